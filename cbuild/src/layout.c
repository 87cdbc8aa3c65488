/* The layout of every public struct, field by field, for bindings to check their mirrors. */
#include <stddef.h>

#include "pycoop.h"

#define F(s, f) {#s, #f, (long)offsetof(s, f), (long)sizeof(((s *)0)->f)}
#define S(s) {#s, "", 0, (long)sizeof(s)}

static const pycoop_field_layout LAYOUT[] = {
    S(pycoop_reference), F(pycoop_reference, center), F(pycoop_reference, radius),
    F(pycoop_reference, period), F(pycoop_reference, orientation), F(pycoop_reference, orientation_amplitude),
    F(pycoop_reference, force_offset), F(pycoop_reference, force_amplitude), F(pycoop_reference, force_period),
    F(pycoop_reference, path),

    S(pycoop_disturbance), F(pycoop_disturbance, arm_offset), F(pycoop_disturbance, arm_amplitude),
    F(pycoop_disturbance, object_offset), F(pycoop_disturbance, object_amplitude), F(pycoop_disturbance, period),

    S(pycoop_controller_params), F(pycoop_controller_params, model), F(pycoop_controller_params, kin),
    F(pycoop_controller_params, theta0), F(pycoop_controller_params, adaptation_gain),
    F(pycoop_controller_params, lambda_p), F(pycoop_controller_params, gamma), F(pycoop_controller_params, kp),
    F(pycoop_controller_params, ki), F(pycoop_controller_params, boundary_layer),
    F(pycoop_controller_params, arm_disturbance_bound), F(pycoop_controller_params, object_disturbance_bound),
    F(pycoop_controller_params, period), F(pycoop_controller_params, delay_periods),
    F(pycoop_controller_params, adaptation_sign), F(pycoop_controller_params, reference),
    F(pycoop_controller_params, max_speed), F(pycoop_controller_params, max_force),
    F(pycoop_controller_params, max_torque), F(pycoop_controller_params, max_position),
    F(pycoop_controller_params, max_closure), F(pycoop_controller_params, q_start),

    S(pycoop_controller), F(pycoop_controller, p), F(pycoop_controller, tick), F(pycoop_controller, theta_hat),
    F(pycoop_controller, memory), F(pycoop_controller, memory_size), F(pycoop_controller, force_integral),
    F(pycoop_controller, f_ring), F(pycoop_controller, fd_ring), F(pycoop_controller, q_d),
    F(pycoop_controller, dq_d), F(pycoop_controller, e_p), F(pycoop_controller, e_v), F(pycoop_controller, f_d),
    F(pycoop_controller, f_c), F(pycoop_controller, e_f), F(pycoop_controller, tau),
    F(pycoop_controller, saturated), F(pycoop_controller, t), F(pycoop_controller, projected),

    S(pycoop_plant_params), F(pycoop_plant_params, model), F(pycoop_plant_params, kin),
    F(pycoop_plant_params, theta), F(pycoop_plant_params, disturbance), F(pycoop_plant_params, substeps),
    F(pycoop_plant_params, max_speed), F(pycoop_plant_params, max_force),

    S(pycoop_trace), F(pycoop_trace, t), F(pycoop_trace, q), F(pycoop_trace, dq), F(pycoop_trace, q_d),
    F(pycoop_trace, dq_d), F(pycoop_trace, f), F(pycoop_trace, f_d), F(pycoop_trace, tau),
    F(pycoop_trace, theta_hat), F(pycoop_trace, closure),

    S(pycoop_kernel), F(pycoop_kernel, name), F(pycoop_kernel, eval), F(pycoop_kernel, n_in),
    F(pycoop_kernel, n_out), F(pycoop_kernel, sz_arg), F(pycoop_kernel, sz_res), F(pycoop_kernel, sz_iw),
    F(pycoop_kernel, sz_w),

    S(pycoop_model), F(pycoop_model, abi_version), F(pycoop_model, name), F(pycoop_model, prefix),
    F(pycoop_model, hash), F(pycoop_model, casadi_version), F(pycoop_model, n_joints), F(pycoop_model, n_task),
    F(pycoop_model, n_pose), F(pycoop_model, n_kin), F(pycoop_model, n_theta), F(pycoop_model, n_health),
    F(pycoop_model, n_desired_health), F(pycoop_model, singular_tolerance), F(pycoop_model, closure_iterative),
    F(pycoop_model, revolute_mask), F(pycoop_model, n_path), F(pycoop_model, kin_names),
    F(pycoop_model, theta_names), F(pycoop_model, kernels), F(pycoop_model, kin_fixed),
};

const pycoop_field_layout *pycoop_layout(int *count)
{
    if (count) *count = (int)(sizeof LAYOUT / sizeof LAYOUT[0]);
    return LAYOUT;
}
