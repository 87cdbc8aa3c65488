/* fuzz_spatial.c — a random driver for the spatial controller and plant (gcc, ASan + UBSan).
 *
 *   fuzz_spatial PARAMS CALLS SEED [SKIP]
 *
 * PARAMS is the parameter file of a spatial scenario (`pycoop export-params dual-ur5`), CALLS the
 * number of runtime calls to make (at least), SEED the generator's seed, SKIP (optional) the
 * letters of the fault classes whose accepted hostile inputs end an episode unjudged (below;
 * "qr" runs clean on this revision).
 * Built with the model library's generated C, the symbol of its table given as
 * -DPYCOOP_FUZZ_MODEL=<prefix>model (cbuild/fuzz/run_spatial.sh builds and runs it). Prints
 * "calls C episodes E failures 0 ..." and exits 0, or names the first oracle that failed and
 * aborts.
 *
 * Setup: the closed loop of the file (plant_eval, controller step, plant_advance at the file's
 * period) runs TICKS ticks from x0; its measurements (q, q̇, f at each tick) are the good inputs,
 * and its states the plant's. Then, until CALLS calls have been made, random episodes:
 *
 *   controller: two controllers from the same parameters, A (fuzzed) and B (fresh), take the same
 *     good measurements from tick 0; before some ticks A also gets hostile steps: the good
 *     measurement with entries of q, q̇, f or t mutated (kept, scaled, shifted, raw bits,
 *     0, ±1e300, ±inf, NaN, a glitch of ±0.5–2 rad on one joint or on all of arm b), or a
 *     negative tick. Oracles:
 *       - a refused step changes nothing: A's struct and memory byte-identical, τ untouched;
 *       - an accepted step's τ is finite with |τ_i| <= max_torque_i, Θ̂ and the errors finite;
 *       - while A has accepted no hostile input it equals B (every field, its memory, τ);
 *       - an accepted hostile input is A's step of that tick (B takes the good one); after one of
 *         a class not in SKIP, RECOVERY good ticks: A steps whenever B does (except that a good
 *         step at a time not after an accepted hostile one's may be refused: time runs forward;
 *         "held", and then A changes nothing), its e_p ends within
 *         1e-6 rad of B's (back on the same IK branch), and where only joint positions were
 *         hostile its τ within TORQUE_TOL × max_torque_i of B's (a plausible but wrong rate,
 *         force or time moves Θ̂ and the force integral legitimately).
 *     Classes: q (joint positions), v (joint rates), f (internal force), t (time); n: a mutation
 *     that kept every value.
 *   plant eval: at a tick's state, arm b's warm start corrupted by up to 1e-6, 0.1 or 3 rad:
 *     refused ⇒ qc byte-identical; accepted ⇒ within PYCOOP_CLOSURE_MAX_CORRECTION of the warm
 *     start, and on the loop's solution (1e-8 rad) with its internal force (1e-6). Class r: an
 *     accepted solution off the loop's from a warm start farther than that from it (the closure
 *     residual's rotation error, vee of the skew part of R_tᵀR, vanishes at a half turn too, so
 *     Newton can close the chain with arm b's tip turned by π). At a hostile state and torque:
 *     refused ⇒ qc unchanged; accepted ⇒ every output finite.
 *   plant advance: hostile x, τ, t, h: refused ⇒ x and qc unchanged; accepted ⇒ finite.
 *   params: kin rotations, Θ masses, the path's period and harmonics, gains, limits, substeps
 *     mutated: a known status and a terminated message; accepted ⇒ masses >= 0, rotations
 *     orthonormal to 1e-12 with det > 0, period and harmonics > 0; then one step or evaluation
 *     with them is finite or refused.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <pycoop.h>

#include "fuzz_oracle.h"
#include "params_file.h"

#ifndef PYCOOP_FUZZ_MODEL
#error "define PYCOOP_FUZZ_MODEL as the model library's table function, e.g. pycoop_s01cc39d097_model"
#endif
PYCOOP_EXPORT const pycoop_model *PYCOOP_FUZZ_MODEL(void);

#define TICKS 600            /* the good closed loop's length, ticks */
#define RECOVERY 40          /* good ticks after the last hostile one */
/* of max_torque_i: a recovered A's torque agrees with B's. A joint-position reading inside every
 * limit (arm b up to limits.closure off the closure) is accepted, and its adaptation step stays in
 * Θ̂: seed 11 of a 1e7-call run measured 1.05 % and 2.04 % of max_torque_i after such readings
 * (a hostile reading let into Θ̂ drives the torque to about 600 × max_torque_i), hence 5 %. */
