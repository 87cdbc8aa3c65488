/* Calling a model's generated kernels through its table; the closure solved by Newton on them. */
#include <math.h>
#include <string.h>

#include "internal.h"

int pycoop_call_padded(const pycoop_model *m, int slot, const double *const *in, int n_in, double *const *out,
                       int n_out)
{
    const pycoop_kernel *k = &m->kernels[slot];
    const double *arg[64];
    double *res[64];
    int iw[PYCOOP_MAX_KERNEL_WORK];
    double w[PYCOOP_MAX_KERNEL_WORK];
    int i;
    if (n_in > k->sz_arg || n_out > k->sz_res) return PYCOOP_ERR_ARGUMENT;
    for (i = 0; i < k->sz_arg; ++i) arg[i] = i < n_in ? in[i] : 0;
    for (i = 0; i < k->sz_res; ++i) res[i] = i < n_out ? out[i] : 0;
    return k->eval(arg, res, iw, w, 0) ? PYCOOP_ERR_KERNEL : PYCOOP_OK;
}

int pycoop_closure_solve(const pycoop_model *m, const double *kin, const double *q, double *qc, double *residual,
                         int *iterations)
{
    double out0[PYCOOP_MAX_CARRIED], res[PYCOOP_MAX_CARRIED], health[PYCOOP_MAX_HEALTH];
    double zero[PYCOOP_MAX_CARRIED] = {0}, alignment[PYCOOP_MAX_ARMS];
    int it, i, status;
    if (pycoop_model_check(m)) return PYCOOP_ERR_MODEL;
    if (!kin || !q || !qc) return PYCOOP_ERR_ARGUMENT;
    if (iterations) *iterations = 0;
    pycoop_aligned_init(alignment);
    for (it = 0; it <= PYCOOP_CLOSURE_MAX_ITERATIONS; ++it) {
        /* outputs residual, step, health, alignment, and in closed form omega, the solution */
        const double *in[] = {q, m->closure_iterative ? qc : zero, kin};
        double *out[PYCOOP_CLOSURE_N_OUT + 1];
        double worst = 0.0;
        out[PYCOOP_CLOSURE_residual] = res;
        out[PYCOOP_CLOSURE_step] = m->closure_iterative ? out0 : 0;
        out[PYCOOP_CLOSURE_health] = health;
        out[PYCOOP_CLOSURE_alignment] = alignment;
        out[PYCOOP_CLOSURE_N_OUT] = m->closure_iterative ? 0 : out0;   /* omega */
        if ((status = pycoop_call(m, PYCOOP_KERNEL_CLOSURE, in, 3, out, PYCOOP_CLOSURE_N_OUT + !m->closure_iterative)))
            return status;
        if (!pycoop_healthy(m, health, m->n_health)) return PYCOOP_ERR_SINGULAR;
        if (residual) memcpy(residual, res, (size_t)m->n_carried * sizeof(double));
        if (!m->closure_iterative) {
            memcpy(qc, out0, (size_t)m->n_carried * sizeof(double));
            return PYCOOP_OK;
        }
        double largest_step = 0.0;
        for (i = 0; i < m->n_carried; ++i) worst = fabs(res[i]) > worst ? fabs(res[i]) : worst;
        if (!(worst == worst) || !pycoop_all_finite(out0, m->n_carried)) return PYCOOP_ERR_SINGULAR;
        if (worst <= PYCOOP_CLOSURE_TOLERANCE)
            return pycoop_aligned(m, alignment) ? PYCOOP_OK : PYCOOP_ERR_HALF_TURN;
        if (it == PYCOOP_CLOSURE_MAX_ITERATIONS) break;
        for (i = 0; i < m->n_carried; ++i) {
            qc[i] -= out0[i];
            largest_step = fabs(out0[i]) > largest_step ? fabs(out0[i]) : largest_step;
        }
        if (iterations) *iterations = it + 1;
        /* Newton converges quadratically: after a step this small the residual is far below the
         * tolerance, so a caller that does not ask for it is spared the confirming evaluation
         * (the alignment, from just before that step, moves by no more than the step) */
        if (!residual && largest_step <= PYCOOP_CLOSURE_FINAL_STEP)
            return pycoop_aligned(m, alignment) ? PYCOOP_OK : PYCOOP_ERR_HALF_TURN;
    }
    /* stopped with the tip turned by more than the least alignment allows: near a half turn,
     * where the rotation residual's Jacobian is singular and Newton cannot settle */
    return pycoop_aligned(m, alignment) ? PYCOOP_ERR_NO_CONVERGENCE : PYCOOP_ERR_HALF_TURN;
}

