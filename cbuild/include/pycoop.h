/* pycoop.h — the one stable C header of libpycoop.
 *
 * C users include only this file. It declares the version, the dimensions, the status
 * codes and the hand-written runtime (controller, plant, simulation loop); the generated
 * kernels (CasADi ABI: f(arg, res, iw, w, mem), column-major dense outputs) come from
 * pycoop_model.h, which this header includes.
 */
#ifndef PYCOOP_H
#define PYCOOP_H

#include "pycoop_model.h"

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32)
#  define PYCOOP_EXPORT __declspec(dllexport)
#else
#  define PYCOOP_EXPORT __attribute__((visibility("default")))
#endif

#define PYCOOP_VERSION "0.1.0"
#define PYCOOP_VERSION_MAJOR 0
#define PYCOOP_VERSION_MINOR 1
#define PYCOOP_VERSION_PATCH 0

/* Dimensions (checked against generated/manifest.json by the tests). */
#define PYCOOP_N 3          /* joints per arm = dimension of a planar wrench */
#define PYCOOP_N_KIN 22     /* kinematic parameter vector kin */
#define PYCOOP_N_THETA 20   /* inertial parameter vector Θ */

/* Status codes returned by every runtime function. */
typedef enum {
    PYCOOP_OK = 0,
    PYCOOP_ERR_ARGUMENT = 1,    /* a null pointer or a dimension/size out of range */
    PYCOOP_ERR_NONFINITE = 2,   /* an input or a state is NaN or infinite */
    PYCOOP_ERR_SINGULAR = 3,    /* a Jacobian is singular or the closure has no solution */
    PYCOOP_ERR_BOUND = 4,       /* a divergence bound (speed, force) was exceeded */
    PYCOOP_ERR_KERNEL = 5,      /* a generated kernel returned non-zero */
    PYCOOP_ERR_DIMENSION = 6    /* an array length differs from the dimension expected */
} pycoop_status;

#define PYCOOP_MAX_DELAY 1024 /* force-feedback delay, control periods */

/* ---- the experiment: desired object trajectory, desired internal force, disturbances ---- */
typedef struct {
    double center[2];             /* ellipse centre, m */
    double radius;                /* r of x²/2 + y² = r², m */
    double period;                /* s */
    double orientation;           /* object angle φ_d, rad */
    double orientation_amplitude; /* φ_d + a sin(2πt/period), rad */
    double force_offset[PYCOOP_N];    /* f_d = offset + amplitude sin(2πt/force_period) */
    double force_amplitude[PYCOOP_N];
    double force_period;              /* s */
} pycoop_reference;

typedef struct {
    double arm_offset[PYCOOP_N];    /* d_a = d_b = offset + amplitude sin(2πt/period), N m */
    double arm_amplitude[PYCOOP_N];
    double object_offset[PYCOOP_N]; /* d_o, N, N, N m */
    double object_amplitude[PYCOOP_N];
    double period;                  /* s */
} pycoop_disturbance;

/* ---- the controller: adaptive motion law + PI internal-force law (one implementation) ---- */
typedef struct {
    double kin[PYCOOP_N_KIN];                /* kinematic parameters (manifest kin_names) */
    double theta0[PYCOOP_N_THETA];           /* Θ̂(0); entries not adapted keep these values */
    double adaptation_gain[PYCOOP_N_THETA];  /* Γ (diagonal); 0 = not adapted */
    double lambda_p[PYCOOP_N];               /* Λ_p, 1/s */
    double gamma;                            /* γ, N m s/rad */
    double kp[PYCOOP_N];                     /* K_p per force channel */
    double ki[PYCOOP_N];                     /* K_i per force channel, 1/s */
    double boundary_layer;                   /* ε of sat(T e_v/ε), rad/s; <= 0: no robust term */
    double arm_disturbance_bound[PYCOOP_N];  /* δd_t per arm joint, N m */
    double object_disturbance_bound[PYCOOP_N]; /* δd_o, N, N, N m */
    double period;                           /* control period h, s */
    int delay_periods;                       /* force-feedback delay d, periods (0..PYCOOP_MAX_DELAY) */
    int adaptation_sign;                     /* +1 (correct) or -1 (the paper's eq. 22) */
    pycoop_reference reference;
} pycoop_controller_params;

typedef struct {
    pycoop_controller_params p;
    long tick;                               /* steps taken since reset */
    double theta_hat[PYCOOP_N_THETA];
    double force_integral[PYCOOP_N];         /* Σ h (f_d − f_m) over delayed samples */
    double f_ring[PYCOOP_MAX_DELAY + 1][PYCOOP_N];  /* measured f, newest at tick % (MAX+1) */
    double fd_ring[PYCOOP_MAX_DELAY + 1][PYCOOP_N]; /* f_d at the same ticks */
    /* last step, for read-out */
    double q_d[PYCOOP_N], dq_d[PYCOOP_N], e_p[PYCOOP_N], e_v[PYCOOP_N];
    double f_d[PYCOOP_N], f_c[PYCOOP_N], e_f[PYCOOP_N], tau[2 * PYCOOP_N];
} pycoop_controller;