#define TORQUE_TOL 0.05
#define MEMORY 2048

static pycoop_params_file base;
static const pycoop_model *model;
static int n, nt;
static double good_t[TICKS], good_q[TICKS][PYCOOP_MAX_JOINTS], good_dq[TICKS][PYCOOP_MAX_JOINTS];
static double good_f[TICKS][PYCOOP_MAX_JOINTS], good_x[TICKS][2 * PYCOOP_MAX_COORDINATES], good_qc[TICKS][PYCOOP_MAX_CARRIED];
static double good_tau_before[TICKS][PYCOOP_MAX_JOINTS];
static unsigned long long calls, episodes, steps_ok, steps_refused, hostile_accepted, skipped, recovered, held;
static unsigned long long evals_ok, evals_refused, branch_refusals, advances_ok, advances_refused, params_refused;
static const char *skip = "";
static uint64_t state;

#define CHECK(cond)                                                                                        \
    do {                                                                                                   \
        if (!(cond)) {                                                                                     \
            fprintf(stderr, "fuzz_spatial: oracle failed at %s:%d (call %llu, episode %llu): %s\n", __FILE__, \
                    __LINE__, calls, episodes, #cond);                                                     \
            abort();                                                                                       \
        }                                                                                                  \
    } while (0)

static uint64_t next(void)
{
    state ^= state << 13, state ^= state >> 7, state ^= state << 17;
    return state;
}

static unsigned pick(unsigned k) { return (unsigned)(next() % k); }
static double uniform(double lo, double hi) { return lo + (hi - lo) * (double)(next() >> 11) * 0x1p-53; }

static const double SPECIAL[] = {0.0, -0.0, 1.0, -1.0, 1e300, -1e300, 1e306, -1e200, 1e-300, 4.9e-324, 1e308,
                                 -1e308, 2147483647.0, 1e20, 1e9, -1e9};

/* a value near v or a hostile one */
static double mutate(double v)
{
    switch (pick(10)) {
    case 0: return v * uniform(-3.0, 3.0);
    case 1: return v + uniform(-8.0, 8.0);
    case 2: { uint64_t bits = next(); double r; memcpy(&r, &bits, sizeof r); return r; }
    case 3: return SPECIAL[pick(sizeof SPECIAL / sizeof SPECIAL[0])];
    case 4: return pick(2) ? INFINITY : -INFINITY;
    case 5: return NAN;
    case 6: return v * 1e3;
    case 7: return v + uniform(-1e-3, 1e-3);
    default: return v + (pick(2) ? 1.0 : -1.0) * uniform(0.5, 2.0);   /* a glitch */
    }
}

static double wrap(double x) { return remainder(x, 6.283185307179586476925); }

/* ---- the controller ---- */

static int step(pycoop_controller *c, double t, const double *q, const double *dq, const double *f, double *tau)
{
    ++calls;
    return pycoop_controller_step(c, t, q, dq, f, tau);
}

/* A and B hold the same state (every field but the pointers, which point into their own memory) */
static int same(const pycoop_controller *a, const double *ma, const pycoop_controller *b, const double *mb, long size)
{
    return a->tick == b->tick && a->saturated == b->saturated && !memcmp(ma, mb, (size_t)size * sizeof(double)) &&
           !memcmp(a->force_integral, b->force_integral, sizeof a->force_integral) &&
           !memcmp(a->f_ring, b->f_ring, sizeof a->f_ring) && !memcmp(a->fd_ring, b->fd_ring, sizeof a->fd_ring) &&
           !memcmp(a->q_d, b->q_d, sizeof a->q_d) && !memcmp(a->dq_d, b->dq_d, sizeof a->dq_d) &&
           !memcmp(a->e_p, b->e_p, sizeof a->e_p) && !memcmp(a->e_v, b->e_v, sizeof a->e_v) &&
           !memcmp(a->f_d, b->f_d, sizeof a->f_d) && !memcmp(a->f_c, b->f_c, sizeof a->f_c) &&
           !memcmp(a->e_f, b->e_f, sizeof a->e_f) && !memcmp(a->tau, b->tau, sizeof a->tau);
}

static void check_accepted(const pycoop_controller *c, const double *tau)
{
    double theta[512], e_p[PYCOOP_MAX_JOINTS], e_v[PYCOOP_MAX_JOINTS], e_f[PYCOOP_MAX_JOINTS];
    int i;
    CHECK(finite(tau, 2 * n));
    for (i = 0; i < 2 * n; ++i) CHECK(fabs(tau[i]) <= c->p.max_torque[i]);
    CHECK(pycoop_controller_estimates(c, theta) == PYCOOP_OK); ++calls;
    CHECK(finite(theta, model->n_theta));
    CHECK(pycoop_controller_errors(c, e_p, e_v, e_f) == PYCOOP_OK); ++calls;
    CHECK(finite(e_p, n) && finite(e_v, n) && finite(e_f, nt));
}

/* one hostile step on A at tick k; returns the classes of an accepted hostile input ("" if refused) */
static const char *hostile_step(pycoop_controller *a, double *memory, long size, int k, char *classes,
                                double *t_used)
{
    static pycoop_controller saved;
    static double saved_memory[MEMORY];
    double q[PYCOOP_MAX_JOINTS], dq[PYCOOP_MAX_JOINTS], f[PYCOOP_MAX_JOINTS], tau[PYCOOP_MAX_JOINTS];
    double tau_before[PYCOOP_MAX_JOINTS], t = good_t[k];
    int i, status, mutated_q = 0, mutated_v = 0, mutated_f = 0, mutated_t = 0, struct_edit = 0;
    long tick = a->tick;
    memcpy(q, good_q[k], sizeof q), memcpy(dq, good_dq[k], sizeof dq), memcpy(f, good_f[k], sizeof f);
    switch (pick(8)) {
    case 0: q[pick(2 * n)] = mutate(q[0]), mutated_q = 1; break;                      /* one joint */
    case 1: { const double d = uniform(-2.0, 2.0); for (i = n; i < 2 * n; ++i) q[i] += d; mutated_q = 1; break; }
    case 2: dq[pick(2 * n)] = mutate(dq[pick(2 * n)]), mutated_v = 1; break;
    case 3: f[pick(nt)] = mutate(f[pick(nt)] + 10.0), mutated_f = 1; break;
    case 4: t = pick(2) ? mutate(t) : t - uniform(0.0, 0.01) * pick(3), mutated_t = 1; break;
    case 5: a->tick = -1 - (long)pick(1000), struct_edit = 1; break;                   /* a corrupt struct */
    default:                                                                           /* several at once */
        for (i = 0; i < 2 * n; ++i) {
            if (!pick(4)) q[i] = mutate(q[i]), mutated_q = 1;
            if (!pick(4)) dq[i] = mutate(dq[i]), mutated_v = 1;
        }
        for (i = 0; i < nt; ++i)
            if (!pick(4)) f[i] = mutate(f[i]), mutated_f = 1;
    }
    for (i = 0; i < PYCOOP_MAX_JOINTS; ++i) tau[i] = tau_before[i] = 12345.0 + i;   /* the whole array: compared whole */
    saved = *a;
    memcpy(saved_memory, memory, (size_t)size * sizeof(double));
    status = step(a, t, q, dq, f, tau);
    CHECK(known_status(status));
    if (struct_edit) {
        CHECK(status != PYCOOP_OK);   /* a negative tick is refused */
        a->tick = tick, saved.tick = tick;
    }
    if (status != PYCOOP_OK) {
        ++steps_refused;
        CHECK(memcmp(&saved, a, sizeof *a) == 0);
        CHECK(memcmp(saved_memory, memory, (size_t)size * sizeof(double)) == 0);
        CHECK(memcmp(tau, tau_before, sizeof tau) == 0);
        classes[0] = '\0';
        return classes;
    }
    ++steps_ok, ++hostile_accepted;
    check_accepted(a, tau);
    *t_used = t;
    i = 0;
    if (mutated_q) classes[i++] = 'q';
    if (mutated_v) classes[i++] = 'v';
    if (mutated_f) classes[i++] = 'f';
    if (mutated_t) classes[i++] = 't';
    if (!i) classes[i++] = 'n';       /* a mutation that kept every value */
    classes[i] = '\0';
    return classes;
}

static void controller_episode(void)
{
    static pycoop_controller a, b;
    static double ma[MEMORY], mb[MEMORY];
    const long size = pycoop_controller_memory_size(model);
    const int ticks = pick(16) ? 1 + (int)pick(48) : 1 + (int)pick(TICKS - RECOVERY - 1);
    const double hostile_rate = uniform(0.05, 0.5);
    double tau_a[PYCOOP_MAX_JOINTS], tau_b[PYCOOP_MAX_JOINTS];
    char accepted[8] = "", classes[8];
    double ahead = -INFINITY;   /* the latest time of an accepted hostile step */
    int k, i, s;
    CHECK(size > 0 && size <= MEMORY);
    CHECK(pycoop_controller_init(&a, &base.controller, ma, size) == PYCOOP_OK); ++calls;
    CHECK(pycoop_controller_init(&b, &base.controller, mb, size) == PYCOOP_OK); ++calls;
    for (k = 0; k < ticks + RECOVERY; ++k) {
        int took_hostile = 0;
        s = step(&b, good_t[k], good_q[k], good_dq[k], good_f[k], tau_b);
        CHECK(s == PYCOOP_OK);   /* the good loop's own measurements */
        ++steps_ok;
        if (k < ticks && uniform(0, 1) < hostile_rate) {
            /* up to three hostile tries at this tick; an accepted one is A's step of the tick */
            const int count = 1 + (int)pick(3);
            int h;
            for (h = 0; h < count && !took_hostile; ++h) {
                double t_used = 0.0;
                hostile_step(&a, ma, size, k, classes, &t_used);
                if (!classes[0]) continue;
                if (t_used > ahead) ahead = t_used;
                for (i = 0; classes[i]; ++i)
                    if (strchr(skip, classes[i])) {
                        ++skipped;      /* a known class: the episode ends unjudged */
                        return;
                    }
                if (strlen(accepted) + strlen(classes) < sizeof accepted) strcat(accepted, classes);
                took_hostile = 1;
            }
        }
        if (took_hostile) continue;
        if (good_t[k] <= ahead) {   /* time must run forward: A may refuse, changing nothing */
            static pycoop_controller saved;
            static double saved_memory[MEMORY];
            saved = a;
            memcpy(saved_memory, ma, (size_t)size * sizeof(double));
            s = step(&a, good_t[k], good_q[k], good_dq[k], good_f[k], tau_a);
            CHECK(known_status(s));
            if (s != PYCOOP_OK) {
                ++steps_refused, ++held;
                CHECK(!memcmp(&saved, &a, sizeof a) && !memcmp(saved_memory, ma, (size_t)size * sizeof(double)));
                continue;
            }
        } else
            s = step(&a, good_t[k], good_q[k], good_dq[k], good_f[k], tau_a);
        CHECK(known_status(s));
        if (!accepted[0]) {   /* every hostile input refused up to this tick: A is B */
            CHECK(s == PYCOOP_OK);
            CHECK(same(&a, ma, &b, mb, size));
            CHECK(!memcmp(tau_a, tau_b, (size_t)(2 * n) * sizeof(double)));
            continue;
        }
        if (s != PYCOOP_OK)
            fprintf(stderr, "fuzz_spatial: after an accepted hostile input (classes %s; latest hostile time %.17g s) "
                    "a good step at tick %d (t = %.17g s) is refused: %s\n", accepted, ahead, k, good_t[k],
                    pycoop_status_message(s));
        CHECK(s == PYCOOP_OK);    /* one bad tick must never break the next */
        ++steps_ok;
        check_accepted(&a, tau_a);
    }
    if (accepted[0]) {   /* recovered: back on the fresh controller's IK branch; torques close after q glitches */
        const int torque_judged = strspn(accepted, "qn") == strlen(accepted);
        double ea[PYCOOP_MAX_JOINTS], eb[PYCOOP_MAX_JOINTS];
        CHECK(pycoop_controller_errors(&a, ea, 0, 0) == PYCOOP_OK);
        CHECK(pycoop_controller_errors(&b, eb, 0, 0) == PYCOOP_OK);
        calls += 2;
        for (i = 0; i < n; ++i) {
            if (!(fabs(ea[i] - eb[i]) <= 1e-6))
                fprintf(stderr, "fuzz_spatial: after classes %s, e_p[%d] %.6g vs the fresh controller's %.6g\n",
                        accepted, i, ea[i], eb[i]);
            CHECK(fabs(ea[i] - eb[i]) <= 1e-6);
        }
        for (i = 0; torque_judged && i < 2 * n; ++i) {
            if (!(fabs(tau_a[i] - tau_b[i]) <= TORQUE_TOL * a.p.max_torque[i]))
                fprintf(stderr, "fuzz_spatial: after classes %s, tau[%d] %.6g vs the fresh controller's %.6g\n",
                        accepted, i, tau_a[i], tau_b[i]);
            CHECK(fabs(tau_a[i] - tau_b[i]) <= TORQUE_TOL * a.p.max_torque[i]);
        }
        ++recovered;
    }
}

/* ---- the plant ---- */

static void plant_eval_episode(void)
{
    const int k = (int)pick(TICKS);
    double x[2 * PYCOOP_MAX_COORDINATES], tau[PYCOOP_MAX_JOINTS], qc[PYCOOP_MAX_CARRIED], warm[PYCOOP_MAX_CARRIED];
    double ddq[PYCOOP_MAX_JOINTS], f[PYCOOP_MAX_JOINTS], F[PYCOOP_MAX_JOINTS], dqc[PYCOOP_MAX_CARRIED];
    const int hostile_state = pick(3) == 0;
    int i, status;
    memcpy(x, good_x[k], sizeof x), memcpy(tau, good_tau_before[k], sizeof tau);
    {
        static const double sizes[] = {1e-6, 0.1, 3.0};
        const double size = sizes[pick(3)];
        for (i = 0; i < n; ++i) qc[i] = good_qc[k][i] + (pick(2) ? uniform(-size, size) : 0.0);
    }
    if (hostile_state) {
        for (i = 0; i < 2 * n; ++i) {
            if (!pick(3)) x[i] = mutate(x[i]);
            if (!pick(3)) tau[i] = mutate(tau[i] + 5.0);
        }
        if (!pick(4)) qc[pick(n)] = mutate(qc[0]);
    }
    memcpy(warm, qc, sizeof warm);
    status = pycoop_plant_eval(&base.plant, good_t[k], x, tau, ddq, f, F, qc, dqc); ++calls;
    CHECK(known_status(status));
    if (status != PYCOOP_OK) {
        ++evals_refused;
        if (status == PYCOOP_ERR_BRANCH) ++branch_refusals;
        CHECK(memcmp(qc, warm, sizeof qc) == 0);   /* the warm start as it came */
        return;
    }
    ++evals_ok;
    CHECK(finite(ddq, n) && finite(f, nt) && finite(F, 2 * nt) && finite(qc, n) && finite(dqc, n));
    for (i = 0; i < n; ++i)   /* followed: within PYCOOP_CLOSURE_MAX_CORRECTION of the warm start */
        CHECK(fabs(wrap(qc[i] - warm[i])) <= PYCOOP_CLOSURE_MAX_CORRECTION);
    if (!hostile_state) {   /* the good state: on the loop's branch, with its force */
        int near = 1, on = 1;
        for (i = 0; i < n; ++i) {
            near = near && fabs(wrap(warm[i] - good_qc[k][i])) <= PYCOOP_CLOSURE_MAX_CORRECTION;
            on = on && fabs(wrap(qc[i] - good_qc[k][i])) <= 1e-8;
        }
        if (!on && !near && strchr(skip, 'r')) {   /* class r: a far warm start closed elsewhere */
            ++skipped;
            return;
        }
        if (!on) {
            fprintf(stderr, "fuzz_spatial: tick %d: pycoop_plant_eval accepted arm b's joints off the loop's "
                    "solution (warm start %s it):\n", k, near ? "near" : "far from");
            for (i = 0; i < n; ++i)
                fprintf(stderr, "  joint %d: loop %.9g, warm start %.9g, solution %.9g\n", i, good_qc[k][i], warm[i],
                        qc[i]);
        }
        CHECK(on);
        for (i = 0; i < nt; ++i) CHECK(fabs(f[i] - good_f[k][i]) <= 1e-6);
    }
}

static void plant_advance_episode(void)
{
    const int k = (int)pick(TICKS);
    double x[2 * PYCOOP_MAX_COORDINATES], x0[2 * PYCOOP_MAX_COORDINATES], tau[PYCOOP_MAX_JOINTS], qc[PYCOOP_MAX_CARRIED];
    double qc0[PYCOOP_MAX_CARRIED], t = good_t[k], h = base.controller.period;
    int i, status;
    memcpy(x, good_x[k], sizeof x), memcpy(tau, good_tau_before[k], sizeof tau), memcpy(qc, good_qc[k], sizeof qc);
    for (i = 0; i < 2 * n; ++i) {
        if (!pick(4)) x[i] = mutate(x[i]);
        if (!pick(4)) tau[i] = mutate(tau[i] + 5.0);
    }
    if (!pick(4)) qc[pick(n)] = mutate(qc[0]);
    if (!pick(4)) t = mutate(t);
    if (!pick(4)) h = mutate(h);
    memcpy(x0, x, sizeof x), memcpy(qc0, qc, sizeof qc);
    status = pycoop_plant_advance(&base.plant, t, h, tau, x, qc); ++calls;
    CHECK(known_status(status));
    if (status != PYCOOP_OK) {
        ++advances_refused;
        CHECK(!memcmp(x, x0, sizeof x) && !memcmp(qc, qc0, sizeof qc));
        return;
    }
    ++advances_ok;
    CHECK(finite(x, 2 * n) && finite(qc, n));
}

/* ---- the parameters ---- */

static double orthonormality_error(const double *r)
{
    double worst = 0.0;
    int i, j, k;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) {
            double dot = -(i == j);
            for (k = 0; k < 3; ++k) dot += r[3 * k + i] * r[3 * k + j];
            if (fabs(dot) > worst) worst = fabs(dot);
        }
    return worst;
}

