/* The paper's controller, corrected (docs/corrections.md):
 *   e_p = q_d − q, q̇_r = q̇_d + Λ_p e_p, q̈_r = q̈_d + Λ_p ė_p, e_v = q̇_r − q̇, s = T e_v;
 *   τ_m = W Θ̂ + γ s + δd ⊙ sat(s/ε),  δd = δd_t + |Aᵀ| δd_o;
 *   Θ̂ ← Θ̂ + h Γ Wᵀ s (adaptation_sign = +1; the paper's eq. 22 has −1);
 *   f_c = f_d(t) + K_p ε + K_i Σ h ε,  ε = f_d(t − dh) − f_m(t − dh);
 *   τ = τ_m + Bᵀ f_c.
 * The saturation acts on the components of s = T e_v, the joint-space velocity error, so
 * e_vᵀTᵀ(d − δd ⊙ sat(s/ε)) = Σ_j s_j (d_j − δd_j sat(s_j/ε)) ≤ 0 outside the boundary layer
 * for every |d_j| ≤ δd_j: inequality (26) holds whatever TᵀT is.
 * Dimensions come from the model table: n_q independent coordinates (q, q̇, the errors), n_t
 * joints in arm order (τ, s, W Θ̂), n_force channels, p = n_theta; the measured joints are split
 * into the coordinates (q, q_c) and the rates q̇ by the table's coordinate_joint.
 * Every model's control_terms kernel gives WΘ̂, s, Wᵀs (never the n_t×p W), T, Bᵀ, A and the
 * health of the measured configuration (symbolic/kernels.py, symbolic/spatial_kernels.py); what
 * differs is the inverse kinematics of `desired`: in closed form (planar), or by Newton
 * warm-started from the last tick's solution (angles wrapped) + h q̇_d + h²/2 q̈_d, the first tick
 * from q_start (iterative models). */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "internal.h"

#define RING (PYCOOP_MAX_DELAY + 1)

/* Doubles of memory after kin, Θ̂(0), Γ and Θ̂: an iterative model's last q̈_d and last solution. */
static long iterative_memory(const pycoop_model *m) { return m->closure_iterative ? 2L * m->n_coordinates : 0; }

/* Doubles of memory a controller of m uses: kin | Θ̂(0) | Γ | Θ̂ | (iterative: last q̈_d, last
 * solution). */
static long memory_doubles(const pycoop_model *m) { return (long)m->n_kin + 3L * m->n_theta + iterative_memory(m); }

long pycoop_controller_memory_size(const pycoop_model *m)
{
    if (pycoop_model_check(m)) return -1;
    return memory_doubles(m);
}

/* The last tick's q̈_d (n_coordinates), kept after Θ̂ in an iterative model's controller memory (the third
 * term of its inverse kinematics' prediction); a closed-form model keeps none. */
static double *last_ddq_d(const pycoop_controller *c)
{
    return c->memory + c->p.model->n_kin + 3L * c->p.model->n_theta;
}

/* The last tick's inverse-kinematics solution (n_coordinates; revolute angles wrapped to [−π, π]), after
 * the last q̈_d: the base of the next warm start, kept apart from the measurement-relative
 * read-out c->q_d so that no measured branch reaches the next tick. */
static double *last_solution(const pycoop_controller *c) { return last_ddq_d(c) + c->p.model->n_coordinates; }

/* 1 if c looks like a controller pycoop_controller_init set up (its pointers into its own
 * memory, a tick that can index the delay line), so a step never trusts a stray struct. Its model
 * passed pycoop_model_check when the controller was initialised (a model table is constant), so
 * each step checks only what it indexes by: the ABI version and the dimensions. */
