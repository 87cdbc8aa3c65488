/* Calling a model's generated kernels through its table, and checking the table. */
#include <math.h>
#include <string.h>

#include "internal.h"

/* Work sizes above this are refused by pycoop_model_check (the work arrays live on the stack). */
#define PYCOOP_KERNEL_WORK_LIMIT 65536

/* Inputs of each kernel slot (symbolic/kernels.py): what the runtime passes. */
static const int KERNEL_INPUTS[PYCOOP_N_KERNELS] = {3, 5, 6, 8, 6, 3, 5, 5, 8};

int pycoop_model_check(const pycoop_model *m)
{
    int i;
    if (!m || m->abi_version != PYCOOP_MODEL_ABI_VERSION) return PYCOOP_ERR_MODEL;
    if (m->n_joints < 1 || m->n_joints > PYCOOP_MAX_DOF || m->n_task < 1 || m->n_task > PYCOOP_MAX_DOF ||
        m->n_pose < 1 || m->n_pose > 4 * PYCOOP_MAX_DOF || m->n_kin < 0 || m->n_theta < 1 ||
        m->n_kin > PYCOOP_KERNEL_WORK_LIMIT || m->n_theta > PYCOOP_KERNEL_WORK_LIMIT ||
        m->n_health < 0 || m->n_health > 16 || m->n_desired_health < 0 || m->n_desired_health > 16 ||
        !(m->singular_tolerance >= 0))
        return PYCOOP_ERR_MODEL;
    for (i = 0; i < PYCOOP_N_KERNELS; ++i) {
        const pycoop_kernel *k = &m->kernels[i];
        if (!k->eval || k->n_in != KERNEL_INPUTS[i] || k->sz_arg < k->n_in || k->sz_res < k->n_out ||
            k->sz_iw < 0 || k->sz_w < 0 || k->sz_arg > 64 || k->sz_res > 64 ||
            k->sz_iw > PYCOOP_KERNEL_WORK_LIMIT || k->sz_w > PYCOOP_KERNEL_WORK_LIMIT)
            return PYCOOP_ERR_MODEL;
    }
    return PYCOOP_OK;
}

int pycoop_call(const pycoop_model *m, int slot, const double *const *in, int n_in, double *const *out,
                int n_out)
{
    const pycoop_kernel *k = &m->kernels[slot];
    const double *arg[64];
    double *res[64];
    int iw[k->sz_iw > 0 ? k->sz_iw : 1];
    double w[k->sz_w > 0 ? k->sz_w : 1];
    int i;
    if (n_in > k->sz_arg || n_out > k->sz_res) return PYCOOP_ERR_ARGUMENT;
    for (i = 0; i < k->sz_arg; ++i) arg[i] = i < n_in ? in[i] : 0;
    for (i = 0; i < k->sz_res; ++i) res[i] = i < n_out ? out[i] : 0;
    return k->eval(arg, res, iw, w, 0) ? PYCOOP_ERR_KERNEL : PYCOOP_OK;
}

double pycoop_wrap(double x) { return remainder(x, 6.283185307179586476925); }

int pycoop_all_finite(const double *x, int n)
{
    int i;
    for (i = 0; i < n; ++i)
        if (!isfinite(x[i])) return 0;
    return 1;
}

int pycoop_healthy(const pycoop_model *m, const double *health, int n)
{
    int i;
    for (i = 0; i < n; ++i)
        if (!(health[i] >= m->singular_tolerance)) return 0;
    return 1;
}
