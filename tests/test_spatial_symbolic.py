"""The spatial symbolic model (symbolic/spatial_*.py), evaluated numerically through CasADi.

References:
- per arm, Pinocchio (``pin``) on example-robot-data's UR5 URDF: frame placement, LOCAL_WORLD_ALIGNED
  Jacobian, crba, rnea, computeGeneralizedGravity, computeJointTorqueRegressor, with the arm's
  base pose (not identity) applied by hand;
- the closed chain (two UR5s facing each other holding a box): the full-coordinate equations of
  both arms (Pinocchio) and of the object (Newton–Euler written here) must hold with the
  kernel's q̈ and F; the model's structural identities (TᵀBᵀ = 0, E = TᵀH symmetric positive
  definite, Ė − 2TᵀN skew by central differences, WΘ = Hq̈_r + Nq̇_r + G); energy conservation
  and power balance under RK4.

The kin/Θ numbers come from Pinocchio's own parsed model (fixed joints already folded into
jointPlacements, merged inertias), not from the production URDF parser.
"""
import copy
import importlib.metadata

import numpy as np
import pytest

ca = pytest.importorskip("casadi")
pin = pytest.importorskip("pinocchio")

import symbolic_source  # noqa: E402,F401  (makes `import symbolic` work from a checkout)

from conftest import rk4_step  # noqa: E402
from symbolic import spatial_chain, spatial_kernels  # noqa: E402

N = 6
START = np.array([0.0, -1.2, 1.8, -2.2, -1.57, 0.0])
GRAVITY = np.array([0.0, 0.0, -9.81])
OBJECT_MASS = 5.0
#: the object's COM in its frame (m) and inertia about the COM (kg m², object axes)
OBJECT_COM = np.array([0.04, -0.06, 0.03])
OBJECT_INERTIA = np.array([[0.05, 0.004, -0.003], [0.004, 0.04, 0.002], [-0.003, 0.002, 0.03]])
#: its Θ block: Pinocchio's dynamic parameters about the object frame
OBJECT = pin.Inertia(OBJECT_MASS, OBJECT_COM, OBJECT_INERTIA).toDynamicParameters()
OBJECT_POSITION = np.array([0.0, 0.0, 0.45])
_AXES = {"X": [1.0, 0.0, 0.0], "Y": [0.0, 1.0, 0.0], "Z": [0.0, 0.0, 1.0]}


def rel_err(a, b):
    """max |a − b| / max(|b|, tiny)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


# --------------------------------------------------------------------------- Pinocchio side
def ur5_urdf():
    """example-robot-data's UR5 URDF (the wheel ships data only, under cmeel.prefix/share)."""
    dist = importlib.metadata.distribution("example-robot-data")
    files = [f for f in dist.files or () if str(f).endswith("ur_description/urdf/ur5_robot.urdf")]
    if not files:
        pytest.skip("example-robot-data has no ur_description/urdf/ur5_robot.urdf")
    return str(dist.locate_file(files[0]))


def _vec(placement):
    return np.concatenate([placement.translation, placement.rotation.reshape(-1)])


def arm_description(model, tag):
    """One arm of the description from Pinocchio's joints (RX/RY/RZ, PX/PY/PZ, RevoluteUnaligned,
    PrismaticUnaligned)."""
    joints = []
    for k in range(1, model.njoints):
        short = model.joints[k].shortname()
        if short.endswith("Unaligned"):
            kind = "revolute" if "Revolute" in short else "prismatic"
            axis = [float(x) for x in model.joints[k].extract().axis]
        else:
            kind, axis = {"R": "revolute", "P": "prismatic"}[short[-2]], _AXES[short[-1]]
        joints.append({"name": model.names[k], "type": kind, "axis": axis, "link": ""})
    return {"tag": tag, "urdf": "ur5_robot.urdf", "joints": joints}


def arm_kin(model, base, grasp, base_link="base_link", tip_link="tool0"):
    """The 108 kin numbers of one arm: base, joint1..6 (joint 1 in base_link), tip, grasp."""
    base_frame = model.frames[model.getFrameId(base_link)].placement
    tip = model.frames[model.getFrameId(tip_link)]
    assert tip.parentJoint == model.njoints - 1, "the tip must hang on the last joint"
    joints = [base_frame.inverse() * model.jointPlacements[1]] + [model.jointPlacements[k]
                                                                  for k in range(2, model.njoints)]
    return np.concatenate([_vec(base)] + [_vec(j) for j in joints] + [_vec(tip.placement), _vec(grasp)])


def arm_theta(model):
    """Pinocchio's dynamic parameters of the 6 (merged) bodies."""
    return np.concatenate([model.inertias[k].toDynamicParameters() for k in range(1, model.njoints)])


def se3(rpy, xyz):
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.asarray(xyz, float))


RZ_PI = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, np.pi), np.zeros(3))
BASE_A = se3([0.05, -0.03, 0.1], [-0.6, 0.05, 0.0])
BASE_B = RZ_PI * BASE_A                                   # arm b = arm a turned by π about world z
GRASP_A = se3([0.0, np.pi / 2, 0.0], [-0.15, 0.0, 0.0])   # tool z pointing into the box (+x)
GRASP_B = RZ_PI * GRASP_A                                 # the mirror grasp on the other face


@pytest.fixture(scope="module")
def ur5():
    model = pin.buildModelFromUrdf(ur5_urdf())
    assert model.nq == N
    return model


@pytest.fixture(scope="module")
def ur5_variant():
    """The UR5 with wrist_1 made prismatic (along y) and wrist_2 turning about (0, 0.6, 0.8):
    the joint types and axes the UR5 alone does not exercise."""
    text = open(ur5_urdf()).read()
    text = text.replace('<joint name="wrist_1_joint" type="revolute">',
                        '<joint name="wrist_1_joint" type="prismatic">')
    start = text.index("<axis", text.index('<joint name="wrist_2_joint"'))
    text = text[:start] + '<axis xyz="0 0.6 0.8"' + text[text.index("/>", start):]
    model = pin.buildModelFromXML(text)
    assert [model.joints[k].shortname() for k in (4, 5)] == ["JointModelPY", "JointModelRevoluteUnaligned"]
    return model