static int initialised(const pycoop_controller *c)
{
    const pycoop_model *m = c->p.model;
    long nk, np;
    if (!pycoop_model_dimensions_ok(m) || !c->memory || c->tick < 0) return 0;
    nk = m->n_kin, np = m->n_theta;
    return c->memory_size >= memory_doubles(m) && c->p.kin == c->memory && c->p.theta0 == c->memory + nk &&
           c->p.adaptation_gain == c->memory + nk + np && c->theta_hat == c->memory + nk + 2 * np;
}

int pycoop_controller_reset(pycoop_controller *c)
{
    if (!c || !initialised(c)) return PYCOOP_ERR_ARGUMENT;
    c->tick = 0;
    memcpy(c->theta_hat, c->p.theta0, (size_t)c->p.model->n_theta * sizeof(double));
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
    if (c->p.model->closure_iterative) memset(last_ddq_d(c), 0, (size_t)iterative_memory(c->p.model) * sizeof(double));
    c->saturated = 0;
    c->t = 0.0;
    c->projected = 0;
    return PYCOOP_OK;
}

/* PYCOOP_OK if the parameters are usable with their model (checks.c says which field is not). */
static int check_params(const pycoop_controller_params *p) { return pycoop_controller_params_check(p, 0, 0); }

int pycoop_controller_init(pycoop_controller *c, const pycoop_controller_params *p, double *memory,
                           long memory_size)
{
    int status, nk, np;
    if (!c || !p || !memory) return PYCOOP_ERR_ARGUMENT;
    if ((status = check_params(p))) return status;
    if (memory_size < pycoop_controller_memory_size(p->model)) return PYCOOP_ERR_ARGUMENT;
    nk = p->model->n_kin, np = p->model->n_theta;
    /* memory: kin | theta0 | adaptation_gain | theta_hat (copies, so the caller's arrays may go),
     * then in an iterative model the last q̈_d and solution (n_coordinates each) */
    memmove(memory, p->kin, (size_t)nk * sizeof(double));
    memmove(memory + nk, p->theta0, (size_t)np * sizeof(double));
    memmove(memory + nk + np, p->adaptation_gain, (size_t)np * sizeof(double));
    c->p = *p;
    c->p.kin = memory;
    c->p.theta0 = memory + nk;
    c->p.adaptation_gain = memory + nk + np;
    c->theta_hat = memory + nk + 2 * np;
    c->memory = memory;
    c->memory_size = memory_size;
    return pycoop_controller_reset(c);
}

static double sat(double x) { return x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x); }

/* The desired independent coordinates q_d, q̇_d, q̈_d at time t, and f_d. The planar model traces
 * the ellipse (experiment.c) and solves its inverse kinematics in closed form; a model with a path
 * kernel takes the object's SE(3) motion from it and solves arm a's inverse kinematics by Newton,
 * warm-started from `guess` (the prediction from the last tick, or q_start at the first). */