/* Copy and check the parameters, then reset. No allocation: the caller owns *c. */
PYCOOP_EXPORT int pycoop_controller_init(pycoop_controller *c, const pycoop_controller_params *p);
/* Back to Θ̂ = theta0, empty delay line, zero integral, tick 0. */
PYCOOP_EXPORT int pycoop_controller_reset(pycoop_controller *c);
/* One control tick at time t (s): measured joints q (2n: arm a then b, rad; arm a's are the
 * independent coordinates), rates dq (2n, rad/s), measured internal force f (n, object frame).
 * Writes the 2n joint torques tau (N m). */
PYCOOP_EXPORT int pycoop_controller_step(pycoop_controller *c, double t, const double *q,
                                         const double *dq, const double *f, double *tau);

/* As pycoop_controller_step, with the length of every array checked first (bindings use this):
 * nq = ndq = ntau = 2n and nf = n, else PYCOOP_ERR_DIMENSION. */
PYCOOP_EXPORT int pycoop_controller_step_checked(pycoop_controller *c, double t, const double *q, int nq,
                                                 const double *dq, int ndq, const double *f, int nf,
                                                 double *tau, int ntau);
/* Current estimates Θ̂ (PYCOOP_N_THETA values). */
PYCOOP_EXPORT int pycoop_controller_estimates(const pycoop_controller *c, double *theta_hat);
/* Errors of the last step: e_p = q_d − q (n, rad), e_v = q̇_r − q̇ (n, rad/s), force error
 * e_f = f_d(t) − f (n, the newest measurement, undelayed); any pointer may be NULL. */
PYCOOP_EXPORT int pycoop_controller_errors(const pycoop_controller *c, double *e_p, double *e_v, double *e_f);

/* ---- the plant: closed-chain forward dynamics with the true parameters ---- */
typedef struct {
    double kin[PYCOOP_N_KIN];
    double theta[PYCOOP_N_THETA];            /* true Θ */
    pycoop_disturbance disturbance;
    int substeps;                            /* RK4 steps per control period */
    double max_speed;                        /* divergence bound on |q̇|, rad/s */
    double max_force;                        /* divergence bound on |f|, N */
} pycoop_plant_params;

/* Joint accelerations ddq (n), internal force f (n), wrenches F (2n) and q_c (n) at state
 * x = (q, dq) under torque tau at time t (disturbances from p). Any output may be NULL. */
PYCOOP_EXPORT int pycoop_plant_eval(const pycoop_plant_params *p, double t, const double *x,
                                    const double *tau, double *ddq, double *f, double *F, double *qc);
/* Advance x = (q, dq) over [t, t + h] with tau held (RK4, p->substeps steps). */
PYCOOP_EXPORT int pycoop_plant_advance(const pycoop_plant_params *p, double t, double h,
                                       const double *tau, double *x);

/* ---- the closed loop, whole run in one call into caller-owned arrays ---- */
typedef struct {          /* each may be NULL; rows are ticks 0..steps (steps+1 rows) */
    double *t;            /* (steps+1) s */
    double *q;            /* (steps+1) × 2n: arm a then arm b, rad */
    double *dq;           /* (steps+1) × n */
    double *q_d;          /* (steps+1) × n */
    double *dq_d;         /* (steps+1) × n */
    double *f;            /* (steps+1) × n internal force f(t_k^-) */
    double *f_d;          /* (steps+1) × n */
    double *tau;          /* (steps+1) × 2n torque applied over [t_k, t_k+1] */
    double *theta_hat;    /* (steps+1) × p */
    double *closure;      /* (steps+1) max |closure residual| */
} pycoop_trace;

/* Run `steps` control periods from x0 = (q, dq) (2n) at t = 0. On return *done holds the
 * number of periods completed; on a failure the status says why and t[*done] when. */
PYCOOP_EXPORT int pycoop_simulate(const pycoop_controller_params *cp, const pycoop_plant_params *pp,
                                  pycoop_controller *workspace, const double *x0, long steps,
                                  pycoop_trace *trace, long *done);

/* sizeof of the public structs (0: controller params, 1: controller, 2: plant params, 3: trace),
 * for bindings to check their layouts. */
PYCOOP_EXPORT long pycoop_struct_size(int which);

PYCOOP_EXPORT const char *pycoop_version(void);
PYCOOP_EXPORT const char *pycoop_model_hash(void);
PYCOOP_EXPORT const char *pycoop_status_message(int status);

#ifdef __cplusplus
}
#endif

#endif /* PYCOOP_H */