static double det3(const double *r)
{
    return r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) + r[2] * (r[3] * r[7] - r[4] * r[6]);
}

/* the invariants the checks promise of accepted kin and Θ */
static void check_physical(const double *kin, const double *theta)
{
    int i;
    for (i = 0; i < model->n_theta; ++i) {
        const char *name = model->theta_names[i];
        const size_t len = strlen(name);
        if (len >= 2 && !strcmp(name + len - 2, ".m")) CHECK(theta[i] >= 0);
    }
    for (i = 0; i + 9 <= model->n_kin; ++i) {
        const char *name = model->kin_names[i];
        const size_t len = strlen(name);
        if (len >= 4 && !strcmp(name + len - 4, ".R00")) {
            CHECK(orthonormality_error(kin + i) <= 1e-12 && det3(kin + i) > 0);
            i += 8;
        }
    }
}

static void params_episode(void)
{
    static double kin[1024], theta[1024], theta0[1024], gain[1024], memory[MEMORY];
    static pycoop_controller c;
    pycoop_controller_params cp = base.controller;
    pycoop_plant_params pp = base.plant;
    char message[160];
    const int edits = 1 + (int)pick(3);
    int e, i, status;
    CHECK(model->n_kin <= 1024 && model->n_theta <= 1024);
    memcpy(kin, cp.kin, (size_t)model->n_kin * sizeof(double));
    memcpy(theta0, cp.theta0, (size_t)model->n_theta * sizeof(double));
    memcpy(gain, cp.adaptation_gain, (size_t)model->n_theta * sizeof(double));
    memcpy(theta, pp.theta, (size_t)model->n_theta * sizeof(double));
    cp.kin = pp.kin = kin, cp.theta0 = theta0, cp.adaptation_gain = gain, pp.theta = theta;
    for (e = 0; e < edits; ++e) {
        switch (pick(9)) {
        case 0: { /* a rotation entry of a placement (kin) */
            int r = (int)pick((unsigned)model->n_kin);
            while (r > 0 && strstr(model->kin_names[r], ".R") == 0) --r;
            kin[r] = pick(2) ? mutate(kin[r]) : kin[r] + uniform(-1e-9, 1e-9);
            break;
        }
        case 1: { const int r = (int)pick((unsigned)model->n_kin); kin[r] = mutate(kin[r]); break; }
        case 2: { const int r = (int)pick((unsigned)model->n_theta); theta[r] = mutate(theta[r]); break; }
        case 3: { const int r = (int)pick((unsigned)model->n_theta); theta0[r] = mutate(theta0[r]); break; }
        case 4: { /* the path's period or a harmonic */
            const int r = pick(4) ? PYCOOP_PATH_HARMONIC + (int)pick(3) : PYCOOP_PATH_PERIOD;
            cp.reference.path[r] = pick(2) ? mutate(cp.reference.path[r]) : -cp.reference.path[r] * (double)pick(2);
            break;
        }
        case 5: cp.reference.path[pick(PYCOOP_MAX_PATH)] = mutate(1.0); break;
        case 6: cp.gamma = mutate(cp.gamma), cp.lambda_p[pick(n)] = mutate(cp.lambda_p[0]); break;
        case 7: cp.max_torque[pick(2 * n)] = mutate(cp.max_torque[0]), cp.max_speed = mutate(cp.max_speed); break;
        default: pp.substeps = pick(2) ? (int)pick(8) - 1 : (int)(next() & 0x7fffffff); break;
        }
    }
    memset(message, 'x', sizeof message);
    status = pycoop_plant_params_check(&pp, message, sizeof message); ++calls;
    CHECK(known_status(status) && memchr(message, '\0', sizeof message));
    if (status == PYCOOP_OK) {
        double x[2 * PYCOOP_MAX_COORDINATES], qc[PYCOOP_MAX_CARRIED], f[PYCOOP_MAX_JOINTS], tau[PYCOOP_MAX_JOINTS] = {0};
        const int k = (int)pick(TICKS);
        check_physical(kin, theta);
        if (pp.substeps > 8) pp.substeps = 8;   /* the bound is checked above; keep the driver fast */
        memcpy(x, good_x[k], sizeof x), memcpy(qc, good_qc[k], sizeof qc);
        status = pycoop_plant_eval(&pp, good_t[k], x, tau, 0, f, 0, qc, 0); ++calls;
        CHECK(known_status(status));
        if (status == PYCOOP_OK) CHECK(finite(f, nt) && finite(qc, n));
    } else ++params_refused;
    memset(message, 'x', sizeof message);
    status = pycoop_controller_params_check(&cp, message, sizeof message); ++calls;
    CHECK(known_status(status) && memchr(message, '\0', sizeof message));
    if (status == PYCOOP_OK) {
        double tau[PYCOOP_MAX_JOINTS];
        const long size = pycoop_controller_memory_size(model);
        check_physical(kin, theta0);
        CHECK(cp.reference.path[PYCOOP_PATH_PERIOD] > 0);
        for (i = 0; i < 3; ++i) CHECK(cp.reference.path[PYCOOP_PATH_HARMONIC + i] > 0);
        CHECK(pycoop_controller_init(&c, &cp, memory, size) == PYCOOP_OK); ++calls;
        status = step(&c, good_t[0], good_q[0], good_dq[0], good_f[0], tau);
        CHECK(known_status(status));
        if (status == PYCOOP_OK) check_accepted(&c, tau);
    } else ++params_refused;
}

