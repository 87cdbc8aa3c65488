/* pycoop.h — the one stable C header of the pycoop runtime (libpycoop).
 *
 * The runtime (controller, plant, simulation loop) is compiled once and is generic in the
 * dimensions: it reaches a model's generated kernels through the model's table
 * (pycoop_model.h), which a model library exports as `const pycoop_model *<prefix>model(void)`
 * (the built-in planar model: pycoop_planar_model(), in libpycoop_planar). C users include this
 * header, link libpycoop and one or more model libraries, and pass the model to each call.
 *
 * Arrays sized by a model (kin, Θ) are passed by pointer; the structs' fixed arrays of values per
 * coordinate, per joint, per force channel or per task entry have the capacity
 * PYCOOP_MAX_COORDINATES, _JOINTS, _FORCE or _TASK (pycoop_model.h), of which the first
 * n_coordinates, n_joints, n_force or n_task are used. Joint-space vectors (q and q̇ measured,
 * τ, disturbances, limits) are in arm order: arm a's joints, then arm b's, ....
 * Matrices are dense, column-major. No function allocates; the caller owns every struct.
 */
#ifndef PYCOOP_H
#define PYCOOP_H

#include <stddef.h>

#include "pycoop_model.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Marks the runtime's public functions, the only symbols libpycoop exports (it is built with
 * -fvisibility=hidden). */
#define PYCOOP_API PYCOOP_EXPORT

#define PYCOOP_VERSION "0.1.0"
#define PYCOOP_VERSION_MAJOR 0
#define PYCOOP_VERSION_MINOR 1
#define PYCOOP_VERSION_PATCH 0

/* Status codes returned by every runtime function: X(NAME, code, message) gives PYCOOP_<NAME>
 * and its row of pycoop_statuses() (name and one-line message for users). */
#define PYCOOP_STATUSES(X)                                                                               \
    X(OK, 0, "ok")                                                                                       \
    /* a null pointer or a value out of its range */                                                    \
    X(ERR_ARGUMENT, 1, "bad argument (null pointer or value out of range)")                              \
    /* an input or a state is NaN or infinite */                                                        \
    X(ERR_NONFINITE, 2, "non-finite input or state")                                                     \
    /* a Jacobian is singular or the closure has no solution */                                         \
    X(ERR_SINGULAR, 3, "singular configuration (Jacobian or closure)")                                   \
    /* a divergence bound (speed, force) was exceeded */                                                \
    X(ERR_BOUND, 4, "divergence bound exceeded")                                                         \
    /* a generated kernel returned non-zero */                                                          \
    X(ERR_KERNEL, 5, "generated kernel failed")                                                          \
    /* an array length differs from the dimension expected */                                           \
    X(ERR_DIMENSION, 6, "array length differs from the dimension expected")                              \
    /* the model table is missing, of another ABI, or inconsistent */                                   \
    X(ERR_MODEL, 7, "model table missing, of another ABI version, or inconsistent")                      \
    /* a result overflowed (not finite) although every input was finite */                              \
    X(ERR_OVERFLOW, 8, "numerical overflow: a result is not finite although the inputs are")             \
    /* a measurement beyond the controller's plausibility limits (|q|, |q̇|, |f|, arm b off the        \
     * closure, time not advancing by one step) */                                                      \
    X(ERR_MEASUREMENT, 9,                                                                                \
      "implausible measurement (|q|, |dq| or |f| beyond the controller's max_position, max_speed or "    \
      "max_force, arm b beyond max_closure off the closure, or a time not after the last step's by at "  \
      "most PYCOOP_MAX_TICK_GAP periods)")                                                               \
    /* Newton on the closure (or the inverse kinematics) did not converge */                            \
    X(ERR_NO_CONVERGENCE, 10,                                                                            \
      "Newton on the closure or the inverse kinematics did not converge (or, at the first step, not "    \
      "near q_start)")                                                                                   \
    /* the closure left the branch of arm b it follows (pycoop_closure_follow) */                       \
    X(ERR_BRANCH, 11, "the closure jumped from its warm start to another branch of arm b's inverse "     \
                      "kinematics")                                                                      \
    /* a solved tip pose is turned by 180° from its target: another root of the closure (arm b) or of  \
     * the inverse kinematics (arm a) */                                                                \
    X(ERR_HALF_TURN, 12,                                                                                 \
      "a tip is turned by 180° from its target (arm b's from its grasp: another root of the closure; "   \
      "arm a's from its desired pose: another root of the inverse kinematics)")