static int desired(const pycoop_controller *c, double t, const double *guess, double *q_d, double *dq_d,
                   double *ddq_d, double *fd)
{
    const pycoop_controller_params *p = &c->p;
    const pycoop_model *m = p->model;
    double health[PYCOOP_MAX_HEALTH];
    int status, it, i;
    if (!m->n_path) {
        double pose[PYCOOP_MAX_TASK], dpose[PYCOOP_MAX_TASK], ddpose[PYCOOP_MAX_TASK];
        const double *in[] = {pose, dpose, ddpose, guess, p->kin};
        double alignment = 1.0;   /* the contract's outputs, then qd, the solution */
        double *out[PYCOOP_DESIRED_N_OUT + 1] = {[PYCOOP_DESIRED_dqd] = dq_d, [PYCOOP_DESIRED_ddqd] = ddq_d,
                                                 [PYCOOP_DESIRED_health] = health,
                                                 [PYCOOP_DESIRED_alignment] = &alignment, [PYCOOP_DESIRED_N_OUT] = q_d};
        pycoop_reference_eval(&p->reference, m->n_force, t, pose, dpose, ddpose, fd);
        if ((status = pycoop_call(m, PYCOOP_KERNEL_DESIRED, in, 5, out, PYCOOP_DESIRED_N_OUT + 1))) return status;
        return pycoop_healthy(m, health, m->n_desired_health) ? PYCOOP_OK : PYCOOP_ERR_SINGULAR;
    }
    {
        double position[3], rotation[9], twist[PYCOOP_MAX_TASK], dtwist[PYCOOP_MAX_TASK], step[PYCOOP_MAX_COORDINATES];
        const double time[1] = {t};
        const double *path_in[] = {time, p->reference.path};
        double *path_out[PYCOOP_PATH_N_OUT] = {[PYCOOP_PATH_position] = position, [PYCOOP_PATH_rotation] = rotation,
                                               [PYCOOP_PATH_twist] = twist, [PYCOOP_PATH_dtwist] = dtwist};
        const double *in[] = {position, rotation, twist, dtwist, q_d, p->kin};
        double alignment = 1.0;
        double *out[PYCOOP_DESIRED_N_OUT] = {[PYCOOP_DESIRED_step] = step, [PYCOOP_DESIRED_dqd] = dq_d,
                                             [PYCOOP_DESIRED_ddqd] = ddq_d, [PYCOOP_DESIRED_health] = health,
                                             [PYCOOP_DESIRED_alignment] = &alignment};
        const double sf = sin(6.283185307179586476925 / p->reference.force_period * t);
        for (i = 0; i < m->n_force; ++i) fd[i] = p->reference.force_offset[i] + p->reference.force_amplitude[i] * sf;
        if ((status = pycoop_call(m, PYCOOP_KERNEL_PATH, path_in, 2, path_out, PYCOOP_PATH_N_OUT))) return status;
        /* the kernel gives the Newton step at q_d and q̇_d, q̈_d at q_d − step: Newton converges
         * quadratically, so after a step of at most PYCOOP_CLOSURE_FINAL_STEP q_d is far inside
         * the tolerance, and q̇_d, q̈_d are already at it (one call from a good warm start) */
        memcpy(q_d, guess, (size_t)m->n_coordinates * sizeof(double));
        for (it = 0; it <= PYCOOP_CLOSURE_MAX_ITERATIONS; ++it) {
            double worst = 0.0;
            if ((status = pycoop_call(m, PYCOOP_KERNEL_DESIRED, in, 6, out, PYCOOP_DESIRED_N_OUT))) return status;
            if (!pycoop_healthy(m, health, m->n_desired_health)) return PYCOOP_ERR_SINGULAR;
            for (i = 0; i < m->n_coordinates; ++i) worst = fabs(step[i]) > worst ? fabs(step[i]) : worst;
            if (!(worst == worst)) return PYCOOP_ERR_SINGULAR;
            for (i = 0; i < m->n_coordinates; ++i) q_d[i] -= step[i];
            /* converged: on the wanted root unless arm a's tip is turned by π from its target */
            if (worst <= PYCOOP_CLOSURE_FINAL_STEP)
                return alignment > PYCOOP_MIN_ALIGNMENT ? PYCOOP_OK : PYCOOP_ERR_HALF_TURN;
        }
        /* near a half turn the residual's Jacobian is singular and Newton cannot settle */
        return alignment <= PYCOOP_MIN_ALIGNMENT ? PYCOOP_ERR_HALF_TURN : PYCOOP_ERR_NO_CONVERGENCE;
    }
}

/* Torque limits: where some |τ_i| would exceed max_torque_i, the force integral keeps its value
 * from before this step (conditional integration: no windup while saturated) and f_c and τ drop
 * this step's increment of it; then each τ_i is clipped to ±max_torque_i and c->saturated gets
 * bit i for every joint clipped. Nothing changes where no limit is reached. */
