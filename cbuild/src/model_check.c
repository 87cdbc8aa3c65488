/* Checking a model table (pycoop_model.h) before the runtime uses it: its ABI version, its
 * dimensions within the runtime's capacities and consistent among themselves, and its kernels
 * those of the contract. Messages name the table's field as pycoop_model.h does ("model.n_force",
 * "model.coordinate_joint[3]", "model.kernels[terms]"), one line, at most `size` bytes. */
#include <stdarg.h>
#include <stdio.h>

#include "internal.h"

/* Each slot's inputs and named outputs, expanded from the header's contract (PYCOOP_KERNEL_SLOTS,
 * PYCOOP_<SLOT>_OUTPUTS): what the runtime passes and reads, the same for every kind. A kernel has
 * exactly its slot's inputs and at least its outputs, then the ones its kinematics append
 * (`appended`); the runtime reads outputs by their position. The path and frames slots may be
 * empty, checked only where they are not. */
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


/* an int field within [lo, hi] */
#define WITHIN(field, lo, hi, what)                                                                        \
    do {                                                                                                   \
        if (!(m->field >= (lo) && m->field <= (hi)))                                                       \
            return pycoop_report(message, size, PYCOOP_ERR_MODEL, "model." #field ": expected %d to %d " what ", got %d", (int)(lo), \
                          (int)(hi), m->field);                                                            \
    } while (0)

/* The dimensions: within the capacities and consistent among themselves. */
static int check_dimensions(const pycoop_model *m, char *message, size_t size)
{
    int seen[PYCOOP_MAX_JOINTS] = {0}, i, sum = 0;
    WITHIN(n_arms, 2, PYCOOP_MAX_ARMS, "arms (PYCOOP_MAX_ARMS)");
    WITHIN(n_joints, 1, PYCOOP_MAX_JOINTS, "joints in all arms (PYCOOP_MAX_JOINTS)");
    WITHIN(n_coordinates, 1, PYCOOP_MAX_COORDINATES, "independent coordinates (PYCOOP_MAX_COORDINATES)");
    WITHIN(n_carried, 1, PYCOOP_MAX_CARRIED, "carried coordinates (PYCOOP_MAX_CARRIED)");
    WITHIN(n_force, 1, PYCOOP_MAX_FORCE, "internal-wrench channels (PYCOOP_MAX_FORCE)");
    WITHIN(n_task, 1, PYCOOP_MAX_TASK, "task entries (PYCOOP_MAX_TASK)");
    WITHIN(n_pose, 1, 4 * PYCOOP_MAX_TASK, "pose coordinates");
    WITHIN(n_kin, 0, PYCOOP_MAX_KIN, "kinematic parameters");
    WITHIN(n_theta, 1, PYCOOP_MAX_THETA, "inertial parameters (PYCOOP_MAX_THETA)");
    WITHIN(n_health, 0, PYCOOP_MAX_HEALTH, "health entries");
    WITHIN(n_desired_health, 0, PYCOOP_MAX_HEALTH, "health entries");
    WITHIN(n_path, 0, PYCOOP_MAX_PATH, "path parameters (PYCOOP_MAX_PATH)");
    if (m->n_coordinates + m->n_carried != m->n_joints)
        return pycoop_report(message, size, PYCOOP_ERR_MODEL, "model.n_joints: expected n_coordinates + n_carried = %d + %d = %d, got %d",
                      m->n_coordinates, m->n_carried, m->n_coordinates + m->n_carried, m->n_joints);
    if (!m->arm_joints) return pycoop_report(message, size, PYCOOP_ERR_MODEL, "model.arm_joints: null pointer");
    for (i = 0; i < m->n_arms; ++i) {
        if (m->arm_joints[i] < 1)
            return pycoop_report(message, size, PYCOOP_ERR_MODEL, "model.arm_joints[%d]: expected >= 1 joint, got %d", i, m->arm_joints[i]);
        sum += m->arm_joints[i];
    }
    if (sum != m->n_joints)
        return pycoop_report(message, size, PYCOOP_ERR_MODEL, "model.arm_joints: expected joints summing to n_joints = %d, got %d",
                      m->n_joints, sum);
    if (!m->coordinate_joint) return pycoop_report(message, size, PYCOOP_ERR_MODEL, "model.coordinate_joint: null pointer");
    for (i = 0; i < m->n_joints; ++i) {
        const int j = m->coordinate_joint[i];
        if (j < 0 || j >= m->n_joints)
            return pycoop_report(message, size, PYCOOP_ERR_MODEL, "model.coordinate_joint[%d]: expected a joint 0 to %d, got %d", i,
                          m->n_joints - 1, j);
        if (seen[j]++)
            return pycoop_report(message, size, PYCOOP_ERR_MODEL, "model.coordinate_joint[%d]: expected each of 0..%d once, got %d again", i,
                          m->n_joints - 1, j);
    }
    if (m->revolute_mask < 0 || (m->n_joints < 31 && m->revolute_mask >> m->n_joints))
        return pycoop_report(message, size, PYCOOP_ERR_MODEL, "model.revolute_mask: expected bits 0 to %d only (one per joint), got %#x",
                      m->n_joints - 1, (unsigned)m->revolute_mask);
    return PYCOOP_OK;
}