#define PYCOOP_STATUS_ENUM(name, code, message) PYCOOP_##name = code,
typedef enum { PYCOOP_STATUSES(PYCOOP_STATUS_ENUM) } pycoop_status; /* C99 allows the trailing comma */
#undef PYCOOP_STATUS_ENUM

#define PYCOOP_STATUS_INFO_FIELDS(S, A, M)                                                               \
    S(int, code)                                                                                         \
    S(const char *, name)    /* e.g. "PYCOOP_ERR_SINGULAR" */                                            \
    S(const char *, message) /* one line for users */
typedef struct {
    PYCOOP_DECLARE(PYCOOP_STATUS_INFO_FIELDS)
} pycoop_status_info;

#define PYCOOP_MAX_DELAY 1024     /* force-feedback delay, control periods */
#define PYCOOP_MAX_SUBSTEPS 1000  /* RK4 steps per control period (pycoop_plant_params.substeps) */
#define PYCOOP_MIN_PERIOD 1e-7    /* control period h, s: 1e-7 <= h <= PYCOOP_MAX_PERIOD */
#define PYCOOP_MAX_PERIOD 10.0
/* A step's time t (the path's time, from 0) must exceed the last step's by at most this many control
 * periods; the first step's must lie in [0, this many periods]. */
#define PYCOOP_MAX_TICK_GAP 10
/* An iterative model's first inverse-kinematics solution farther than this from q_start (max over
 * joints, angles modulo 2π; rad, m) is taken for another branch and refused. */
#define PYCOOP_START_TOLERANCE 0.5
/* Least eigenvalue of an adapted body's pseudo-inertia after a projection (SI units: kg, kg m,
 * kg m²); half of it is the least one that needs none. */
#define PYCOOP_MIN_PSEUDO_INERTIA 1e-9

/* ---- the experiment: desired object trajectory, desired internal force, disturbances ---- */
#define PYCOOP_REFERENCE_FIELDS(S, A, M)                                                                 \
    A(double, center, 2)                   /* ellipse centre, m */                                       \
    S(double, radius)                      /* r of x²/2 + y² = r², m */                                  \
    S(double, period)                      /* s */                                                       \
    S(double, orientation)                 /* object angle φ_d, rad */                                   \
    S(double, orientation_amplitude)       /* φ_d + a sin(2πt/period), rad */                            \
    A(double, force_offset, PYCOOP_MAX_FORCE) /* f_d = offset + amplitude sin(2πt/force_period),     \
                                               * n_force used */                                        \
    A(double, force_amplitude, PYCOOP_MAX_FORCE)                                                         \
    S(double, force_period)                /* s */                                                       \
    A(double, path, PYCOOP_MAX_PATH)       /* models with a path kernel: its model->n_path parameters */
typedef struct {
    PYCOOP_DECLARE(PYCOOP_REFERENCE_FIELDS)
} pycoop_reference;

/* The parameters of the path kernel (pycoop_reference.path) where a model has PYCOOP_PATH_SIZE of
 * them (symbolic/spatial_path.py, PATH_NAMES): start_x, _y, _z (m), roll, pitch, yaw (rad), radius
 * (m, >= 0), height (m), period (s, > 0), amplitude_x, _y, _z (rad), harmonic_x, _y, _z (> 0), then
 * the Fourier series' 36 coefficients: per axis x, y, z (m), rx, ry, rz (rad), per harmonic k = 1, 2,
 * 3, a_k (sin) then b_k (cos). */
