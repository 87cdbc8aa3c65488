"""Self-checks of the spatial reference (tests/reference_spatial.py): it is the ruler, so it must be right.

Set-up: tests/dual_ur5.py — two example-robot-data UR5s facing each other holding a 4 kg box with a
full inertia tensor, gravity (0, 0, −9.81) m/s². Random states: reference_spatial.random_states
around the nominal closed configuration (seeded; σ_min(J) ≥ 0.1 for both arms).

Where each expected value comes from is said per test: finite differences of Pinocchio's forward
kinematics, Pinocchio's RNEA (a different algorithm from the CRBA + nonLinearEffects the KKT solve
uses), the object's Newton–Euler equations written out here, Pinocchio's own constrained dynamics
(reference_spatial_contact.py), and energy bookkeeping along RK4 runs.
"""
import xml.etree.ElementTree as ET

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

import dual_ur5  # noqa: E402
from conftest import rel_err, rk4_step  # noqa: E402
from reference_spatial import (  # noqa: E402
    ArmModel,
    SpatialReference,
    pose_se3,
    kin_names,
    random_states,
    rpy_matrix,
    theta_names,
)
from reference_spatial_contact import ContactReference  # noqa: E402


rel = rel_err   # max |a − b| / max |b| (tests/conftest.py)


@pytest.fixture(scope="module")
def ref():
    try:
        return dual_ur5.make_reference()
    except FileNotFoundError as exc:
        pytest.skip(str(exc))


@pytest.fixture(scope="module")
def q0(ref):
    return dual_ur5.nominal(ref)


@pytest.fixture(scope="module")
def states(ref, q0):
    return random_states(ref, *q0, count=60, seed=7, sigma_min=0.1)


