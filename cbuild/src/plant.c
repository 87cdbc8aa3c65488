/* The plant: closed-chain forward dynamics with the true parameters and the disturbances,
 * integrated with RK4 on the independent coordinates (q, q̇). Arm b's joints q_c = Ω(q) are
 * found at every evaluation — in closed form inside the planar kernels, by Newton on the
 * closure kernel (warm-started from the carried q_c) in an iterative model — so the chain
 * never drifts off closure. Dimensions come from the model table. */
#include <math.h>
#include <string.h>

#include "internal.h"

static int check(const pycoop_plant_params *p) { return pycoop_plant_params_check(p, 0, 0); }

/* The status of a non-finite result at (q, q_c): singular where the configuration is unhealthy
 * (or the closure has no solution), an overflow where it is healthy. */
static int nonfinite_status(const pycoop_plant_params *p, const double *x, const double *qc)
{
    const pycoop_model *m = p->model;
    double omega[PYCOOP_MAX_DOF], residual[PYCOOP_MAX_DOF], health[16];
    const double *in[] = {x, m->closure_iterative ? qc : 0, p->kin};
    double *out[] = {omega, residual, health};   /* health is the third output of both closure kinds */
    if (pycoop_call(m, PYCOOP_KERNEL_CLOSURE, in, 3, out, 3)) return PYCOOP_ERR_KERNEL;
    return pycoop_healthy(m, health, m->n_health) ? PYCOOP_ERR_OVERFLOW : PYCOOP_ERR_SINGULAR;
}

/* Solve the closure at x into qc (iterative models; qc holds the warm start) — nothing to do in a
 * closed-form model, whose kernels compute q_c themselves. */
static int close_chain(const pycoop_plant_params *p, const double *x, double *qc)
{
    if (!p->model->closure_iterative) return PYCOOP_OK;
    if (!qc) return PYCOOP_ERR_ARGUMENT;
    return pycoop_closure_solve(p->model, p->kin, x, qc, 0, 0);
}

static int evaluate(const pycoop_plant_params *p, double t, const double *x, const double *tau,
                    double *ddq, double *f, double *F, double *qc, double *dqc, double *ddq_dtau,
                    double *closure)
{
    const pycoop_model *m = p->model;
    const int n = m->n_joints, nt = m->n_task, iterative = m->closure_iterative;
    double d_t[2 * PYCOOP_MAX_DOF], d_o[PYCOOP_MAX_DOF], f_buf[PYCOOP_MAX_DOF], F_buf[2 * PYCOOP_MAX_DOF];
    double qc_buf[PYCOOP_MAX_DOF], dqc_buf[PYCOOP_MAX_DOF], r_buf[PYCOOP_MAX_DOF], health[16];
    double s_buf[n * 2 * n];
    double *fo = f ? f : f_buf, *Fo = F ? F : F_buf, *qco = qc ? qc : qc_buf, *dqco = dqc ? dqc : dqc_buf;
    double *so = ddq_dtau ? ddq_dtau : s_buf, *ro = closure ? closure : r_buf;
    /* outputs of the closed-form kernels: ddq f F omega dqc ddq_dtau closure health; of the
     * iterative ones: ddq f F dqc ddq_dtau closure health (q_c is the solved input) */
    const double *in[] = {x, iterative ? qc : 0, x + n, tau, d_t, d_o, p->kin, p->theta};
    double *out_closed[] = {ddq, fo, Fo, qco, dqco, so, ro, health};
    double *out_iterative[] = {ddq, fo, Fo, dqco, so, ro, health};
    int status;
    if (!isfinite(t) || !pycoop_all_finite(x, 2 * n) || !pycoop_all_finite(tau, 2 * n)) return PYCOOP_ERR_NONFINITE;
    if ((status = close_chain(p, x, qc))) return status;
    pycoop_disturbance_eval(&p->disturbance, n, nt, t, d_t, d_o);
    status = iterative ? pycoop_call(m, PYCOOP_KERNEL_FORWARD_DYNAMICS, in, 8, out_iterative, 7)
                       : pycoop_call(m, PYCOOP_KERNEL_FORWARD_DYNAMICS, in, 8, out_closed, 8);
    if (status) return status;
    if (!pycoop_healthy(m, health, m->n_health)) return PYCOOP_ERR_SINGULAR;
    if (!pycoop_all_finite(ddq, n) || !pycoop_all_finite(fo, nt) || !pycoop_all_finite(Fo, 2 * nt) ||
        !pycoop_all_finite(qco, n) || !pycoop_all_finite(dqco, n) || !pycoop_all_finite(so, 2 * n * n) ||
        !pycoop_all_finite(ro, nt))
        return PYCOOP_ERR_OVERFLOW; /* healthy, finite inputs */
    return PYCOOP_OK;
}

int pycoop_plant_measure(const pycoop_plant_params *p, double t, const double *x, const double *tau,
                         double *f, double *qc, double *dqc, double *ddq, double *ddq_dtau, double *closure)
{
    return evaluate(p, t, x, tau, ddq, f, 0, qc, dqc, ddq_dtau, closure);
}

