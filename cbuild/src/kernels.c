/* Calling the generated CasADi kernels with stack work arrays (no allocation). */
#include <math.h>

#include "internal.h"

#define PYCOOP_FITS(fn) \
    typedef char fn##_fits[(fn##_SZ_ARG <= PYCOOP_KERNEL_ARGS && fn##_SZ_RES <= PYCOOP_KERNEL_ARGS && \
                            fn##_SZ_IW <= PYCOOP_KERNEL_WORK && fn##_SZ_W <= PYCOOP_KERNEL_WORK) ? 1 : -1]
PYCOOP_FITS(pycoop_closure);
PYCOOP_FITS(pycoop_terms);
PYCOOP_FITS(pycoop_regressor);
PYCOOP_FITS(pycoop_forward_dynamics);
PYCOOP_FITS(pycoop_control_terms);
PYCOOP_FITS(pycoop_object_state);
PYCOOP_FITS(pycoop_energy);
PYCOOP_FITS(pycoop_desired);
PYCOOP_FITS(pycoop_plant_rhs);

int pycoop_call(pycoop_kernel k, const double *const *in, int n_in, double *const *out, int n_out)
{
    const casadi_real *arg[PYCOOP_KERNEL_ARGS];
    casadi_real *res[PYCOOP_KERNEL_ARGS];
    casadi_int iw[PYCOOP_KERNEL_WORK];
    casadi_real w[PYCOOP_KERNEL_WORK];
    int i;
    if (n_in > PYCOOP_KERNEL_ARGS || n_out > PYCOOP_KERNEL_ARGS) return PYCOOP_ERR_ARGUMENT;
    for (i = 0; i < PYCOOP_KERNEL_ARGS; ++i) { arg[i] = 0; res[i] = 0; }
    for (i = 0; i < n_in; ++i) arg[i] = in[i];
    for (i = 0; i < n_out; ++i) res[i] = out[i];
    return k(arg, res, iw, w, 0) ? PYCOOP_ERR_KERNEL : PYCOOP_OK;
}

double pycoop_wrap(double x) { return remainder(x, 6.283185307179586476925); }

int pycoop_all_finite(const double *x, int n)
{
    int i;
    for (i = 0; i < n; ++i)
        if (!isfinite(x[i])) return 0;
    return 1;
}