@pytest.fixture(scope="module")
def description(ur5):
    return {"kind": "spatial", "task_dim": 6, "arms": [arm_description(ur5, "a"), arm_description(ur5, "b")]}


def chain_kin(ur5, gravity=GRAVITY):
    return np.concatenate([gravity, arm_kin(ur5, BASE_A, GRASP_A), arm_kin(ur5, BASE_B, GRASP_B)])


@pytest.fixture(scope="module")
def theta(ur5):
    return np.concatenate([arm_theta(ur5), arm_theta(ur5), OBJECT])


@pytest.fixture(scope="module")
def kernels(description):
    """The contract's kernels, built once per module, by their short names."""
    functions = spatial_kernels.build(description, "test_")
    return {f.name()[len("test_"):]: f for f in functions}


def call(f, *args):
    """Evaluate a CasADi function, outputs as numpy arrays (vectors flattened)."""
    out = f(*args)
    out = out if isinstance(out, (list, tuple)) else [out]
    return [np.array(o).ravel() if min(o.shape) == 1 else np.array(o) for o in out]


# --------------------------------------------------------------------------- one arm vs Pinocchio
def make_arm_function(model):
    """tip p, tip R, J, M, inverse dynamics, G, regressor, C of one SpatialArm as a CasADi function."""
    kin, th = ca.SX.sym("kin", 108), ca.SX.sym("theta", 60)
    q, dq, ddq, g = ca.SX.sym("q", N), ca.SX.sym("dq", N), ca.SX.sym("ddq", N), ca.SX.sym("g", 3)
    arm, _ = spatial_chain.arm_from_vectors(arm_description(model, "a")["joints"], kin, th)
    frames, tip = arm.forward_kinematics(q)
    tau = arm.inverse_dynamics(q, dq, ddq, g)
    return ca.Function("arm", [q, dq, ddq, g, kin, th],
                       [tip.p, tip.R, arm.jacobian(q), arm.mass_matrix(q), tau, arm.gravity_torque(q, g),
                        ca.jacobian(tau, th), arm.coriolis_matrix(q, dq)])


@pytest.fixture(scope="module")
def arm_function(ur5):
    return make_arm_function(ur5)


@pytest.mark.parametrize("variant", ["ur5", "ur5 with a prismatic and an unaligned joint"])
def test_arm_matches_pinocchio(ur5, ur5_variant, arm_function, variant):
    """50 random q: FK, J (LOCAL_WORLD_ALIGNED), M, C q̇ + G, G and the regressor, to 1e-10."""
    if variant != "ur5":
        ur5, arm_function = ur5_variant, make_arm_function(ur5_variant)
    base = se3([0.3, -0.2, 0.7], [0.1, -0.4, 0.3])
    gravity = np.array([0.3, -0.5, -9.81])
    model = ur5.copy()
    model.gravity.linear = base.rotation.T @ gravity      # Pinocchio's world is base_link
    data = model.createData()
    kin, theta = arm_kin(model, base, pin.SE3.Identity()), arm_theta(model)
    tip_id = model.getFrameId("tool0")
    rot6 = np.kron(np.eye(2), base.rotation)
    rng = np.random.default_rng(1)
    for _ in range(50):
        q, dq, ddq = rng.uniform(-np.pi, np.pi, N), rng.normal(0, 1, N), rng.normal(0, 1, N)
        p, R, J, M, tau, G, Y, _ = call(arm_function, q, dq, ddq, gravity, kin, theta)
        pin.framesForwardKinematics(model, data, q)
        tip = base * data.oMf[tip_id]
        assert rel_err(p, tip.translation) < 1e-10 and rel_err(R, tip.rotation) < 1e-10
        J_ref = rot6 @ pin.computeFrameJacobian(model, data, q, tip_id, pin.LOCAL_WORLD_ALIGNED)
        assert rel_err(J, J_ref) < 1e-10
        M_ref = pin.crba(model, data, q)
        assert rel_err(M, np.triu(M_ref) + np.triu(M_ref, 1).T) < 1e-10
        assert rel_err(call(arm_function, q, dq, np.zeros(N), gravity, kin, theta)[4],
                       pin.nonLinearEffects(model, data, q, dq)) < 1e-10
        assert rel_err(tau, pin.rnea(model, data, q, dq, ddq)) < 1e-10
        assert rel_err(G, pin.computeGeneralizedGravity(model, data, q)) < 1e-10
        assert rel_err(Y, pin.computeJointTorqueRegressor(model, data, q, dq, ddq)) < 1e-10


def test_arm_coriolis_is_skew_compatible(ur5, arm_function):
    """Ṁ − 2C is skew (Ṁ by central differences of M along q̇) and C q̇ is Pinocchio's Coriolis."""
    kin, theta = arm_kin(ur5, BASE_A, pin.SE3.Identity()), arm_theta(ur5)
    data = ur5.createData()
    rng = np.random.default_rng(2)
    h = 1e-6
    for _ in range(10):
        q, dq = rng.uniform(-np.pi, np.pi, N), rng.normal(0, 1, N)
        C = call(arm_function, q, dq, np.zeros(N), np.zeros(3), kin, theta)[7]
        m_dot = (call(arm_function, q + h * dq, dq, dq, GRAVITY, kin, theta)[3]
                 - call(arm_function, q - h * dq, dq, dq, GRAVITY, kin, theta)[3]) / (2 * h)
        skew = m_dot - 2 * C
        assert np.max(np.abs(skew + skew.T)) < 1e-7 * np.max(np.abs(m_dot))
        model = ur5.copy()
        model.gravity.linear[:] = 0.0
        assert rel_err(C @ dq, pin.nonLinearEffects(model, model.createData(), q, dq)) < 1e-10


# --------------------------------------------------------------------------- closed chain states
def solve_closure(kernels, q, qc, kin, tol=1e-12, iterations=30):
    """Newton on the closure kernel: qc ← qc − step until |residual| < tol."""
    for _ in range(iterations):
        residual, step, _, _ = call(kernels["closure"], q, qc, kin)
        if np.max(np.abs(residual)) < tol:
            return qc
        qc = qc - step
    raise AssertionError(f"closure Newton did not converge: residual {residual}")