/* ---- the good closed loop ---- */

static void setup(const char *path)
{
    static pycoop_controller c;
    static double memory[MEMORY];
    char err[512];
    double x[2 * PYCOOP_MAX_COORDINATES], qc[PYCOOP_MAX_CARRIED], tau[PYCOOP_MAX_JOINTS] = {0}, dqc[PYCOOP_MAX_CARRIED], h;
    int k, status;
    long size;
    model = PYCOOP_FUZZ_MODEL();
    if (pycoop_params_read(path, model, &base, err, sizeof err)) {
        fprintf(stderr, "fuzz_spatial: %s\n", err);
        exit(2);
    }
    n = model->n_coordinates, nt = model->n_force, h = base.controller.period;
    size = pycoop_controller_memory_size(model);
    if (!model->closure_iterative || size <= 0 || size > MEMORY ||
        pycoop_controller_init(&c, &base.controller, memory, size)) {
        fprintf(stderr, "fuzz_spatial: %s: expected the parameters of a spatial (iterative) model\n", path);
        exit(2);
    }
    memcpy(x, base.x0, sizeof x), memcpy(qc, base.qc0, sizeof qc);
    for (k = 0; k < TICKS; ++k) {
        const double t = k * h;
        const char *where = "pycoop_plant_eval";
        good_t[k] = t;
        memcpy(good_tau_before[k], tau, sizeof tau);
        status = pycoop_plant_eval(&base.plant, t, x, tau, 0, good_f[k], 0, qc, dqc);
        memcpy(good_q[k], x, (size_t)n * sizeof(double)), memcpy(good_q[k] + n, qc, (size_t)n * sizeof(double));
        memcpy(good_dq[k], x + n, (size_t)n * sizeof(double)), memcpy(good_dq[k] + n, dqc, (size_t)n * sizeof(double));
        memcpy(good_x[k], x, sizeof x), memcpy(good_qc[k], qc, sizeof qc);
        if (!status) {
            where = "pycoop_controller_step";
            status = pycoop_controller_step(&c, t, good_q[k], good_dq[k], good_f[k], tau);
        }
        if (!status) {
            where = "pycoop_plant_advance";
            status = pycoop_plant_advance(&base.plant, t, h, tau, x, qc);
        }
        if (status) {
            fprintf(stderr, "fuzz_spatial: the good loop failed at tick %d in %s: %s\n", k, where,
                    pycoop_status_message(status));
            exit(2);
        }
        calls += 3;
    }
}