#define PYCOOP_PATH_SIZE 51
#define PYCOOP_PATH_RADIUS 6
#define PYCOOP_PATH_PERIOD 8
#define PYCOOP_PATH_HARMONIC 12   /* the first of three */
#define PYCOOP_PATH_FOURIER 15    /* the first of 36 */

#define PYCOOP_DISTURBANCE_FIELDS(S, A, M)                                                               \
    A(double, arm_offset, PYCOOP_MAX_JOINTS) /* d_t = offset + amplitude sin(2πt/period), N m; every  \
                                              * joint in arm order (n_joints used) */                   \
    A(double, arm_amplitude, PYCOOP_MAX_JOINTS)                                                          \
    A(double, object_offset, PYCOOP_MAX_TASK) /* d_o, n_task used (N, N m) */                            \
    A(double, object_amplitude, PYCOOP_MAX_TASK)                                                         \
    S(double, period)                        /* s */
typedef struct {
    PYCOOP_DECLARE(PYCOOP_DISTURBANCE_FIELDS)
} pycoop_disturbance;

/* ---- the controller: adaptive motion law + PI internal-force law (one implementation) ---- */
#define PYCOOP_CONTROLLER_PARAMS_FIELDS(S, A, M)                                                         \
    S(const pycoop_model *, model)                                                                       \
    S(const double *, kin)             /* model->n_kin kinematic parameters (kin_names) */               \
    S(const double *, theta0)          /* model->n_theta: Θ̂(0); entries not adapted keep these */        \
    S(const double *, adaptation_gain) /* model->n_theta: Γ (diagonal); 0 = not adapted */               \
    A(double, lambda_p, PYCOOP_MAX_COORDINATES) /* Λ_p per independent coordinate, 1/s */                \
    S(double, gamma)                   /* γ, N m s/rad */                                                \
    A(double, kp, PYCOOP_MAX_FORCE)    /* K_p per force channel */                                       \
    A(double, ki, PYCOOP_MAX_FORCE)    /* K_i per force channel, 1/s */                                  \
    S(double, boundary_layer)          /* ε of sat(T e_v/ε), rad/s; <= 0: no robust term */              \
    A(double, arm_disturbance_bound, PYCOOP_MAX_JOINTS)  /* δd_t per joint, arm order, N m */            \
    A(double, object_disturbance_bound, PYCOOP_MAX_TASK) /* δd_o per object wrench entry */              \
    S(double, period)                  /* control period h, s */                                         \
    S(int, delay_periods)              /* force-feedback delay d, periods (0..PYCOOP_MAX_DELAY) */        \
    S(int, adaptation_sign)            /* +1 (correct) or -1 (the paper's eq. 22) */                     \
    S(pycoop_reference, reference)                                                                       \
    /* plausibility limits and torque limits (docs/faults.md); all > 0 */                               \
    S(double, max_speed)               /* a measured |q̇_i| above this is refused, rad/s */              \
    S(double, max_force)               /* a measured |f_i| above this is refused (N, N m) */             \
    A(double, max_torque, PYCOOP_MAX_JOINTS)   /* |τ_i| is saturated to this, N m (arm order); while     \
                                                * saturated the force integral is held (anti-windup) */ \
    A(double, max_position, PYCOOP_MAX_JOINTS) /* a measured |q_i| above this is refused, rad (m for a   \
                                                * prismatic joint), arm order */                        \
    S(double, max_closure)             /* iterative models: measured carried joints off the closure by   \
                                        * more than this (max |residual|, m and rad) are refused */    \
    A(double, q_start, PYCOOP_MAX_COORDINATES) /* every independent coordinate at the start: the first  \
                                        * warm start of an iterative model's inverse kinematics, rad   \
                                        * (unused by a closed-form model) */
typedef struct {
    PYCOOP_DECLARE(PYCOOP_CONTROLLER_PARAMS_FIELDS)
} pycoop_controller_params;