def clik(model, base, target, q, iterations=100):
    """Pinocchio closed-loop inverse kinematics (damped least squares on log6): a seed for the
    kernels' Newton, whose rotation residual also vanishes at half-turn errors and so needs one."""
    data = model.createData()
    tip_id = model.getFrameId("tool0")
    local_target = base.inverse() * target
    for _ in range(iterations):
        pin.framesForwardKinematics(model, data, q)
        err = pin.log6(data.oMf[tip_id].inverse() * local_target).vector
        if np.linalg.norm(err) < 1e-12:
            return q
        J = pin.computeFrameJacobian(model, data, q, tip_id, pin.LOCAL)
        q = q + J.T @ np.linalg.solve(J @ J.T + 1e-6 * np.eye(6), err)
    raise AssertionError(f"CLIK did not converge: error {err}")


@pytest.fixture(scope="module")
def home(kernels, ur5):
    """Arm a's joints holding the box at OBJECT_POSITION with R_o = 1 (CLIK from START, then the
    `desired` kernel's Newton); by the mirror symmetry of the scene arm b's joints are the same."""
    kin = chain_kin(ur5)
    q = clik(ur5, BASE_A, pin.SE3(np.eye(3), OBJECT_POSITION) * GRASP_A, START.copy())
    for _ in range(5):
        q = q - call(kernels["desired"], OBJECT_POSITION, np.eye(3), np.zeros(6), np.zeros(6), q, kin)[0]
    residual = call(kernels["closure"], q, q, kin)[0]
    assert np.max(np.abs(residual)) < 1e-12, "the mirror configuration does not close"
    return q


@pytest.fixture(scope="module")
def states(kernels, ur5, home):
    """20 (q, qc, dq) with q within ±0.25 rad of home, qc by Newton, away from singular arms."""
    kin = chain_kin(ur5)
    rng = np.random.default_rng(3)
    out = []
    while len(out) < 20:
        q = home + rng.uniform(-0.25, 0.25, N)
        qc = solve_closure(kernels, q, home.copy(), kin)
        health = call(kernels["closure"], q, qc, kin)[2]
        if np.min(np.abs(health)) < 1e-3:
            continue
        out.append((q, qc, rng.normal(0, 0.5, N)))
    return out


def test_closure_residual_and_newton(kernels, ur5, home):
    """The residual is tip_b − target and R_t vee(½(R_tᵀR_b − R_bᵀR_t)) (numpy + Pinocchio FK),
    and Newton from a perturbed q_c reaches |residual| < 1e-12, quadratically."""
    kin = chain_kin(ur5)
    data = ur5.createData()
    tip_id = ur5.getFrameId("tool0")
    q, qc = home + 0.1, home + np.array([0.05, -0.04, 0.03, 0.02, -0.05, 0.04])
    residual, _, _, alignment = call(kernels["closure"], q, qc, kin)
    pin.framesForwardKinematics(ur5, data, q)
    tip_a = BASE_A * data.oMf[tip_id]
    target = tip_a * GRASP_A.inverse() * GRASP_B
    pin.framesForwardKinematics(ur5, data, qc)
    tip_b = BASE_B * data.oMf[tip_id]
    s = 0.5 * (target.rotation.T @ tip_b.rotation - tip_b.rotation.T @ target.rotation)
    expected = np.concatenate([tip_b.translation - target.translation,
                               target.rotation @ np.array([s[2, 1], s[0, 2], s[1, 0]])])
    assert rel_err(residual, expected) < 1e-12
    # the alignment: cos θ of tip b's turn from its target, θ from Pinocchio's log3
    angle = np.linalg.norm(pin.log3(target.rotation.T @ tip_b.rotation))
    assert abs(float(np.ravel(alignment)[0]) - np.cos(angle)) < 1e-12 and angle > 0.01
    norms = []
    for _ in range(8):
        residual, step, _, _ = call(kernels["closure"], q, qc, kin)
        norms.append(np.max(np.abs(residual)))
        if norms[-1] < 1e-12:
            break
        qc = qc - step
    assert norms[-1] < 1e-12, norms
    assert len(norms) <= 6, f"Newton is not quadratic: {norms}"


def test_structure_identities(kernels, ur5, theta, states):
    """TᵀBᵀ = 0; E = TᵀH, symmetric positive definite; A T q̇ is the object twist (object_state)."""
    kin = chain_kin(ur5)
    for q, qc, dq in states:
        H, Nn, G, B, T, E, Tdot, A, health = call(kernels["terms"], q, qc, dq, kin, theta)
        assert np.max(np.abs(T.T @ B.T)) < 1e-12 * np.max(np.abs(T)) * np.max(np.abs(B))
        assert rel_err(E, T.T @ H) < 1e-12
        assert rel_err(E, E.T) < 1e-12
        assert np.min(np.linalg.eigvalsh(0.5 * (E + E.T))) > 0
        twist = call(kernels["object_state"], q, dq, kin)[2]
        assert rel_err(A @ T @ dq, twist) < 1e-12


def test_edot_minus_2_ttn_is_skew(kernels, ur5, theta, states):
    """Ė (central difference along the motion, q_c re-closed by Newton at both ends) − 2TᵀN is
    skew; Ṫ matches the same central difference of T."""
    kin = chain_kin(ur5)
    h = 1e-5
    for q, qc, dq in states[:8]:
        _, Nn, _, _, T, E, Tdot, _, _ = call(kernels["terms"], q, qc, dq, kin, theta)
        ends = []
        for sign in (1, -1):
            qs = q + sign * h * dq
            qcs = solve_closure(kernels, qs, qc + sign * h * (T[N:] @ dq), kin, tol=1e-14)
            ends.append(call(kernels["terms"], qs, qcs, dq, kin, theta))
        e_dot = (ends[0][5] - ends[1][5]) / (2 * h)
        t_dot = (ends[0][4] - ends[1][4]) / (2 * h)
        assert rel_err(Tdot, t_dot) < 1e-6
        skew = e_dot - 2 * T.T @ Nn
        assert np.max(np.abs(skew + skew.T)) < 1e-6 * np.max(np.abs(e_dot))


