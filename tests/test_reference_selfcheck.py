"""Self-checks of the independent numeric reference (pycoop/benchmarks/independent_dynamics.py).

Each check states where its expected value comes from and its tolerance.
Test configuration: base_a = [-0.5, 0, 0], base_b = [0.5, 0, pi]; links
0.4/0.4/0.15 m, masses 1.5/1.5/1.0 kg, COM at half length, I_c = m l^2/12;
object 20 kg, 5 kg m^2; grasp_a = [-0.15, 0, 0], grasp_b = [0.15, 0, pi];
gravity [0, -9.81]; nominal object pose (0, 0.45, 0).
"""
import numpy as np
import pytest

from conftest import rk4_step

from pycoop.benchmarks.independent_dynamics import (
    arm_fk,
    arm_terms,
    closure_residual,
    dependent_newton,
    dependent_velocity,
    energy,
    forward_dynamics,
    grasp_matrix,
    ik_newton,
    link_kinematics,
    object_pose,
    pose_compose,
    power,
    rnea,
    unpack_kin,
    unpack_theta,
    wrap_angle,
)

G0 = 9.81
LENGTHS = np.array([0.4, 0.4, 0.15])
MASSES = np.array([1.5, 1.5, 1.0])


def make_params():
    # per arm: base (x, y, θ), grasp (x, y, cos γ, sin γ), elbow, lengths; arm b's grasp γ = π
    kin = np.zeros(24)
    kin[0:2] = [0.0, -G0]
    kin[2:13] = [-0.5, 0.0, 0.0, -0.15, 0.0, 1.0, 0.0, 1.0, *LENGTHS]
    kin[13:24] = [0.5, 0.0, np.pi, 0.15, 0.0, np.cos(np.pi), np.sin(np.pi), -1.0, *LENGTHS]
    c = LENGTHS / 2
    Ic = MASSES * LENGTHS**2 / 12
    arm = np.column_stack([MASSES, MASSES * c, Ic + MASSES * c**2]).ravel()
    theta = np.concatenate([arm, arm, [20.0, 5.0]])
    return kin, theta


KIN, THETA = make_params()
LINKS, _, _, _ = unpack_theta(THETA, KIN)
BASE = np.array([-0.5, 0.0, 0.0])


def nominal_closed():
    """Closed configuration found by Newton from a reasonable guess."""
    _, arms = unpack_kin(KIN)
    target_a = pose_compose([0.0, 0.45, 0.0], arms[0]["grasp"])
    q_a = ik_newton(target_a, arms[0]["base"], arms[0]["lengths"], [1.6, -1.8, 0.2])
    q_b = dependent_newton(q_a, [-1.6, 1.8, -0.2], KIN)
    return q_a, q_b


Q_A0, Q_B0 = nominal_closed()