#define PYCOOP_CONTROLLER_FIELDS(S, A, M)                                                                \
    S(pycoop_controller_params, p)     /* kin, theta0, adaptation_gain point into memory */              \
    S(long, tick)                      /* steps taken since reset */                                     \
    S(double *, theta_hat)             /* model->n_theta, in memory */                                   \
    S(double *, memory)                /* caller-owned, pycoop_controller_memory_size doubles */         \
    S(long, memory_size)                                                                                 \
    A(double, force_integral, PYCOOP_MAX_FORCE) /* Σ h (f_d − f_m) over delayed samples */               \
    M(double, f_ring, PYCOOP_MAX_DELAY + 1, PYCOOP_MAX_FORCE)  /* measured f, newest at tick % (MAX+1) */\
    M(double, fd_ring, PYCOOP_MAX_DELAY + 1, PYCOOP_MAX_FORCE) /* f_d at the same ticks */               \
    /* last step, for read-out: per independent coordinate, per force channel, per joint */             \
    A(double, q_d, PYCOOP_MAX_COORDINATES) A(double, dq_d, PYCOOP_MAX_COORDINATES)                       \
    A(double, e_p, PYCOOP_MAX_COORDINATES) A(double, e_v, PYCOOP_MAX_COORDINATES)                        \
    A(double, f_d, PYCOOP_MAX_FORCE) A(double, f_c, PYCOOP_MAX_FORCE) A(double, e_f, PYCOOP_MAX_FORCE)   \
    A(double, tau, PYCOOP_MAX_JOINTS)                                                                    \
    S(int, saturated)                  /* bit i set: τ_i (arm order) was saturated at the last step */   \
    S(double, t)                       /* time of the last step, s (read when tick > 0) */               \
    S(int, projected)                  /* bit k set (k <= 30; later bodies share bit 30): the last step  \
                                        * projected body k's estimates (bodies in Θ's order) back to   \
                                        * physical consistency */
typedef struct {
    PYCOOP_DECLARE(PYCOOP_CONTROLLER_FIELDS)
} pycoop_controller;

/* Doubles of caller memory a controller of this model needs (kin, Θ̂(0), Γ, Θ̂: n_kin + 3 n_theta;
 * an iterative model's also the last q̈_d and inverse-kinematics solution, 2 n_coordinates more);
 * < 0 if the model is unusable. */
PYCOOP_API long pycoop_controller_memory_size(const pycoop_model *model);
/* PYCOOP_OK if the parameters are usable, else the status and, in message (size bytes, may be
 * NULL/0), one line naming the field and the allowed range, e.g.
 * "controller.gamma: expected >= 0, got -5". */
PYCOOP_API int pycoop_controller_params_check(const pycoop_controller_params *p, char *message,
                                              size_t size);
/* Check and copy the parameters (their arrays into `memory`), then reset. No allocation. */
PYCOOP_API int pycoop_controller_init(pycoop_controller *c, const pycoop_controller_params *p,
                                      double *memory, long memory_size);
/* Back to Θ̂ = theta0, empty delay line, zero integral, tick 0. */
PYCOOP_API int pycoop_controller_reset(pycoop_controller *c);
/* One control tick at time t (s): measured joints q (n_joints, arm order, rad), their rates dq
 * (n_joints, rad/s), measured internal wrenches f (n_force, object frame); the model's
 * coordinate_joint picks the independent coordinates, their rates and the carried coordinates
 * out of them. Writes the n_joints joint torques tau (N m, arm order). Atomic: every input is
 * checked first (finite; else PYCOOP_ERR_MEASUREMENT unless |q_i| <= max_position_i, |dq_i| <=
 * max_speed, |f_i| <= max_force, t after the last step's t by at most PYCOOP_MAX_TICK_GAP
 * periods and, in an iterative model, the carried joints within max_closure of the closure), the
 * configuration's health (every arm's Jacobian; the planar arm b's reach) before any torque is
 * formed (PYCOOP_ERR_SINGULAR); an iterative model's first step starts its inverse kinematics at
 * q_start and refuses a solution beyond PYCOOP_START_TOLERANCE of it (PYCOOP_ERR_NO_CONVERGENCE);
 * a measured carried arm, or an inverse-kinematics solution of arm a, with a tip turned by 180°
 * from its target is PYCOOP_ERR_HALF_TURN (PYCOOP_MIN_ALIGNMENT). Unless it returns PYCOOP_OK
 * neither the controller nor tau is changed, so the next valid step works. Torques beyond
 * max_torque are saturated (c->saturated says which); Θ̂ is kept physically consistent: where
 * an adapted body's pseudo-inertia [[Σ, m c], [m cᵀ, m]] (Σ = ∫ r rᵀ dm; planar [[I, m c],
 * [m c, m]]) has an eigenvalue below PYCOOP_MIN_PSEUDO_INERTIA / 2, the body is projected to
 * eigenvalues >= PYCOOP_MIN_PSEUDO_INERTIA (c->projected says which; the projection may move
 * that body's entries that are not adapted). */