int pycoop_model_check_message(const pycoop_model *m, char *message, size_t size)
{
    int i, status;
    if (!m) return pycoop_report(message, size, PYCOOP_ERR_MODEL, "model: null pointer");
    if (m->abi_version != PYCOOP_MODEL_ABI_VERSION)
        return pycoop_report(message, size, PYCOOP_ERR_MODEL, "model.abi_version: expected %d (this runtime's PYCOOP_MODEL_ABI_VERSION), "
                      "got %d", PYCOOP_MODEL_ABI_VERSION, m->abi_version);
    if ((status = check_dimensions(m, message, size))) return status;
    if (!(m->singular_tolerance >= 0))
        return pycoop_report(message, size, PYCOOP_ERR_MODEL, "model.singular_tolerance: expected >= 0, got %g", m->singular_tolerance);
    if (m->closure_iterative != 0 && m->closure_iterative != 1)
        return pycoop_report(message, size, PYCOOP_ERR_MODEL, "model.closure_iterative: expected 0 or 1, got %d", m->closure_iterative);
    if ((m->n_path > 0) != (m->kernels[PYCOOP_KERNEL_PATH].eval != 0))
        return pycoop_report(message, size, PYCOOP_ERR_MODEL, "model.n_path: expected > 0 exactly where the path kernel is given, got %d",
                      m->n_path);
    if (m->closure_iterative && !m->n_path)
        return pycoop_report(message, size, PYCOOP_ERR_MODEL, "model.n_path: expected a path kernel in an iterative model, got 0");
    for (i = 0; i < PYCOOP_N_KERNELS; ++i) {
        const pycoop_kernel *k = &m->kernels[i];
        /* desired takes the desired motion first: the path kernel's outputs, or the ellipse's pose,
         * velocity and acceleration (3) */
        const int motion = i != PYCOOP_KERNEL_DESIRED ? 0 : m->n_path ? m->kernels[PYCOOP_KERNEL_PATH].n_out : 3;
        const int inputs = KERNEL_INPUTS[i] + motion;
        const int outputs = KERNEL_OUTPUTS[i] + appended(m, i);
        if (!k->eval && (i == PYCOOP_KERNEL_PATH || i == PYCOOP_KERNEL_FRAMES)) continue;
        if (!k->eval) return pycoop_report(message, size, PYCOOP_ERR_MODEL, "model.kernels[%s]: expected a kernel, got none", SLOT_NAMES[i]);
        if (k->n_in != inputs || k->n_out < outputs)
            return pycoop_report(message, size, PYCOOP_ERR_MODEL, "model.kernels[%s]: expected %d inputs and at least %d outputs, got %d and %d",
                          SLOT_NAMES[i], inputs, outputs, k->n_in, k->n_out);
        if (k->sz_arg < k->n_in || k->sz_res < k->n_out || k->sz_iw < 0 || k->sz_w < 0 || k->sz_arg > 64 ||
            k->sz_res > 64 || k->sz_iw > PYCOOP_MAX_KERNEL_WORK || k->sz_w > PYCOOP_MAX_KERNEL_WORK)
            return pycoop_report(message, size, PYCOOP_ERR_MODEL, "model.kernels[%s]: expected work sizes sz_arg >= n_in, sz_res >= n_out "
                          "(at most 64) and sz_iw, sz_w 0 to %d, got %d, %d, %d, %d", SLOT_NAMES[i],
                          PYCOOP_MAX_KERNEL_WORK, k->sz_arg, k->sz_res, k->sz_iw, k->sz_w);
    }
    if (message && size > 0) message[0] = '\0';
    return PYCOOP_OK;
}

int pycoop_model_check(const pycoop_model *m) { return pycoop_model_check_message(m, 0, 0); }
