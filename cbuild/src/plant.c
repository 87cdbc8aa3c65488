/* The plant: closed-chain forward dynamics with the true parameters and the disturbances,
 * integrated with RK4 on the independent coordinates (q, q̇). The carried coordinates q_c = Ω(q): in a
 * closed-form model the kernels compute them at every evaluation. In an iterative model q_c is
 * part of the RK4 state within a step (q̇_c from plant_rhs): the closure residual Φ is an
 * exact invariant of that ODE (each carried arm's tip moves with the grasp frame it must match), so RK4
 * keeps it to its local error, O(h⁵), and no stage solves the closure. The measurement
 * (pycoop_plant_eval) evaluates the forward dynamics at the carried q_c and accepts it where the
 * kernel's closure residual is within PYCOOP_CLOSURE_TOLERANCE; otherwise the carried q_c is the
 * predictor of a Newton solve on the closure kernel, and the dynamics are evaluated again there.
 * So every measured state closes the chain to the Newton tolerance, and the chain never drifts.
 * Dimensions come from the model table. */
#include <math.h>
#include <string.h>

#include "internal.h"

static int check(const pycoop_plant_params *p) { return pycoop_plant_params_check(p, 0, 0); }

/* The status of a non-finite result at (q, q_c): singular where the configuration is unhealthy
 * (or the closure has no solution), an overflow where it is healthy. */
static int nonfinite_status(const pycoop_plant_params *p, const double *x, const double *qc)
{
    const pycoop_model *m = p->model;
    double residual[PYCOOP_MAX_CARRIED], health[PYCOOP_MAX_HEALTH];
    const double *in[] = {x, m->closure_iterative ? qc : 0, p->kin};
    double *out[PYCOOP_CLOSURE_N_OUT] = {0};
    out[PYCOOP_CLOSURE_residual] = residual;
    out[PYCOOP_CLOSURE_health] = health;
    if (pycoop_call(m, PYCOOP_KERNEL_CLOSURE, in, 3, out, PYCOOP_CLOSURE_N_OUT)) return PYCOOP_ERR_KERNEL;
    return pycoop_healthy(m, health, m->n_health) ? PYCOOP_ERR_OVERFLOW : PYCOOP_ERR_SINGULAR;
}

static int within_tolerance(const double *residual, int n)
{
    int i;
    for (i = 0; i < n; ++i)
        if (!(fabs(residual[i]) <= PYCOOP_CLOSURE_TOLERANCE)) return 0;
    return 1;
}

/* The plant's evaluation at (t, x) under tau; finite: the caller knows t, x and tau finite. The
 * results asked for (F, ddq_dtau and closure may be NULL) are checked finite, an overflow where not. */
