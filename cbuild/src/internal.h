/* Internal helpers of the hand-written runtime (not installed). */
#ifndef PYCOOP_INTERNAL_H
#define PYCOOP_INTERNAL_H

#include <math.h>

#include "pycoop.h"

/* n_kin above this is refused by pycoop_model_check (a bound on sizes, far beyond any model; kin
 * is never copied to the stack). */
#define PYCOOP_MAX_KIN 65536

/* Health entries a kernel may give (n_health, n_desired_health): one per arm and a few more. */
#define PYCOOP_MAX_HEALTH 16

/* pycoop_call where the caller's arrays are shorter than the kernel's argument or result arrays:
 * copied into arrays of the kernel's sizes, padded with null pointers. */
int pycoop_call_padded(const pycoop_model *m, int slot, const double *const *in, int n_in, double *const *out,
                       int n_out);

/* Call kernel `slot` of model m with n_in inputs and n_out outputs (NULL outputs are skipped);
 * its work arrays are fixed arrays on the stack (pycoop_model_check refuses a kernel whose work
 * exceeds PYCOOP_MAX_KERNEL_WORK). Where the caller gives every argument and result slot the
 * kernel has (every planar call of a tick), its own arrays are passed as they are: a generated
 * kernel reads arg[] and res[] and writes through them only. */
static inline int pycoop_call(const pycoop_model *m, int slot, const double *const *in, int n_in,
                              double *const *out, int n_out)
{
    const pycoop_kernel *k = &m->kernels[slot];
    if (n_in == k->sz_arg && n_out == k->sz_res) {
        int iw[PYCOOP_MAX_KERNEL_WORK];
        double w[PYCOOP_MAX_KERNEL_WORK];
        return k->eval((const double **)in, (double **)out, iw, w, 0) ? PYCOOP_ERR_KERNEL : PYCOOP_OK;
    }
    return pycoop_call_padded(m, slot, in, n_in, out, n_out);
}

/* x wrapped to [−π, π] (IEEE remainder by 2π). Where |x| ≤ π (the double nearest π, half of the
 * double 2π exactly) x/2π ≤ 1/2 rounds to 0 (ties to even), so remainder returns x itself: the
 * libm call is needed only outside, and the result is the same bits either way. */
static inline double pycoop_wrap(double x)
{
    return fabs(x) <= 3.141592653589793115997963 ? x : remainder(x, 6.283185307179586476925);
}

/* 1 if all n values are finite: x·0 is ±0 for a finite x and NaN for ±inf or NaN, and a NaN
 * stays NaN through the sum, so the sum is 0 exactly when every value is finite (one branch). */
static inline int pycoop_all_finite(const double *x, int n)
{
    double acc = 0.0;
    int i;
    for (i = 0; i < n; ++i) acc += x[i] * 0.0;
    return acc == 0.0;
}

/* 1 if m is a model table of this ABI with dimensions within the runtime's bounds: the part of
 * pycoop_model_check a step relies on where the whole check ran when its params were checked. */
static inline int pycoop_model_dimensions_ok(const pycoop_model *m)
{
    return m && m->abi_version == PYCOOP_MODEL_ABI_VERSION && m->n_joints >= 1 &&
           m->n_joints <= PYCOOP_MAX_JOINTS && m->n_coordinates >= 1 && m->n_coordinates <= PYCOOP_MAX_COORDINATES &&
           m->n_carried >= 1 && m->n_carried <= PYCOOP_MAX_CARRIED && m->n_coordinates + m->n_carried == m->n_joints &&
           m->n_arms >= 2 && m->n_arms <= PYCOOP_MAX_ARMS && m->n_force >= 1 && m->n_force <= PYCOOP_MAX_FORCE &&
           m->n_task >= 1 && m->n_task <= PYCOOP_MAX_TASK && m->n_kin >= 0 && m->n_kin <= PYCOOP_MAX_KIN &&
           m->n_theta >= 1 && m->n_theta <= PYCOOP_MAX_THETA && m->n_health >= 0 &&
           m->n_health <= PYCOOP_MAX_HEALTH && m->n_desired_health >= 0 && m->n_desired_health <= PYCOOP_MAX_HEALTH &&
           m->coordinate_joint;
}

/* 1 if coordinate k (q[k] for k < n_coordinates, else qc[k − n_coordinates]) is a revolute joint. */
static inline int pycoop_revolute(const pycoop_model *m, int k)
{
    return m->revolute_mask >> m->coordinate_joint[k] & 1;
}