/* 1 if some carried coordinate moved from `from` to `to` by more than PYCOOP_CLOSURE_MAX_CORRECTION
 * (revolute joints compared modulo 2π). */
static int branch_jump(const pycoop_model *m, const double *from, const double *to)
{
    int i;
    for (i = 0; i < m->n_carried; ++i) {
        const double step = to[i] - from[i];
        const int revolute = pycoop_revolute(m, m->n_coordinates + i);
        if (!(fabs(revolute ? pycoop_wrap(step) : step) <= PYCOOP_CLOSURE_MAX_CORRECTION)) return 1;
    }
    return 0;
}

int pycoop_closure_follow(const pycoop_model *m, const double *kin, const double *q, double *qc, double *residual,
                          int *iterations)
{
    double solved[PYCOOP_MAX_CARRIED];
    int status;
    if (pycoop_model_check(m)) return PYCOOP_ERR_MODEL;
    if (!kin || !q || !qc) return PYCOOP_ERR_ARGUMENT;
    memcpy(solved, qc, (size_t)m->n_carried * sizeof(double));
    if ((status = pycoop_closure_solve(m, kin, q, solved, residual, iterations))) return status;
    if (m->closure_iterative && branch_jump(m, qc, solved)) return PYCOOP_ERR_BRANCH;
    memcpy(qc, solved, (size_t)m->n_carried * sizeof(double));
    return PYCOOP_OK;
}

/* ---- many states in one call (pycoop.h: pycoop_kernel_eval_batch, pycoop_closure_solve_batch) ---- */

/* Bound on the states of one batched call: far beyond any use, small enough that k times a stride
 * never overflows a long on any platform we build for. */
#define PYCOOP_BATCH_MAX_STATES (1L << 40)

int pycoop_kernel_eval_batch(const pycoop_model *m, int slot, long k, const double *const *in,
                             const long *in_stride, double *const *out, const long *out_stride)
{
    const pycoop_kernel *kern;
    const double *arg[64];
    double *res[64];
    long j;
    int i;
    if (pycoop_model_check(m)) return PYCOOP_ERR_MODEL;
    if (slot < 0 || slot >= PYCOOP_N_KERNELS || !m->kernels[slot].eval) return PYCOOP_ERR_ARGUMENT;
    if (k < 0 || k > PYCOOP_BATCH_MAX_STATES || !in || !in_stride || !out || !out_stride)
        return PYCOOP_ERR_ARGUMENT;
    kern = &m->kernels[slot];
    for (i = 0; i < kern->n_in; ++i)
        if (!in[i] || in_stride[i] < 0) return PYCOOP_ERR_ARGUMENT;
    for (i = 0; i < kern->n_out; ++i)
        if (out_stride[i] < 0 || (out[i] && k > 1 && out_stride[i] == 0)) return PYCOOP_ERR_ARGUMENT;
    {
        /* one work buffer for every state: the kernels write their work before reading it */
        int iw[PYCOOP_MAX_KERNEL_WORK];
        double w[PYCOOP_MAX_KERNEL_WORK];
        for (i = 0; i < kern->sz_arg; ++i) arg[i] = 0;
        for (i = 0; i < kern->sz_res; ++i) res[i] = 0;
        for (j = 0; j < k; ++j) {
            for (i = 0; i < kern->n_in; ++i) arg[i] = in[i] + j * in_stride[i];
            for (i = 0; i < kern->n_out; ++i) res[i] = out[i] ? out[i] + j * out_stride[i] : 0;
            if (kern->eval(arg, res, iw, w, 0)) return PYCOOP_ERR_KERNEL;
        }
    }
    return PYCOOP_OK;
}

int pycoop_closure_solve_batch(const pycoop_model *m, const double *kin, long k, const double *q,
                               const double *warm, double *qc, double *residual, long *done)
{
    long j;
    int status;
    if (done) *done = 0;
    if (pycoop_model_check(m)) return PYCOOP_ERR_MODEL;
    if (!kin || !q || !warm || !qc || k < 0 || k > PYCOOP_BATCH_MAX_STATES) return PYCOOP_ERR_ARGUMENT;
    for (j = 0; j < k; ++j) {
        const long nq = m->n_coordinates, nc = m->n_carried;
        double *x = qc + j * nc;
        memcpy(x, j ? x - nc : warm, (size_t)nc * sizeof(double));
        status = pycoop_closure_follow(m, kin, q + j * nq, x, residual ? residual + j * nc : 0, 0);
        if (status) return status;
        if (done) *done = j + 1;
    }
    return PYCOOP_OK;
}
