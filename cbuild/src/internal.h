/* Internal helpers of the hand-written runtime (not installed). */
#ifndef PYCOOP_INTERNAL_H
#define PYCOOP_INTERNAL_H

#include "pycoop.h"

/* Call kernel `slot` of model m with n_in inputs and n_out outputs (NULL outputs are skipped);
 * its work arrays live on the stack, sized by the kernel's own work sizes. */
int pycoop_call(const pycoop_model *m, int slot, const double *const *in, int n_in, double *const *out,
                int n_out);

/* x wrapped to [−π, π] (IEEE remainder by 2π). */
double pycoop_wrap(double x);

/* 1 if all n values are finite. */
int pycoop_all_finite(const double *x, int n);

/* 1 if every one of the n health measures is at least the model's singular tolerance (NaN is not). */
int pycoop_healthy(const pycoop_model *m, const double *health, int n);

/* Reference and disturbance signals at time t (n_task channels, n_joints joints). */
void pycoop_reference_eval(const pycoop_reference *r, int n_task, double t, double *pose, double *dpose,
                           double *ddpose, double *fd);
void pycoop_disturbance_eval(const pycoop_disturbance *d, int n_joints, int n_task, double t, double *d_t,
                             double *d_o);

/* The plant at state x under tau (plant.c): internal force f, q_c (in/out: the warm start of an
 * iterative model's closure, replaced by the solution where it is not within the Newton tolerance), q̇_c, q̈, ∂q̈/∂τ (n×2n,
 * column-major; q̈ is affine in τ, so the next RK4 stage at a new torque costs no kernel call)
 * and the closure residual (n_task: arm b's end-effector pose minus its grasp pose). */
int pycoop_plant_measure(const pycoop_plant_params *p, double t, const double *x, const double *tau,
                         double *f, double *qc, double *dqc, double *ddq, double *ddq_dtau, double *closure);
/* RK4 over [t, t + h]; `first` (2n, may be NULL) is the known derivative at (t, x) and, in an
 * iterative model, `first_dqc` (n, may be NULL: then neither is used) the known q̇_c there; qc
 * (iterative models) is integrated with x (plant.c). */
int pycoop_plant_advance_from(const pycoop_plant_params *p, double t, double h, const double *tau, double *x,
                              const double *first, const double *first_dqc, double *qc);

#endif