PYCOOP_API int pycoop_controller_step(pycoop_controller *c, double t, const double *q,
                                      const double *dq, const double *f, double *tau);
/* As pycoop_controller_step, with the length of every array checked first (bindings use this):
 * nq = ndq = ntau = n_joints and nf = n_force, else PYCOOP_ERR_DIMENSION. */
PYCOOP_API int pycoop_controller_step_checked(pycoop_controller *c, double t, const double *q, int nq,
                                              const double *dq, int ndq, const double *f, int nf,
                                              double *tau, int ntau);
/* Current estimates Θ̂ (model->n_theta values). */
PYCOOP_API int pycoop_controller_estimates(const pycoop_controller *c, double *theta_hat);
/* Errors of the last step: e_p = q_d − q (n_coordinates, rad), e_v = q̇_r − q̇ (n_coordinates,
 * rad/s), force error e_f = f_d(t) − f (n_force, the newest measurement, undelayed); any pointer
 * may be NULL. */
PYCOOP_API int pycoop_controller_errors(const pycoop_controller *c, double *e_p, double *e_v, double *e_f);

/* ---- the plant: closed-chain forward dynamics with the true parameters ---- */
#define PYCOOP_PLANT_PARAMS_FIELDS(S, A, M)                                                              \
    S(const pycoop_model *, model)                                                                       \
    S(const double *, kin)             /* model->n_kin */                                                \
    S(const double *, theta)           /* model->n_theta: true Θ */                                      \
    S(pycoop_disturbance, disturbance)                                                                   \
    S(int, substeps)                   /* RK4 steps per control period */                                \
    S(double, max_speed)               /* divergence bound on |q̇|, rad/s */                             \
    S(double, max_force)               /* divergence bound on |f| */
typedef struct {
    PYCOOP_DECLARE(PYCOOP_PLANT_PARAMS_FIELDS)
} pycoop_plant_params;

/* As pycoop_controller_params_check, for the plant: kin, Θ and the disturbance finite,
 * 1 <= substeps <= PYCOOP_MAX_SUBSTEPS, max_speed > 0, max_force > 0. */
PYCOOP_API int pycoop_plant_params_check(const pycoop_plant_params *p, char *message, size_t size);
/* Accelerations ddq (n_coordinates), internal wrenches f (n_force), grasp wrenches F (n_arms ×
 * n_task), the carried coordinates q_c (n_carried) and their rates q̇_c (n_carried) at state
 * x = (q, dq) (2 n_coordinates) under torque tau (n_joints, arm order) at time t
 * (disturbances from p). Any output may be NULL, except that an iterative model
 * (model->closure_iterative) needs qc: in, the warm start of its closure; out, the solution (kept
 * as it came where the closure residual there is already within PYCOOP_CLOSURE_TOLERANCE);
 * unchanged unless PYCOOP_OK. A solution more than PYCOOP_CLOSURE_MAX_CORRECTION from the warm
 * start (another branch of a carried arm) is PYCOOP_ERR_BRANCH; q_c on the closure with a
 * carried arm's tip turned by 180° from its grasp (another root) is PYCOOP_ERR_HALF_TURN.
 * Every output is finite on PYCOOP_OK; a non-finite one is PYCOOP_ERR_SINGULAR where the
 * configuration is unhealthy, else PYCOOP_ERR_OVERFLOW. */
