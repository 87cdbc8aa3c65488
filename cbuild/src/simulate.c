/* The closed loop in one call: at each tick k (t_k = k h) measure f(t_k^-) (the plant under
 * the torque of tick k − 1; zero torque before the first tick), step the controller, hold
 * its torque over [t_k, t_k+1] while RK4 advances the plant. Nothing is allocated. */
#include <math.h>
#include <string.h>

#include "internal.h"

#define N PYCOOP_N

long pycoop_struct_size(int which)
{
    switch (which) {
    case 0: return (long)sizeof(pycoop_controller_params);
    case 1: return (long)sizeof(pycoop_controller);
    case 2: return (long)sizeof(pycoop_plant_params);
    case 3: return (long)sizeof(pycoop_trace);
    default: return -1;
    }
}

static void put(double *dst, long row, const double *src, int width)
{
    if (dst) memcpy(dst + row * width, src, (size_t)width * sizeof(double));
}

static double norm_inf(const double *x, int n)
{
    double m = 0.0;
    int i;
    for (i = 0; i < n; ++i) m = fabs(x[i]) > m ? fabs(x[i]) : m;
    return m;
}

int pycoop_simulate(const pycoop_controller_params *cp, const pycoop_plant_params *pp,
                    pycoop_controller *c, const double *x0, long steps, pycoop_trace *trace, long *done)
{
    double x[2 * N], q[2 * N], dq[2 * N], f[N], tau[2 * N], tau_old[2 * N], residual[3];
    double ddq[N], ddq_dtau[N * 2 * N], first[2 * N];
    const double h = cp ? cp->period : 0.0;
    long k;
    int status, i;
    if (!cp || !pp || !c || !x0 || !trace || !done || steps < 0) return PYCOOP_ERR_ARGUMENT;
    *done = 0;
    if (!(pp->max_speed > 0) || !(pp->max_force > 0) || pp->substeps < 1) return PYCOOP_ERR_ARGUMENT;
    if ((status = pycoop_controller_init(c, cp))) return status;
    memcpy(x, x0, sizeof x);
    memset(tau, 0, sizeof tau);
    for (k = 0; k <= steps; ++k) {
        const double t = (double)k * h;
        *done = k;
        if (trace->t) trace->t[k] = t;
        if ((status = pycoop_plant_measure(pp, t, x, tau, f, q + N, dq + N, ddq, ddq_dtau, residual)))
            return status;
        memcpy(tau_old, tau, sizeof tau);
        memcpy(q, x, N * sizeof(double));
        for (i = N; i < 2 * N; ++i) q[i] = pycoop_wrap(q[i]);   /* arm b as reported */
        memcpy(dq, x + N, N * sizeof(double));
        put(trace->q, k, q, 2 * N);
        put(trace->dq, k, dq, N);
        put(trace->f, k, f, N);
        put(trace->theta_hat, k, c->theta_hat, PYCOOP_N_THETA);
        if (trace->closure) trace->closure[k] = norm_inf(residual, 3);
        if (norm_inf(x + N, N) > pp->max_speed || norm_inf(dq + N, N) > pp->max_speed) return PYCOOP_ERR_BOUND;
        if (norm_inf(f, N) > pp->max_force) return PYCOOP_ERR_BOUND;
        if ((status = pycoop_controller_step(c, t, q, dq, f, tau))) return status;
        put(trace->q_d, k, c->q_d, N);
        put(trace->dq_d, k, c->dq_d, N);
        put(trace->f_d, k, c->f_d, N);
        put(trace->tau, k, tau, 2 * N);
        if (k == steps) break;
        /* RK4's first stage at the new torque: q̈ + ∂q̈/∂τ (τ_k − τ_k−1), no kernel call */
        for (i = 0; i < N; ++i) {
            int j;
            first[i] = x[N + i];
            first[N + i] = ddq[i];
            for (j = 0; j < 2 * N; ++j) first[N + i] += ddq_dtau[i + N * j] * (tau[j] - tau_old[j]);
        }
        if ((status = pycoop_plant_advance_from(pp, t, h, tau, x, first))) return status;
        for (i = 0; i < 2 * N; ++i)
            if (!isfinite(x[i])) return PYCOOP_ERR_NONFINITE;
    }
    *done = steps;
    return PYCOOP_OK;
}
