/* The plant: closed-chain forward dynamics with the true parameters and the disturbances,
 * integrated with RK4 on the independent coordinates (q, q̇). The model's closure gives
 * q_c = Ω(q) at every evaluation (in closed form for the planar model), so the chain never
 * drifts off closure. Dimensions come from the model table. */
#include <math.h>
#include <string.h>

#include "internal.h"

static int check(const pycoop_plant_params *p) { return pycoop_plant_params_check(p, 0, 0); }

/* The status of a non-finite result at (q, q_c): singular where the configuration is unhealthy
 * (or the closure has no solution), an overflow where it is healthy. */
static int nonfinite_status(const pycoop_plant_params *p, const double *x)
{
    const pycoop_model *m = p->model;
    double omega[PYCOOP_MAX_DOF], residual[PYCOOP_MAX_DOF], health[16];
    const double *in[] = {x, 0, p->kin};
    double *out[] = {omega, residual, health};
    if (pycoop_call(m, PYCOOP_KERNEL_CLOSURE, in, 3, out, 3)) return PYCOOP_ERR_KERNEL;
    return pycoop_healthy(m, health, m->n_health) ? PYCOOP_ERR_OVERFLOW : PYCOOP_ERR_SINGULAR;
}

static int evaluate(const pycoop_plant_params *p, double t, const double *x, const double *tau,
                    double *ddq, double *f, double *F, double *qc, double *dqc, double *ddq_dtau,
                    double *closure)
{
    const pycoop_model *m = p->model;
    const int n = m->n_joints, nt = m->n_task;
    double d_t[2 * PYCOOP_MAX_DOF], d_o[PYCOOP_MAX_DOF], f_buf[PYCOOP_MAX_DOF], F_buf[2 * PYCOOP_MAX_DOF];
    double qc_buf[PYCOOP_MAX_DOF], dqc_buf[PYCOOP_MAX_DOF], r_buf[PYCOOP_MAX_DOF], health[16];
    double s_buf[n * 2 * n];
    /* qc input: the planar kernels compute q_c = Ω(q) themselves and do not read it */
    const double *in[] = {x, 0, x + n, tau, d_t, d_o, p->kin, p->theta};
    double *out[] = {ddq, f ? f : f_buf, F ? F : F_buf, qc ? qc : qc_buf, dqc ? dqc : dqc_buf,
                     ddq_dtau ? ddq_dtau : s_buf, closure ? closure : r_buf, health};
    int status;
    if (!isfinite(t) || !pycoop_all_finite(x, 2 * n) || !pycoop_all_finite(tau, 2 * n)) return PYCOOP_ERR_NONFINITE;
    pycoop_disturbance_eval(&p->disturbance, n, nt, t, d_t, d_o);
    if ((status = pycoop_call(m, PYCOOP_KERNEL_FORWARD_DYNAMICS, in, 8, out, 8))) return status;
    if (!pycoop_healthy(m, health, m->n_health)) return PYCOOP_ERR_SINGULAR;
    if (!pycoop_all_finite(ddq, n) || !pycoop_all_finite(out[1], nt) || !pycoop_all_finite(out[2], 2 * nt) ||
        !pycoop_all_finite(out[3], n) || !pycoop_all_finite(out[4], n) || !pycoop_all_finite(out[5], 2 * n * n) ||
        !pycoop_all_finite(out[6], nt))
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

/* dx = (q̇, q̈) from the q̈-only kernel (no f, F or health: the RK4 stages' fast path). */
static int derivative(const pycoop_plant_params *p, double t, const double *x, const double *tau, double *dx)
{
    const pycoop_model *m = p->model;
    const int n = m->n_joints;
    double d_t[2 * PYCOOP_MAX_DOF], d_o[PYCOOP_MAX_DOF];
    const double *in[] = {x, 0, x + n, tau, d_t, d_o, p->kin, p->theta};
    double *out[] = {dx + n};
    int i, status;
    for (i = 0; i < n; ++i) dx[i] = x[n + i];
    pycoop_disturbance_eval(&p->disturbance, n, m->n_task, t, d_t, d_o);
    if ((status = pycoop_call(m, PYCOOP_KERNEL_PLANT_RHS, in, 8, out, 1))) return status;
    return pycoop_all_finite(dx + n, n) ? PYCOOP_OK : nonfinite_status(p, x);
}

int pycoop_plant_advance(const pycoop_plant_params *p, double t, double h, const double *tau, double *x)
{
    int status;
    if ((status = check(p))) return status;
    if (!tau || !x) return PYCOOP_ERR_ARGUMENT;
    if (!isfinite(t) || !isfinite(h) || !pycoop_all_finite(x, 2 * p->model->n_joints) ||
        !pycoop_all_finite(tau, 2 * p->model->n_joints))
        return PYCOOP_ERR_NONFINITE;
    if (!(h > 0) || h > PYCOOP_MAX_PERIOD) return PYCOOP_ERR_ARGUMENT;
    {   /* x changes only on success */
        double y[2 * PYCOOP_MAX_DOF];
        const int n2 = 2 * p->model->n_joints;
        memcpy(y, x, (size_t)n2 * sizeof(double));
        if ((status = pycoop_plant_advance_from(p, t, h, tau, y, 0))) return status;
        memcpy(x, y, (size_t)n2 * sizeof(double));
    }
    return PYCOOP_OK;
}

int pycoop_plant_advance_from(const pycoop_plant_params *p, double t, double h, const double *tau, double *x,
                              const double *first)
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
        } else if ((status = derivative(p, t, x, tau, k1))) {
            return status;
        }
        for (i = 0; i < n2; ++i) y[i] = x[i] + 0.5 * dt * k1[i];
        if ((status = derivative(p, t + 0.5 * dt, y, tau, k2))) return status;
        for (i = 0; i < n2; ++i) y[i] = x[i] + 0.5 * dt * k2[i];
        if ((status = derivative(p, t + 0.5 * dt, y, tau, k3))) return status;
        for (i = 0; i < n2; ++i) y[i] = x[i] + dt * k3[i];
        if ((status = derivative(p, t + dt, y, tau, k4))) return status;
        for (i = 0; i < n2; ++i) x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    return pycoop_all_finite(x, n2) ? PYCOOP_OK : PYCOOP_ERR_OVERFLOW;
}