PYCOOP_API int pycoop_plant_eval(const pycoop_plant_params *p, double t, const double *x,
                                 const double *tau, double *ddq, double *f, double *F, double *qc,
                                 double *dqc);
/* Advance x = (q, dq) over [t, t + h] with tau held (RK4, p->substeps steps); qc (n_carried):
 * an iterative model's carried coordinates, in/out, integrated with x (q̇_c from T; the closure is an
 * invariant of that ODE, kept to RK4's local error) and closed to PYCOOP_CLOSURE_TOLERANCE by the
 * next pycoop_plant_eval; may be NULL otherwise. x and qc are changed only on PYCOOP_OK, and are
 * then finite. */
PYCOOP_API int pycoop_plant_advance(const pycoop_plant_params *p, double t, double h,
                                    const double *tau, double *x, double *qc);

/* ---- the closed loop, whole run in one call into caller-owned arrays ---- */
/* Each may be NULL; rows are ticks 0..steps (steps+1 rows). */
#define PYCOOP_TRACE_FIELDS(S, A, M)                                                                     \
    S(double *, t)         /* (steps+1) s */                                                             \
    S(double *, q)         /* (steps+1) × n_joints: every joint, arm order, rad */                       \
    S(double *, dq)        /* (steps+1) × n_coordinates */                                               \
    S(double *, q_d)       /* (steps+1) × n_coordinates */                                               \
    S(double *, dq_d)      /* (steps+1) × n_coordinates */                                               \
    S(double *, f)         /* (steps+1) × n_force internal wrenches f(t_k^-) */                          \
    S(double *, f_d)       /* (steps+1) × n_force */                                                     \
    S(double *, tau)       /* (steps+1) × n_joints torque applied over [t_k, t_k+1] */                   \
    S(double *, theta_hat) /* (steps+1) × n_theta */                                                     \
    S(double *, closure)   /* (steps+1) max |closure residual| */
typedef struct {
    PYCOOP_DECLARE(PYCOOP_TRACE_FIELDS)
} pycoop_trace;

/* Run `steps` control periods from x0 = (q, dq) (2 n_coordinates) at t = 0, with the controller
 * in `workspace` (its memory as for pycoop_controller_init); qc0 (n_carried): the carried
 * coordinates near the start,
 * the warm start of an iterative model's closure (NULL for a closed-form model). cp->model and
 * pp->model must be the same. On return *done holds the number of periods completed; on a
 * failure the status says why and t[*done] when. */
PYCOOP_API int pycoop_simulate(const pycoop_controller_params *cp, const pycoop_plant_params *pp,
                               pycoop_controller *workspace, double *memory, long memory_size,
                               const double *x0, const double *qc0, long steps, pycoop_trace *trace,
                               long *done);

/* Closure to this max |residual| (m, rad) by at most this many Newton steps. */
#define PYCOOP_CLOSURE_TOLERANCE 1e-12
#define PYCOOP_CLOSURE_MAX_ITERATIONS 25
/* A Newton step at most this large (rad, m) is the last one when no residual is asked for. */
#define PYCOOP_CLOSURE_FINAL_STEP 1e-8
/* pycoop_closure_follow (the plant's closure: pycoop_plant_eval, pycoop_simulate) refuses with
 * PYCOOP_ERR_BRANCH a solution farther than this from its warm start in some carried joint (rad,
 * revolute joints modulo 2π; m): another branch of a carried arm's inverse kinematics, not the one
 * followed. A carried q_c is off by RK4's local error only, and a tick moves a joint by |q̇| h. */
#define PYCOOP_CLOSURE_MAX_CORRECTION 0.25
/* The rotation residual of a tip pose (closure, inverse kinematics) is zero where the tip is
 * turned by 0 and by π from its target. A pose whose kernel's alignment output, cos θ of that
 * turn, is not above this is refused with PYCOOP_ERR_HALF_TURN: a solution has cos θ near 1,
 * the false root near −1. Newton that does not converge and stops at such a pose is
 * PYCOOP_ERR_HALF_TURN too (near a half turn the residual's Jacobian is singular). */