static void saturate(pycoop_controller *c, double *tau, const double *Bt, const double *integral_before)
{
    const pycoop_controller_params *p = &c->p;
    const int n2 = p->model->n_joints, nt = p->model->n_force;
    int i, j, over = 0;
    c->saturated = 0;
    for (i = 0; i < n2; ++i)
        if (fabs(tau[i]) > p->max_torque[i]) over = 1;
    if (!over) return;
    for (j = 0; j < nt; ++j) {
        const double increment = p->ki[j] * (c->force_integral[j] - integral_before[j]);
        c->force_integral[j] = integral_before[j];
        c->f_c[j] -= increment;
        for (i = 0; i < n2; ++i) tau[i] -= Bt[i + n2 * j] * increment;
    }
    for (i = 0; i < n2; ++i) {
        if (tau[i] > p->max_torque[i]) tau[i] = p->max_torque[i], c->saturated |= 1 << i;
        else if (tau[i] < -p->max_torque[i]) tau[i] = -p->max_torque[i], c->saturated |= 1 << i;
    }
}

/* PYCOOP_ERR_SINGULAR where the measured configuration z = (q, q_c) (n_joints, coordinate order)
 * is unhealthy (the closure kernel's health), else PYCOOP_OK (or a kernel's failure). residual
 * (n_carried, may be NULL): the closure residual at the measured carried joints (a closed-form
 * model's is at its own solution); alignment (n_arms − 1, may be NULL): the closure's alignments
 * there. */
static int measured_health(const pycoop_controller *c, const double *z, double *residual, double *alignment)
{
    const pycoop_model *m = c->p.model;
    double out0[PYCOOP_MAX_CARRIED], health[PYCOOP_MAX_HEALTH], cosine[PYCOOP_MAX_ARMS];
    const double *in[] = {z, z + m->n_coordinates, c->p.kin};
    double *out[PYCOOP_CLOSURE_N_OUT] = {0};
    int status;
    pycoop_aligned_init(cosine);
    out[PYCOOP_CLOSURE_residual] = residual ? residual : out0;
    out[PYCOOP_CLOSURE_health] = health;
    out[PYCOOP_CLOSURE_alignment] = cosine;
    if ((status = pycoop_call(m, PYCOOP_KERNEL_CLOSURE, in, 3, out, PYCOOP_CLOSURE_N_OUT))) return status;
    if (alignment) memcpy(alignment, cosine, sizeof cosine);
    return pycoop_healthy(m, health, m->n_health) ? PYCOOP_OK : PYCOOP_ERR_SINGULAR;
}

/* The measured carried joints on the closure (iterative models, which take them as they come; a
 * closed-form model computes them from the independent coordinates): PYCOOP_ERR_MEASUREMENT where
 * some |residual| exceeds max_closure, PYCOOP_ERR_SINGULAR where the configuration is unhealthy,
 * PYCOOP_ERR_HALF_TURN where a carried arm's tip is turned by about π from its grasp. `known`: the
 * residual at z = (q, q_c) where the caller has it from a measurement that has refused an unhealthy
 * configuration and a half turn already (pycoop_simulate's plant), else NULL. */
static int measured_closure(const pycoop_controller *c, const double *z, const double *known)
{
    const pycoop_model *m = c->p.model;
    double solved[PYCOOP_MAX_CARRIED], alignment[PYCOOP_MAX_ARMS];
    const double *residual = known ? known : solved;
    int i, status;
    if (!m->closure_iterative) return PYCOOP_OK;
    pycoop_aligned_init(alignment);
    if (!known && (status = measured_health(c, z, solved, alignment))) return status;
    for (i = 0; i < m->n_carried; ++i)
        if (!(fabs(residual[i]) <= c->p.max_closure)) return PYCOOP_ERR_MEASUREMENT;
    return pycoop_aligned(m, alignment) ? PYCOOP_OK : PYCOOP_ERR_HALF_TURN;
}