def random_closed_states(n, seed):
    """Random consistent (position + velocity) closed-chain states near nominal."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q_a = Q_A0 + 0.1 * rng.standard_normal(3)
        q_b = dependent_newton(q_a, Q_B0, KIN)
        dq_a = 0.4 * rng.standard_normal(3)
        dq_b = dependent_velocity(q_a, dq_a, q_b, KIN)
        tau = 5.0 * rng.standard_normal(6)
        d_t = 0.5 * rng.standard_normal(6)
        d_o = 2.0 * rng.standard_normal(3)
        out.append((q_a, dq_a, q_b, dq_b, tau, d_t, d_o))
    return out


STATES = random_closed_states(5, seed=1)


# ---------------------------------------------------------------- helpers
def test_wrap_angle_half_open():
    # definition: (-pi, pi]
    assert wrap_angle(np.pi) == pytest.approx(np.pi, abs=1e-15)
    assert wrap_angle(-np.pi) == pytest.approx(np.pi, abs=1e-15)
    assert wrap_angle(3 * np.pi / 2) == pytest.approx(-np.pi / 2, abs=1e-15)


def test_unpack_kin_reads_the_grasp_angle_from_its_cos_sin():
    # make_params writes arm a's grasp as γ = 0 and arm b's as (cos π, sin π)
    _, arms = unpack_kin(KIN)
    assert arms[0]["grasp"].tolist() == [-0.15, 0.0, 0.0]
    assert arms[1]["grasp"].tolist() == [0.15, 0.0, np.pi]
    bad = KIN.copy()
    bad[13 + 5] = 0.5                      # arm b's grasp_cos: (0.5, sin π) is off the unit circle
    with pytest.raises(ValueError, match=r"kin\[18:20\]: arm 1's grasp"):
        unpack_kin(bad)


def test_links_from_theta_roundtrip():
    # theta = [m, m c, I_c + m c^2]  ->  [l, m, c, I_c]; exact arithmetic up to 1e-15
    np.testing.assert_allclose(LINKS[:, 0], LENGTHS, rtol=0, atol=1e-15)
    np.testing.assert_allclose(LINKS[:, 1], MASSES, rtol=0, atol=1e-15)
    np.testing.assert_allclose(LINKS[:, 2], LENGTHS / 2, rtol=0, atol=1e-15)
    np.testing.assert_allclose(LINKS[:, 3], MASSES * LENGTHS**2 / 12, rtol=0, atol=1e-15)


# ------------------------------------------------------------- single arm
RNG = np.random.default_rng(7)
ARM_STATES = [(RNG.uniform(-np.pi, np.pi, 3), RNG.standard_normal(3)) for _ in range(5)]


@pytest.mark.parametrize("q,dq", ARM_STATES)
def test_mass_matrix_spd_and_matches_rnea_columns(q, dq):
    t = arm_terms(q, dq, BASE, LINKS, [0.0, -G0])
    np.testing.assert_allclose(t.M, t.M.T, rtol=0, atol=1e-15)
    assert np.linalg.eigvalsh(t.M).min() > 1e-4  # SPD (min eigenvalue ~1e-3 here)
    # independent path: column j of M = RNEA(q, 0, e_j) with g = 0 (tol 1e-13 abs)
    for j in range(3):
        e = np.zeros(3)
        e[j] = 1.0
        col, _, _ = rnea(q, np.zeros(3), e, BASE, LINKS, np.zeros(2))
        np.testing.assert_allclose(t.M[:, j], col, rtol=0, atol=1e-13)


@pytest.mark.parametrize("q,dq", ARM_STATES)
def test_coriolis_matches_christoffel_of_fd_mass_matrix(q, dq):
    # c_i = sum_jk Gamma_ijk dq_j dq_k, Gamma_ijk = 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i);
    # dM/dq by central differences, h = 1e-5 (truncation ~1e-10, roundoff ~1e-11).
    h = 1e-5
    dM = np.zeros((3, 3, 3))  # dM[:, :, k] = dM/dq_k
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        dM[:, :, k] = (arm_terms(q + e, dq, BASE, LINKS).M
                       - arm_terms(q - e, dq, BASE, LINKS).M) / (2 * h)
    Gam = 0.5 * (dM + dM.transpose(0, 2, 1) - dM.transpose(2, 0, 1))
    c_fd = np.einsum("ijk,j,k->i", Gam, dq, dq)
    c = arm_terms(q, dq, BASE, LINKS).c
    np.testing.assert_allclose(c, c_fd, rtol=0, atol=1e-8 * max(1.0, np.abs(c).max()))


@pytest.mark.parametrize("q,dq", ARM_STATES)
def test_gravity_is_gradient_of_potential(q, dq):
    # G = dU/dq, U = -sum m g . p_c; central differences h = 1e-6, tol 1e-8 abs
    g = np.array([1.3, -G0])
    t = arm_terms(q, dq, BASE, LINKS, g)

    def U(qq):
        _, _, pc = link_kinematics(qq, BASE, LINKS)
        return -np.sum(LINKS[:, 1] * (pc @ g))

    h = 1e-6
    G_fd = np.array([(U(q + h * e) - U(q - h * e)) / (2 * h) for e in np.eye(3)])
    np.testing.assert_allclose(t.G, G_fd, rtol=0, atol=1e-8)


@pytest.mark.parametrize("q,dq", ARM_STATES)
def test_jacobian_and_jdot_match_finite_differences(q, dq):
    # J = d ee / dq (central differences, h = 1e-6, tol 1e-9 abs);
    # Jdot dq = d/dt [J(q + t dq) dq] at t = 0 (central, h = 1e-6, tol 1e-8 abs).
    t = arm_terms(q, dq, BASE, LINKS)
    h = 1e-6
    J_fd = np.column_stack([(arm_fk(q + h * e, BASE, LINKS) - arm_fk(q - h * e, BASE, LINKS))
                            / (2 * h) for e in np.eye(3)])
    np.testing.assert_allclose(t.J, J_fd, rtol=0, atol=1e-9)
    Jp = arm_terms(q + h * dq, dq, BASE, LINKS).J
    Jm = arm_terms(q - h * dq, dq, BASE, LINKS).J
    np.testing.assert_allclose(t.Jdot_dq, (Jp - Jm) @ dq / (2 * h), rtol=0, atol=1e-8)
    np.testing.assert_allclose(t.ee, arm_fk(q, BASE, LINKS), rtol=0, atol=1e-15)


def test_tip_wrench_enters_as_J_transpose():
    # RNEA with a tip wrench F must add J^T F exactly (tol 1e-13 abs)
    q, dq = ARM_STATES[0]
    F = np.array([3.0, -2.0, 0.7])
    t = arm_terms(q, dq, BASE, LINKS, [0.0, -G0])
    tau0, _, _ = rnea(q, dq, np.zeros(3), BASE, LINKS, [0.0, -G0])
    tau1, _, _ = rnea(q, dq, np.zeros(3), BASE, LINKS, [0.0, -G0], F)
    np.testing.assert_allclose(tau1 - tau0, t.J.T @ F, rtol=0, atol=1e-13)
    np.testing.assert_allclose(tau0, t.c + t.G, rtol=0, atol=1e-13)


def test_one_link_pendulum_textbook():
    # Textbook pendulum, phi = btheta + q measured CCW from world x, gravity (0, -g0):
    #   I_joint q'' + m c g0 cos(phi) = tau,  I_joint = I_c + m c^2  (tol 1e-13 abs)
    m, l, c, Ic = 2.0, 0.7, 0.3, 0.05
    links = np.array([[l, m, c, Ic]])
    base = np.array([0.1, -0.2, 0.4])
    for q, ddq in ((0.3, -1.2), (2.5, 0.7), (-1.0, 3.0)):
        tau, _, _ = rnea([q], [0.9], [ddq], base, links, [0.0, -G0])
        phi = base[2] + q
        expected = (Ic + m * c * c) * ddq + m * c * G0 * np.cos(phi)
        assert tau[0] == pytest.approx(expected, abs=1e-13)
        t = arm_terms([q], [0.9], base, links, [0.0, -G0])
        assert t.M[0, 0] == pytest.approx(Ic + m * c * c, abs=1e-15)
        assert t.c[0] == pytest.approx(0.0, abs=1e-15)


def test_two_link_textbook_spong():
    # Spong, Hutchinson & Vidyasagar, "Robot Modeling and Control", 2-link planar arm:
    #  M11 = m1 c1^2 + m2 (l1^2 + c2^2 + 2 l1 c2 cos q2) + I1 + I2,
    #  M12 = m2 (c2^2 + l1 c2 cos q2) + I2, M22 = m2 c2^2 + I2,
    #  h = -m2 l1 c2 sin q2, c = [h (2 dq1 dq2 + dq2^2), -h dq1^2],
    #  G = [(m1 c1 + m2 l1) g0 cos q1 + m2 c2 g0 cos(q1+q2), m2 c2 g0 cos(q1+q2)].
    # (base angle 0, gravity (0, -g0)); tol 1e-13 abs.
    l1, m1, c1, I1 = 0.5, 2.0, 0.2, 0.03
    l2, m2, c2, I2 = 0.4, 1.2, 0.25, 0.02
    links = np.array([[l1, m1, c1, I1], [l2, m2, c2, I2]])
    q = np.array([0.4, -1.1])
    dq = np.array([0.8, -1.5])
    t = arm_terms(q, dq, [0.0, 0.0, 0.0], links, [0.0, -G0])
    C2 = np.cos(q[1])
    M = np.array([[m1 * c1**2 + m2 * (l1**2 + c2**2 + 2 * l1 * c2 * C2) + I1 + I2,
                   m2 * (c2**2 + l1 * c2 * C2) + I2],
                  [m2 * (c2**2 + l1 * c2 * C2) + I2, m2 * c2**2 + I2]])
    h = -m2 * l1 * c2 * np.sin(q[1])
    cc = np.array([h * (2 * dq[0] * dq[1] + dq[1] ** 2), -h * dq[0] ** 2])
    c12 = np.cos(q[0] + q[1])
    G = np.array([(m1 * c1 + m2 * l1) * G0 * np.cos(q[0]) + m2 * c2 * G0 * c12,
                  m2 * c2 * G0 * c12])
    np.testing.assert_allclose(t.M, M, rtol=0, atol=1e-13)
    np.testing.assert_allclose(t.c, cc, rtol=0, atol=1e-13)
    np.testing.assert_allclose(t.G, G, rtol=0, atol=1e-13)


# ------------------------------------------------------------ closed chain
def test_nominal_closure_and_object_pose():
    # Newton solve converges (tol 1e-13 in dependent_newton); object at (0, 0.45, 0)
    np.testing.assert_allclose(object_pose(Q_A0, KIN), [0.0, 0.45, 0.0], atol=1e-13)
    assert np.abs(closure_residual(Q_A0, Q_B0, KIN)).max() < 1e-12
    # mirror symmetry of the chosen scenario: q_b = -q_a (tol 1e-12)
    np.testing.assert_allclose(Q_B0, -Q_A0, atol=1e-12)
    # a perturbation of q_b shows up to first order as J_b dq_b (tol 1e-9)
    _, arms = unpack_kin(KIN)
    lb = np.column_stack([arms[1]["lengths"], np.zeros((3, 3))])
    Jb = arm_terms(Q_B0, np.zeros(3), arms[1]["base"], lb).J
    dqb = np.array([1.0, -2.0, 0.5]) * 1e-6
    r = closure_residual(Q_A0, Q_B0 + dqb, KIN) - closure_residual(Q_A0, Q_B0 - dqb, KIN)
    np.testing.assert_allclose(r / 2, Jb @ dqb, rtol=0, atol=1e-15)


@pytest.mark.parametrize("state", STATES)
def test_forward_dynamics_satisfies_its_equations(state):
    q_a, dq_a, q_b, dq_b, tau, d_t, d_o = state
    out = forward_dynamics(q_a, dq_a, q_b, dq_b, tau, d_t, d_o, KIN, THETA)
    g, arms = unpack_kin(KIN)
    la, lb, m_o, I_o = unpack_theta(THETA, KIN)
    ta = arm_terms(q_a, dq_a, arms[0]["base"], la, g)
    tb = arm_terms(q_b, dq_b, arms[1]["base"], lb, g)
    phi = out["x_o"][2]
    Da, ra = grasp_matrix(phi, arms[0]["grasp"])
    Db, rb = grasp_matrix(phi, arms[1]["grasp"])
    dx, ddx = out["dx_o"], out["ddx_o"]
    Fa, Fb = out["F"]
    assert np.abs(out["velocity_residual"]).max() < 1e-12
    # acceleration constraint J_i ddq_i + Jdot_i dq_i = D_i ddx_o + Ddot_i dx_o (tol 1e-12)
    w2 = dx[2] ** 2
    for t, ddq, D, r in ((ta, out["ddq_a"], Da, ra), (tb, out["ddq_b"], Db, rb)):
        lhs = t.J @ ddq + t.Jdot_dq
        rhs = D @ ddx + np.array([-w2 * r[0], -w2 * r[1], 0.0])
        np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-12)
    # Newton-Euler for the object about its COM (tol 1e-10 abs, forces ~1e2 N)
    Fo = Da.T @ Fa + Db.T @ Fb
    lhs = np.array([m_o * ddx[0], m_o * ddx[1], I_o * ddx[2]]) - m_o * np.array([*g, 0.0]) + d_o
    np.testing.assert_allclose(lhs, Fo, rtol=0, atol=1e-10)
    # moment about the COM written out: r x f + mz for each arm
    mz = sum(r[0] * F[1] - r[1] * F[0] + F[2] for r, F in ((ra, Fa), (rb, Fb)))
    assert I_o * ddx[2] + d_o[2] == pytest.approx(mz, abs=1e-10)
    # arm equations through the independent RNEA path (M from RNEA, J^T F via tip wrench)
    for q, dq, ddq, F, base, links, tq, dd in (
            (q_a, dq_a, out["ddq_a"], Fa, arms[0]["base"], la, tau[:3], d_t[:3]),
            (q_b, dq_b, out["ddq_b"], Fb, arms[1]["base"], lb, tau[3:], d_t[3:])):
        tau_id, _, _ = rnea(q, dq, ddq, base, links, g, F)
        np.testing.assert_allclose(tau_id + dd, tq, rtol=0, atol=1e-10)
    # internal-force decomposition F = D+^T F_o + P f (tol 1e-10)
    Rt = np.eye(3)
    Rt[:2, :2] = [[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]]
    Dp = 0.5 * np.hstack([np.linalg.inv(Da), np.linalg.inv(Db)])
    P = np.vstack([np.linalg.inv(Da).T @ Rt, -np.linalg.inv(Db).T @ Rt])
    np.testing.assert_allclose(Dp.T @ Fo + P @ out["f"], np.concatenate([Fa, Fb]),
                               rtol=0, atol=1e-10)


@pytest.mark.parametrize("state", STATES[:3])
def test_accelerations_match_kinematics_of_the_closure(state):
    # Independent of the solve: along q_i(t) = q_i + t dq_i + t^2/2 ddq_i the closure residual
    # has zero second derivative, and d^2/dt^2 object_pose = ddx_o.
    # Fourth-order central second difference, h = 1e-3 s (truncation ~h^4, roundoff
    # ~1e-16/h^2 ~ 1e-10): tol 1e-8 abs.
    q_a, dq_a, q_b, dq_b, tau, d_t, d_o = state
    out = forward_dynamics(q_a, dq_a, q_b, dq_b, tau, d_t, d_o, KIN, THETA)

    def path(t):
        return (q_a + t * dq_a + 0.5 * t * t * out["ddq_a"],
                q_b + t * dq_b + 0.5 * t * t * out["ddq_b"])

    h = 1e-3
    w = np.array([-1.0, 16.0, -30.0, 16.0, -1.0]) / (12 * h * h)
    ts = h * np.arange(-2, 3)
    r = np.array([closure_residual(*path(t), KIN) for t in ts])
    np.testing.assert_allclose(w @ r, 0.0, atol=1e-8)
    x = np.array([object_pose(path(t)[0], KIN) for t in ts])
    np.testing.assert_allclose(w @ x, out["ddx_o"], atol=1e-8)


def _rhs(s, tau, d_t, d_o):
    out = forward_dynamics(s[0:3], s[6:9], s[3:6], s[9:12], tau, d_t, d_o, KIN, THETA)
    return np.concatenate([s[6:12], out["ddq_a"], out["ddq_b"]])


def _E(s):
    T, U = energy(s[0:3], s[6:9], s[3:6], s[9:12], KIN, THETA)
    return T + U


@pytest.mark.parametrize("state", STATES)
def test_power_balance(state):
    # dE/dt along the flow (directional derivative of E(s) along ds = f(s), fourth-order
    # central difference with h = 1e-4 s: truncation ~h^4, roundoff ~1e-16 E/h ~ 1e-10) equals
    # dq_a^T (tau_a - d_a) + dq_b^T (tau_b - d_b) - dx_o^T d_o.  Tol 1e-7 abs (powers ~10 W).
    q_a, dq_a, q_b, dq_b, tau, d_t, d_o = state
    s = np.concatenate([q_a, q_b, dq_a, dq_b])
    ds = _rhs(s, tau, d_t, d_o)
    h = 1e-4
    dE = (-_E(s + 2 * h * ds) + 8 * _E(s + h * ds) - 8 * _E(s - h * ds)
          + _E(s - 2 * h * ds)) / (12 * h)
    out = forward_dynamics(q_a, dq_a, q_b, dq_b, tau, d_t, d_o, KIN, THETA)
    P = power(dq_a, dq_b, out["dx_o"], tau, d_t, d_o)
    assert abs(P) > 0.1  # non-trivial
    assert dE == pytest.approx(P, abs=1e-8)


def test_energy_kinetic_matches_mass_matrices():
    # energy() sums link kinetic energies directly; compare with 1/2 dq^T M dq (tol 1e-13)
    q_a, dq_a, q_b, dq_b = STATES[0][:4]
    g, arms = unpack_kin(KIN)
    la, lb, m_o, I_o = unpack_theta(THETA, KIN)
    Ma = arm_terms(q_a, dq_a, arms[0]["base"], la).M
    Mb = arm_terms(q_b, dq_b, arms[1]["base"], lb).M
    out = forward_dynamics(q_a, dq_a, q_b, dq_b, np.zeros(6), np.zeros(6), np.zeros(3),
                           KIN, THETA)
    dx = out["dx_o"]
    T_expected = 0.5 * (dq_a @ Ma @ dq_a + dq_b @ Mb @ dq_b
                        + m_o * dx[:2] @ dx[:2] + I_o * dx[2] ** 2)
    T, _ = energy(q_a, dq_a, q_b, dq_b, KIN, THETA)
    assert T == pytest.approx(T_expected, abs=1e-13)


def _rk4_energy_drift(s, dt, n):
    z6, z3 = np.zeros(6), np.zeros(3)
    E0 = _E(s)
    for _ in range(n):
        s = rk4_step(lambda x: _rhs(x, z6, z6, z3), s, dt)
    return _E(s) - E0, s


def test_free_motion_conserves_energy_rk4():
    # Unforced closed chain under gravity (it falls), RK4 in full coordinates (q_a, q_b),
    # no constraint stabilisation, 0.2 s.  Measured: drift 1.3e-8 J at dt = 1e-3 s and
    # 7.9e-10 J at dt = 5e-4 s on E ~ 97 J (ratio 16 = RK4's order 4, so the drift is
    # integration error, not a model error).  Asserted: |drift| < 1e-7 J at dt = 1e-3,
    # halving dt reduces it by > 10, closure drift < 1e-10.
    q_a, dq_a, q_b, dq_b = STATES[2][:4]
    s0 = np.concatenate([q_a, q_b, dq_a, dq_b])
    d1, s1 = _rk4_energy_drift(s0, 1e-3, 200)
    d2, _ = _rk4_energy_drift(s0, 5e-4, 400)
    assert np.linalg.norm(s1[6:12] - s0[6:12]) > 1.0  # it moved
    assert abs(d1) < 1e-7
    assert abs(d1) > 10 * abs(d2)
    assert np.abs(closure_residual(s1[0:3], s1[3:6], KIN)).max() < 1e-10