#define PYCOOP_MIN_ALIGNMENT 0.0

/* The carried coordinates qc (n_carried) closing the chain at the independent coordinates q
 * (n_coordinates): in a closed-form model (closure_iterative = 0) qc is written; in an iterative
 * one, qc holds the warm start and is replaced by the Newton solution (PYCOOP_ERR_NO_CONVERGENCE,
 * qc unchanged in value after failure is not promised; PYCOOP_ERR_HALF_TURN where Newton
 * converged with a carried arm's tip turned by 180° from its grasp). residual (n_carried, may be
 * NULL): the closure residual at the result; iterations (may be NULL). */
PYCOOP_API int pycoop_closure_solve(const pycoop_model *model, const double *kin, const double *q,
                                    double *qc, double *residual, int *iterations);
/* As pycoop_closure_solve, following the branch of the carried arms that the warm start qc is on: an
 * iterative model's solution farther than PYCOOP_CLOSURE_MAX_CORRECTION from qc in some joint is
 * refused with PYCOOP_ERR_BRANCH; qc is changed only on PYCOOP_OK. */
PYCOOP_API int pycoop_closure_follow(const pycoop_model *model, const double *kin, const double *q,
                                     double *qc, double *residual, int *iterations);

/* ---- many states in one call ---- */
/* Kernel `slot` of model m at k states with one work buffer: input i of state j is read at
 * in[i] + j * in_stride[i] and output i written at out[i] + j * out_stride[i] (strides in doubles;
 * a stride of 0 gives every state the same input, e.g. kin and Θ). in and in_stride have
 * m->kernels[slot].n_in entries, out and out_stride n_out; out[i] may be NULL (not wanted).
 * Outputs are dense column-major, as in one call; the caller sizes the strides (>= the output's
 * size, > 0 for a wanted output when k > 1). PYCOOP_ERR_MODEL for an unusable table,
 * PYCOOP_ERR_ARGUMENT for an empty slot, k outside 0..2^40, a null array or input, a negative
 * stride; PYCOOP_ERR_KERNEL if a kernel call fails (the states before it are written). */
PYCOOP_API int pycoop_kernel_eval_batch(const pycoop_model *m, int slot, long k, const double *const *in,
                                        const long *in_stride, double *const *out, const long *out_stride);
/* pycoop_closure_follow at k states q (k × n_coordinates, state-major): state j is warm-started
 * from the solution of state j − 1, the first from warm (n_carried), as k calls in a row would
 * be; qc (k × n_carried) the solutions, residual (k × n_carried, may be NULL) their residuals, *done (may be NULL) the states
 * solved. On a failure the status is that of state *done, and the states before it are written. */
PYCOOP_API int pycoop_closure_solve_batch(const pycoop_model *m, const double *kin, long k, const double *q,
                                          const double *warm, double *qc, double *residual, long *done);

/* ---- the experiment's signals and angle wrapping, for bindings (one implementation) ---- */
/* The runtime's planar ellipse: the desired object pose, velocity, acceleration (3 each) and the
 * internal wrenches f_d (n_force, 1..PYCOOP_MAX_FORCE) of reference r at time t (s); any output
 * may be NULL. */
PYCOOP_API int pycoop_reference_at(const pycoop_reference *r, int n_force, double t, double *pose,
                                   double *dpose, double *ddpose, double *fd);
/* x[i] wrapped to [−π, π] in place (IEEE remainder by 2π), as the controller compares angles. */
PYCOOP_API int pycoop_wrap_angles(double *x, long n);

