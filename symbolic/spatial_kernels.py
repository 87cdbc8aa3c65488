"""The named CasADi functions of a spatial model (docs/kernels.md), ready for C generation.

``build(description, prefix)`` returns them in the contract's order; every function has named
inputs and outputs (so the generated header documents itself), dense outputs (column-major)
and common subexpressions merged (``ca.cse``), as ``symbolic/kernels.py`` does for the planar
model. The kinematic and inertial numbers are inputs (``kin``, ``theta``; names from
``kin_names()``/``theta_names()``), so one library serves every placement of the same structure;
where a description gives an arm's "origins" (its URDF chain's joint and tip placements) those
entries of kin are folded in as constants (``spatial_chain.folded_kin``) and the library serves
every base, grasp and gravity of those chains.

Sizes (docs/kernels.md, ``dimensions``): N arms of n_i joints, n_q independent coordinates (q, dq,
dqr, ddqr, e_v, qguess), n_c = 6(N − 1) carried ones (qc), n_t = Σ n_i joints in arm order (tau,
d_t and the joint-space rows), 6(N − 1) internal-wrench channels.

Health outputs, one per arm: |det J_i,s| of the 6×6 geometric tip Jacobian of its solved joints
(all its joints for a 6-joint arm; m³ for six revolute joints; zero at a singular arm; the runtime
calls a configuration regular where every entry is at least the model's singular tolerance);
``desired`` gives arm a's |det J_a,s| at q_guess − step.

Alignment outputs (``closure``, ``forward_dynamics``: every arm i ≥ 2's tip; ``desired``: arm a's
at q_guess): cos θ of the tip's rotation from its target (``spatial_chain.rotation_alignment``).
The rotation residual vanishes at θ = 0 and at θ = π, so the runtime accepts a solved pose
only where this is positive.

What the runtime's closed loop calls per tick, and so what is shaped for it:

- ``plant_rhs`` also gives q̇_c (the solved rows of T q̇), so the plant integrates the carried joints with the state
  within an RK4 step (the closure is an exact invariant of that ODE, dΦ/dt = 0, so RK4 keeps it
  to its local error) instead of solving the closure at every stage;
- ``control_terms`` gives what the adaptive law uses, not the n_t × p regressor: WΘ̂ by one
  Slotine–Li Newton–Euler pass with Θ̂ as an input, s = T e_v, and Wᵀs = ∂(sᵀWΘ̂)/∂Θ̂ by the
  passes' hand-built adjoint (``SpatialArm.torque_regressor_transpose``: 2 bilinear forms a link,
  about two thirds of the instructions of CasADi's reverse mode), plus the health of the
  measured configuration.
"""
import re

import casadi as ca

from . import spatial_object as so
from .spatial_linalg import QR
from .spatial_path import path_function_parts
from .spatial_chain import (TASK_DIM, SpatialClosedChain, kin_names, pose_error_step, rotation_alignment,
                            rotation_error, scatter, select_columns, spatial_symbols, theta_names,
                            validate_description)

__all__ = ["build", "dimensions", "kin_names", "theta_names", "KERNEL_NAMES", "frame_points"]

_PREFIX = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)?")
#: In the slot order of ``pycoop_model.kernels`` (cbuild/include/pycoop_model.h), as the planar
#: symbolic/kernels.py KERNEL_NAMES: ``desired`` before ``plant_rhs``.
KERNEL_NAMES = ("closure", "terms", "regressor", "forward_dynamics", "control_terms", "object_state",
                "energy", "desired", "plant_rhs", "path", "frames")


def frame_points(n):
    """Points of an n-joint arm in the ``frames`` kernel: base, joint 1..n frame origins, tip."""
    return 2 + n


def dimensions(description):
    """The sizes of a spatial model (docs/model-layout.md): n_coordinates (n_q), n_carried (n_c),
    n_joints (n_t, all arms), n_arms, arm_joints, coordinate_joint (arm-order joint of q then qc
    entries), n_force (internal-wrench channels) and n_task."""
    layout = validate_description(description)
    return {"n_coordinates": layout.n_coordinates, "n_carried": layout.n_carried, "n_joints": layout.n_joints,
            "n_arms": layout.n_arms, "arm_joints": layout.arm_joints, "coordinate_joint": layout.coordinate_joint,
            "n_force": TASK_DIM * (layout.n_arms - 1), "n_task": TASK_DIM}