# --------------------------------------------------------------------------- frames and kinematics
def test_rpy_is_urdf_fixed_axis_convention():
    # URDF: R = Rz(yaw) Ry(pitch) Rx(roll); Pinocchio's rpyToMatrix implements the same.
    rpy = np.array([0.3, -1.1, 2.4])
    a = 0.7
    c, s = np.cos(a), np.sin(a)
    np.testing.assert_allclose(rpy_matrix([a, 0, 0]), [[1, 0, 0], [0, c, -s], [0, s, c]], atol=1e-15)
    np.testing.assert_allclose(rpy_matrix([0, a, 0]), [[c, 0, s], [0, 1, 0], [-s, 0, c]], atol=1e-15)
    np.testing.assert_allclose(rpy_matrix([0, 0, a]), [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-15)
    R = rpy_matrix(rpy)
    np.testing.assert_allclose(R, rpy_matrix([0, 0, rpy[2]]) @ rpy_matrix([0, rpy[1], 0]) @ rpy_matrix([rpy[0], 0, 0]),
                               atol=1e-15)
    np.testing.assert_allclose(R, pin.rpy.rpyToMatrix(*rpy), atol=1e-15)


def test_base_pose_places_the_arm(ref):
    # Expected: base · (tool0 in base_link, from Pinocchio's unplaced model of the same URDF).
    raw = pin.buildModelFromUrdf(str(dual_ur5.example_robot_data_ur5()))
    data = raw.createData()
    rng = np.random.default_rng(1)
    for arm, base in zip(ref.arms, (dual_ur5.BASE_A, dual_ur5.BASE_B)):
        for _ in range(5):
            q = rng.uniform(-np.pi, np.pi, 6)
            pin.framesForwardKinematics(raw, data, q)
            expected = pose_se3(base) * data.oMf[raw.getFrameId("base_link")].inverse() * data.oMf[raw.getFrameId("tool0")]
            np.testing.assert_allclose(arm.tip_pose(q).homogeneous, expected.homogeneous, atol=1e-14)


def test_jacobian_and_drift_match_finite_differences(ref):
    # Expected: central differences (h = 1e-6) of the world tip pose and of J q̇ along q̇.
    rng = np.random.default_rng(2)
    h = 1e-6
    for arm in ref.arms:
        q, dq = rng.uniform(-2, 2, 6), rng.normal(0, 1, 6)
        J = arm.jacobian(q)
        for k in range(6):
            e = np.zeros(6)
            e[k] = h
            P, M = arm.tip_pose(q + e), arm.tip_pose(q - e)
            lin = (P.translation - M.translation) / (2 * h)
            ang = pin.log3(P.rotation @ M.rotation.T) / (2 * h)
            np.testing.assert_allclose(J[:, k], np.concatenate([lin, ang]), atol=1e-8)
        drift = arm.terms(q, dq)["Jdot_dq"]
        fd = (arm.jacobian(q + h * dq) @ dq - arm.jacobian(q - h * dq) @ dq) / (2 * h)
        np.testing.assert_allclose(drift, fd, atol=1e-7 * max(1.0, np.abs(fd).max()))


def test_closure_converges_and_both_arms_agree_on_the_object(ref, states):
    # Expected: residual below the 1e-13 Newton tolerance; tip_b · grasp_b⁻¹ equals tip_a · grasp_a⁻¹.
    for s in states:
        assert np.linalg.norm(ref.closure_residual(s.q_a, s.q_b)) < 1e-13
        from_b = ref.arms[1].tip_pose(s.q_b) * ref.grasp[1].inverse()
        np.testing.assert_allclose(from_b.homogeneous, ref.object_pose(s.q_a).homogeneous, atol=1e-13)


def test_closure_follows_the_seed_branch(ref, q0):
    # A seed 0.2 rad off the nominal q_b converges back to the same q_b (same branch, 1e-12 rad).
    q_a0, q_b0 = q0
    seed = q_b0 + 0.2 * np.array([1, -1, 1, -1, 1, -1])
    np.testing.assert_allclose(ref.close(q_a0, seed), q_b0, atol=1e-12)


def test_dependent_rates_are_the_derivative_of_the_closure(ref, states):
    # Expected: central difference (h = 1e-6) of q_b(q_a) along q̇_a, q_b re-closed by Newton.
    h = 1e-6
    for s in states[:10]:
        qp = ref.close(s.q_a + h * s.dq_a, s.q_b)
        qm = ref.close(s.q_a - h * s.dq_a, s.q_b)
        np.testing.assert_allclose(s.dq_b, (qp - qm) / (2 * h), atol=1e-7 * max(1.0, np.abs(s.dq_b).max()))


# --------------------------------------------------------------------------- dynamics
def test_constraint_accelerations_hold(ref, states):
    # Expected: Pinocchio's classical tip acceleration at (q, q̇, q̈_KKT) equals the acceleration of
    # the grasp point as a point of the object, v̇ + ω̇ × r + ω × (ω × r), and ω̇ (both arms).
    for s in states:
        acc = ref.forward_dynamics(s.q_a, s.q_b, s.dq_a, s.tau, s.d_t, s.d_o)
        pose_o = ref.object_pose(s.q_a)
        twist = ref.object_twist(s.q_a, s.dq_a)
        w = twist[3:]
        for arm, q, dq, ddq in ((ref.arms[0], s.q_a, s.dq_a, acc.ddq_a), (ref.arms[1], s.q_b, s.dq_b, acc.ddq_b)):
            r = arm.tip_pose(q).translation - pose_o.translation
            expected = np.concatenate([acc.ddx_o[:3] + np.cross(acc.ddx_o[3:], r) + np.cross(w, np.cross(w, r)),
                                       acc.ddx_o[3:]])
            got = arm.tip_acceleration(q, dq, ddq)
            assert rel(got, expected) < 1e-11, arm.tag


def test_arm_rows_match_rnea(ref, states):
    # Expected: Pinocchio's RNEA, τ_i − d_i = rnea(q_i, q̇_i, q̈_i) + J_iᵀ F_i.
    for s in states:
        acc = ref.forward_dynamics(s.q_a, s.q_b, s.dq_a, s.tau, s.d_t, s.d_o)
        for k, (arm, q, dq, ddq) in enumerate(((ref.arms[0], s.q_a, s.dq_a, acc.ddq_a),
                                               (ref.arms[1], s.q_b, s.dq_b, acc.ddq_b))):
            lhs = pin.rnea(arm.model, arm.data, q, dq, ddq) + arm.jacobian(q).T @ acc.F[k]
            expected = s.tau[6 * k:6 * k + 6] - s.d_t[6 * k:6 * k + 6]
            assert rel(lhs, expected) < 1e-11, arm.tag


def test_grasp_wrenches_satisfy_the_objects_newton_euler_equations(ref, states):
    # Expected (docs/conventions.md, written out here): m v̇ − m g = f_a + f_b + d_o,f;
    # I_w ω̇ + ω × I_w ω = m_a + m_b + r_a × f_a + r_b × f_b + d_o,m, r_i from the tip positions.
    m, g = dual_ur5.OBJECT_MASS, dual_ur5.GRAVITY
    ixx, iyy, izz, ixy, ixz, iyz = dual_ur5.OBJECT_INERTIA
    I_body = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    for s in states:
        acc = ref.forward_dynamics(s.q_a, s.q_b, s.dq_a, s.tau, s.d_t, s.d_o)
        pose_o = ref.object_pose(s.q_a)
        Iw = pose_o.rotation @ I_body @ pose_o.rotation.T
        w = ref.object_twist(s.q_a, s.dq_a)[3:]
        r = [arm.tip_pose(q).translation - pose_o.translation for arm, q in zip(ref.arms, (s.q_a, s.q_b))]
        Fa, Fb = acc.F
        force = Fa[:3] + Fb[:3]
        moment = Fa[3:] + Fb[3:] + np.cross(r[0], Fa[:3]) + np.cross(r[1], Fb[:3])
        assert rel(m * acc.ddx_o[:3] - m * g - s.d_o[:3], force) < 1e-12
        assert rel(Iw @ acc.ddx_o[3:] + np.cross(w, Iw @ w) - s.d_o[3:], moment) < 1e-11


def test_internal_wrench_definition(ref, states):
    # Expected: docs/conventions.md's f = ½ R̃ᵀ (D_aᵀ F_a − D_bᵀ F_b), with D_iᵀ F_i = (f_i, m_i + r_i × f_i).
    for s in states[:10]:
        acc = ref.forward_dynamics(s.q_a, s.q_b, s.dq_a, s.tau, s.d_t, s.d_o)
        pose_o = ref.object_pose(s.q_a)
        R = pose_o.rotation
        moved = []
        for arm, q, F in zip(ref.arms, (s.q_a, s.q_b), acc.F):
            r = arm.tip_pose(q).translation - pose_o.translation
            moved.append(np.concatenate([F[:3], F[3:] + np.cross(r, F[:3])]))
        diff = 0.5 * (moved[0] - moved[1])
        np.testing.assert_allclose(acc.f, np.concatenate([R.T @ diff[:3], R.T @ diff[3:]]),
                                   atol=1e-12 * np.abs(acc.F).max())


def test_kkt_equals_pinocchio_constraint_dynamics(ref, states):
    # Expected: pin.constraintDynamics on one model (both arms + free-flyer object, two CONTACT_6D
    # constraints): q̈_a, q̈_b, F, f and the object acceleration to round-off.
    contact = ContactReference(ref)
    worst = 0.0
    for s in states:
        a = ref.forward_dynamics(s.q_a, s.q_b, s.dq_a, s.tau, s.d_t, s.d_o)
        b = contact.forward_dynamics(s.q_a, s.q_b, s.dq_a, s.tau, s.d_t, s.d_o)
        worst = max(worst, *(rel(x, y) for x, y in zip(a, b)))
    assert worst < 1e-10, worst


def test_energy_equals_pinocchios_sum_over_the_combined_model(ref, states):
    # Expected: Pinocchio's kinetic and potential energy of the combined tree (object as a free flyer).
    contact = ContactReference(ref)
    for s in states[:20]:
        np.testing.assert_allclose(ref.energy(s.q_a, s.q_b, s.dq_a), contact.energy(s.q_a, s.q_b, s.dq_a),
                                   rtol=1e-13, atol=1e-12)


# --------------------------------------------------------------------------- reduced form
def test_reduced_form_reproduces_the_kkt_solution(ref, states):
    # Expected: the KKT q̈ and f satisfy τ = H q̈ + N q̇ + G + Bᵀ f + d (paper eq. 16), TᵀBᵀ = 0 (eq. 18),
    # the projected equation Tᵀ(τ − H q̈ − N q̇ − G − d) = 0, q̈_b = T₁ q̈_a + Ṫ₁ q̇_a, the n × n
    # solve (TᵀH)⁻¹Tᵀ(τ − N q̇ − G − d) gives q̈_a, TᵀH is symmetric positive definite and
    # ½ q̇ᵀ TᵀH q̇ is the kinetic energy.
    for s in states:
        acc = ref.forward_dynamics(s.q_a, s.q_b, s.dq_a, s.tau, s.d_t, s.d_o)
        t = ref.reduced_terms(s.q_a, s.q_b, s.dq_a)
        d = s.d_t - t.A.T @ s.d_o
        full = t.H @ acc.ddq_a + t.Ndq + t.G + t.Bt @ acc.f + d
        assert rel(full, s.tau) < 1e-11
        scale = np.abs(t.T).max() * np.abs(t.Bt).max()
        assert np.abs(t.T.T @ t.Bt).max() < 1e-13 * scale
        proj = t.T.T @ (s.tau - t.H @ acc.ddq_a - t.Ndq - t.G - d)
        assert np.abs(proj).max() < 1e-11 * np.abs(t.T.T @ s.tau).max()
        np.testing.assert_allclose(acc.ddq_b, t.T[6:] @ acc.ddq_a + t.Tdot_dq[6:],
                                   atol=1e-11 * np.abs(acc.ddq_b).max())
        E = t.T.T @ t.H
        assert rel(E, E.T) < 1e-13
        assert np.linalg.eigvalsh(0.5 * (E + E.T)).min() > 0
        ddq = np.linalg.solve(E, t.T.T @ (s.tau - t.Ndq - t.G - d))
        assert rel(ddq, acc.ddq_a) < 1e-10
        np.testing.assert_allclose(0.5 * s.dq_a @ E @ s.dq_a, ref.energy(s.q_a, s.q_b, s.dq_a)[0], rtol=1e-12)
        np.testing.assert_allclose(t.dq_b, s.dq_b, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(t.T[6:] @ s.dq_a, s.dq_b, atol=1e-12)


# --------------------------------------------------------------------------- energy along runs
def _rk4(ref, q_a, q_b, dq_a, tau, d_t, d_o, dt, steps):
    """RK4 on x = (q_a, q̇_a, W), W = ∫ power dt; q_b re-closed at each evaluation (warm-started).

    Returns (q_a, q_b, q̇_a, W) at the end.
    """
    last = [q_b]

    def rhs(x):
        qa, dqa = x[:6], x[6:12]
        qb = ref.close(qa, last[0])
        last[0] = qb
        acc = ref.forward_dynamics(qa, qb, dqa, tau, d_t, d_o)
        return np.concatenate([dqa, acc.ddq_a, [ref.power(qa, qb, dqa, tau, d_t, d_o)]])

    x = np.concatenate([q_a, dq_a, [0.0]])
    for _ in range(steps):
        x = rk4_step(rhs, x, dt)
    q_a = x[:6]
    return q_a, ref.close(q_a, last[0]), x[6:12], x[12]


def test_free_chain_conserves_energy_under_rk4(ref, q0):
    # Zero torque, gravity on: the chain falls for 0.4 s (dt = 2 ms). Expected E(T) = E(0); the
    # tolerance 1e-7 of the energy exchanged (|ΔU|) is far above RK4's O(dt⁴) error and far below
    # what a wrong term (e.g. a missing ω × I ω or a sign of J̇q̇) produces.
    q_a, q_b = q0
    dq_a = np.array([0.3, -0.2, 0.4, -0.5, 0.6, -0.4])
    zero = np.zeros(12)
    T0, U0 = ref.energy(q_a, q_b, dq_a)
    qa1, qb1, dqa1, W = _rk4(ref, q_a, q_b, dq_a, zero, zero, np.zeros(6), 2e-3, 200)
    T1, U1 = ref.energy(qa1, qb1, dqa1)
    assert abs(U1 - U0) > 1.0            # it really moved: joules of potential energy exchanged
    assert W == 0.0
    assert abs((T1 + U1) - (T0 + U0)) < 1e-7 * abs(U1 - U0)


def test_power_balance_with_torques(ref, q0):
    # Constant torques (gravity compensation at the start plus ±3 N m) and disturbances: expected
    # E(T) − E(0) = ∫ (q̇_tᵀ(τ − d_t) + ẋ_oᵀ d_o) dt, the integral carried as an RK4 state; and,
    # at the start, dE/dt by a central difference (h = 1e-5 s) of E along the flow equals the power.
    q_a, q_b = q0
    rng = np.random.default_rng(11)
    dq_a = rng.normal(0, 0.4, 6)
    t = ref.reduced_terms(q_a, q_b, np.zeros(6))
    # τ = G alone would hold the chain at rest (q̈ = 0, f = 0); add random torques
    tau = t.G + rng.uniform(-3, 3, 12)
    d_t, d_o = rng.normal(0, 0.5, 12), rng.normal(0, 0.5, 6)

    def E(qa, qb, dqa):
        return sum(ref.energy(qa, qb, dqa))

    E0 = E(q_a, q_b, dq_a)
    qa1, qb1, dqa1, W = _rk4(ref, q_a, q_b, dq_a, tau, d_t, d_o, 2e-3, 150)
    assert abs(W) > 0.5                 # the torques did work
    assert abs(E(qa1, qb1, dqa1) - E0 - W) < 1e-7 * abs(W)

    h = 1e-5
    acc = ref.forward_dynamics(q_a, q_b, dq_a, tau, d_t, d_o)
    ends = []
    for sgn in (1.0, -1.0):
        # second-order Taylor step of the flow; the O(h³) error cancels in the central difference
        qa = q_a + sgn * h * dq_a + 0.5 * h * h * acc.ddq_a
        dqa = dq_a + sgn * h * acc.ddq_a
        ends.append(E(qa, ref.close(qa, q_b), dqa))
    dEdt = (ends[0] - ends[1]) / (2 * h)
    P = ref.power(q_a, q_b, dq_a, tau, d_t, d_o)
    assert abs(dEdt - P) < 1e-6 * max(1.0, abs(P))


# --------------------------------------------------------------------------- helpers and refusals
def test_random_states_are_far_from_singular_and_closed(ref, states):
    for s in states:
        assert ref.sigma_min(s.q_a, s.q_b).min() >= 0.1
        np.testing.assert_allclose(ref.dependent_rates(s.q_a, s.q_b, s.dq_a), s.dq_b, rtol=1e-14, atol=1e-14)


def test_unknown_link_and_unreachable_closure_are_refused(ref, q0):
    urdf = dual_ur5.example_robot_data_ur5()
    with pytest.raises(ValueError, match="no link named 'tool9'"):
        ArmModel(urdf, "base_link", "tool9", dual_ur5.BASE_A, dual_ur5.GRAVITY, "a")
    far = SpatialReference(urdf, urdf, "base_link", "tool0", dual_ur5.BASE_A, [5.0, 0, 0, 0, 0, np.pi],
                           dual_ur5.GRASP_A, dual_ur5.GRASP_B, 1.0, [0.01, 0.01, 0.01, 0, 0, 0], dual_ur5.GRAVITY)
    with pytest.raises(RuntimeError, match="arm b: inverse kinematics did not converge"):
        far.close(q0[0], q0[1])
    with pytest.raises(ValueError, match="q_b does not close the chain"):
        ref.forward_dynamics(q0[0], q0[1] + 1e-6, np.zeros(6), np.zeros(12))


# --------------------------------------------------------------------------- kin and Θ layouts
def _axis_rotation(axis, angle):
    """Rodrigues: rotation by ``angle`` about the unit ``axis``."""
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def _urdf_joints(path):
    root = ET.parse(path).getroot()
    return [j for j in root.findall("joint") if j.get("type") != "fixed"], {
        link.get("name"): link for link in root.findall("link")}


def test_kin_blocks_rebuild_forward_kinematics(ref):
    # Expected: Pinocchio's tip pose; rebuilt here as base · Π(joint_k · Rot(axis_k, q_k)) · tip from
    # the 219-vector alone and the URDF's joint axes (docs/model-layout.md).
    kin = dict(zip(kin_names(), ref.kin()))
    assert len(kin) == len(ref.kin()) == 219
    joints, _ = _urdf_joints(dual_ur5.example_robot_data_ur5())
    axes = [np.array([float(v) for v in j.find("axis").get("xyz").split()]) for j in joints]

    def block(tag, name):
        X = np.eye(4)
        X[:3, 3] = [kin[f"{tag}.{name}.{c}"] for c in "xyz"]
        X[:3, :3] = np.array([[kin[f"{tag}.{name}.R{i}{j}"] for j in range(3)] for i in range(3)])
        return X

    rng = np.random.default_rng(9)
    for tag, arm in zip("ab", ref.arms):
        q = rng.uniform(-np.pi, np.pi, 6)
        X = block(tag, "base")
        for k in range(6):
            rot = np.eye(4)
            rot[:3, :3] = _axis_rotation(axes[k], q[k])
            X = X @ block(tag, f"joint{k + 1}") @ rot
        X = X @ block(tag, "tip")
        np.testing.assert_allclose(X, arm.tip_pose(q).homogeneous, atol=1e-14)
    np.testing.assert_allclose([kin[f"gravity_{c}"] for c in "xyz"], dual_ur5.GRAVITY)
    np.testing.assert_allclose(block("b", "grasp"), pose_se3(dual_ur5.GRASP_B).homogeneous, atol=1e-16)


def test_theta_is_the_urdf_inertials_about_the_link_frame(ref):
    # Expected: the URDF's <inertial> of each moving link (zero origin rpy in this file), moved to the
    # link frame origin: [m, m c, I_c + m(cᵀc 1 − c cᵀ)] in the order m, mcx, mcy, mcz, Ixx, Ixy, Iyy,
    # Ixz, Iyz, Izz; then the object's, about its frame, COM 0 here (docs/model-layout.md).
    theta = dict(zip(theta_names(), ref.theta()))
    assert len(theta) == 130
    joints, links = _urdf_joints(dual_ur5.example_robot_data_ur5())
    for tag in "ab":
        for k, joint in enumerate(joints, start=1):
            inertial = links[joint.find("child").get("link")].find("inertial")
            assert inertial.find("origin").get("rpy").split() == ["0", "0", "0"]
            m = float(inertial.find("mass").get("value"))
            c = np.array([float(v) for v in inertial.find("origin").get("xyz").split()])
            t = inertial.find("inertia")
            g = {key: float(t.get(key)) for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
            Ic = np.array([[g["ixx"], g["ixy"], g["ixz"]], [g["ixy"], g["iyy"], g["iyz"]], [g["ixz"], g["iyz"], g["izz"]]])
            I = Ic + m * (c @ c * np.eye(3) - np.outer(c, c))
            expected = [m, *(m * c), I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2], I[2, 2]]
            got = [theta[f"{tag}.link{k}.{n}"] for n in ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")]
            np.testing.assert_allclose(got, expected, rtol=1e-14, atol=1e-15)
    ixx, iyy, izz, ixy, ixz, iyz = dual_ur5.OBJECT_INERTIA
    np.testing.assert_array_equal([theta["object." + n] for n in ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz",
                                                                  "Iyz", "Izz")],
                                  [dual_ur5.OBJECT_MASS, 0, 0, 0, ixx, ixy, iyy, ixz, iyz, izz])