/* max over the independent coordinates of |a_i − b_i| (revolute joints modulo 2π) */
static double joint_distance(const pycoop_model *m, const double *a, const double *b)
{
    double worst = 0.0;
    int i;
    for (i = 0; i < m->n_coordinates; ++i) {
        const double d = fabs(pycoop_revolute(m, i) ? pycoop_wrap(a[i] - b[i]) : a[i] - b[i]);
        worst = d > worst ? d : worst;
    }
    return worst;
}

/* The step proper, on inputs pycoop_controller_step has checked: z = (q, q_c) the measured
 * coordinates (n_joints, coordinate order), dq the independent rates (n_coordinates), f
 * (n_force); tau (n_joints, arm order). It writes the controller's state as it goes; the caller
 * restores it when this returns non-zero. */
static int step_body(pycoop_controller *c, double t, const double *q, const double *dq, const double *f,
                     double *tau)
{
    const pycoop_controller_params *p = &c->p;
    const pycoop_model *m = p->model;
    const int n = m->n_coordinates, n2 = m->n_joints, nt = m->n_force, nw = m->n_task, np = m->n_theta;
    int i, j, status;
    double adapted = 0.0;
    {
        double fd[PYCOOP_MAX_FORCE], ddq_d[PYCOOP_MAX_COORDINATES], health[PYCOOP_MAX_HEALTH];
        double dqr[PYCOOP_MAX_COORDINATES], ddqr[PYCOOP_MAX_COORDINATES], guess[PYCOOP_MAX_COORDINATES];
        double s[PYCOOP_MAX_JOINTS], eps[PYCOOP_MAX_FORCE], integral_before[PYCOOP_MAX_FORCE];
        const int iterative = m->closure_iterative;
        double Wts[PYCOOP_MAX_THETA], Wtheta[PYCOOP_MAX_JOINTS], T[PYCOOP_MAX_JOINTS * PYCOOP_MAX_COORDINATES];
        double Bt[PYCOOP_MAX_JOINTS * PYCOOP_MAX_FORCE], A[PYCOOP_MAX_TASK * PYCOOP_MAX_JOINTS];

        /* desired independent coordinates from the desired object motion; warm start: the last q_d (an
         * iterative model: q_start at the first tick, then the Taylor prediction from the last
         * solution, q_d + h q̇_d + h²/2 q̈_d, O(h³) from the new one) */
        if (c->tick == 0) {
            memcpy(guess, iterative ? p->q_start : q, (size_t)n * sizeof(double));
        } else if (iterative) {
            const double *last = last_ddq_d(c), *base = last_solution(c), h = p->period;
            for (i = 0; i < n; ++i) guess[i] = base[i] + h * c->dq_d[i] + 0.5 * h * h * last[i];
        } else {
            memcpy(guess, c->q_d, (size_t)n * sizeof(double));
        }
        if ((status = desired(c, t, guess, c->q_d, c->dq_d, ddq_d, fd))) {
            /* the health of the measured configuration (every arm's Jacobian; arm b's reach in
             * the planar model) comes from control_terms; where the inverse kinematics fails first,
             * the closure kernel gives it, so a singular measurement is reported first, as always */
            const int singular = measured_health(c, q, 0, 0);
            return singular ? singular : status;
        }
        if (iterative) {
            /* the first solution must be on the start's branch */
            if (c->tick == 0 && !(joint_distance(m, c->q_d, p->q_start) <= PYCOOP_START_TOLERANCE))
                return PYCOOP_ERR_NO_CONVERGENCE;
            memcpy(last_ddq_d(c), ddq_d, (size_t)n * sizeof(double));
            for (i = 0; i < n; ++i)
                last_solution(c)[i] = pycoop_revolute(m, i) ? pycoop_wrap(c->q_d[i]) : c->q_d[i];
        }
        for (i = 0; i < n; ++i) {
            /* q_d of a revolute joint may come from the inverse kinematics on any 2π branch:
             * compare angles modulo 2π, and report the desired angle nearest to the measured one */
            c->e_p[i] = pycoop_revolute(m, i) ? pycoop_wrap(c->q_d[i] - q[i]) : c->q_d[i] - q[i];
            c->q_d[i] = q[i] + c->e_p[i];
            dqr[i] = c->dq_d[i] + p->lambda_p[i] * c->e_p[i];
            ddqr[i] = ddq_d[i] + p->lambda_p[i] * (c->dq_d[i] - dq[i]);
            c->e_v[i] = dqr[i] - dq[i];
        }
        {
            const double *in[] = {q, q + n, dq, dqr, ddqr, p->kin, c->theta_hat, c->e_v};
            double *out[PYCOOP_CONTROL_TERMS_N_OUT] = {
                [PYCOOP_CONTROL_TERMS_Wtheta] = Wtheta, [PYCOOP_CONTROL_TERMS_s] = s, [PYCOOP_CONTROL_TERMS_Wts] = Wts,
                [PYCOOP_CONTROL_TERMS_T] = T, [PYCOOP_CONTROL_TERMS_Bt] = Bt, [PYCOOP_CONTROL_TERMS_A] = A,
                [PYCOOP_CONTROL_TERMS_health] = health};
            if ((status = pycoop_call(m, PYCOOP_KERNEL_CONTROL_TERMS, in, 8, out, PYCOOP_CONTROL_TERMS_N_OUT))) return status;
            if (!pycoop_healthy(m, health, m->n_health)) return PYCOOP_ERR_SINGULAR;
        }
        /* T holds the carried arms' J⁻¹ and the closure: non-finite there means singular. A non-finite WΘ̂ or Wᵀs
         * (built from the same closure) would reach tau or Θ̂, which are checked below. */
        if (!pycoop_all_finite(T, n2 * n)) return PYCOOP_ERR_SINGULAR;

        /* motion law: τ_m = W Θ̂ + γ s + δd ⊙ sat(s/ε), s = T e_v (matrices column-major) */
        for (i = 0; i < n2; ++i) {
            double acc = p->gamma * s[i] + Wtheta[i];
            if (p->boundary_layer > 0) {
                double bound = p->arm_disturbance_bound[i];
                for (j = 0; j < nw; ++j) bound += fabs(A[j + nw * i]) * p->object_disturbance_bound[j];
                acc += bound * sat(s[i] / p->boundary_layer);
            }
            tau[i] = acc;
        }

        /* force law with the delayed measurement (ring of the last PYCOOP_MAX_DELAY + 1 samples) */
        {
            const long slot = c->tick % RING;
            for (i = 0; i < nt; ++i) integral_before[i] = c->force_integral[i];
            for (i = 0; i < nt; ++i) { c->f_ring[slot][i] = f[i]; c->fd_ring[slot][i] = fd[i]; }
            for (i = 0; i < nt; ++i) eps[i] = 0.0;
            if (c->tick >= p->delay_periods) {
                const long old = (c->tick - p->delay_periods) % RING;
                for (i = 0; i < nt; ++i) {
                    eps[i] = c->fd_ring[old][i] - c->f_ring[old][i];
                    c->force_integral[i] += p->period * eps[i];
                }
            }
            for (i = 0; i < nt; ++i) {
                c->f_d[i] = fd[i];
                c->e_f[i] = fd[i] - f[i];
                c->f_c[i] = fd[i] + p->kp[i] * eps[i] + p->ki[i] * c->force_integral[i];
            }
        }
        for (i = 0; i < n2; ++i)
            for (j = 0; j < nt; ++j) tau[i] += Bt[i + n2 * j] * c->f_c[j];
        saturate(c, tau, Bt, integral_before);

        /* adaptation, explicit Euler at the control rate: Θ̂ += h σ Γ Wᵀ s; `adapted` sums Θ̂_j·0
         * over the entries that change (pycoop_all_finite's test, fused: the others are as the
         * last step left them, finite) */
        for (j = 0; j < np; ++j)
            if (p->adaptation_gain[j] != 0.0) {
                c->theta_hat[j] += p->period * p->adaptation_sign * p->adaptation_gain[j] * Wts[j];
                adapted += c->theta_hat[j] * 0.0;
            }
    }
    /* every input was finite: a non-finite result is an overflow */
    if (!pycoop_all_finite(tau, n2) || adapted != 0.0 || !pycoop_all_finite(c->force_integral, nt) ||
        !pycoop_all_finite(c->f_c, nt))
        return PYCOOP_ERR_OVERFLOW;
    c->projected = pycoop_project_estimates(m, p->adaptation_gain, c->theta_hat);
    if (c->projected && !pycoop_all_finite(c->theta_hat, np)) return PYCOOP_ERR_OVERFLOW;
    memcpy(c->tau, tau, (size_t)n2 * sizeof(double));
    c->t = t;
    c->tick += 1;
    return PYCOOP_OK;
}