def _function(prefix, name, inputs, outputs):
    names_in, values_in = zip(*inputs)
    names_out, values_out = zip(*outputs)
    # SX graphs built by substitution and AD repeat subexpressions; merge them before codegen.
    values_out = ca.cse([ca.densify(ca.SX(v)) for v in values_out])
    return ca.Function(prefix + name, list(values_in), values_out, list(names_in), list(names_out))


def _desired(chain, sym):
    """Arm a's inverse-kinematics Newton step at q_guess for an object pose, and q̇_d, q̈_d at the
    Newton iterate q_guess − step (so a warm start close enough for one step needs one call).

    Target tip pose: (p_o + R_o g_a, R_o R_ga). Residual as the closure's (position error,
    rotation_error); step = (∂residual/∂q_a,s)⁻¹ residual (``pose_error_step``) on arm a's solved
    joints, its held joints fixed. At q = q_guess − step, J_a,s q̇_d,s = D_a ẋ_o and
    J_a,s q̈_d,s = D_a ẍ_o + Ḋ_a ẋ_o − J̇_a q̇_d with Ḋ_a ẋ_o = (ω × (ω × r_a), 0). Every held
    coordinate (arm a's held joints and every q entry beyond arm a's) gets step 0 and
    q̇_d = q̈_d = 0: the null-space task holds it where q_guess has it."""
    layout = chain.layout
    solved, n_a, n_q = layout.arms[0].solved, layout.arms[0].n, layout.n_coordinates
    position, rotation = ca.SX.sym("position", 3), ca.SX.sym("rotation", 3, 3)
    twist, dtwist = ca.SX.sym("twist", TASK_DIM), ca.SX.sym("dtwist", TASK_DIM)
    qguess = ca.SX.sym("qguess", n_q)
    arm, grasp = chain.arms[0], chain.grasps[0]

    def full(x):
        """arm a's solved-joint vector x as an n_q vector, zero elsewhere"""
        return x if len(solved) == n_q else scatter(n_q, {k: x[m] for m, k in enumerate(solved)})

    q_a = qguess[0:n_a] if n_a < n_q else qguess
    frames, tip = arm.forward_kinematics(q_a)
    radius = rotation @ grasp.p
    target = rotation @ grasp.R
    residual = ca.vertcat(tip.p - (position + radius), rotation_error(target, tip.R))
    jac_s = select_columns(arm.jacobian(q_a, frames, tip), solved)
    step = full(pose_error_step(target, tip.R, QR(jac_s), residual))
    alignment = rotation_alignment(target, tip.R)
    qd = qguess - step
    qd_a = qd[0:n_a] if n_a < n_q else qd
    frames, tip = arm.forward_kinematics(qd_a)
    jac = QR(select_columns(arm.jacobian(qd_a, frames, tip), solved))
    dqd = full(jac.solve(so.grasp_matrix(radius) @ twist))
    dqd_a = dqd[0:n_a] if n_a < n_q else dqd
    # J̇_a q̇_d from a kinematic forward pass at q̈ = 0 (no J̇ matrix)
    jdot_dq = arm.tip_motion(arm.forward_pass(qd_a, dqd_a), frames)[1]
    accel = so.grasp_matrix(radius) @ dtwist + so.grasp_acceleration(radius, twist[3:6]) - jdot_dq
    ddqd = full(jac.solve(accel))
    return ([("position", position), ("rotation", rotation), ("twist", twist), ("dtwist", dtwist),
             ("qguess", qguess), ("kin", sym.kin)],
            [("step", step), ("dqd", dqd), ("ddqd", ddqd), ("health", jac.abs_det()), ("alignment", alignment)])


def _frames(chain):
    """The world origins (m) of arm a's base, joint 1..n_a frames and tip, then every other
    arm's: 3 × Σ(n_i + 2).

    For drawing the arms (``pycoop.animation``): the same forward kinematics as every other
    kernel (``SpatialArm.forward_kinematics``), so a picture cannot disagree with the model."""
    columns = []
    for arm, (frames, tip) in zip(chain.arms, chain._fk):
        columns += [arm.base.p] + [f.p for f in frames] + [tip.p]
    return ca.horzcat(*columns)