def test_regressor_identity(kernels, ur5, theta, states):
    """W Θ = H q̈_r + N q̇_r + G (the terms kernel), and control_terms agrees with terms/regressor:
    its WΘ̂ (a Newton–Euler pass with Θ̂ as an input), s = T e_v and Wᵀs (the passes' hand-built
    adjoint, ``torque_regressor_transpose``) equal the
    products with the regressor kernel's W, at a Θ̂ away from Θ (to round-off, 1e-12 relative)."""
    kin = chain_kin(ur5)
    rng = np.random.default_rng(4)
    for q, qc, dq in states:
        dqr, ddqr = rng.normal(0, 0.5, N), rng.normal(0, 1, N)
        H, Nn, G, B, T, _, _, A, _ = call(kernels["terms"], q, qc, dq, kin, theta)
        W = call(kernels["regressor"], q, qc, dq, dqr, ddqr, kin)[0]
        assert W.shape == (2 * N, len(theta))
        assert rel_err(W @ theta, H @ ddqr + Nn @ dqr + G) < 1e-10
        theta_hat, e_v = theta * rng.uniform(0.5, 1.5, theta.size), rng.normal(0, 0.5, N)
        w_theta, s, w_ts, T2, Bt2, A2, health = call(kernels["control_terms"], q, qc, dq, dqr, ddqr, kin,
                                                     theta_hat, e_v)
        assert rel_err(w_theta, W @ theta_hat) < 1e-12 and rel_err(s, T @ e_v) < 1e-12
        assert rel_err(w_ts, W.T @ (T @ e_v)) < 1e-12
        assert rel_err(T2, T) < 1e-14 and rel_err(Bt2, B.T) < 1e-14 and rel_err(A2, A) < 1e-14
        assert np.array_equal(health, call(kernels["closure"], q, qc, kin)[2])


def _pin_tip(model, data, base, q, dq, ddq):
    """Tip pose, twist (v, ω) and classical acceleration (a, α), world axes, from Pinocchio."""
    tip_id = model.getFrameId("tool0")
    pin.forwardKinematics(model, data, q, dq, ddq)
    pin.updateFramePlacements(model, data)
    rot6 = np.kron(np.eye(2), base.rotation)
    v = rot6 @ pin.getFrameVelocity(model, data, tip_id, pin.LOCAL_WORLD_ALIGNED).vector
    a = rot6 @ pin.getFrameClassicalAcceleration(model, data, tip_id, pin.LOCAL_WORLD_ALIGNED).vector
    return base * data.oMf[tip_id], v, a


def test_forward_dynamics_satisfies_full_coordinate_equations(kernels, ur5, theta, states):
    """With the kernel's q̈ and F, every equation of the full-coordinate system holds (which fixes
    its solution): arm a and arm b by Pinocchio's rnea and Jacobians, arm b's acceleration from
    the grasp constraint (Pinocchio's classical accelerations), the object by Newton–Euler; f is
    ½R̃ᵀ(D_aᵀF_a − D_bᵀF_b) and q̇_c closes the velocity constraint. Also TᵀH q̈ identity with
    the terms kernel and plant_rhs == forward_dynamics."""
    kin = chain_kin(ur5)
    model = ur5.copy()
    rng = np.random.default_rng(5)
    m, inertia = OBJECT_MASS, OBJECT_INERTIA
    skew = lambda r: np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    dmat = lambda r: np.block([[np.eye(3), -skew(r)], [np.zeros((3, 3)), np.eye(3)]])
    for q, qc, dq in states:
        tau, d_t, d_o = rng.normal(0, 10, 2 * N), rng.normal(0, 1, 2 * N), rng.normal(0, 1, 6)
        ddq, f, F, dqc, ddq_dtau, closure, _, _ = call(kernels["forward_dynamics"], q, qc, dq, tau, d_t, d_o,
                                                     kin, theta)
        rhs_ddq, rhs_dqc = call(kernels["plant_rhs"], q, qc, dq, tau, d_t, d_o, kin, theta)
        assert rel_err(rhs_ddq, ddq) < 1e-12 and rel_err(rhs_dqc, dqc) < 1e-12
        assert np.max(np.abs(closure)) < 1e-12
        F_a, F_b = F[:6], F[6:]
        # arm a and the object's motion
        model.gravity.linear = BASE_A.rotation.T @ GRAVITY
        data = model.createData()
        tip_a, v_a, acc_a = _pin_tip(model, data, BASE_A, q, dq, ddq)
        J_a = np.kron(np.eye(2), BASE_A.rotation) @ pin.computeFrameJacobian(
            model, data, q, model.getFrameId("tool0"), pin.LOCAL_WORLD_ALIGNED)
        lhs_a = pin.rnea(model, data, q, dq, ddq) + J_a.T @ F_a
        assert rel_err(lhs_a, tau[:N] - d_t[:N]) < 1e-9
        rot_o = tip_a.rotation @ GRASP_A.rotation.T
        r_a, r_b = rot_o @ GRASP_A.translation, rot_o @ GRASP_B.translation
        omega, alpha = v_a[3:], acc_a[3:]
        v_o = v_a[:3] - np.cross(omega, r_a)
        a_o = acc_a[:3] - np.cross(alpha, r_a) - np.cross(omega, np.cross(omega, r_a))
        inertia_w = rot_o @ inertia @ rot_o.T
        # the object (docs/conventions.md), Newton–Euler about its COM c_w = R_o c from the frame's
        # origin, wrenches at the origin: m(a_c − g) = f_a + f_b + d_o,f and
        # I_w α + ω × I_w ω + c_w × m(a_c − g) = Σ m_i + r_i × f_i + d_o,m
        c_w = rot_o @ OBJECT_COM
        a_c = a_o + np.cross(alpha, c_w) + np.cross(omega, np.cross(omega, c_w))
        force = F_a[:3] + F_b[:3]
        moment = F_a[3:] + F_b[3:] + np.cross(r_a, F_a[:3]) + np.cross(r_b, F_b[:3])
        assert rel_err(m * (a_c - GRAVITY) - d_o[:3], force) < 1e-9
        assert rel_err(inertia_w @ alpha + np.cross(omega, inertia_w @ omega) + np.cross(c_w, m * (a_c - GRAVITY))
                       - d_o[3:], moment) < 1e-9
        # arm b: velocity constraint, acceleration from the grasp constraint, its equation
        model.gravity.linear = BASE_B.rotation.T @ GRAVITY
        data = model.createData()
        tip_b, v_b, acc_b0 = _pin_tip(model, data, BASE_B, qc, dqc, np.zeros(N))
        J_b = np.kron(np.eye(2), BASE_B.rotation) @ pin.computeFrameJacobian(
            model, data, qc, model.getFrameId("tool0"), pin.LOCAL_WORLD_ALIGNED)
        assert rel_err(v_b, dmat(r_b) @ np.concatenate([v_o, omega])) < 1e-10
        acc_b = np.concatenate([a_o + np.cross(alpha, r_b) + np.cross(omega, np.cross(omega, r_b)), alpha])
        ddqc = np.linalg.solve(J_b, acc_b - acc_b0)
        lhs_b = pin.rnea(model, data, qc, dqc, ddqc) + J_b.T @ F_b
        assert rel_err(lhs_b, tau[N:] - d_t[N:]) < 1e-9
        # internal wrench, object frame
        rt = np.kron(np.eye(2), rot_o)
        assert rel_err(f, 0.5 * rt.T @ (dmat(r_a).T @ F_a - dmat(r_b).T @ F_b)) < 1e-12
        # the projected equation with the terms kernel, and ∂q̈/∂τ
        H, Nn, G, _, T, E, _, A, _ = call(kernels["terms"], q, qc, dq, kin, theta)
        residual = T.T @ (tau - d_t + A.T @ d_o - H @ ddq - Nn @ dq - G)
        assert np.max(np.abs(residual)) < 1e-9 * np.max(np.abs(T.T @ tau))
        assert rel_err(ddq_dtau, np.linalg.solve(E, T.T)) < 1e-10


