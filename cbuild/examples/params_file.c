/* params_file.c — the reader of params_file.h (the format is documented there). */
#define _POSIX_C_SOURCE 200809L
#include "params_file.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { REAL, INT };

typedef struct {
    const char *name;
    size_t offset; /* in pycoop_params_file */
    int count;
    int type;
} field;

#define CP(member, n, ty) {"controller." #member, offsetof(pycoop_params_file, controller.member), n, ty}
#define PP(member, n, ty) {"plant." #member, offsetof(pycoop_params_file, plant.member), n, ty}

static const field FIELDS[] = {
    CP(kin, PYCOOP_N_KIN, REAL),
    CP(theta0, PYCOOP_N_THETA, REAL),
    CP(adaptation_gain, PYCOOP_N_THETA, REAL),
    CP(lambda_p, PYCOOP_N, REAL),
    CP(gamma, 1, REAL),
    CP(kp, PYCOOP_N, REAL),
    CP(ki, PYCOOP_N, REAL),
    CP(boundary_layer, 1, REAL),
    CP(arm_disturbance_bound, PYCOOP_N, REAL),
    CP(object_disturbance_bound, PYCOOP_N, REAL),
    CP(period, 1, REAL),
    CP(delay_periods, 1, INT),
    CP(adaptation_sign, 1, INT),
    CP(reference.center, 2, REAL),
    CP(reference.radius, 1, REAL),
    CP(reference.period, 1, REAL),
    CP(reference.orientation, 1, REAL),
    CP(reference.orientation_amplitude, 1, REAL),
    CP(reference.force_offset, PYCOOP_N, REAL),
    CP(reference.force_amplitude, PYCOOP_N, REAL),
    CP(reference.force_period, 1, REAL),
    PP(kin, PYCOOP_N_KIN, REAL),
    PP(theta, PYCOOP_N_THETA, REAL),
    PP(disturbance.arm_offset, PYCOOP_N, REAL),
    PP(disturbance.arm_amplitude, PYCOOP_N, REAL),
    PP(disturbance.object_offset, PYCOOP_N, REAL),
    PP(disturbance.object_amplitude, PYCOOP_N, REAL),
    PP(disturbance.period, 1, REAL),
    PP(substeps, 1, INT),
    PP(max_speed, 1, REAL),
    PP(max_force, 1, REAL),
    {"x0", offsetof(pycoop_params_file, x0), 2 * PYCOOP_N, REAL},
};
#define N_FIELDS ((int)(sizeof FIELDS / sizeof FIELDS[0]))

static int fail(char *err, size_t errlen, const char *fmt, ...)
{
    va_list ap;
    if (err && errlen) {
        va_start(ap, fmt);
        vsnprintf(err, errlen, fmt, ap);
        va_end(ap);
    }
    return -1;
}

int pycoop_params_read(const char *path, pycoop_params_file *out, char *err, size_t errlen)
{
    char line[PYCOOP_PARAMS_LINE_MAX];
    int seen[N_FIELDS];
    long lineno = 0;
    int i;
    FILE *fp;
    if (!path || !out) return fail(err, errlen, "pycoop_params_read: null argument");
    if (!(fp = fopen(path, "r"))) return fail(err, errlen, "%s: %s", path, strerror(errno));
    memset(out, 0, sizeof *out);
    memset(seen, 0, sizeof seen);
    while (fgets(line, sizeof line, fp)) {
        char *name, *cursor, *save = 0;
        const field *fd = 0;
        int k;
        ++lineno;
        if (!strchr(line, '\n') && !feof(fp)) {
            fclose(fp);
            return fail(err, errlen, "%s:%ld: line longer than %d characters", path, lineno,
                        PYCOOP_PARAMS_LINE_MAX - 1);
        }
        name = strtok_r(line, " \t\r\n", &save);
        if (!name || name[0] == '#') continue;
        for (i = 0; i < N_FIELDS; ++i)
            if (!strcmp(name, FIELDS[i].name)) { fd = &FIELDS[i]; break; }
        if (!fd) {
            fclose(fp);
            return fail(err, errlen, "%s:%ld: unknown field '%s'", path, lineno, name);
        }
        if (seen[i]++) {
            fclose(fp);
            return fail(err, errlen, "%s:%ld: field '%s' given twice", path, lineno, name);
        }
        for (k = 0; (cursor = strtok_r(0, " \t\r\n", &save)) != 0; ++k) {
            char *end;
            if (k >= fd->count) break;
            errno = 0;
            if (fd->type == REAL) {
                double v = strtod(cursor, &end);
                ((double *)((char *)out + fd->offset))[k] = v;
            } else {
                long v = strtol(cursor, &end, 10);
                if (errno || v < -2147483647L || v > 2147483647L) end = cursor;
                ((int *)((char *)out + fd->offset))[k] = (int)v;
            }
            if (end == cursor || *end) {
                fclose(fp);
                return fail(err, errlen, "%s:%ld: field '%s': value %d '%s' is not %s", path, lineno, name,
                            k + 1, cursor, fd->type == REAL ? "a number" : "an integer");
            }
        }
        if (k != fd->count) {
            fclose(fp);
            return fail(err, errlen, "%s:%ld: field '%s' needs %d value%s, got %s%d", path, lineno, name,
                        fd->count, fd->count == 1 ? "" : "s", cursor ? "more than " : "", k);
        }
    }
    if (ferror(fp)) {
        fclose(fp);
        return fail(err, errlen, "%s: read error", path);
    }
    fclose(fp);
    for (i = 0; i < N_FIELDS; ++i)
        if (!seen[i]) return fail(err, errlen, "%s: field '%s' is missing", path, FIELDS[i].name);
    return 0;
}