static int evaluate(const pycoop_plant_params *p, double t, const double *x, const double *tau, int finite,
                    const pycoop_disturbance_at *known, double *ddq, double *f, double *F, double *qc,
                    double *dqc, double *ddq_dtau, double *closure)
{
    const pycoop_model *m = p->model;
    const int n = m->n_coordinates, nc = m->n_carried, nj = m->n_joints, nt = m->n_force;
    const int nF = m->n_arms * m->n_task, iterative = m->closure_iterative;
    pycoop_disturbance_at d_now;
    const pycoop_disturbance_at *d = known ? known : &d_now;
    double f_buf[PYCOOP_MAX_FORCE], F_buf[PYCOOP_MAX_ARMS * PYCOOP_MAX_TASK];
    double qc_buf[PYCOOP_MAX_CARRIED], dqc_buf[PYCOOP_MAX_CARRIED], r_buf[PYCOOP_MAX_CARRIED];
    double health[PYCOOP_MAX_HEALTH], s_buf[PYCOOP_MAX_COORDINATES * PYCOOP_MAX_JOINTS];
    double *fo = f ? f : f_buf, *Fo = F ? F : F_buf, *qco = qc ? qc : qc_buf, *dqco = dqc ? dqc : dqc_buf;
    double *so = ddq_dtau ? ddq_dtau : s_buf, *ro = closure ? closure : r_buf;
    double solved[PYCOOP_MAX_CARRIED], alignment[PYCOOP_MAX_ARMS];
    /* the contract's outputs, and in closed form omega, q_c (an iterative model's q_c is the
     * solved input) */
    const double *in[] = {x, iterative ? qc : 0, x + n, tau, d->t, d->o, p->kin, p->theta};
    double *out[PYCOOP_FORWARD_DYNAMICS_N_OUT + 1] = {
        [PYCOOP_FORWARD_DYNAMICS_ddq] = ddq, [PYCOOP_FORWARD_DYNAMICS_f] = fo, [PYCOOP_FORWARD_DYNAMICS_F] = Fo,
        [PYCOOP_FORWARD_DYNAMICS_dqc] = dqco, [PYCOOP_FORWARD_DYNAMICS_ddq_dtau] = so,
        [PYCOOP_FORWARD_DYNAMICS_closure] = ro, [PYCOOP_FORWARD_DYNAMICS_health] = health,
        [PYCOOP_FORWARD_DYNAMICS_alignment] = alignment, [PYCOOP_FORWARD_DYNAMICS_N_OUT] = iterative ? 0 : qco};
    const int n_out = PYCOOP_FORWARD_DYNAMICS_N_OUT + !iterative;
    int status;
    if (!finite && (!isfinite(t) || !pycoop_all_finite(x, 2 * n) || !pycoop_all_finite(tau, nj)))
        return PYCOOP_ERR_NONFINITE;
    if (iterative && !qc) return PYCOOP_ERR_ARGUMENT;
    pycoop_aligned_init(alignment);
    if (!known) pycoop_disturbance_eval(&p->disturbance, nj, m->n_task, t, d_now.t, d_now.o);
    if ((status = pycoop_call(m, PYCOOP_KERNEL_FORWARD_DYNAMICS, in, 8, out, n_out))) return status;
    if (iterative) {
        if (!pycoop_healthy(m, health, m->n_health) || !within_tolerance(ro, nc)) {
            /* the carried q_c is off the closure (or here unhealthy): Newton from it into a copy
             * (q_c changes only on success), refused where it left q_c's branch, then again */
            memcpy(solved, qc, (size_t)nc * sizeof(double));
            if ((status = pycoop_closure_follow(m, p->kin, x, solved, 0, 0))) return status;
            in[1] = solved;
            if ((status = pycoop_call(m, PYCOOP_KERNEL_FORWARD_DYNAMICS, in, 8, out, n_out))) return status;
            qco = solved;
        }
    }
    if (!pycoop_healthy(m, health, m->n_health)) return PYCOOP_ERR_SINGULAR;
    /* a q_c on the closure with a carried arm's tip turned by π from its grasp is another root of it */
    if (!pycoop_aligned(m, alignment)) return PYCOOP_ERR_HALF_TURN;
    if (!pycoop_all_finite(ddq, n) || !pycoop_all_finite(fo, nt) || (F && !pycoop_all_finite(F, nF)) ||
        !pycoop_all_finite(qco, nc) || !pycoop_all_finite(dqco, nc) ||
        (ddq_dtau && !pycoop_all_finite(ddq_dtau, n * nj)) || (closure && !pycoop_all_finite(closure, nc)))
        return PYCOOP_ERR_OVERFLOW; /* healthy, finite inputs */
    if (iterative && qco == solved) memcpy(qc, solved, (size_t)nc * sizeof(double));
    return PYCOOP_OK;
}

int pycoop_plant_measure(const pycoop_plant_params *p, double t, const double *x, const double *tau,
                         const pycoop_disturbance_at *known, double *f, double *qc, double *dqc, double *ddq,
                         double *ddq_dtau, double *closure)
{
    return evaluate(p, t, x, tau, 1, known, ddq, f, 0, qc, dqc, ddq_dtau, closure);
}

int pycoop_plant_eval(const pycoop_plant_params *p, double t, const double *x, const double *tau,
                      double *ddq, double *f, double *F, double *qc, double *dqc)
{
    double ddq_buf[PYCOOP_MAX_COORDINATES];
    int status;
    if ((status = check(p))) return status;
    if (!x || !tau) return PYCOOP_ERR_ARGUMENT;
    return evaluate(p, t, x, tau, 0, 0, ddq ? ddq : ddq_buf, f, F, qc, dqc, 0, 0);
}

/* The RK4 state: z = (q, q̇) in a closed-form model, z = (q, q̇, q_c) in an iterative one. */
static int state_size(const pycoop_model *m)
{
    return 2 * m->n_coordinates + (m->closure_iterative ? m->n_carried : 0);
}

/* Capacity of the RK4 state. */
#define STATE (2 * PYCOOP_MAX_COORDINATES + PYCOOP_MAX_CARRIED)

/* dz from the q̈-only kernel (no f, F or health: the RK4 stages' fast path) under the
 * disturbances d (evaluated by the caller: RK4's two midpoint stages share them): (q̇, q̈), and
 * q̇_c (the kernel's second output) in an iterative model, which carries q_c. */
static int derivative(const pycoop_plant_params *p, const pycoop_disturbance_at *d, const double *z, const double *tau,
                      double *dz)
{
    const pycoop_model *m = p->model;
    const int n = m->n_coordinates, iterative = m->closure_iterative;
    const double *in[] = {z, iterative ? z + 2 * n : 0, z + n, tau, d->t, d->o, p->kin, p->theta};
    double *out[PYCOOP_PLANT_RHS_N_OUT + 1] = {[PYCOOP_PLANT_RHS_ddq] = dz + n,
                                               [PYCOOP_PLANT_RHS_N_OUT] = iterative ? dz + 2 * n : 0}; /* dqc */
    int i, status;
    for (i = 0; i < n; ++i) dz[i] = z[n + i];
    if ((status = pycoop_call(m, PYCOOP_KERNEL_PLANT_RHS, in, 8, out, PYCOOP_PLANT_RHS_N_OUT + iterative)))
        return status;
    return pycoop_all_finite(dz + n, state_size(m) - n) ? PYCOOP_OK
                                                         : nonfinite_status(p, z, iterative ? z + 2 * n : 0);
}