# --------------------------------------------------------------------------- the tick's forms vs the ones they replaced
def test_factorisations_equal_numpy():
    """spatial_linalg's QR (A⁻¹b, A⁻ᵀb, |det A|) and Cholesky (A⁻¹b, A⁻¹), factored once with
    the pivots' reciprocals, equal numpy's dense solve, det and inv on random 6×6 matrices
    (cond ≲ 1e3) to 1e-12 relative."""
    from symbolic.spatial_linalg import QR, Cholesky
    a, s, b = ca.SX.sym("a", N, N), ca.SX.sym("s", N, N), ca.SX.sym("b", N, 2)
    qr, chol = QR(a), Cholesky(s)
    f = ca.Function("f", [a, s, b], [qr.solve(b), qr.solve_transpose(b[:, 0]), qr.abs_det(), chol.solve(b),
                                     chol.inverse()])
    rng = np.random.default_rng(11)
    for _ in range(50):
        am, bm = rng.normal(size=(N, N)), rng.normal(size=(N, 2))
        if np.linalg.cond(am) > 1e3:
            continue
        sm = am @ am.T + 0.1 * np.eye(N)
        x, xt, det, y, inv = call(f, am, np.tril(sm), bm)      # Cholesky reads the lower triangle only
        assert rel_err(x, np.linalg.solve(am, bm)) < 1e-12
        assert rel_err(xt, np.linalg.solve(am.T, bm[:, 0])) < 1e-12
        assert abs(det - abs(np.linalg.det(am))) < 1e-12 * abs(np.linalg.det(am))
        assert rel_err(y, np.linalg.solve(sm, bm)) < 1e-12
        assert rel_err(inv, np.linalg.inv(sm)) < 1e-12 and np.array_equal(inv, inv.T)


def test_pass_forms_equal_the_jacobian_rate_forms(description, ur5, theta, states):
    """The tick kernels' bias accelerations come from the Newton–Euler passes; the terms kernel
    keeps the J̇-matrix forms (``motion_rates``). They agree: ẍ_o = Vq̈ + c_o with c_o = V̇q̇ and
    q̈_c = T₁q̈ + c_b with c_b = Ṫ₁q̇; the reference motion's ẋ_r = Vq̇_r, ẍ_r = Vq̈_r + V̇q̇_r; a
    tip's J q̈ + J̇ q̇ (``tip_motion``) is ``jacobian``·q̈ + ``jacobian_rate_matrix``·q̇; the health
    (|det V| and J_b's QR) is numpy's |det J_a|, |det J_b|; all to 1e-12 relative."""
    sym = spatial_chain.spatial_symbols()
    chain = spatial_chain.SpatialClosedChain(description, sym)
    dqr, ddqr = ca.SX.sym("dqr", N), ca.SX.sym("ddqr", N)
    free, ref = chain.free_motion(), chain.reference_motion(dqr, ddqr)
    (t1dot_dq,), vdot_dq = chain.motion_rates(sym.dq)
    vdot_dqr = chain.motion_rates(dqr)[1]
    arm, (frames, tip) = chain.arms[0], chain._fk[0]
    tip_acc = arm.tip_motion(arm.forward_pass(sym.q, sym.dq, None, ddqr), frames)[1]
    old_tip_acc = arm.jacobian(sym.q, frames, tip) @ ddqr + arm.jacobian_rate_matrix(sym.q, sym.dq, frames, tip) @ sym.dq
    f = ca.Function("f", [sym.q, sym.qc, sym.dq, dqr, ddqr, sym.kin, sym.theta],
                    [free["c_o"], vdot_dq, free["c"][1], t1dot_dq, ref["twist"], chain.V @ dqr, ref["acceleration"],
                     chain.V @ ddqr + vdot_dqr, tip_acc, old_tip_acc, chain.health(), chain.jac[0], chain.jac[1]])
    kin = chain_kin(ur5)
    rng = np.random.default_rng(12)
    for q, qc, dq in states:
        out = call(f, q, qc, dq, rng.normal(0, 0.5, N), rng.normal(0, 1, N), kin, theta)
        for new, old in zip(out[0:10:2], out[1:10:2]):
            assert rel_err(new, old) < 1e-12
        health, j_a, j_b = out[10:]
        assert rel_err(health, np.abs([np.linalg.det(j_a), np.linalg.det(j_b)])) < 1e-12


