/* Calling a model's generated kernels through its table, and checking the table. */
#include <math.h>
#include <string.h>

#include "internal.h"

/* Each slot's inputs and named outputs, expanded from the header's contract (PYCOOP_KERNEL_SLOTS,
 * PYCOOP_<SLOT>_OUTPUTS): what the runtime passes and reads, the same for every kind. A kernel has
 * exactly its slot's inputs and at least its outputs, then the ones its kinematics append
 * (`appended`); the runtime reads outputs by their position. The path
 * and frames slots may be empty, checked only where they are not. */
#define SLOT_INPUTS(slot, name, inputs) inputs,
#define SLOT_OUTPUTS(slot, name, inputs) PYCOOP_##slot##_N_OUT,
#define SLOT_NAME(slot, name, inputs) #name,
static const int KERNEL_INPUTS[PYCOOP_N_KERNELS] = {PYCOOP_KERNEL_SLOTS(SLOT_INPUTS)};
static const int KERNEL_OUTPUTS[PYCOOP_N_KERNELS] = {PYCOOP_KERNEL_SLOTS(SLOT_OUTPUTS)};
static const char *const SLOT_NAMES[PYCOOP_N_KERNELS] = {PYCOOP_KERNEL_SLOTS(SLOT_NAME)};

const char *const *pycoop_kernel_slot_names(int *count)
{
    if (count) *count = PYCOOP_N_KERNELS;
    return SLOT_NAMES;
}

/* The outputs a model appends to slot's contract: a closed-form model its solution
 * (PYCOOP_SOLUTION_OUTPUTS), a model solved by Newton what it carries (PYCOOP_CARRIED_OUTPUTS). */
#define IS_SLOT(name_of_slot, output) || slot == PYCOOP_KERNEL_##name_of_slot
static int appended(const pycoop_model *m, int slot)
{
    return m->closure_iterative ? 0 PYCOOP_CARRIED_OUTPUTS(IS_SLOT) : 0 PYCOOP_SOLUTION_OUTPUTS(IS_SLOT);
}