int pycoop_plant_advance(const pycoop_plant_params *p, double t, double h, const double *tau, double *x,
                         double *qc)
{
    int status;
    if ((status = check(p))) return status;
    if (!tau || !x || (p->model->closure_iterative && !qc)) return PYCOOP_ERR_ARGUMENT;
    if (!isfinite(t) || !isfinite(h) || !pycoop_all_finite(x, 2 * p->model->n_coordinates) ||
        !pycoop_all_finite(tau, p->model->n_joints))
        return PYCOOP_ERR_NONFINITE;
    if (!(h > 0) || h > PYCOOP_MAX_PERIOD) return PYCOOP_ERR_ARGUMENT;
    {   /* x (and the carried qc) change only on success */
        double y[2 * PYCOOP_MAX_COORDINATES], qy[PYCOOP_MAX_CARRIED];
        const int n = p->model->n_coordinates, nc = p->model->n_carried, iterative = p->model->closure_iterative;
        memcpy(y, x, (size_t)(2 * n) * sizeof(double));
        if (iterative) memcpy(qy, qc, (size_t)nc * sizeof(double));
        if ((status = pycoop_plant_advance_from(p, t, h, tau, y, 0, 0, iterative ? qy : 0, 0))) return status;
        memcpy(x, y, (size_t)(2 * n) * sizeof(double));
        if (iterative) memcpy(qc, qy, (size_t)nc * sizeof(double));
    }
    return PYCOOP_OK;
}

int pycoop_plant_advance_from(const pycoop_plant_params *p, double t, double h, const double *tau, double *x,
                              const double *first, const double *first_dqc, double *qc, pycoop_disturbance_at *end)
{
    const pycoop_model *m = p->model;
    const int n2 = 2 * m->n_coordinates, ns = state_size(m), iterative = m->closure_iterative;
    double k1[STATE], k2[STATE], k3[STATE], k4[STATE];
    double z[STATE], y[STATE];
    int step, i, status;
    double dt;
    pycoop_disturbance_at d_start, d_mid, d_end;
    if (!(h > 0) || p->substeps < 1 || p->substeps > PYCOOP_MAX_SUBSTEPS) return PYCOOP_ERR_ARGUMENT;
    if (iterative && !qc) return PYCOOP_ERR_ARGUMENT;
    memcpy(z, x, (size_t)n2 * sizeof(double));
    if (iterative) memcpy(z + n2, qc, (size_t)(ns - n2) * sizeof(double));
    dt = h / p->substeps;
    for (step = 0; step < p->substeps; ++step, t += dt) {
        const int n = m->n_joints, nt = m->n_task; /* the disturbances: per joint, per object wrench entry */
        if (step == 0 && first && (!iterative || first_dqc)) {
            for (i = 0; i < n2; ++i) k1[i] = first[i];
            for (i = n2; i < ns; ++i) k1[i] = first_dqc[i - n2];
        } else {
            /* at a later step t is the last step's t + dt, where its k4 had the disturbances */
            if (step == 0) pycoop_disturbance_eval(&p->disturbance, n, nt, t, d_start.t, d_start.o);
            else d_start = d_end;
            if ((status = derivative(p, &d_start, z, tau, k1))) return status;
        }
        pycoop_disturbance_eval(&p->disturbance, n, nt, t + 0.5 * dt, d_mid.t, d_mid.o);
        for (i = 0; i < ns; ++i) y[i] = z[i] + 0.5 * dt * k1[i];
        if ((status = derivative(p, &d_mid, y, tau, k2))) return status;
        for (i = 0; i < ns; ++i) y[i] = z[i] + 0.5 * dt * k2[i];
        if ((status = derivative(p, &d_mid, y, tau, k3))) return status;
        pycoop_disturbance_eval(&p->disturbance, n, nt, t + dt, d_end.t, d_end.o);
        for (i = 0; i < ns; ++i) y[i] = z[i] + dt * k3[i];
        if ((status = derivative(p, &d_end, y, tau, k4))) return status;
        for (i = 0; i < ns; ++i) z[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    memcpy(x, z, (size_t)n2 * sizeof(double));
    if (iterative) memcpy(qc, z + n2, (size_t)(ns - n2) * sizeof(double));
    if (end) *end = d_end;
    return pycoop_all_finite(z, ns) ? PYCOOP_OK : PYCOOP_ERR_OVERFLOW;
}
