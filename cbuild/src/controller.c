/* The paper's controller, corrected (README, "Corrections"):
 *   e_p = q_d − q, q̇_r = q̇_d + Λ_p e_p, q̈_r = q̈_d + Λ_p ė_p, e_v = q̇_r − q̇, s = T e_v;
 *   τ_m = W Θ̂ + γ s + δd ⊙ sat(s/ε),  δd = δd_t + |Aᵀ| δd_o;
 *   Θ̂ ← Θ̂ + h Γ Wᵀ s (adaptation_sign = +1; the paper's eq. 22 has −1);
 *   f_c = f_d(t) + K_p ε + K_i Σ h ε,  ε = f_d(t − dh) − f_m(t − dh);
 *   τ = τ_m + Bᵀ f_c.
 * The saturation acts on the components of s = T e_v, the joint-space velocity error, so
 * e_vᵀTᵀ(d − δd ⊙ sat(s/ε)) = Σ_j s_j (d_j − δd_j sat(s_j/ε)) ≤ 0 outside the boundary layer
 * for every |d_j| ≤ δd_j: inequality (26) holds whatever TᵀT is. */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "internal.h"

#define N PYCOOP_N
#define N2 (2 * PYCOOP_N)
#define P PYCOOP_N_THETA
#define RING (PYCOOP_MAX_DELAY + 1)

int pycoop_controller_reset(pycoop_controller *c)
{
    if (!c) return PYCOOP_ERR_ARGUMENT;
    c->tick = 0;
    memcpy(c->theta_hat, c->p.theta0, sizeof c->theta_hat);
    memset(c->force_integral, 0, sizeof c->force_integral);
    memset(c->f_ring, 0, sizeof c->f_ring);
    memset(c->fd_ring, 0, sizeof c->fd_ring);
    memset(c->q_d, 0, sizeof c->q_d);
    memset(c->dq_d, 0, sizeof c->dq_d);
    memset(c->e_p, 0, sizeof c->e_p);
    memset(c->e_v, 0, sizeof c->e_v);
    memset(c->f_d, 0, sizeof c->f_d);
    memset(c->f_c, 0, sizeof c->f_c);
    memset(c->e_f, 0, sizeof c->e_f);
    memset(c->tau, 0, sizeof c->tau);
    return PYCOOP_OK;
}

int pycoop_controller_init(pycoop_controller *c, const pycoop_controller_params *p)
{
    int i;
    if (!c || !p) return PYCOOP_ERR_ARGUMENT;
    if (!pycoop_all_finite((const double *)p, (int)(offsetof(pycoop_controller_params, delay_periods) / sizeof(double))))
        return PYCOOP_ERR_NONFINITE;
    if (!(p->period > 0) || p->delay_periods < 0 || p->delay_periods > PYCOOP_MAX_DELAY || p->gamma < 0 ||
        (p->adaptation_sign != 1 && p->adaptation_sign != -1) || !(p->reference.period > 0) ||
        !(p->reference.force_period > 0))
        return PYCOOP_ERR_ARGUMENT;
    for (i = 0; i < P; ++i)
        if (p->adaptation_gain[i] < 0) return PYCOOP_ERR_ARGUMENT;
    for (i = 0; i < N; ++i)
        if (!(p->lambda_p[i] > 0) || p->kp[i] < 0 || p->ki[i] < 0) return PYCOOP_ERR_ARGUMENT;
    if (!pycoop_all_finite(&p->reference.center[0], (int)(sizeof p->reference / sizeof(double))))
        return PYCOOP_ERR_NONFINITE;
    c->p = *p;
    return pycoop_controller_reset(c);
}

static double sat(double x) { return x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x); }

