/* The closed loop in one call: at each tick k (t_k = k h) measure f(t_k^-) (the plant under
 * the torque of tick k − 1; zero torque before the first tick), step the controller, hold
 * its torque over [t_k, t_k+1] while RK4 advances the plant. Nothing is allocated. */
#include <math.h>
#include <string.h>

#include "internal.h"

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

int pycoop_simulate(const pycoop_controller_params *cp, const pycoop_plant_params *pp, pycoop_controller *c,
                    double *memory, long memory_size, const double *x0, const double *qc0, long steps,
                    pycoop_trace *trace, long *done)
{
    const pycoop_model *m;
    long k;
    int status, i, n, nc, nj, nt;
    if (!cp || !pp || !c || !x0 || !trace || !done || steps < 0) return PYCOOP_ERR_ARGUMENT;
    *done = 0;
    if (cp->model != pp->model) return PYCOOP_ERR_ARGUMENT;
    if (pycoop_model_check(cp->model)) return PYCOOP_ERR_MODEL;
    if ((status = pycoop_plant_params_check(pp, 0, 0))) return status;
    if (cp->model->closure_iterative && !qc0) return PYCOOP_ERR_ARGUMENT;
    if ((status = pycoop_controller_init(c, cp, memory, memory_size))) return status;
    m = cp->model;
    n = m->n_coordinates, nc = m->n_carried, nj = m->n_joints, nt = m->n_force;
    /* the measurement takes its state as finite: checked here once, then kept by every step */
    if (!pycoop_all_finite(x0, 2 * n)) return PYCOOP_ERR_NONFINITE;
    {
        const double h = cp->period;
        double x[2 * PYCOOP_MAX_COORDINATES], q[PYCOOP_MAX_JOINTS], dq[PYCOOP_MAX_JOINTS], f[PYCOOP_MAX_FORCE];
        double tau[PYCOOP_MAX_JOINTS], tau_old[PYCOOP_MAX_JOINTS], residual[PYCOOP_MAX_CARRIED];
        double ddq[PYCOOP_MAX_COORDINATES], ddq_dtau[PYCOOP_MAX_COORDINATES * PYCOOP_MAX_JOINTS];
        double first[2 * PYCOOP_MAX_COORDINATES], qc[PYCOOP_MAX_CARRIED], dqc[PYCOOP_MAX_CARRIED];
        const int *joint = m->coordinate_joint;
        /* the disturbances at t_k: from the last RK4 stage of the step before (round-off from
         * evaluating them at k h), none before the first measurement */
        pycoop_disturbance_at d_next;
        memcpy(x, x0, 2 * (size_t)n * sizeof(double));
        memset(tau, 0, sizeof tau);
        if (qc0) memcpy(qc, qc0, (size_t)nc * sizeof(double));
        else memset(qc, 0, sizeof qc);
        for (k = 0; k <= steps; ++k) {
            const double t = (double)k * h;
            *done = k;
            if (trace->t) trace->t[k] = t;
            if ((status = pycoop_plant_measure(pp, t, x, tau, k ? &d_next : 0, f, qc, dqc, ddq, ddq_dtau, residual)))
                return status;
            memcpy(tau_old, tau, (size_t)nj * sizeof(double));
            /* every joint as measured, in arm order: the carried ones' revolute angles wrapped */
            for (i = 0; i < n; ++i) q[joint[i]] = x[i], dq[joint[i]] = x[n + i];
            for (i = 0; i < nc; ++i) {
                const int j = joint[n + i];
                q[j] = pycoop_revolute(m, n + i) ? pycoop_wrap(qc[i]) : qc[i];
                dq[j] = dqc[i];
            }
            put(trace->q, k, q, nj);
            put(trace->dq, k, x + n, n);
            put(trace->f, k, f, nt);
            put(trace->theta_hat, k, c->theta_hat, m->n_theta);
            if (trace->closure) trace->closure[k] = norm_inf(residual, nc);
            if (norm_inf(x + n, n) > pp->max_speed || norm_inf(dqc, nc) > pp->max_speed) return PYCOOP_ERR_BOUND;
            if (norm_inf(f, nt) > pp->max_force) return PYCOOP_ERR_BOUND;
            if ((status = pycoop_controller_step_measured(c, t, q, dq, f, tau, 1, residual))) return status;
            put(trace->q_d, k, c->q_d, n);
            put(trace->dq_d, k, c->dq_d, n);
            put(trace->f_d, k, c->f_d, nt);
            put(trace->tau, k, tau, nj);
            if (k == steps) break;
            /* RK4's first stage at the new torque: q̈ + ∂q̈/∂τ (τ_k − τ_k−1), no kernel call */
            for (i = 0; i < n; ++i) {
                int j;
                first[i] = x[n + i];
                first[n + i] = ddq[i];
                for (j = 0; j < nj; ++j) first[n + i] += ddq_dtau[i + n * j] * (tau[j] - tau_old[j]);
            }
            /* a non-finite state is refused there (PYCOOP_ERR_OVERFLOW: every input was finite) */
            if ((status = pycoop_plant_advance_from(pp, t, h, tau, x, first, dqc, qc, &d_next))) return status;
        }
    }
    *done = steps;
    return PYCOOP_OK;
}