def build(description, prefix):
    """All kernels of the contract for ``description``, named ``prefix + kernel``.

    Parameters
    ----------
    description : dict
        The spatial description (docs/model-layout.md); validated here.
    prefix : str
        Per-model prefix of every function name (a C identifier prefix, e.g. ``"ur5x2_"``).

    Returns
    -------
    list of casadi.Function
        In the order of ``KERNEL_NAMES``.
    """
    if not isinstance(prefix, str) or not _PREFIX.fullmatch(prefix):
        raise ValueError(f"prefix must be a C identifier prefix (letters, digits, _), got {prefix!r}")
    sym = spatial_symbols(description)
    chain = SpatialClosedChain(description, sym)
    n, n_t, m = chain.n_q, chain.layout.n_joints, TASK_DIM
    q, qc, dq, kin, theta = (("q", sym.q), ("qc", sym.qc), ("dq", sym.dq), ("kin", sym.kin),
                             ("theta", sym.theta))
    tau, d_t, d_o = ca.SX.sym("tau", n_t), ca.SX.sym("d_t", n_t), ca.SX.sym("d_o", m)
    dqr, ddqr, e_v = ca.SX.sym("dqr", n), ca.SX.sym("ddqr", n), ca.SX.sym("e_v", n)
    health = ("health", chain.health())
    terms = chain.terms()
    w = chain.regressor(dqr, ddqr)
    reference = chain.reference_motion(dqr, ddqr)
    w_theta, s_ev = chain.inverse_dynamics(dqr, ddqr, reference), chain.T @ e_v
    w_ts = chain.regressor_transpose(dqr, ddqr, e_v, reference)
    ddq, f, grasp_wrench, ddq_dtau = chain.forward_dynamics(tau, d_t, d_o)
    kinetic, potential = chain.energies()
    fn = lambda name, inputs, outputs: _function(prefix, name, inputs, outputs)
    return [
        fn("closure", [q, qc, kin],
           [("residual", chain.closure_residual), ("step", chain.closure_step()), health,
            ("alignment", chain.closure_alignment)]),
        fn("terms", [q, qc, dq, kin, theta],
           [("H", terms["H"]), ("N", terms["N"]), ("G", chain.G), ("B", chain.Bt.T), ("T", chain.T),
            ("E", chain.E), ("Tdot", terms["Tdot"]), ("A", chain.A), health]),
        fn("regressor", [q, qc, dq, ("dqr", dqr), ("ddqr", ddqr), kin], [("W", w)]),
        fn("forward_dynamics", [q, qc, dq, ("tau", tau), ("d_t", d_t), ("d_o", d_o), kin, theta],
           [("ddq", ddq), ("f", f), ("F", grasp_wrench), ("dqc", chain.dqc), ("ddq_dtau", ddq_dtau),
            ("closure", chain.closure_residual), health, ("alignment", chain.closure_alignment)]),
        fn("control_terms", [q, qc, dq, ("dqr", dqr), ("ddqr", ddqr), kin, theta, ("e_v", e_v)],
           [("Wtheta", w_theta), ("s", s_ev), ("Wts", w_ts),
            ("T", chain.T), ("Bt", chain.Bt), ("A", chain.A), health]),
        fn("object_state", [q, dq, kin],
           [("position", chain.position), ("rotation", chain.rotation), ("twist", chain.twist)]),
        fn("energy", [q, qc, dq, kin, theta], [("kinetic", kinetic), ("potential", potential)]),
        fn("desired", *_desired(chain, sym)),
        fn("plant_rhs", [q, qc, dq, ("tau", tau), ("d_t", d_t), ("d_o", d_o), kin, theta],
           [("ddq", chain.joint_accelerations(tau, d_t, d_o)), ("dqc", chain.dqc)]),
        fn("path", *path_function_parts()),
        fn("frames", [q, qc, kin], [("points", _frames(chain))]),
    ]