int main(int argc, char **argv)
{
    unsigned long long target;
    if (argc < 4 || argc > 5) {
        fprintf(stderr, "usage: %s PARAMS CALLS SEED [SKIP]   (SKIP: letters of q v f t r)\n", argv[0]);
        return 2;
    }
    target = strtoull(argv[2], 0, 10);
    state = strtoull(argv[3], 0, 10) * 2654435761ULL + 88172645463325252ULL;
    if (argc == 5) skip = argv[4];
    setup(argv[1]);
    while (calls < target) {
        ++episodes;
        switch (pick(8)) {
        case 0: case 1: case 2: controller_episode(); break;
        case 3: case 4: plant_eval_episode(); break;
        case 5: case 6: plant_advance_episode(); break;
        default: params_episode();
        }
    }
    pycoop_params_free(&base);
    printf("calls %llu episodes %llu failures 0 (steps ok %llu, refused %llu; hostile accepted %llu, of them "
           "skipped %llu, recovered %llu, held %llu; evals ok %llu, refused %llu, of them branch %llu; advances ok %llu, "
           "refused %llu; params refused %llu)\n", calls, episodes, steps_ok, steps_refused, hostile_accepted, skipped,
           recovered, held, evals_ok, evals_refused, branch_refusals, advances_ok, advances_refused, params_refused);
    return 0;
}