int pycoop_model_check(const pycoop_model *m)
{
    int i;
    if (!m || m->abi_version != PYCOOP_MODEL_ABI_VERSION) return PYCOOP_ERR_MODEL;
    if (m->n_joints < 1 || m->n_joints > PYCOOP_MAX_DOF || m->n_task < 1 || m->n_task > PYCOOP_MAX_DOF ||
        m->n_pose < 1 || m->n_pose > 4 * PYCOOP_MAX_DOF || m->n_kin < 0 || m->n_theta < 1 ||
        m->n_kin > PYCOOP_MAX_KIN || m->n_theta > PYCOOP_MAX_THETA ||
        m->n_health < 0 || m->n_health > 16 || m->n_desired_health < 0 || m->n_desired_health > 16 ||
        !(m->singular_tolerance >= 0) || (m->closure_iterative != 0 && m->closure_iterative != 1) ||
        m->n_path < 0 || m->n_path > PYCOOP_MAX_PATH || (m->n_path > 0) != (m->kernels[PYCOOP_KERNEL_PATH].eval != 0) ||
        (m->closure_iterative && !m->n_path))
        return PYCOOP_ERR_MODEL;
    for (i = 0; i < PYCOOP_N_KERNELS; ++i) {
        const pycoop_kernel *k = &m->kernels[i];
        /* desired takes the desired motion first: the path kernel's outputs, or the ellipse's pose,
         * velocity and acceleration (3) */
        const int motion = i != PYCOOP_KERNEL_DESIRED ? 0 : m->n_path ? m->kernels[PYCOOP_KERNEL_PATH].n_out : 3;
        const int inputs = KERNEL_INPUTS[i] + motion;
        const int outputs = KERNEL_OUTPUTS[i] + appended(m, i);
        if (!k->eval && (i == PYCOOP_KERNEL_PATH || i == PYCOOP_KERNEL_FRAMES)) continue;
        if (!k->eval || k->n_in != inputs || k->n_out < outputs || k->sz_arg < k->n_in ||
            k->sz_res < k->n_out ||
            k->sz_iw < 0 || k->sz_w < 0 || k->sz_arg > 64 || k->sz_res > 64 ||
            k->sz_iw > PYCOOP_MAX_KERNEL_WORK || k->sz_w > PYCOOP_MAX_KERNEL_WORK)
            return PYCOOP_ERR_MODEL;
    }
    return PYCOOP_OK;
}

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
    double out0[PYCOOP_MAX_DOF], res[PYCOOP_MAX_DOF], health[16], zero[PYCOOP_MAX_DOF] = {0}, alignment = 1.0;
    int it, i, status;
    if (pycoop_model_check(m)) return PYCOOP_ERR_MODEL;
    if (!kin || !q || !qc) return PYCOOP_ERR_ARGUMENT;
    if (iterations) *iterations = 0;
    for (it = 0; it <= PYCOOP_CLOSURE_MAX_ITERATIONS; ++it) {
        /* outputs residual, step, health, alignment, and in closed form omega, the solution */
        const double *in[] = {q, m->closure_iterative ? qc : zero, kin};
        double *out[PYCOOP_CLOSURE_N_OUT + 1];
        double worst = 0.0;
        out[PYCOOP_CLOSURE_residual] = res;
        out[PYCOOP_CLOSURE_step] = m->closure_iterative ? out0 : 0;
        out[PYCOOP_CLOSURE_health] = health;
        out[PYCOOP_CLOSURE_alignment] = &alignment;
        out[PYCOOP_CLOSURE_N_OUT] = m->closure_iterative ? 0 : out0;   /* omega */
        if ((status = pycoop_call(m, PYCOOP_KERNEL_CLOSURE, in, 3, out, PYCOOP_CLOSURE_N_OUT + !m->closure_iterative)))
            return status;
        if (!pycoop_healthy(m, health, m->n_health)) return PYCOOP_ERR_SINGULAR;
        if (residual) memcpy(residual, res, (size_t)m->n_task * sizeof(double));
        if (!m->closure_iterative) {
            memcpy(qc, out0, (size_t)m->n_joints * sizeof(double));
            return PYCOOP_OK;
        }
        double largest_step = 0.0;
        for (i = 0; i < m->n_task; ++i) worst = fabs(res[i]) > worst ? fabs(res[i]) : worst;
        if (!(worst == worst) || !pycoop_all_finite(out0, m->n_joints)) return PYCOOP_ERR_SINGULAR;
        if (worst <= PYCOOP_CLOSURE_TOLERANCE)
            return alignment > PYCOOP_MIN_ALIGNMENT ? PYCOOP_OK : PYCOOP_ERR_HALF_TURN;
        if (it == PYCOOP_CLOSURE_MAX_ITERATIONS) break;
        for (i = 0; i < m->n_joints; ++i) {
            qc[i] -= out0[i];
            largest_step = fabs(out0[i]) > largest_step ? fabs(out0[i]) : largest_step;
        }
        if (iterations) *iterations = it + 1;
        /* Newton converges quadratically: after a step this small the residual is far below the
         * tolerance, so a caller that does not ask for it is spared the confirming evaluation
         * (the alignment, from just before that step, moves by no more than the step) */
        if (!residual && largest_step <= PYCOOP_CLOSURE_FINAL_STEP)
            return alignment > PYCOOP_MIN_ALIGNMENT ? PYCOOP_OK : PYCOOP_ERR_HALF_TURN;
    }
    /* stopped with the tip turned by more than the least alignment allows: near a half turn,
     * where the rotation residual's Jacobian is singular and Newton cannot settle */
    return alignment <= PYCOOP_MIN_ALIGNMENT ? PYCOOP_ERR_HALF_TURN : PYCOOP_ERR_NO_CONVERGENCE;
}

/* 1 if some joint of arm b moved from `from` to `to` by more than PYCOOP_CLOSURE_MAX_CORRECTION
 * (revolute joints compared modulo 2π; arm b's joint i is bit n + i of the mask). */
static int branch_jump(const pycoop_model *m, const double *from, const double *to)
{
    int i;
    for (i = 0; i < m->n_joints; ++i) {
        const double step = to[i] - from[i];
        const int revolute = m->revolute_mask >> (m->n_joints + i) & 1;
        if (!(fabs(revolute ? pycoop_wrap(step) : step) <= PYCOOP_CLOSURE_MAX_CORRECTION)) return 1;
    }
    return 0;
}

int pycoop_closure_follow(const pycoop_model *m, const double *kin, const double *q, double *qc, double *residual,
                          int *iterations)
{
    double solved[PYCOOP_MAX_DOF];
    int status;
    if (pycoop_model_check(m)) return PYCOOP_ERR_MODEL;
    if (!kin || !q || !qc) return PYCOOP_ERR_ARGUMENT;
    memcpy(solved, qc, (size_t)m->n_joints * sizeof(double));
    if ((status = pycoop_closure_solve(m, kin, q, solved, residual, iterations))) return status;
    if (m->closure_iterative && branch_jump(m, qc, solved)) return PYCOOP_ERR_BRANCH;
    memcpy(qc, solved, (size_t)m->n_joints * sizeof(double));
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
        const long n = m->n_joints;
        double *x = qc + j * n;
        memcpy(x, j ? x - n : warm, (size_t)n * sizeof(double));
        status = pycoop_closure_follow(m, kin, q + j * n, x, residual ? residual + j * m->n_task : 0, 0);
        if (status) return status;
        if (done) *done = j + 1;
    }
    return PYCOOP_OK;
}