int pycoop_controller_step(pycoop_controller *c, double t, const double *q, const double *dq,
                           const double *f, double *tau)
{
    const pycoop_controller_params *p;
    double pose[N], dpose[N], ddpose[N], fd[N], ddq_d[N], health[2];
    double dqr[N], ddqr[N], s[N2], eps[N];
    double W[N2 * P], T[N2 * N], Bt[N2 * N], A[N * N2];
    int i, j, status;
    if (!c || !q || !dq || !f || !tau) return PYCOOP_ERR_ARGUMENT;
    p = &c->p;
    if (!isfinite(t) || !pycoop_all_finite(q, N2) || !pycoop_all_finite(dq, N2) || !pycoop_all_finite(f, N))
        return PYCOOP_ERR_NONFINITE;

    /* desired joints of arm a from the desired object motion */
    pycoop_reference_eval(&p->reference, t, pose, dpose, ddpose, fd);
    {
        const double *in[] = {pose, dpose, ddpose, p->kin};
        double *out[] = {c->q_d, c->dq_d, ddq_d, health};
        if ((status = pycoop_call(pycoop_desired, in, 4, out, 4))) return status;
        if (!(fabs(health[0]) >= PYCOOP_SINGULAR_TOLERANCE) || !(health[1] >= PYCOOP_SINGULAR_TOLERANCE))
            return PYCOOP_ERR_SINGULAR;
    }
    for (i = 0; i < N; ++i) {
        /* q_d comes from the inverse kinematics on any 2π branch: compare angles modulo 2π,
         * and report the desired angle nearest to the measured one */
        c->e_p[i] = pycoop_wrap(c->q_d[i] - q[i]);
        c->q_d[i] = q[i] + c->e_p[i];
        dqr[i] = c->dq_d[i] + p->lambda_p[i] * c->e_p[i];
        ddqr[i] = ddq_d[i] + p->lambda_p[i] * (c->dq_d[i] - dq[i]);
        c->e_v[i] = dqr[i] - dq[i];
    }
    {
        const double *in[] = {q, dq, dqr, ddqr, p->kin};
        double *out[] = {W, T, Bt, A};
        if ((status = pycoop_call(pycoop_control_terms, in, 5, out, 4))) return status;
    }
    /* T holds J_b⁻¹ and the closure: non-finite there means singular. A non-finite W (built
     * from the same closure) would reach tau, which is checked below. */
    if (!pycoop_all_finite(T, N2 * N)) return PYCOOP_ERR_SINGULAR;

    /* motion law: s = T e_v; τ_m = W Θ̂ + γ s + δd ⊙ sat(s/ε) (matrices column-major) */
    for (i = 0; i < N2; ++i) {
        double acc = 0.0;
        for (j = 0; j < N; ++j) acc += T[i + N2 * j] * c->e_v[j];
        s[i] = acc;
    }
    for (i = 0; i < N2; ++i) {
        double acc = p->gamma * s[i];
        for (j = 0; j < P; ++j) acc += W[i + N2 * j] * c->theta_hat[j];
        if (p->boundary_layer > 0) {
            double bound = p->arm_disturbance_bound[i % N];
            for (j = 0; j < N; ++j) bound += fabs(A[j + N * i]) * p->object_disturbance_bound[j];
            acc += bound * sat(s[i] / p->boundary_layer);
        }
        tau[i] = acc;
    }

    /* force law with the delayed measurement (ring of the last PYCOOP_MAX_DELAY + 1 samples) */
    {
        const long slot = c->tick % RING;
        for (i = 0; i < N; ++i) { c->f_ring[slot][i] = f[i]; c->fd_ring[slot][i] = fd[i]; }
        for (i = 0; i < N; ++i) eps[i] = 0.0;
        if (c->tick >= p->delay_periods) {
            const long old = (c->tick - p->delay_periods) % RING;
            for (i = 0; i < N; ++i) {
                eps[i] = c->fd_ring[old][i] - c->f_ring[old][i];
                c->force_integral[i] += p->period * eps[i];
            }
        }
        for (i = 0; i < N; ++i) {
            c->f_d[i] = fd[i];
            c->e_f[i] = fd[i] - f[i];
            c->f_c[i] = fd[i] + p->kp[i] * eps[i] + p->ki[i] * c->force_integral[i];
        }
    }
    for (i = 0; i < N2; ++i)
        for (j = 0; j < N; ++j) tau[i] += Bt[i + N2 * j] * c->f_c[j];

    /* adaptation, explicit Euler at the control rate: Θ̂ += h σ Γ Wᵀ s */
    for (j = 0; j < P; ++j) {
        double acc = 0.0;
        if (p->adaptation_gain[j] == 0.0) continue;
        for (i = 0; i < N2; ++i) acc += W[i + N2 * j] * s[i];
        c->theta_hat[j] += p->period * p->adaptation_sign * p->adaptation_gain[j] * acc;
    }
    if (!pycoop_all_finite(tau, N2) || !pycoop_all_finite(c->theta_hat, P)) return PYCOOP_ERR_NONFINITE;
    memcpy(c->tau, tau, sizeof c->tau);
    c->tick += 1;
    return PYCOOP_OK;
}

int pycoop_controller_step_checked(pycoop_controller *c, double t, const double *q, int nq, const double *dq,
                                   int ndq, const double *f, int nf, double *tau, int ntau)
{
    if (nq != N2 || ndq != N2 || nf != N || ntau != N2) return PYCOOP_ERR_DIMENSION;
    return pycoop_controller_step(c, t, q, dq, f, tau);
}

int pycoop_controller_estimates(const pycoop_controller *c, double *theta_hat)
{
    if (!c || !theta_hat) return PYCOOP_ERR_ARGUMENT;
    memcpy(theta_hat, c->theta_hat, sizeof c->theta_hat);
    return PYCOOP_OK;
}

int pycoop_controller_errors(const pycoop_controller *c, double *e_p, double *e_v, double *e_f)
{
    if (!c) return PYCOOP_ERR_ARGUMENT;
    if (e_p) memcpy(e_p, c->e_p, sizeof c->e_p);
    if (e_v) memcpy(e_v, c->e_v, sizeof c->e_v);
    if (e_f) memcpy(e_f, c->e_f, sizeof c->e_f);
    return PYCOOP_OK;
}
