/* params_file.c — the reader of params_file.h (the format is documented there). */
#define _POSIX_C_SOURCE 200809L
#include "params_file.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { REAL, INT, KIN, THETA, MODEL, LIBRARY, STATE, CARRIED };

typedef struct {
    const char *name;
    size_t offset; /* in pycoop_params_file (for KIN/THETA: of the pointer to set) */
    int count;     /* values (for KIN, THETA, MODEL and STATE: from the model) */
    int type;
} field;

#define CP(member, n, ty) {"controller." #member, offsetof(pycoop_params_file, controller.member), n, ty}
#define PP(member, n, ty) {"plant." #member, offsetof(pycoop_params_file, plant.member), n, ty}
#define C PYCOOP_MAX_COORDINATES /* per independent coordinate */
#define J PYCOOP_MAX_JOINTS      /* per joint, arm order */
#define F PYCOOP_MAX_FORCE       /* per internal-wrench channel */
#define W PYCOOP_MAX_TASK        /* per object wrench entry */

static const field FIELDS[] = {
    {"model", 0, 2, MODEL},
    {"library", 0, 2, LIBRARY},
    CP(kin, 0, KIN),
    CP(theta0, 0, THETA),
    CP(adaptation_gain, 0, THETA),
    CP(lambda_p, C, REAL),
    CP(gamma, 1, REAL),
    CP(kp, F, REAL),
    CP(ki, F, REAL),
    CP(boundary_layer, 1, REAL),
    CP(arm_disturbance_bound, J, REAL),
    CP(object_disturbance_bound, W, REAL),
    CP(period, 1, REAL),
    CP(delay_periods, 1, INT),
    CP(adaptation_sign, 1, INT),
    CP(reference.center, 2, REAL),
    CP(reference.radius, 1, REAL),
    CP(reference.period, 1, REAL),
    CP(reference.orientation, 1, REAL),
    CP(reference.orientation_amplitude, 1, REAL),
    CP(reference.force_offset, F, REAL),
    CP(reference.force_amplitude, F, REAL),
    CP(reference.force_period, 1, REAL),
    CP(reference.path, PYCOOP_MAX_PATH, REAL),
    CP(max_speed, 1, REAL),
    CP(max_force, 1, REAL),
    CP(max_torque, J, REAL),
    CP(max_position, J, REAL),
    CP(max_closure, 1, REAL),
    CP(q_start, C, REAL),
    PP(kin, 0, KIN),
    PP(theta, 0, THETA),
    PP(disturbance.arm_offset, J, REAL),
    PP(disturbance.arm_amplitude, J, REAL),
    PP(disturbance.object_offset, W, REAL),
    PP(disturbance.object_amplitude, W, REAL),
    PP(disturbance.period, 1, REAL),
    PP(substeps, 1, INT),
    PP(max_speed, 1, REAL),
    PP(max_force, 1, REAL),
    {"x0", offsetof(pycoop_params_file, x0), 0, STATE},
    {"qc0", offsetof(pycoop_params_file, qc0), 0, CARRIED},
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

void pycoop_params_free(pycoop_params_file *pf)
{
    if (!pf) return;
    free(pf->storage);
    pf->storage = 0;
}

/* The values a field holds, and where they go (model-sized arrays into the storage). */
static int field_count(const field *fd, const pycoop_model *m)
{
    switch (fd->type) {
    case KIN: return m->n_kin;
    case THETA: return m->n_theta;
    case STATE: return 2 * m->n_coordinates;
    case CARRIED: return m->n_carried;
    default: return fd->count;
    }
}

/* One line of fp into line (size bytes: at most size - 2 characters and the '\n'): 1 when read,
 * 0 at the end of the file, -1 for a line too long, -2 for a NUL byte in it. */
static int read_line(FILE *fp, char *line, size_t size)
{
    size_t len = 0;
    int ch, nul = 0;
    while ((ch = getc(fp)) != EOF) {
        if (ch == '\0') nul = 1;
        if (len + 1 >= size) return -1;
        line[len++] = (char)ch;
        if (ch == '\n') break;
    }
    line[len] = '\0';
    if (len > size - 2 && line[len - 1] != '\n') return -1; /* the last line, too long, no newline */
    if (nul) return -2;
    return len > 0 ? 1 : 0;
}

/* The rest of a `library BYTES SHA256` line (after its name, strtok_r state *save): 0 and the
 * values when it holds a positive size and 64 lower-case hex digits, nothing more; else -1. */
static int library_line(char **save, long *size, char sha[65])
{
    const char *bytes = strtok_r(0, " \t\r\n", save), *hex = strtok_r(0, " \t\r\n", save);
    char *end;
    if (!bytes || !hex || strtok_r(0, " \t\r\n", save) || strlen(hex) != 64 ||
        strspn(hex, "0123456789abcdef") != 64)
        return -1;
    errno = 0;
    *size = strtol(bytes, &end, 10);
    if (errno || end == bytes || *end || *size <= 0) return -1;
    memcpy(sha, hex, 65);
    return 0;
}

static int read_file(const char *path, const pycoop_model *model, pycoop_params_file *out, char *err,
                     size_t errlen)
{
    char line[PYCOOP_PARAMS_LINE_MAX + 1]; /* PYCOOP_PARAMS_LINE_MAX - 1 characters, '\n', NUL */
    int got;
    int seen[N_FIELDS];
    long lineno = 0;
    int i;
    double *next;
    FILE *fp;
    if (!path || !out || !model) return fail(err, errlen, "pycoop_params_read: null argument");
    if (pycoop_model_check(model))
        return fail(err, errlen, "pycoop_params_read: %s", pycoop_status_message(PYCOOP_ERR_MODEL));
    if (!(fp = fopen(path, "r"))) return fail(err, errlen, "%s: %s", path, strerror(errno));
    memset(out, 0, sizeof *out);
    memset(seen, 0, sizeof seen);
    /* kin twice (controller, plant), Θ three times (theta0, adaptation_gain, theta) */
    out->storage = malloc((size_t)(2 * model->n_kin + 3 * model->n_theta) * sizeof(double));
    if (!out->storage) {
        fclose(fp);
        return fail(err, errlen, "%s: out of memory", path);
    }
    next = out->storage;
    out->controller.model = out->plant.model = model;
    while ((got = read_line(fp, line, sizeof line)) != 0) {
        char *name, *cursor, *save = 0;
        const field *fd = 0;
        int k;
        ++lineno;
        if (got == -1) {
            fclose(fp);
            return fail(err, errlen, "%s:%ld: line longer than %d characters", path, lineno,
                        PYCOOP_PARAMS_LINE_MAX - 1);
        }
        if (got == -2) {
            fclose(fp);
            return fail(err, errlen, "%s:%ld: a NUL byte in the line (not a text file?)", path, lineno);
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
        if (fd->type == MODEL) {
            const char *got_name = strtok_r(0, " \t\r\n", &save), *got_hash = strtok_r(0, " \t\r\n", &save);
            const char *got_prefix = strtok_r(0, " \t\r\n", &save);
            if (!got_name || !got_hash || !got_prefix || strtok_r(0, " \t\r\n", &save) ||
                strcmp(got_name, model->name) || strcmp(got_hash, model->hash) || strcmp(got_prefix, model->prefix)) {
                fclose(fp);
                pycoop_params_free(out);
                return fail(err, errlen, "%s:%ld: written for model '%s %.12s', this program has '%s %.12s'", path,
                            lineno, got_name ? got_name : "?", got_hash ? got_hash : "?", model->name, model->hash);
            }
            continue;
        }
        if (fd->type == LIBRARY) {
            long size;
            char sha[65];
            if (library_line(&save, &size, sha)) {
                fclose(fp);
                return fail(err, errlen, "%s:%ld: expected 'library BYTES SHA256' (the model library's size and "
                            "SHA-256, 64 hex digits)", path, lineno);
            }
            continue;
        }
        if (fd->type == KIN || fd->type == THETA) {
            *(double **)((char *)out + fd->offset) = next;
            next += field_count(fd, model);
        }
        for (k = 0; (cursor = strtok_r(0, " \t\r\n", &save)) != 0; ++k) {
            char *end;
            if (k >= field_count(fd, model)) break;
            errno = 0;
            if (fd->type == KIN || fd->type == THETA) {
                (*(double **)((char *)out + fd->offset))[k] = strtod(cursor, &end);
            } else if (fd->type == REAL || fd->type == STATE || fd->type == CARRIED) {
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
                            k + 1, cursor, fd->type == INT ? "an integer" : "a number");
            }
        }
        if (cursor || k != field_count(fd, model)) { /* cursor: a value beyond the field's count */
            fclose(fp);
            pycoop_params_free(out);
            return fail(err, errlen, "%s:%ld: field '%s' needs %d value%s, got %s%d", path, lineno, name,
                        field_count(fd, model), field_count(fd, model) == 1 ? "" : "s", cursor ? "more than " : "", k);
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

int pycoop_params_read(const char *path, const pycoop_model *model, pycoop_params_file *out, char *err,
                       size_t errlen)
{
    const int rc = read_file(path, model, out, err, errlen);
    if (rc && out) pycoop_params_free(out);
    return rc;
}

/* The tokens after NAME on the first line whose first token is NAME (strtok_r into line), or -1. */
static int find_line(FILE *fp, const char *name, char *line, size_t size, char **save, long *lineno)
{
    while (fgets(line, (int)size, fp)) {
        const char *first = strtok_r(line, " \t\r\n", save);
        ++*lineno;
        if (first && !strcmp(first, name)) return 0;
    }
    return -1;
}

int pycoop_params_model(const char *path, char *prefix, size_t size, char *err, size_t errlen)
{
    char line[PYCOOP_PARAMS_LINE_MAX + 1], *save = 0;
    const char *tokens[3];
    long lineno = 0;
    int k;
    FILE *fp;
    if (!path || !prefix || !size) return fail(err, errlen, "pycoop_params_model: null argument");
    if (!(fp = fopen(path, "r"))) return fail(err, errlen, "%s: %s", path, strerror(errno));
    if (find_line(fp, "model", line, sizeof line, &save, &lineno)) {
        fclose(fp);
        return fail(err, errlen, "%s: no 'model NAME HASH PREFIX' line", path);
    }
    fclose(fp);
    for (k = 0; k < 3; ++k) tokens[k] = strtok_r(0, " \t\r\n", &save);
    if (!tokens[2] || strlen(tokens[2]) + 1 > size)
        return fail(err, errlen, "%s:%ld: expected 'model NAME HASH PREFIX'", path, lineno);
    memcpy(prefix, tokens[2], strlen(tokens[2]) + 1);
    return 0;
}

int pycoop_params_library(const char *path, long *bytes, char sha256[65], char *err, size_t errlen)
{
    char line[PYCOOP_PARAMS_LINE_MAX + 1], *save = 0;
    long lineno = 0;
    int rc;
    FILE *fp;
    if (!path || !bytes || !sha256) return fail(err, errlen, "pycoop_params_library: null argument");
    if (!(fp = fopen(path, "r"))) return fail(err, errlen, "%s: %s", path, strerror(errno));
    rc = find_line(fp, "library", line, sizeof line, &save, &lineno);
    fclose(fp);
    if (rc) return fail(err, errlen, "%s: no 'library BYTES SHA256' line (written by pycoop export-params)", path);
    if (library_line(&save, bytes, sha256))
        return fail(err, errlen, "%s:%ld: expected 'library BYTES SHA256' (the model library's size and "
                    "SHA-256, 64 hex digits)", path, lineno);
    return 0;
}