int pycoop_controller_step(pycoop_controller *c, double t, const double *q, const double *dq,
                           const double *f, double *tau)
{
    return pycoop_controller_step_measured(c, t, q, dq, f, tau, 0, 0);
}

int pycoop_controller_step_measured(pycoop_controller *c, double t, const double *q, const double *dq,
                                    const double *f, double *tau, int finite, const double *closure)
{
    const pycoop_model *m;
    int i, status, n, n2, nt, np;
    double z[PYCOOP_MAX_JOINTS], rates[PYCOOP_MAX_COORDINATES];
    if (!c || !q || !dq || !f || !tau) return PYCOOP_ERR_ARGUMENT;
    m = c->p.model;
    if (!initialised(c)) return pycoop_model_dimensions_ok(m) ? PYCOOP_ERR_ARGUMENT : PYCOOP_ERR_MODEL;
    n = m->n_coordinates, n2 = m->n_joints, nt = m->n_force, np = m->n_theta;
    if (!finite && (!isfinite(t) || !pycoop_all_finite(q, n2) || !pycoop_all_finite(dq, n2) ||
                    !pycoop_all_finite(f, nt)))
        return PYCOOP_ERR_NONFINITE;
    for (i = 0; i < n2; ++i)
        if (fabs(dq[i]) > c->p.max_speed) return PYCOOP_ERR_MEASUREMENT;
    for (i = 0; i < nt; ++i)
        if (fabs(f[i]) > c->p.max_force) return PYCOOP_ERR_MEASUREMENT;
    for (i = 0; i < n2; ++i)
        if (fabs(q[i]) > c->p.max_position[i]) return PYCOOP_ERR_MEASUREMENT;
    /* the controller's time is the path's: the first step at 0 <= t <= the gap, each later one after the
     * last accepted step by at most the gap (a first time far off would refuse every later tick) */
    if (c->tick == 0 ? !(t >= 0.0 && t <= PYCOOP_MAX_TICK_GAP * c->p.period)
                     : !(t > c->t && t - c->t <= PYCOOP_MAX_TICK_GAP * c->p.period))
        return PYCOOP_ERR_MEASUREMENT;
    /* the measured joints (arm order) as the kernels take them: z = (q, q_c) and the independent rates */
    for (i = 0; i < n2; ++i) z[i] = q[m->coordinate_joint[i]];
    for (i = 0; i < n; ++i) rates[i] = dq[m->coordinate_joint[i]];
    if ((status = measured_closure(c, z, closure))) return status;
    {
        /* what step_body may change, restored unless it succeeds (the step is atomic; the fixed
         * arrays copied whole, a copy of constant size) */
        const long slot = c->tick % RING;
        const size_t coordinates = (size_t)n * sizeof(double);
        double theta_hat[PYCOOP_MAX_THETA], integral[PYCOOP_MAX_FORCE], f_row[PYCOOP_MAX_FORCE], fd_row[PYCOOP_MAX_FORCE];
        double per_coordinate[4][PYCOOP_MAX_COORDINATES], per_channel[3][PYCOOP_MAX_FORCE], out[PYCOOP_MAX_JOINTS];
        double ddq_d[PYCOOP_MAX_COORDINATES], solution[PYCOOP_MAX_COORDINATES];
        double *const coordinate_fields[4] = {c->q_d, c->dq_d, c->e_p, c->e_v};
        double *const channel_fields[3] = {c->f_d, c->f_c, c->e_f};
        const int saturated = c->saturated, projected = c->projected;
        memcpy(theta_hat, c->theta_hat, (size_t)np * sizeof(double));
        memcpy(integral, c->force_integral, sizeof integral);
        memcpy(f_row, c->f_ring[slot], sizeof f_row);
        memcpy(fd_row, c->fd_ring[slot], sizeof fd_row);
        for (i = 0; i < 4; ++i) memcpy(per_coordinate[i], coordinate_fields[i], sizeof per_coordinate[i]);
        for (i = 0; i < 3; ++i) memcpy(per_channel[i], channel_fields[i], sizeof per_channel[i]);
        if (m->closure_iterative) {
            memcpy(ddq_d, last_ddq_d(c), coordinates);
            memcpy(solution, last_solution(c), coordinates);
        }
        status = step_body(c, t, z, rates, f, out);
        if (status) {
            memcpy(c->theta_hat, theta_hat, (size_t)np * sizeof(double));
            memcpy(c->force_integral, integral, sizeof integral);
            memcpy(c->f_ring[slot], f_row, sizeof f_row);
            memcpy(c->fd_ring[slot], fd_row, sizeof fd_row);
            for (i = 0; i < 4; ++i) memcpy(coordinate_fields[i], per_coordinate[i], sizeof per_coordinate[i]);
            for (i = 0; i < 3; ++i) memcpy(channel_fields[i], per_channel[i], sizeof per_channel[i]);
            if (m->closure_iterative) {
                memcpy(last_ddq_d(c), ddq_d, coordinates);
                memcpy(last_solution(c), solution, coordinates);
            }
            c->saturated = saturated;
            c->projected = projected;
            return status;
        }
        memcpy(tau, out, (size_t)n2 * sizeof(double));
    }
    return PYCOOP_OK;
}

