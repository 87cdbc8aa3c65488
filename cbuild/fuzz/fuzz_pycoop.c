/* fuzz_pycoop.c — a libFuzzer target for the runtime's entry points and the params reader.
 *
 * Each input picks a target from its first byte and drives it with the rest:
 *   0  pycoop_controller_params_check / _init on mutated parameters, then a run of
 *      pycoop_controller_step calls on mutated measurements (and, now and then, a corrupted
 *      tick or reset);
 *   1  pycoop_plant_params_check / pycoop_plant_eval on mutated parameters, states, torques;
 *   2  pycoop_plant_advance likewise (with a step h);
 *   3  pycoop_params_read on the bytes as a parameter file.
 * Parameters and states start from a real scenario (the parameter file named by
 * $PYCOOP_FUZZ_PARAMS, written by `pycoop export-params seed`) and are mutated field by field
 * with values from the input: kept, scaled, raw doubles, or one of the special values
 * (0, ±1e300, ±inf, NaN, denormals, huge integers).
 *
 * Oracles (a violation aborts, which the fuzzer reports as a crash), besides ASan/UBSan:
 *   - every status is one of the table's codes; messages are terminated and fit their buffer;
 *   - PYCOOP_OK from a step: τ finite and |τ_i| <= max_torque_i; from eval/advance: every
 *     output finite;
 *   - a refused step changes neither the controller (its bytes and its memory) nor τ; a
 *     refused advance leaves x unchanged.
 *
 * Build with libFuzzer: cbuild/fuzz/run.sh. With -DPYCOOP_FUZZ_STANDALONE it has its own main()
 * that feeds N pseudo-random inputs (tests/test_fuzz.py builds it with any C compiler):
 *   fuzz_standalone PARAMS N SEED   -> prints "inputs N calls C failures 0"
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <pycoop.h>

#include "fuzz_oracle.h"
#include "params_file.h"

PYCOOP_EXPORT const pycoop_model *pycoop_planar_model(void);

static pycoop_params_file base;        /* the scenario's parameters */
static double base_q[PYCOOP_MAX_JOINTS], base_dq[PYCOOP_MAX_JOINTS], base_f[PYCOOP_MAX_JOINTS];
static int ready;
static unsigned long long calls;       /* calls into the runtime, reported by the standalone driver */
static unsigned long long steps_ok, steps_refused, saturated_steps, reads_ok;
static pycoop_controller controller, saved;
static char tmp_path[256];