def test_object_state_and_desired(kernels, ur5, states):
    """object_state is tip_a · grasp_a⁻¹ with the COM twist (Pinocchio), and `desired` inverts it:
    its Newton reaches q from a guess 0.05 rad away; q̇_d, q̈_d equal the q̇, q̈ the object's
    twist and its rate (Pinocchio's classical acceleration) came from."""
    kin = chain_kin(ur5)
    model = ur5.copy()
    data = model.createData()
    rng = np.random.default_rng(6)
    for q, _, dq in states[:8]:
        ddq = rng.normal(0, 1, N)
        position, rotation, twist = call(kernels["object_state"], q, dq, kin)
        tip, v, acc = _pin_tip(model, data, BASE_A, q, dq, ddq)
        pose = tip * GRASP_A.inverse()
        assert rel_err(position, pose.translation) < 1e-12 and rel_err(rotation, pose.rotation) < 1e-12
        r = pose.rotation @ GRASP_A.translation
        omega, alpha = v[3:], acc[3:]
        assert rel_err(twist, np.concatenate([v[:3] - np.cross(omega, r), omega])) < 1e-12
        dtwist = np.concatenate([acc[:3] - np.cross(alpha, r) - np.cross(omega, np.cross(omega, r)), alpha])
        guess = q + rng.uniform(-0.05, 0.05, N)
        for _ in range(10):
            step, dqd, ddqd, health, _ = call(kernels["desired"], position, rotation, twist, dtwist, guess, kin)
            guess = guess - step
        assert np.max(np.abs(guess - q)) < 1e-12
        step, dqd, ddqd, health, _ = call(kernels["desired"], position, rotation, twist, dtwist, guess, kin)
        assert rel_err(dqd, dq) < 1e-10 and rel_err(ddqd, ddq) < 1e-9
        assert abs(health[0]) > 1e-3


def _rk4_run(kernels, kin, theta, q, qc, dq, tau, dt, steps):
    """RK4 of (q, q̇, q_c, work) with q_c corrected by Newton every evaluation; returns the energy
    (kinetic + potential) at every step and the accumulated work ∫ τᵀ T q̇ dt."""
    zeros = np.zeros(2 * N), np.zeros(6)

    def rhs(state):
        q_, dq_, qc_ = state[:N], state[N:2 * N], state[2 * N:3 * N]
        qc_ = solve_closure(kernels, q_, qc_, kin, tol=1e-13)
        ddq, _, _, dqc, *_ = call(kernels["forward_dynamics"], q_, qc_, dq_, tau, *zeros, kin, theta)
        power = tau[:N] @ dq_ + tau[N:] @ dqc
        return np.concatenate([dq_, ddq, dqc, [power]])

    def energy(state):
        qc_ = solve_closure(kernels, state[:N], state[2 * N:3 * N], kin, tol=1e-13)
        kinetic, potential = call(kernels["energy"], state[:N], qc_, state[N:2 * N], kin, theta)
        return float(kinetic[0] + potential[0])

    state = np.concatenate([q, dq, qc, [0.0]])
    energies, work = [energy(state)], [0.0]
    for _ in range(steps):
        state = rk4_step(rhs, state, dt)
        state[2 * N:3 * N] = solve_closure(kernels, state[:N], state[2 * N:3 * N], kin, tol=1e-13)
        energies.append(energy(state))
        work.append(state[-1])
    return np.array(energies), np.array(work)


def test_energy_kernel_matches_e(kernels, ur5, theta, states):
    """kinetic = ½ q̇ᵀE q̇ (the energy kernel sums the bodies; E is the reduced inertia)."""
    kin = chain_kin(ur5)
    for q, qc, dq in states:
        E = call(kernels["terms"], q, qc, dq, kin, theta)[5]
        kinetic = call(kernels["energy"], q, qc, dq, kin, theta)[0]
        assert rel_err(kinetic, 0.5 * dq @ E @ dq) < 1e-12


def test_free_chain_conserves_energy(kernels, ur5, theta, states):
    """Zero torque, no gravity, RK4 over 0.1 s: the energy drift is below 1e-9 of the energy and
    falls by more than 10 when the step halves (RK4's h⁴: truncation, not a modelling error,
    which would not shrink with the step)."""
    kin = chain_kin(ur5, gravity=np.zeros(3))
    q, qc, dq = states[0]
    drift = []
    for dt, steps in ((4e-3, 25), (2e-3, 50)):
        energies, _ = _rk4_run(kernels, kin, theta, q, qc, 2 * dq, np.zeros(2 * N), dt, steps)
        drift.append(np.max(np.abs(energies - energies[0])) / energies[0])
    assert drift[1] < 1e-9 and drift[0] > 10 * drift[1], drift


def test_power_balance_with_gravity(kernels, ur5, theta, states):
    """Gravity and constant torques, RK4 over 0.1 s: E(t) − E(0) = ∫ (τ_aᵀq̇ + τ_bᵀq̇_c) dt to 1e-9
    of the energy exchanged, with the error falling by more than 10 when the step halves."""
    kin = chain_kin(ur5)
    q, qc, dq = states[1]
    tau = np.random.default_rng(7).normal(0, 5, 2 * N)
    error = []
    for dt, steps in ((4e-3, 25), (2e-3, 50)):
        energies, work = _rk4_run(kernels, kin, theta, q, qc, dq, tau, dt, steps)
        scale = max(np.max(np.abs(work)), np.max(np.abs(energies - energies[0])))
        assert scale > 1e-2, "the run exchanged no energy: the test would not see an error"
        error.append(np.max(np.abs(energies - energies[0] - work)) / scale)
    assert error[1] < 1e-9 and error[0] > 10 * error[1], error