/* The closure's alignments (one per carried arm, n_arms − 1) before a kernel writes them: 1, a
 * tip on its target. */
static inline void pycoop_aligned_init(double *alignment)
{
    int i;
    for (i = 0; i < PYCOOP_MAX_ARMS; ++i) alignment[i] = 1.0;
}

/* 1 if every carried arm's alignment (n_arms − 1 of them) is above PYCOOP_MIN_ALIGNMENT (NaN is not). */
static inline int pycoop_aligned(const pycoop_model *m, const double *alignment)
{
    int i;
    for (i = 0; i + 1 < m->n_arms; ++i)
        if (!(alignment[i] > PYCOOP_MIN_ALIGNMENT)) return 0;
    return 1;
}

/* 1 if every one of the n health measures is at least the model's singular tolerance (NaN is not). */
static inline int pycoop_healthy(const pycoop_model *m, const double *health, int n)
{
    int i;
    for (i = 0; i < n; ++i)
        if (!(health[i] >= m->singular_tolerance)) return 0;
    return 1;
}

/* The disturbances at one time: d_t (n_joints, arm order) and d_o (n_task). */
typedef struct {
    double t[PYCOOP_MAX_JOINTS], o[PYCOOP_MAX_TASK];
} pycoop_disturbance_at;

/* Reference and disturbance signals at time t (n_force channels; n_joints joints, n_task object
 * wrench entries). */
void pycoop_reference_eval(const pycoop_reference *r, int n_force, double t, double *pose, double *dpose,
                           double *ddpose, double *fd);
void pycoop_disturbance_eval(const pycoop_disturbance *d, int n_joints, int n_task, double t, double *d_t,
                             double *d_o);

/* The plant at state x under tau (plant.c), t, x and tau known finite (pycoop_simulate: x from a
 * step that refused a non-finite state, tau from the controller, which refuses a non-finite
 * torque): internal wrenches f, q_c (in/out: the warm start of an iterative model's closure,
 * replaced by the solution where it is not within the Newton tolerance), q̇_c, q̈, ∂q̈/∂τ
 * (n_coordinates × n_joints, column-major; q̈ is affine in τ, so the next RK4 stage at a new
 * torque costs no kernel call) and the closure residual (n_carried: each carried arm's
 * end-effector pose minus its grasp pose). `known`
 * (may be NULL: then they are evaluated at t) holds the disturbances at t. */
int pycoop_plant_measure(const pycoop_plant_params *p, double t, const double *x, const double *tau,
                         const pycoop_disturbance_at *known, double *f, double *qc, double *dqc, double *ddq,
                         double *ddq_dtau, double *closure);
/* RK4 over [t, t + h]; `first` (2 n_coordinates, may be NULL) is the known derivative at (t, x)
 * and, in an iterative model, `first_dqc` (n_carried, may be NULL: then neither is used) the known q̇_c there; qc
 * (iterative models) is integrated with x; `end` (may be NULL) receives the disturbances of the
 * last stage, at the end of the step as RK4 reaches it (t + h up to the rounding of the substeps'
 * sum), for the next measurement (plant.c). */
int pycoop_plant_advance_from(const pycoop_plant_params *p, double t, double h, const double *tau, double *x,
                              const double *first, const double *first_dqc, double *qc, pycoop_disturbance_at *end);

/* pycoop_controller_step (pycoop.bench_instructions counts a tick's controller by this name);
 * finite: the caller knows t, q, dq and f finite -- pycoop_simulate, whose measurement refuses a
 * non-finite state, q_c, q̇_c or f -- so the step spares that check (the plausibility bounds on
 * q̇ and f are the controller's own and stay). closure (n_carried, or NULL): the closure
 * residual at q from that measurement, which has also refused an unhealthy configuration and a half
 * turn, so the step compares it with max_closure instead of evaluating the closure kernel. */
int pycoop_controller_step_measured(pycoop_controller *c, double t, const double *q, const double *dq,
                                    const double *f, double *tau, int finite, const double *closure);

/* Θ̂ (model->n_theta) with each body that has an entry with gain != 0 kept physically
 * consistent (consistency.c); returns the bits of the bodies projected (pycoop_controller.projected). */
int pycoop_project_estimates(const pycoop_model *m, const double *gain, double *theta);

/* Write one line (printf's format) into message (size bytes; nothing where NULL or 0) and return
 * status: how every check names the field it refuses (checks.c). */
int pycoop_report(char *message, size_t size, int status, const char *fmt, ...);

#endif