int pycoop_plant_eval(const pycoop_plant_params *p, double t, const double *x, const double *tau,
                      double *ddq, double *f, double *F, double *qc, double *dqc)
{
    double ddq_buf[PYCOOP_MAX_DOF];
    int status;
    if ((status = check(p))) return status;
    if (!x || !tau) return PYCOOP_ERR_ARGUMENT;
    return evaluate(p, t, x, tau, ddq ? ddq : ddq_buf, f, F, qc, dqc, 0, 0);
}

/* dx = (q̇, q̈) from the q̈-only kernel (no f, F or health: the RK4 stages' fast path); an
 * iterative model first closes the chain at x from the carried qc. */
static int derivative(const pycoop_plant_params *p, double t, const double *x, const double *tau, double *dx,
                      double *qc)
{
    const pycoop_model *m = p->model;
    const int n = m->n_joints;
    double d_t[2 * PYCOOP_MAX_DOF], d_o[PYCOOP_MAX_DOF];
    const double *in[] = {x, m->closure_iterative ? qc : 0, x + n, tau, d_t, d_o, p->kin, p->theta};
    double *out[] = {dx + n};
    int i, status;
    if ((status = close_chain(p, x, qc))) return status;
    for (i = 0; i < n; ++i) dx[i] = x[n + i];
    pycoop_disturbance_eval(&p->disturbance, n, m->n_task, t, d_t, d_o);
    if ((status = pycoop_call(m, PYCOOP_KERNEL_PLANT_RHS, in, 8, out, 1))) return status;
    return pycoop_all_finite(dx + n, n) ? PYCOOP_OK : nonfinite_status(p, x, qc);
}

int pycoop_plant_advance(const pycoop_plant_params *p, double t, double h, const double *tau, double *x,
                         double *qc)
{
    int status;
    if ((status = check(p))) return status;
    if (!tau || !x || (p->model->closure_iterative && !qc)) return PYCOOP_ERR_ARGUMENT;
    if (!isfinite(t) || !isfinite(h) || !pycoop_all_finite(x, 2 * p->model->n_joints) ||
        !pycoop_all_finite(tau, 2 * p->model->n_joints))
        return PYCOOP_ERR_NONFINITE;
    if (!(h > 0) || h > PYCOOP_MAX_PERIOD) return PYCOOP_ERR_ARGUMENT;
    {   /* x (and the carried qc) change only on success */
        double y[2 * PYCOOP_MAX_DOF], qy[PYCOOP_MAX_DOF];
        const int n = p->model->n_joints, iterative = p->model->closure_iterative;
        memcpy(y, x, (size_t)(2 * n) * sizeof(double));
        if (iterative) memcpy(qy, qc, (size_t)n * sizeof(double));
        if ((status = pycoop_plant_advance_from(p, t, h, tau, y, 0, iterative ? qy : 0))) return status;
        memcpy(x, y, (size_t)(2 * n) * sizeof(double));
        if (iterative) memcpy(qc, qy, (size_t)n * sizeof(double));
    }
    return PYCOOP_OK;
}

int pycoop_plant_advance_from(const pycoop_plant_params *p, double t, double h, const double *tau, double *x,
                              const double *first, double *qc)
{
    const int n2 = 2 * p->model->n_joints;
    double k1[2 * PYCOOP_MAX_DOF], k2[2 * PYCOOP_MAX_DOF], k3[2 * PYCOOP_MAX_DOF], k4[2 * PYCOOP_MAX_DOF];
    double y[2 * PYCOOP_MAX_DOF] = {0}; /* initialised: gcc cannot see that n2 > 0 */
    int step, i, status;
    double dt;
    if (!(h > 0) || p->substeps < 1 || p->substeps > PYCOOP_MAX_SUBSTEPS) return PYCOOP_ERR_ARGUMENT;
    dt = h / p->substeps;
    for (step = 0; step < p->substeps; ++step, t += dt) {
        if (step == 0 && first) {
            for (i = 0; i < n2; ++i) k1[i] = first[i];
        } else if ((status = derivative(p, t, x, tau, k1, qc))) {
            return status;
        }
        for (i = 0; i < n2; ++i) y[i] = x[i] + 0.5 * dt * k1[i];
        if ((status = derivative(p, t + 0.5 * dt, y, tau, k2, qc))) return status;
        for (i = 0; i < n2; ++i) y[i] = x[i] + 0.5 * dt * k2[i];
        if ((status = derivative(p, t + 0.5 * dt, y, tau, k3, qc))) return status;
        for (i = 0; i < n2; ++i) y[i] = x[i] + dt * k3[i];
        if ((status = derivative(p, t + dt, y, tau, k4, qc))) return status;
        for (i = 0; i < n2; ++i) x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    return pycoop_all_finite(x, n2) ? PYCOOP_OK : PYCOOP_ERR_OVERFLOW;
}