int pycoop_controller_step_checked(pycoop_controller *c, double t, const double *q, int nq, const double *dq,
                                   int ndq, const double *f, int nf, double *tau, int ntau)
{
    const pycoop_model *m;
    if (!c) return PYCOOP_ERR_ARGUMENT;
    m = c->p.model;
    if (pycoop_model_check(m)) return PYCOOP_ERR_MODEL;
    if (nq != m->n_joints || ndq != m->n_joints || nf != m->n_force || ntau != m->n_joints)
        return PYCOOP_ERR_DIMENSION;
    return pycoop_controller_step(c, t, q, dq, f, tau);
}

int pycoop_controller_estimates(const pycoop_controller *c, double *theta_hat)
{
    if (!c || !theta_hat || !initialised(c)) return PYCOOP_ERR_ARGUMENT;
    memcpy(theta_hat, c->theta_hat, (size_t)c->p.model->n_theta * sizeof(double));
    return PYCOOP_OK;
}

int pycoop_controller_errors(const pycoop_controller *c, double *e_p, double *e_v, double *e_f)
{
    if (!c || !initialised(c)) return PYCOOP_ERR_ARGUMENT;
    if (e_p) memcpy(e_p, c->e_p, (size_t)c->p.model->n_coordinates * sizeof(double));
    if (e_v) memcpy(e_v, c->e_v, (size_t)c->p.model->n_coordinates * sizeof(double));
    if (e_f) memcpy(e_f, c->e_f, (size_t)c->p.model->n_force * sizeof(double));
    return PYCOOP_OK;
}
