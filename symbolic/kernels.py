"""The named CasADi functions that ``pycoop generate`` turns into C.

Each function has named inputs and outputs so that the generated header documents
itself; matrices are dense and column-major (CasADi's convention).
"""
import casadi as ca

from . import frames, layout, rigid_object
from .closed_chain import ClosedChain, Symbols, _arm, grasp_cos_sin

#: The built-in planar model: its name, and the prefix of every generated symbol.
NAME = "planar"
PREFIX = "pycoop_planar_"

#: The kernels of a model, in the slot order of ``pycoop_model.kernels`` (cbuild/include/pycoop_model.h).
KERNEL_NAMES = ("closure", "terms", "regressor", "forward_dynamics", "control_terms", "object_state",
                "energy", "desired", "plant_rhs")


def dimensions():
    """The sizes of the planar model (docs/model-layout.md): two 3-joint arms, arm a's joints the
    coordinates q, arm b's the carried q_c (closed form), one 3-channel squeeze force."""
    n = layout.N_JOINTS
    return {"n_coordinates": n, "n_carried": n, "n_joints": 2 * n, "n_arms": 2, "arm_joints": [n, n],
            "coordinate_joint": list(range(2 * n)), "n_force": layout.N_TASK, "n_task": layout.N_TASK}


def _function(name, inputs, outputs, chain=None, prefix=PREFIX, wrapped=False):
    names_in, values_in = zip(*inputs)
    names_out, values_out = zip(*outputs)
    values_out = list(values_out)
    if chain is not None:
        values_out = chain.substitute_closure(values_out, wrapped)
    # SX graphs built by substitution and AD repeat subexpressions (e.g. sin/cos of the same
    # angle built twice); common-subexpression elimination merges them before code generation.
    values_out = ca.cse([ca.densify(v) for v in values_out])
    return ca.Function(prefix + name, list(values_in), values_out, list(names_in), list(names_out))


def _health(chain):
    """[|det J_a|/(l1 l2), |det J_b|/(l1 l2), 1 − cos²q2 of arm b's inverse kinematics]: the
    configuration is regular where every entry is at least ``layout.SINGULAR_TOLERANCE``.
    |det J|/(l1 l2) = |sin q2| (``PlanarArm.sin_q2``, shared with the Jacobian solves)."""
    dets = [ca.fabs(arm.sin_q2(qi)) for arm, qi in zip(chain.arms, (chain.sym.q, chain.sym.qc))]
    return ca.vertcat(*dets, chain.reach)


def _at_solution(n):
    """The contract's Newton ``step`` of a closed-form kernel (docs/kernels.md): every closed-form
    output is evaluated at the solution itself (q_c = Ω(q), q_d), where the step is zero."""
    return [("step", ca.SX.zeros(n))]


def desired_joints(sym):
    """Map a desired object trajectory to arm a's desired joints q_d, q̇_d, q̈_d. Arm a is built
    on carried link cosines and sines (trig.AngleTrig), replaced by the inverse kinematics'
    algebraic values: no sin/cos of q_d."""
    xo, dxo, ddxo = (ca.SX.sym(s, 3) for s in ("xo", "dxo", "ddxo"))
    arm, grasp = _arm(sym, "a", joints=sym.q)
    rotation = frames.cos_sin(xo[2])
    grasp_cs = grasp_cos_sin(grasp)        # kin's: no sin/cos of the grasp angle
    ik = arm.inverse_kinematics(frames.compose(xo, grasp, cs=rotation, angle=xo[2] + frames.angle_of(grasp_cs)),
                                cs=frames.angle_sum(rotation, grasp_cs))
    qd, reach = ik.q_unwrapped, ik.reach   # the controller wraps q_d − q itself
    d = rigid_object.grasp_matrix(rotation, grasp)
    d_dot_dxo = rigid_object.grasp_matrix_rate_product(rotation, grasp, dxo[2], dxo)
    dqd = arm.solve_jacobian(sym.q, d @ dxo)
    ddqd = arm.solve_jacobian(sym.q, d @ ddxo + d_dot_dxo - arm.jacobian_rate(sym.q, dqd, dqd))
    at_qd = lambda exprs: ca.substitute(exprs, [ca.vertcat(sym.q, arm.calculus.symbols)],
                                        [ca.vertcat(qd, ik.cos, ik.sin)])
    out = at_qd([qd, dqd, ddqd])
    det = ca.fabs(at_qd([arm.sin_q2(sym.q)])[0])   # |det J|/(l1 l2) at q_d
    # qguess: the warm start of an iterative inverse kinematics (spatial models); the planar
    # one is in closed form and ignores it
    qguess = ca.SX.sym("qguess", layout.N_JOINTS)
    return [("xo", xo), ("dxo", dxo), ("ddxo", ddxo), ("qguess", qguess), ("kin", sym.kin)], \
        [*_at_solution(layout.N_JOINTS), ("dqd", out[1]), ("ddqd", out[2]), ("health", ca.vertcat(det, reach)),
         ("alignment", ca.SX(1.0)), ("qd", out[0])]