# --------------------------------------------------------------------------- contract and refusals
_CONTRACT = {
    "closure": (["q", "qc", "kin"], ["residual", "step", "health", "alignment"]),
    "terms": (["q", "qc", "dq", "kin", "theta"], ["H", "N", "G", "B", "T", "E", "Tdot", "A", "health"]),
    "regressor": (["q", "qc", "dq", "dqr", "ddqr", "kin"], ["W"]),
    "forward_dynamics": (["q", "qc", "dq", "tau", "d_t", "d_o", "kin", "theta"],
                         ["ddq", "f", "F", "dqc", "ddq_dtau", "closure", "health", "alignment"]),
    "control_terms": (["q", "qc", "dq", "dqr", "ddqr", "kin", "theta", "e_v"],
                      ["Wtheta", "s", "Wts", "T", "Bt", "A", "health"]),
    "object_state": (["q", "dq", "kin"], ["position", "rotation", "twist"]),
    "energy": (["q", "qc", "dq", "kin", "theta"], ["kinetic", "potential"]),
    "desired": (["position", "rotation", "twist", "dtwist", "qguess", "kin"], ["step", "dqd", "ddqd", "health", "alignment"]),
    "plant_rhs": (["q", "qc", "dq", "tau", "d_t", "d_o", "kin", "theta"], ["ddq", "dqc"]),
    "path": (["t", "path"], ["position", "rotation", "twist", "dtwist"]),
    "frames": (["q", "qc", "kin"], ["points"]),
}


def test_kernels_follow_the_contract(kernels):
    """Names of kernels (in the runtime's slot order), inputs and outputs (docs/kernels.md),
    shapes, dense outputs."""
    assert list(kernels) == list(_CONTRACT) == list(spatial_kernels.KERNEL_NAMES)
    n, m, p, k = N, 6, 130, 219   # path: 15 keys and 36 Fourier coefficients (symbolic/spatial_path.py)
    shapes = {"q": (n, 1), "qc": (n, 1), "dq": (n, 1), "kin": (k, 1), "theta": (p, 1), "dqr": (n, 1),
              "ddqr": (n, 1), "tau": (2 * n, 1), "d_t": (2 * n, 1), "d_o": (m, 1), "position": (3, 1),
              "rotation": (3, 3), "twist": (m, 1), "dtwist": (m, 1), "qguess": (n, 1),
              "residual": (6, 1), "step": (n, 1), "H": (2 * n, n), "N": (2 * n, n), "G": (2 * n, 1),
              "B": (n, 2 * n), "T": (2 * n, n), "E": (n, n), "Tdot": (2 * n, n), "A": (m, 2 * n),
              "W": (2 * n, p), "ddq": (n, 1), "f": (m, 1), "F": (2 * m, 1), "dqc": (n, 1),
              "ddq_dtau": (n, 2 * n), "closure": (6, 1), "Bt": (2 * n, m), "kinetic": (1, 1),
              "potential": (1, 1), "dqd": (n, 1), "ddqd": (n, 1), "t": (1, 1), "path": (51, 1),
              "points": (3, 2 * spatial_kernels.frame_points(N)), "e_v": (n, 1), "Wtheta": (2 * n, 1),
              "s": (2 * n, 1), "Wts": (p, 1), "alignment": (1, 1)}
    for name, (inputs, outputs) in _CONTRACT.items():
        f = kernels[name]
        assert f.name_in() == inputs and f.name_out() == outputs, name
        for i, nm in enumerate(inputs):
            assert f.size_in(i) == shapes[nm], (name, nm)
        for i, nm in enumerate(outputs):
            expected = (1 if name == "desired" else 2, 1) if nm == "health" else shapes[nm]
            assert f.size_out(i) == expected, (name, nm, f.size_out(i))
            assert f.sparsity_out(i).is_dense(), (name, nm)
    assert len(spatial_kernels.kin_names()) == k and len(spatial_kernels.theta_names()) == p
    assert spatial_kernels.kin_names()[3:6] == ("a.base.x", "a.base.y", "a.base.z")
    assert spatial_kernels.theta_names()[-10:] == tuple(f"object.{s}" for s in
                                                        ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz",
                                                         "Iyz", "Izz"))


@pytest.mark.parametrize("change, message", [
    (lambda d: d["arms"][0]["joints"].append(dict(d["arms"][0]["joints"][0])),
     r"7 moving joints need 1 held joints .*'held' lists 0"),
    (lambda d: d["arms"][0]["joints"].pop(), "expected at least 6 moving joints"),
    (lambda d: d["arms"][1].update(held=[0]), "6 moving joints need 0 held joints"),
    (lambda d: (d["arms"][0]["joints"].append(dict(d["arms"][0]["joints"][0])), d["arms"][0].update(held=[7])),
     r"'held' must be distinct sorted indices in 0..6, got \[7\]"),
    (lambda d: (d["arms"][0]["joints"].append(dict(d["arms"][0]["joints"][0])), d["arms"][0].update(held="2")),
     "'held' must be a list of joint indices"),
    (lambda d: d["arms"].extend([copy.deepcopy(d["arms"][1]) for _ in range(3)]), "2 to 4 entries"),
    (lambda d: d["arms"][1]["joints"][2].update(type="floating"), "joint 'elbow_joint': type must be"),
    (lambda d: d["arms"][0]["joints"][0].update(axis=[0, 0, 2]), "axis must be a unit 3-vector"),
    (lambda d: d.update(task_dim=3), "task_dim must be 6"),
    (lambda d: d["arms"].pop(), "2 to 4 entries"),
])
def test_description_refusals(description, change, message):
    bad = copy.deepcopy(description)
    change(bad)
    with pytest.raises(ValueError, match=message):
        spatial_kernels.build(bad, "x_")