/* ---- the ABI, described by the library itself (bindings build their mirrors from these) ---- */
#define PYCOOP_FIELD_LAYOUT_FIELDS(S, A, M)                                                              \
    S(const char *, structure) /* e.g. "pycoop_controller_params" */                                     \
    S(const char *, field)     /* "" for the struct itself */                                            \
    S(long, offset)            /* offsetof, bytes (0 for the struct itself) */                           \
    S(long, size)              /* sizeof the field (or of the struct) */                                 \
    S(const char *, type)      /* the C type of an element, as written in the list (e.g. "double",      \
                                * "const double *", "pycoop_reference"); "" for the struct itself */   \
    A(long, shape, 2)          /* element counts: {0, 0} a scalar, {n, 0} an array of n, {n1, n2} an   \
                                * n1 × n2 array */
typedef struct {
    PYCOOP_DECLARE(PYCOOP_FIELD_LAYOUT_FIELDS)
} pycoop_field_layout;

/* A named constant of this header, for bindings (pycoop_constants). */
#define PYCOOP_CONSTANT_FIELDS(S, A, M)                                                                  \
    S(const char *, name)      /* without the PYCOOP_ prefix, e.g. "MAX_JOINTS" */                          \
    S(double, value)                                                                                     \
    S(int, integer)            /* 1: an integer constant (value holds it exactly) */
typedef struct {
    PYCOOP_DECLARE(PYCOOP_CONSTANT_FIELDS)
} pycoop_constant;

/* The constants pycoop_constants() exports: I(NAME) an integer PYCOOP_<NAME>, D(NAME) a real one. */
#define PYCOOP_CONSTANTS(I, D)                                                                           \
    I(MODEL_ABI_VERSION) I(MAX_ARMS) I(MAX_COORDINATES) I(MAX_CARRIED) I(MAX_JOINTS) I(MAX_FORCE)      \
    I(MAX_TASK) I(MAX_THETA) I(MAX_PATH) I(MAX_KERNEL_WORK) I(N_KERNELS) I(MAX_DELAY) I(MAX_SUBSTEPS)   \
    D(MIN_PERIOD) D(MAX_PERIOD) I(MAX_TICK_GAP) D(START_TOLERANCE) D(MIN_PSEUDO_INERTIA)                 \
    I(PATH_SIZE) I(PATH_RADIUS) I(PATH_PERIOD) I(PATH_HARMONIC) I(PATH_FOURIER)                          \
    D(CLOSURE_TOLERANCE) I(CLOSURE_MAX_ITERATIONS) D(CLOSURE_FINAL_STEP) D(CLOSURE_MAX_CORRECTION)       \
    D(MIN_ALIGNMENT)

/* The layout of every public struct (PYCOOP_STRUCTS): for each, a row for the struct itself then
 * one for each field in order; *count entries. */
PYCOOP_API const pycoop_field_layout *pycoop_layout(int *count);
/* The constants of PYCOOP_CONSTANTS with their values; *count entries. */
PYCOOP_API const pycoop_constant *pycoop_constants(int *count);
/* Every status code with its name and message; *count entries. */
PYCOOP_API const pycoop_status_info *pycoop_statuses(int *count);
PYCOOP_API const char *pycoop_status_message(int status);
PYCOOP_API const char *pycoop_version(void);
/* The names of the kernel slots of pycoop_model.kernels, in slot order; *count entries. */
PYCOOP_API const char *const *pycoop_kernel_slot_names(int *count);
/* PYCOOP_OK if the runtime can use this model table, else PYCOOP_ERR_MODEL: its ABI version,
 * its dimensions within the capacities, consistent among themselves (n_coordinates + n_carried =
 * n_joints = Σ arm_joints, coordinate_joint a permutation of 0..n_joints − 1) and its kernels
 * those of the contract. */
PYCOOP_API int pycoop_model_check(const pycoop_model *model);
/* As pycoop_model_check, with one line in message (size bytes, may be NULL/0) naming the first
 * field that fails, what it allows and what it holds, e.g. "model.coordinate_joint[2]: expected
 * each of 0..5 once, got 0 again". */
PYCOOP_API int pycoop_model_check_message(const pycoop_model *model, char *message, size_t size);

#ifdef __cplusplus
}
#endif

#endif /* PYCOOP_H */