def control_terms(chain, dqr, ddqr):
    """(inputs, outputs) of the controller's kernel, in the spatial model's form
    (symbolic/spatial_kernels.py): WΘ̂ (Θ̂ is the ``theta`` input), s = T e_v, Wᵀs, T, Bᵀ, A and
    the measured configuration's health (``_health``, as forward_dynamics gives it). The planar W
    (2n × p) has 42 structural non-zeros of 120, so the products with W in CasADi use its
    sparsity (790 instructions; the inverse dynamics with Θ̂ and reverse AD for Wᵀs, the spatial
    way, take 827), and the runtime does no dense W loop."""
    sym = chain.sym
    e_v = ca.SX.sym("e_v", layout.N_JOINTS)
    w, s_ev = chain.regressor(dqr, ddqr), chain.T @ e_v
    return ([("q", sym.q), ("qc", sym.qc), ("dq", sym.dq), ("dqr", dqr), ("ddqr", ddqr), ("kin", sym.kin),
             ("theta", sym.theta), ("e_v", e_v)],
            [("Wtheta", w @ sym.theta), ("s", s_ev), ("Wts", w.T @ s_ev), ("T", chain.T), ("Bt", chain.Bt),
             ("A", chain.A), ("health", _health(chain))])


def build(prefix=PREFIX):
    """All generated functions, in the order of ``KERNEL_NAMES``, with the contract's inputs and
    outputs (cbuild/include/pycoop_model.h, PYCOOP_<SLOT>_OUTPUTS; the same for every kind).

    Every kernel of the state takes arm b's joints ``qc`` after ``q``: a spatial model carries
    them (corrected by Newton on the closure); the planar closure has a closed form, so these
    kernels compute q_c = Ω(q) themselves, ignore that input and append the solution (output
    ``omega``; ``desired``: ``qd``) after the contract's outputs, which they give at it (a zero
    Newton step, alignment 1).
    """
    sym = Symbols.create()
    chain = ClosedChain(sym)
    n = layout.N_JOINTS
    q, qc, dq = ("q", sym.q), ("qc", sym.qc), ("dq", sym.dq)
    kin, theta = ("kin", sym.kin), ("theta", sym.theta)
    tau, d_t, d_o = ca.SX.sym("tau", 2 * n), ca.SX.sym("d_t", 2 * n), ca.SX.sym("d_o", n)
    dqr, ddqr = ca.SX.sym("dqr", n), ca.SX.sym("ddqr", n)
    ddq, f, grasp_wrench = chain.forward_dynamics(tau, d_t, d_o)
    kinetic, potential = chain.energies()
    w = chain.regressor(dqr, ddqr)
    fn = lambda *args, **kw: _function(*args, prefix=prefix, **kw)
    functions = [
        fn("closure", [q, qc, kin],
           [("residual", chain.closure_residual), *_at_solution(n), ("health", _health(chain)),
            ("alignment", ca.SX(1.0)), ("omega", chain.omega)],
           chain, wrapped=True),   # the residual's angle is wrapped: q_c may be wrapped too
        fn("terms", [q, qc, dq, kin, theta],
           [("H", chain.H), ("N", chain.N), ("G", chain.G),
            ("B", chain.Bt.T), ("T", chain.T), ("E", chain.E), ("Tdot", chain.Tdot),
            ("A", chain.A), ("health", _health(chain)), ("omega", chain.omega)], chain),
        fn("regressor", [q, qc, dq, ("dqr", dqr), ("ddqr", ddqr), kin], [("W", w)], chain),
        fn("forward_dynamics", [q, qc, dq, ("tau", tau), ("d_t", d_t), ("d_o", d_o), kin, theta],
           [("ddq", ddq), ("f", f), ("F", grasp_wrench), ("dqc", chain.dqt[n:]),
            ("ddq_dtau", chain.accelerations_per_torque()), ("closure", chain.closure_residual_raw),
            ("health", _health(chain)), ("alignment", ca.SX(1.0)), ("omega", chain.omega_unwrapped)], chain),
        fn("control_terms", *control_terms(chain, dqr, ddqr), chain),
        fn("object_state", [q, dq, kin],
           [("pose", chain.pose), ("dpose", chain.dpose)], chain),
        fn("energy", [q, qc, dq, kin, theta],
           [("kinetic", kinetic), ("potential", potential)], chain),
        fn("desired", *desired_joints(sym)),
        fn("plant_rhs", [q, qc, dq, ("tau", tau), ("d_t", d_t), ("d_o", d_o), kin, theta],
           [("ddq", chain.joint_accelerations(tau, d_t, d_o))], chain),
    ]
    if tuple(f.name()[len(prefix):] for f in functions) != KERNEL_NAMES:
        raise RuntimeError("symbolic/kernels.py: the kernels are out of the order of KERNEL_NAMES")
    return functions