#define CHECK(cond)                                                                          \
    do {                                                                                     \
        if (!(cond)) {                                                                       \
            fprintf(stderr, "fuzz_pycoop: oracle failed at %s:%d: %s\n", __FILE__, __LINE__, #cond); \
            abort();                                                                         \
        }                                                                                    \
    } while (0)

typedef struct {
    const uint8_t *data;
    size_t size, pos;
} input;

static unsigned take(input *in)
{
    return in->pos < in->size ? in->data[in->pos++] : 0u;
}

static int empty(const input *in) { return in->pos >= in->size; }

static double raw_double(input *in)
{
    uint64_t bits = 0;
    double v;
    int i;
    for (i = 0; i < 8; ++i) bits = bits << 8 | take(in);
    memcpy(&v, &bits, sizeof v);
    return v;
}

static const double SPECIAL[] = {0.0, -0.0, 1.0, -1.0, 1e300, -1e300, 1e306, 1e200, -1e200, 1e-300, 4.9e-324,
                                 1e308, -1e308, 2147483647.0, 4294967297.0, 1e20};

/* a value near `v` or a hostile one, chosen by the input */
static double mutate(input *in, double v)
{
    const unsigned k = take(in);
    switch (k % 10) {
    case 0: case 1: case 2: return v;
    case 3: return v * (1.0 + ((double)take(in) - 128.0) / 64.0);
    case 4: return v + ((double)take(in) - 128.0) / 16.0;
    case 5: return raw_double(in);
    case 6: return SPECIAL[take(in) % (sizeof SPECIAL / sizeof SPECIAL[0])];
    case 7: return (take(in) & 1) ? INFINITY : -INFINITY;
    case 8: return NAN;
    default: return v * 1e3;
    }
}

static void check_message(const char *msg, size_t size)
{
    CHECK(memchr(msg, '\0', size) != 0);
}

/* ---- target 0: the controller ---- */
static void mutate_controller(input *in, pycoop_controller_params *p, double *kin, double *theta0, double *gain)
{
    const pycoop_model *m = p->model;
    double *reals[] = {&p->gamma, &p->boundary_layer, &p->period, &p->max_speed, &p->max_force,
                       &p->lambda_p[0], &p->lambda_p[1], &p->lambda_p[2], &p->kp[0], &p->kp[1], &p->kp[2],
                       &p->ki[0], &p->ki[1], &p->ki[2], &p->arm_disturbance_bound[0],
                       &p->object_disturbance_bound[1], &p->max_torque[0], &p->max_torque[3], &p->max_torque[5],
                       &p->reference.center[0], &p->reference.radius, &p->reference.period,
                       &p->reference.orientation_amplitude, &p->reference.force_offset[0],
                       &p->reference.force_period, &kin[0], &kin[5], &theta0[0], &theta0[m->n_theta - 1],
                       &gain[m->n_theta - 1]};
    const int n_reals = (int)(sizeof reals / sizeof reals[0]);
    unsigned edits = take(in) % 4, e;
    for (e = 0; e < edits; ++e) {
        const unsigned which = take(in);
        if (which % 16 == 15) {
            p->delay_periods = (int)(take(in) | take(in) << 8) - 100;
        } else if (which % 16 == 14) {
            p->adaptation_sign = (int)(take(in) % 5) - 2;
        } else {
            double *v = reals[which % n_reals];
            *v = mutate(in, *v);
        }
    }
}

static void measurement(input *in, double *q, double *dq, double *f, int n2, int nt)
{
    int i;
    const unsigned mode = take(in) % 4;
    for (i = 0; i < n2; ++i) q[i] = base_q[i], dq[i] = base_dq[i];
    for (i = 0; i < nt; ++i) f[i] = base_f[i];
    if (mode == 0) return;
    for (i = 0; i < n2; ++i) {
        if (take(in) % 3 == 0) q[i] = mutate(in, q[i]);
        if (take(in) % 3 == 0) dq[i] = mutate(in, dq[i]);
    }
    for (i = 0; i < nt; ++i)
        if (take(in) % 3 == 0) f[i] = mutate(in, f[i]);
}

static void fuzz_controller(input *in)
{
    const pycoop_model *m = base.controller.model;
    const int n2 = 2 * m->n_coordinates, nt = m->n_force;
    pycoop_controller_params p = base.controller;
    double kin[256], theta0[256], gain[256], memory[1024], memory_saved[1024];
    char message[96];
    long size = pycoop_controller_memory_size(m);
    int status, steps, k;
    CHECK(size > 0 && size <= 1024 && m->n_kin <= 256 && m->n_theta <= 256);
    memcpy(kin, p.kin, (size_t)m->n_kin * sizeof(double));
    memcpy(theta0, p.theta0, (size_t)m->n_theta * sizeof(double));
    memcpy(gain, p.adaptation_gain, (size_t)m->n_theta * sizeof(double));
    p.kin = kin, p.theta0 = theta0, p.adaptation_gain = gain;
    mutate_controller(in, &p, kin, theta0, gain);
    status = pycoop_controller_params_check(&p, message, sizeof message); ++calls;
    CHECK(known_status(status));
    check_message(message, sizeof message);
    status = pycoop_controller_init(&controller, &p, memory, size); ++calls;
    CHECK(known_status(status));
    if (status) return;
    steps = 1 + (int)(take(in) % 24);
    for (k = 0; k < steps && !empty(in); ++k) {
        double q[PYCOOP_MAX_JOINTS], dq[PYCOOP_MAX_JOINTS], f[PYCOOP_MAX_JOINTS], tau[PYCOOP_MAX_JOINTS],
            tau_before[PYCOOP_MAX_JOINTS];
        const unsigned op = take(in) % 32;
        const double t = (op == 31) ? mutate(in, 0.001 * k) : 0.001 * (double)controller.tick;
        int i;
        if (op == 30) {              /* a corrupted tick (an uninitialised struct) */
            controller.tick = (long)(int16_t)(take(in) | take(in) << 8);
        } else if (op == 29) {
            CHECK(pycoop_controller_reset(&controller) == PYCOOP_OK || controller.tick < 0); ++calls;
            continue;
        }
        measurement(in, q, dq, f, n2, nt);
        for (i = 0; i < n2; ++i) tau[i] = tau_before[i] = 12345.0 + i;
        saved = controller;
        memcpy(memory_saved, memory, (size_t)size * sizeof(double));
        status = pycoop_controller_step(&controller, t, q, dq, f, tau); ++calls;
        CHECK(known_status(status));
        if (status == PYCOOP_OK) {
            ++steps_ok;
            if (controller.saturated) ++saturated_steps;
            CHECK(finite(tau, n2));
            for (i = 0; i < n2; ++i) CHECK(fabs(tau[i]) <= controller.p.max_torque[i]);
        } else {
            ++steps_refused; /* atomic: nothing changed */
            CHECK(memcmp(&saved, &controller, sizeof controller) == 0);
            CHECK(memcmp(memory_saved, memory, (size_t)size * sizeof(double)) == 0);
            CHECK(memcmp(tau, tau_before, (size_t)n2 * sizeof(double)) == 0);
        }
        {
            double e_p[PYCOOP_MAX_JOINTS], th[256];
            status = pycoop_controller_errors(&controller, e_p, 0, 0); ++calls;
            CHECK(known_status(status));
            status = pycoop_controller_estimates(&controller, th); ++calls;
            CHECK(known_status(status));
            if (status == PYCOOP_OK) CHECK(finite(th, m->n_theta));
        }
        if (controller.tick < 0) controller.tick = 0;
    }
}

/* ---- targets 1, 2: the plant ---- */
static void mutate_plant(input *in, pycoop_plant_params *p, double *kin, double *theta)
{
    const pycoop_model *m = p->model;
    double *reals[] = {&p->max_speed, &p->max_force, &p->disturbance.period, &p->disturbance.arm_offset[0],
                       &p->disturbance.object_amplitude[2], &kin[0], &kin[3], &kin[m->n_kin - 1], &theta[0],
                       &theta[m->n_theta - 1], &theta[m->n_theta / 2]};
    const int n_reals = (int)(sizeof reals / sizeof reals[0]);
    unsigned edits = take(in) % 3, e;
    for (e = 0; e < edits; ++e) {
        const unsigned which = take(in);
        if (which % 8 == 7)
            p->substeps = (int)(take(in) % 4 == 0 ? (int32_t)(take(in) << 24 | take(in) << 16 | take(in)) : (int)(take(in) % 6) - 1);
        else {
            double *v = reals[which % n_reals];
            *v = mutate(in, *v);
        }
    }
}

static void fuzz_plant(input *in, int advance)
{
    const pycoop_model *m = base.plant.model;
    const int n = m->n_coordinates, nt = m->n_force;
    pycoop_plant_params p = base.plant;
    double kin[256], theta[256], x[2 * PYCOOP_MAX_COORDINATES], x_before[2 * PYCOOP_MAX_COORDINATES], tau[PYCOOP_MAX_JOINTS];
    char message[64];
    int status, i, rounds, r;
    memcpy(kin, p.kin, (size_t)m->n_kin * sizeof(double));
    memcpy(theta, p.theta, (size_t)m->n_theta * sizeof(double));
    p.kin = kin, p.theta = theta;
    mutate_plant(in, &p, kin, theta);
    status = pycoop_plant_params_check(&p, message, sizeof message); ++calls;
    CHECK(known_status(status));
    check_message(message, sizeof message);
    if (p.substeps > 64) p.substeps = 64 + p.substeps % 2; /* keep the fuzzer fast; the bound is checked above */
    rounds = 1 + (int)(take(in) % 4);
    for (r = 0; r < rounds && !empty(in); ++r) {
        const double t = mutate(in, 0.01);
        for (i = 0; i < 2 * n; ++i) x[i] = mutate(in, base.x0[i]);
        for (i = 0; i < 2 * n; ++i) tau[i] = mutate(in, 5.0);
        if (!advance) {
            double ddq[PYCOOP_MAX_JOINTS], f[PYCOOP_MAX_JOINTS], F[PYCOOP_MAX_JOINTS], qc[PYCOOP_MAX_CARRIED], dqc[PYCOOP_MAX_CARRIED];
            status = pycoop_plant_eval(&p, t, x, tau, ddq, f, F, qc, dqc); ++calls;
            CHECK(known_status(status));
            if (status == PYCOOP_OK)
                CHECK(finite(ddq, n) && finite(f, nt) && finite(F, 2 * nt) && finite(qc, n) && finite(dqc, n));
        } else {
            const double h = mutate(in, 0.001);
            memcpy(x_before, x, sizeof x);
            status = pycoop_plant_advance(&p, t, h, tau, x, 0); ++calls;   /* planar: no carried q_c */
            CHECK(known_status(status));
            if (status == PYCOOP_OK) CHECK(finite(x, 2 * n));
            else CHECK(memcmp(x, x_before, (size_t)(2 * n) * sizeof(double)) == 0);
        }
    }
}

/* ---- target 3: the params reader ---- */
static void fuzz_reader(input *in)
{
    pycoop_params_file pf;
    char err[128];
    FILE *fp = fopen(tmp_path, "wb");
    int rc;
    if (!fp) return;
    if (in->size > in->pos) fwrite(in->data + in->pos, 1, in->size - in->pos, fp);
    fclose(fp);
    memset(err, 'x', sizeof err);
    rc = pycoop_params_read(tmp_path, base.controller.model, &pf, err, sizeof err); ++calls;
    if (rc == 0) {
        char message[128];
        ++reads_ok;
        CHECK(known_status(pycoop_controller_params_check(&pf.controller, message, sizeof message))); ++calls;
        CHECK(known_status(pycoop_plant_params_check(&pf.plant, message, sizeof message))); ++calls;
        pycoop_params_free(&pf);
        return;
    }
    CHECK(memchr(err, '\0', sizeof err) != 0);
}

static void report(void)
{
    fprintf(stderr, "fuzz_pycoop: calls %llu (steps ok %llu, of which saturated %llu; refused %llu; files read %llu)\n",
            calls, steps_ok, saturated_steps, steps_refused, reads_ok);
}

static void setup(void)
{
    const char *path = getenv("PYCOOP_FUZZ_PARAMS");
    const pycoop_model *m = pycoop_planar_model();
    char err[512];
    double tau[PYCOOP_MAX_JOINTS] = {0};
    int i;
    if (!path || pycoop_params_read(path, m, &base, err, sizeof err)) {
        fprintf(stderr, "fuzz_pycoop: set PYCOOP_FUZZ_PARAMS to a parameter file (pycoop export-params seed): %s\n",
                path ? err : "unset");
        exit(2);
    }
    for (i = 0; i < m->n_coordinates; ++i) base_q[i] = base.x0[i], base_dq[i] = base.x0[m->n_coordinates + i];
    if (pycoop_plant_eval(&base.plant, 0.0, base.x0, tau, 0, base_f, 0, base_q + m->n_coordinates,
                          base_dq + m->n_coordinates)) {
        fprintf(stderr, "fuzz_pycoop: the base state is not valid\n");
        exit(2);
    }
    snprintf(tmp_path, sizeof tmp_path, "/tmp/fuzz_pycoop_%ld.params", (long)getpid());
#ifndef PYCOOP_FUZZ_STANDALONE
    atexit(report);
#endif
    ready = 1;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    input in;
    if (!ready) setup();
    in.data = data, in.size = size, in.pos = 0;
    switch (take(&in) % 4) {
    case 0: fuzz_controller(&in); break;
    case 1: fuzz_plant(&in, 0); break;
    case 2: fuzz_plant(&in, 1); break;
    default:
        if (size < 8192) fuzz_reader(&in);
    }
    return 0;
}

#ifdef PYCOOP_FUZZ_STANDALONE
/* N inputs of xorshift bytes: most drive targets 0-2; target-3 inputs are a real parameter file
 * with a few bytes flipped, cut or doubled (pure noise would not reach past the first line). */
int main(int argc, char **argv)
{
    static uint8_t buf[8192];
    static char text[65536];
    unsigned long long state, n, i;
    size_t text_len = 0;
    FILE *fp;
    if (argc != 4) {
        fprintf(stderr, "usage: %s PARAMS N SEED\n", argv[0]);
        return 2;
    }
    setenv("PYCOOP_FUZZ_PARAMS", argv[1], 1);
    n = strtoull(argv[2], 0, 10);
    state = strtoull(argv[3], 0, 10) * 2654435761ULL + 88172645463325252ULL;
    if ((fp = fopen(argv[1], "rb"))) {
        text_len = fread(text, 1, sizeof text - 1, fp);
        fclose(fp);
    }
    for (i = 0; i < n; ++i) {
        size_t size, k;
        state ^= state << 13, state ^= state >> 7, state ^= state << 17;
        if (state % 8 == 3 && text_len > 0 && text_len < sizeof buf) {
            size_t flips = state >> 8 & 7;
            buf[0] = 3;
            memcpy(buf + 1, text, text_len);
            size = 1 + text_len;
            for (k = 0; k < flips; ++k) {
                state ^= state << 13, state ^= state >> 7, state ^= state << 17;
                buf[1 + state % text_len] = (uint8_t)(state >> 40);
            }
            if (state >> 20 & 1) size = 1 + (state >> 24) % text_len;
        } else {
            size = 1 + (size_t)(state >> 32) % 600;
            for (k = 0; k < size; ++k) {
                state ^= state << 13, state ^= state >> 7, state ^= state << 17;
                buf[k] = (uint8_t)(state >> 24);
            }
        }
        LLVMFuzzerTestOneInput(buf, size);
    }
    unlink(tmp_path);
    printf("inputs %llu calls %llu failures 0 (steps ok %llu, of which saturated %llu; refused %llu; files read "
           "%llu)\n", n, calls, steps_ok, saturated_steps, steps_refused, reads_ok);
    return 0;
}
#endif
