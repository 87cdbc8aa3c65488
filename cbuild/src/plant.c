/* The plant: closed-chain forward dynamics with the true parameters and the disturbances,
 * integrated with RK4 on the independent coordinates (q, q̇). The dependent joints are
 * q_c = Ω(q) in closed form at every evaluation, so the chain never drifts off closure. */
#include <math.h>

#include "internal.h"

#define N PYCOOP_N

static int health_ok(const double *h)
{
    return fabs(h[0]) >= PYCOOP_SINGULAR_TOLERANCE && fabs(h[1]) >= PYCOOP_SINGULAR_TOLERANCE &&
           h[2] >= PYCOOP_SINGULAR_TOLERANCE;
}

static int evaluate(const pycoop_plant_params *p, double t, const double *x, const double *tau,
                    double *ddq, double *f, double *F, double *qc, double *dqc, double *ddq_dtau,
                    double *closure)
{
    double d_t[2 * N], d_o[N], f_buf[N], F_buf[2 * N], qc_buf[N], dqc_buf[N], s_buf[N * 2 * N], r_buf[N];
    double health[3];
    const double *in[] = {x, x + N, tau, d_t, d_o, p->kin, p->theta};
    double *out[] = {ddq, f ? f : f_buf, F ? F : F_buf, qc ? qc : qc_buf, dqc ? dqc : dqc_buf,
                     ddq_dtau ? ddq_dtau : s_buf, closure ? closure : r_buf, health};
    int status;
    if (!pycoop_all_finite(x, 2 * N) || !pycoop_all_finite(tau, 2 * N)) return PYCOOP_ERR_NONFINITE;
    pycoop_disturbance_eval(&p->disturbance, t, d_t, d_o);
    if ((status = pycoop_call(pycoop_forward_dynamics, in, 7, out, 8))) return status;
    if (!(health[0] == health[0] && health[1] == health[1] && health[2] == health[2]) || !health_ok(health))
        return PYCOOP_ERR_SINGULAR;
    if (!pycoop_all_finite(ddq, N)) return PYCOOP_ERR_NONFINITE;
    return PYCOOP_OK;
}

int pycoop_plant_measure(const pycoop_plant_params *p, double t, const double *x, const double *tau,
                         double *f, double *qc, double *dqc, double *ddq, double *ddq_dtau, double *closure)
{
    return evaluate(p, t, x, tau, ddq, f, 0, qc, dqc, ddq_dtau, closure);
}

int pycoop_plant_eval(const pycoop_plant_params *p, double t, const double *x, const double *tau,
                      double *ddq, double *f, double *F, double *qc)
{
    double ddq_buf[N];
    if (!p || !x || !tau) return PYCOOP_ERR_ARGUMENT;
    return evaluate(p, t, x, tau, ddq ? ddq : ddq_buf, f, F, qc, 0, 0, 0);
}

/* dx = (q̇, q̈) from the q̈-only kernel (no f, F or health: the RK4 stages' fast path). */
static int derivative(const pycoop_plant_params *p, double t, const double *x, const double *tau, double *dx)
{
    double d_t[2 * N], d_o[N];
    const double *in[] = {x, x + N, tau, d_t, d_o, p->kin, p->theta};
    double *out[] = {dx + N};
    int i, status;
    for (i = 0; i < N; ++i) dx[i] = x[N + i];
    pycoop_disturbance_eval(&p->disturbance, t, d_t, d_o);
    if ((status = pycoop_call(pycoop_plant_rhs, in, 7, out, 1))) return status;
    return pycoop_all_finite(dx + N, N) ? PYCOOP_OK : PYCOOP_ERR_SINGULAR;
}

int pycoop_plant_advance(const pycoop_plant_params *p, double t, double h, const double *tau, double *x)
{
    if (!p || !tau || !x) return PYCOOP_ERR_ARGUMENT;
    if (!pycoop_all_finite(x, 2 * N) || !pycoop_all_finite(tau, 2 * N)) return PYCOOP_ERR_NONFINITE;
    return pycoop_plant_advance_from(p, t, h, tau, x, 0);
}

int pycoop_plant_advance_from(const pycoop_plant_params *p, double t, double h, const double *tau, double *x,
                              const double *first)
{
    double k1[2 * N], k2[2 * N], k3[2 * N], k4[2 * N], y[2 * N];
    int step, i, status;
    double dt;
    if (!(h > 0) || p->substeps < 1) return PYCOOP_ERR_ARGUMENT;
    dt = h / p->substeps;
    for (step = 0; step < p->substeps; ++step, t += dt) {
        if (step == 0 && first) {
            for (i = 0; i < 2 * N; ++i) k1[i] = first[i];
        } else if ((status = derivative(p, t, x, tau, k1))) {
            return status;
        }
        for (i = 0; i < 2 * N; ++i) y[i] = x[i] + 0.5 * dt * k1[i];
        if ((status = derivative(p, t + 0.5 * dt, y, tau, k2))) return status;
        for (i = 0; i < 2 * N; ++i) y[i] = x[i] + 0.5 * dt * k2[i];
        if ((status = derivative(p, t + 0.5 * dt, y, tau, k3))) return status;
        for (i = 0; i < 2 * N; ++i) y[i] = x[i] + dt * k3[i];
        if ((status = derivative(p, t + dt, y, tau, k4))) return status;
        for (i = 0; i < 2 * N; ++i) x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    return PYCOOP_OK;
}