def test_generated_c_is_deterministic(description, kernels, tmp_path):
    """A second build of the same description generates byte-identical C (CasADi's CodeGenerator)."""
    texts = []
    for k, functions in enumerate((list(kernels.values()), spatial_kernels.build(description, "test_"))):
        gen = ca.CodeGenerator(f"model{k}.c", {"with_header": True, "casadi_int": "int"})
        for f in functions:
            gen.add(f)
        gen.generate(str(tmp_path) + "/")
        texts.append((tmp_path / f"model{k}.c").read_text().replace(f"model{k}", "model"))
    assert texts[0] == texts[1]


def test_prefix_must_be_an_identifier(description):
    with pytest.raises(ValueError, match="prefix must be a C identifier"):
        spatial_kernels.build(description, "9-bad")


def test_health_vanishes_at_a_singular_arm(kernels, ur5, home):
    """|det J| is 0 at the UR5's wrist singularity (q5 = 0: joints 4 and 6 aligned) and not at home."""
    kin = chain_kin(ur5)
    singular = home.copy()
    singular[4] = 0.0
    health = call(kernels["closure"], singular, home, kin)[2]
    regular = call(kernels["closure"], home, home, kin)[2]
    assert health[0] < 1e-14 and regular[0] > 1e-3 and regular[1] > 1e-3, (health, regular)


PATH_KEYS = [0.1, -0.2, 0.6, 0.1, -0.3, 0.4, 0.08, 0.03, 6.0, 0.3, 0.2, 0.25, 1.0, 2.0, 3.0]


@pytest.mark.parametrize("fourier", ["zero", "random"])
def test_path_is_smooth_from_rest_and_its_derivatives_are_exact(kernels, fourier):
    """The desired SE(3) motion: at rest at t = 0 at the start pose; twist and its rate equal
    central differences of the pose (ω from Ṙ Rᵀ); R stays a rotation — with the Fourier series
    zero and with random coefficients (1 cm and 0.05 rad)."""
    f = kernels["path"]
    from symbolic.spatial_path import PATH_NAMES
    coefficients = np.zeros(36) if fourier == "zero" else np.random.default_rng(3).uniform(-1, 1, 36) * np.repeat(
        [0.01, 0.05], 18)
    p = np.concatenate([PATH_KEYS, coefficients])
    assert len(PATH_NAMES) == len(p)
    out = lambda t: [np.array(v.full()) for v in f(t, p)]
    pos0, rot0, tw0, _ = out(0.0)
    np.testing.assert_allclose(pos0.ravel(), p[:3], atol=1e-15)
    np.testing.assert_allclose(tw0.ravel(), np.zeros(6), atol=1e-15)
    h = 1e-5
    for t in (0.7, 2.3, 5.1):
        pos, rot, tw, dtw = out(t)
        assert np.max(np.abs(rot.T @ rot - np.eye(3))) < 1e-14 and abs(np.linalg.det(rot) - 1) < 1e-14
        (pp, rp, twp, _), (pm, rm, twm, _) = out(t + h), out(t - h)
        np.testing.assert_allclose(tw[:3].ravel(), ((pp - pm) / (2 * h)).ravel(), rtol=1e-7, atol=1e-9)
        wskew = (rp - rm) / (2 * h) @ rot.T
        np.testing.assert_allclose(tw[3:].ravel(), [wskew[2, 1], wskew[0, 2], wskew[1, 0]], rtol=1e-7, atol=1e-9)
        np.testing.assert_allclose(dtw.ravel(), ((twp - twm) / (2 * h)).ravel(), rtol=1e-6, atol=1e-8)


def test_path_rotations_follow_their_harmonics(kernels):
    """R(t) = R_0 Rz(γ) Ry(β) Rx(α), (α, β, γ) = ρ (a sin(k s) + f_r(s)), s = 2πt/P,
    ρ = 1 − exp(−(6t/P)²), and the origin start + ρ (d(s) + f_p(s)) (symbolic/spatial_path.py),
    against scipy's rotations (intrinsic z-y-x composition), f the Fourier series of the documented
    coefficient order (axis x, y, z, rx, ry, rz; k = 1, 2, 3; sin then cos); the COM curve does not
    depend on the harmonics."""
    from scipy.spatial.transform import Rotation
    from pycoop.mechanisms.spatial import PATH_NAMES as RUNTIME_NAMES
    from symbolic.spatial_path import PATH_NAMES
    assert PATH_NAMES == RUNTIME_NAMES
    f = kernels["path"]
    amplitude, harmonic, period, radius, height = np.array([0.3, 0.2, 0.25]), np.array([1.0, 2.0, 3.0]), 4.0, 0.08, 0.03
    coefficients = np.random.default_rng(5).uniform(-1, 1, (6, 3, 2)) * np.array([0.01] * 3 + [0.05] * 3)[:, None, None]
    keys = np.concatenate([[0.1, -0.2, 0.6, 0.1, -0.3, 0.4, radius, height, period], amplitude, harmonic])
    p = np.concatenate([keys, coefficients.ravel()])
    r0 = Rotation.from_euler("ZYX", [0.4, -0.3, 0.1]).as_matrix()
    for t in (0.3, 1.7, 3.1):
        s, ramp = 2 * np.pi * t / period, 1 - np.exp(-(t / (period / 6)) ** 2)
        k = np.arange(1, 4)
        series = coefficients[:, :, 0] @ np.sin(k * s) + coefficients[:, :, 1] @ (np.cos(k * s) - 1)
        angles = ramp * (amplitude * np.sin(harmonic * s) + series[3:])
        expected = r0 @ Rotation.from_euler("ZYX", angles[::-1]).as_matrix()
        d = np.array([np.sqrt(2) * radius * (1 - np.cos(s)), radius * np.sin(s), height * np.sin(2 * s)])
        position, rotation = (np.array(v.full()) for v in f(t, p)[:2])
        np.testing.assert_allclose(rotation, expected, atol=1e-14)
        np.testing.assert_allclose(position.ravel(), keys[:3] + ramp * (d + series[:3]), atol=1e-15)
        other = np.array(f(t, np.concatenate([p[:12], [1.0, 1.0, 1.0], p[15:]]))[0].full())
        np.testing.assert_allclose(position, other, atol=0)
