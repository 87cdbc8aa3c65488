"""The planar two-arm closed-chain dynamics, independent of the project's symbolic model.

Written from first principles with numpy only: planar recursive Newton-Euler
(RNEA) per arm for the velocity/gravity/tip-wrench terms, the Jacobian-sum
M = sum_k m_k Jv_k^T Jv_k + I_k Jw_k^T Jw_k for the mass matrix, the analytic
geometric Jacobian of the tip, and a full-coordinate Lagrange-multiplier solve
(15 unknowns) for the closed chain.  It shares no derivation with the
project's symbolic model: the tests check that model against it, and the
Pinocchio baseline of ``pycoop bench`` checks Pinocchio's per-arm terms
against it (:func:`pycoop.benchmarks.pinocchio_planar.pinocchio_check`).

Units: metres, radians, kilograms, seconds; forces in N, moments/torques in
N m, inertias in kg m^2, energies in J.

Conventions (docs/conventions.md, Planar):

* Arm ``base = [bx, by, btheta]`` is the pose of joint 1; joint angles are
  relative; absolute angle of link k is ``btheta + q1 + ... + qk``.
* Link k: length ``l``, mass ``m``, centre of mass ``c`` metres from its joint
  along the link x-axis, inertia ``I_c`` about its centre of mass.
* End-effector frame at the tip of the last link, x-axis along it.
* ``kin`` (24) = [gx, gy, arm a (11), arm b (11)], each arm
  [base_x, base_y, base_theta, grasp_x, grasp_y, cos(grasp_angle), sin(grasp_angle),
  elbow, l1, l2, l3]; :func:`unpack_kin` returns the grasp as [x, y, angle].
* ``theta`` (20) = arm a then arm b, links 1..3: [m, m c, I_c + m c^2],
  then the object [m_o, I_o].
* ``F_i = (fx, fy, mz)`` is the wrench arm i applies to the object at its
  grasp point (end-effector origin), world axes.
  Arm:    M q'' + C q' + G + J^T F + d = tau.
  Object: M_o x_o'' + G_o + d_o = D_a^T F_a + D_b^T F_b.
* Internal force (object frame): f = 1/2 Rt^T (D_a^T F_a - D_b^T F_b),
  Rt = blockdiag(R(phi), 1).
"""
from __future__ import annotations

from collections import namedtuple

import numpy as np

__all__ = [
    "ArmTerms",
    "wrap_angle",
    "pose_compose",
    "pose_inverse",
    "links_from_theta",
    "unpack_kin",
    "unpack_theta",
    "rnea",
    "link_kinematics",
    "arm_terms",
    "arm_fk",
    "object_pose",
    "grasp_matrix",
    "closure_residual",
    "dependent_newton",
    "ik_newton",
    "dependent_velocity",
    "object_velocity",
    "forward_dynamics",
    "energy",
    "power",
]


# --------------------------------------------------------------------------
# small planar helpers
# --------------------------------------------------------------------------
def wrap_angle(a):
    """Wrap angle(s) to the half-open interval (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), 2.0 * np.pi)


def _rot(phi):
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s], [s, c]])


def _cross(a, b):
    """z-component of the planar cross product a x b."""
    return a[0] * b[1] - a[1] * b[0]


def _perp(r):
    """e_z x r."""
    return np.array([-r[1], r[0]])


def pose_compose(p1, p2):
    """Planar pose composition p1 o p2 for poses (x, y, angle); angle not wrapped."""
    p1 = np.asarray(p1, dtype=float)
    p2 = np.asarray(p2, dtype=float)
    xy = p1[:2] + _rot(p1[2]) @ p2[:2]
    return np.array([xy[0], xy[1], p1[2] + p2[2]])


def pose_inverse(p):
    """Inverse of the planar pose p = (x, y, angle)."""
    p = np.asarray(p, dtype=float)
    xy = -_rot(-p[2]) @ p[:2]
    return np.array([xy[0], xy[1], -p[2]])


# --------------------------------------------------------------------------
# parameter unpacking
# --------------------------------------------------------------------------
def links_from_theta(lengths, theta_arm):
    """Link table from lengths and the arm's 9 inertial parameters.

    ``theta_arm`` = [m1, m1 c1, I1_joint, m2, ...].  Returns an (n, 4) array of
    rows [l, m, c, I_c] with c = (m c)/m (0 for a massless link) and
    I_c = I_joint - m c^2.
    """
    lengths = np.asarray(lengths, dtype=float)
    th = np.asarray(theta_arm, dtype=float).reshape(len(lengths), 3)
    rows = []
    for l, (m, mc, ij) in zip(lengths, th):
        c = mc / m if m != 0.0 else 0.0
        rows.append([l, m, c, ij - m * c * c])
    return np.array(rows)


def unpack_kin(kin):
    """Split the 24-vector ``kin``.

    Returns (g (2,), arms) where arms is a list of two dicts with keys
    'base' (3,), 'grasp' (3,) = [x, y, angle] (the angle from kin's cosine and
    sine by arctan2), 'elbow' (float), 'lengths' (3,).

    Raises
    ------
    ValueError
        if kin is not 24 long, or a grasp's (cos, sin) is off the unit circle
        by more than 1e-12 in c^2 + s^2 - 1.
    """
    kin = np.asarray(kin, dtype=float)
    if kin.shape != (24,):
        raise ValueError(f"kin must have length 24, got shape {kin.shape}")
    g = kin[0:2].copy()
    arms = []
    for i in range(2):
        k = kin[2 + 11 * i: 13 + 11 * i]
        c, s = k[5], k[6]
        if not abs(c * c + s * s - 1.0) <= 1e-12:
            raise ValueError(f"kin[{7 + 11 * i}:{9 + 11 * i}]: arm {i}'s grasp (cos, sin) = ({c}, {s}) "
                             "is not a unit vector")
        arms.append(dict(base=k[0:3].copy(), grasp=np.array([k[3], k[4], np.arctan2(s, c)]),
                         elbow=float(k[7]), lengths=k[8:11].copy()))
    return g, arms


def unpack_theta(theta, kin):
    """Split the 20-vector ``theta``.

    Returns (links_a (3, 4), links_b (3, 4), m_o, I_o); link rows are
    [l, m, c, I_c] (see :func:`links_from_theta`).
    """
    theta = np.asarray(theta, dtype=float)
    if theta.shape != (20,):
        raise ValueError("theta must have length 20")
    _, arms = unpack_kin(kin)
    la = links_from_theta(arms[0]["lengths"], theta[0:9])
    lb = links_from_theta(arms[1]["lengths"], theta[9:18])
    return la, lb, float(theta[18]), float(theta[19])


# --------------------------------------------------------------------------
# single serial arm (any number of links)
# --------------------------------------------------------------------------
def link_kinematics(q, base, links):
    """Joint positions, absolute link angles and COM positions.

    Returns (p_joint (n+1, 2) incl. the tip as last row, phi (n,), p_com (n, 2)).
    """
    q = np.asarray(q, dtype=float)
    base = np.asarray(base, dtype=float)
    links = np.asarray(links, dtype=float)
    n = len(q)
    pj = np.zeros((n + 1, 2))
    pc = np.zeros((n, 2))
    phi = base[2] + np.cumsum(q)
    pj[0] = base[:2]
    for k in range(n):
        u = np.array([np.cos(phi[k]), np.sin(phi[k])])
        pc[k] = pj[k] + links[k, 2] * u
        pj[k + 1] = pj[k] + links[k, 0] * u
    return pj, phi, pc


def arm_fk(q, base, links):
    """End-effector pose (x, y, angle) of the arm (angle not wrapped)."""
    pj, phi, _ = link_kinematics(q, base, links)
    return np.array([pj[-1, 0], pj[-1, 1], phi[-1]])


def _point_jacobian(pj, point, upto):
    """Linear (2, n) and angular (n,) Jacobian of a point rigidly on link ``upto``."""
    n = pj.shape[0] - 1
    Jv = np.zeros((2, n))
    Jw = np.zeros(n)
    for j in range(upto + 1):
        Jv[:, j] = _perp(point - pj[j])
        Jw[j] = 1.0
    return Jv, Jw


def rnea(q, dq, ddq, base, links, g, F_tip=None):
    """Planar recursive Newton-Euler inverse dynamics (world frame).

    Parameters
    ----------
    q, dq, ddq : (n,) joint angles [rad], rates [rad/s], accelerations [rad/s^2]
    base : (3,) pose of joint 1 [m, m, rad]
    links : (n, 4) rows [l m, m kg, c m, I_c kg m^2]
    g : (2,) acceleration of gravity [m/s^2]
    F_tip : (3,) wrench (fx, fy, mz) [N, N, N m] that the tip applies to the
        environment, world axes, at the tip point (default zero).

    Returns
    -------
    tau : (n,) joint torques [N m] = M ddq + C dq + G + J^T F_tip
    a_tip : (2,) linear acceleration of the tip [m/s^2]
    alpha_tip : float, angular acceleration of the last link [rad/s^2]
    """
    q = np.asarray(q, dtype=float)
    dq = np.asarray(dq, dtype=float)
    ddq = np.asarray(ddq, dtype=float)
    links = np.asarray(links, dtype=float)
    g = np.asarray(g, dtype=float)
    n = len(q)
    pj, phi, pc = link_kinematics(q, base, links)
    # forward recursion
    w = 0.0
    al = 0.0
    a_p = np.zeros(2)
    alph = np.zeros(n)
    a_c = np.zeros((n, 2))
    for k in range(n):
        w += dq[k]
        al += ddq[k]
        alph[k] = al
        rc = pc[k] - pj[k]
        rl = pj[k + 1] - pj[k]
        a_c[k] = a_p + al * _perp(rc) - w * w * rc
        a_p = a_p + al * _perp(rl) - w * w * rl
    a_tip = a_p
    # backward recursion: f_k, n_k = force / moment (about joint k) that link
    # k-1 applies to link k; f_{n+1}, n_{n+1} = what the tip applies outward.
    if F_tip is None:
        F_tip = np.zeros(3)
    F_tip = np.asarray(F_tip, dtype=float)
    f_next = F_tip[:2].copy()
    n_next = float(F_tip[2])
    tau = np.zeros(n)
    for k in range(n - 1, -1, -1):
        m, Ic = links[k, 1], links[k, 3]
        f_k = m * a_c[k] - m * g + f_next
        # moment balance about the COM
        n_k = (Ic * alph[k] + n_next
               - _cross(pj[k] - pc[k], f_k)
               + _cross(pj[k + 1] - pc[k], f_next))
        tau[k] = n_k
        f_next, n_next = f_k, n_k
    return tau, a_tip, float(alph[-1])


ArmTerms = namedtuple("ArmTerms", ["M", "c", "G", "J", "Jdot_dq", "ee"])
ArmTerms.__doc__ = """Dynamic terms of one serial arm at (q, dq).

M       (n, n) joint-space inertia [kg m^2]
c       (n,)   C(q, dq) dq, Coriolis/centrifugal torques [N m]
G       (n,)   dU/dq gravity torques [N m]
J       (3, n) geometric Jacobian of the end-effector, rows (vx, vy, omega)
Jdot_dq (3,)   Jdot dq [m/s^2, m/s^2, rad/s^2]
ee      (3,)   end-effector pose (x, y, angle) [m, m, rad], angle not wrapped
"""


def arm_terms(q, dq, base, links, g=(0.0, 0.0)):
    """Numeric dynamic terms of one planar serial arm.

    Parameters
    ----------
    q, dq : (n,) relative joint angles [rad] and rates [rad/s]
    base : (3,) pose [x, y, theta] of joint 1 [m, m, rad]
    links : (n, 4) rows [l, m, c, I_c] (length m, mass kg, COM distance m,
        inertia about COM kg m^2); see :func:`links_from_theta`.
    g : (2,) acceleration of gravity [m/s^2]

    Returns
    -------
    ArmTerms(M, c, G, J, Jdot_dq, ee) -- see :class:`ArmTerms`.
    M from the Jacobian sum, c and G from RNEA, J analytic, Jdot_dq from the
    forward RNEA recursion with ddq = 0.
    """
    q = np.asarray(q, dtype=float)
    dq = np.asarray(dq, dtype=float)
    links = np.asarray(links, dtype=float)
    n = len(q)
    pj, phi, pc = link_kinematics(q, base, links)
    M = np.zeros((n, n))
    for k in range(n):
        Jv, Jw = _point_jacobian(pj, pc[k], k)
        M += links[k, 1] * Jv.T @ Jv + links[k, 3] * np.outer(Jw, Jw)
    M = 0.5 * (M + M.T)
    zero = np.zeros(n)
    c, a_tip, alpha_tip = rnea(q, dq, zero, base, links, np.zeros(2))
    G, _, _ = rnea(q, zero, zero, base, links, g)
    Jv, Jw = _point_jacobian(pj, pj[-1], n - 1)
    J = np.vstack([Jv, Jw[None, :]])
    Jdot_dq = np.array([a_tip[0], a_tip[1], alpha_tip])
    ee = np.array([pj[-1, 0], pj[-1, 1], phi[-1]])
    return ArmTerms(M, c, G, J, Jdot_dq, ee)


# --------------------------------------------------------------------------
# closed chain
# --------------------------------------------------------------------------
def _arm_links_geometric(lengths):
    """Massless link table (kinematics only)."""
    lengths = np.asarray(lengths, dtype=float)
    return np.column_stack([lengths, np.zeros((len(lengths), 3))])


def object_pose(q_a, kin):
    """Object pose x_o = ee_a o grasp_a^-1 (x, y, phi) from arm a's joints."""
    _, arms = unpack_kin(kin)
    A = arms[0]
    ee_a = arm_fk(q_a, A["base"], _arm_links_geometric(A["lengths"]))
    return pose_compose(ee_a, pose_inverse(A["grasp"]))


def grasp_matrix(phi, grasp):
    """D_i (3, 3) with xdot_i = D_i xdot_o, and r = R(phi) grasp[:2] (2,)."""
    r = _rot(phi) @ np.asarray(grasp, dtype=float)[:2]
    D = np.array([[1.0, 0.0, -r[1]], [0.0, 1.0, r[0]], [0.0, 0.0, 1.0]])
    return D, r


def closure_residual(q_a, q_b, kin):
    """ee_b(q_b) - x_o o grasp_b with x_o = ee_a(q_a) o grasp_a^-1.

    Returns (3,) [m, m, rad]; the angle difference is wrapped to (-pi, pi].
    """
    _, arms = unpack_kin(kin)
    B = arms[1]
    x_o = object_pose(q_a, kin)
    target = pose_compose(x_o, B["grasp"])
    ee_b = arm_fk(q_b, B["base"], _arm_links_geometric(B["lengths"]))
    r = ee_b - target
    r[2] = wrap_angle(r[2])
    return r


def ik_newton(target, base, lengths, q_guess, tol=1e-13, max_iter=100):
    """Joint angles putting the end-effector at ``target`` (x, y, angle).

    Damped-free Newton iteration with the analytic geometric Jacobian (angle
    error wrapped).  Raises RuntimeError without convergence.  Returns (n,).
    """
    links = _arm_links_geometric(lengths)
    q = np.array(q_guess, dtype=float)
    target = np.asarray(target, dtype=float)
    for _ in range(max_iter):
        pj, phi, _ = link_kinematics(q, base, links)
        r = np.array([pj[-1, 0] - target[0], pj[-1, 1] - target[1],
                      wrap_angle(phi[-1] - target[2])])
        if np.max(np.abs(r)) < tol:
            return q
        Jv, Jw = _point_jacobian(pj, pj[-1], len(q) - 1)
        J = np.vstack([Jv, Jw[None, :]])
        step = np.linalg.solve(J, r)
        # limit the step to keep Newton in its basin
        s = np.max(np.abs(step))
        if s > 0.5:
            step *= 0.5 / s
        q = q - step
    raise RuntimeError("ik_newton did not converge")


def dependent_newton(q_a, q_b_guess, kin, tol=1e-13, max_iter=100):
    """Arm b's joints (3,) [rad] with closure_residual(q_a, q_b, kin) ~ 0.

    Newton iteration on closure_residual starting from ``q_b_guess``
    (the branch is whichever the guess converges to; ``elbow`` is ignored).
    Converges to max |residual| < tol or raises RuntimeError.
    """
    _, arms = unpack_kin(kin)
    B = arms[1]
    target = pose_compose(object_pose(q_a, kin), B["grasp"])
    return ik_newton(target, B["base"], B["lengths"], q_b_guess, tol, max_iter)


def object_velocity(q_a, dq_a, kin):
    """xdot_o = D_a^-1 J_a dq_a (3,) [m/s, m/s, rad/s]."""
    _, arms = unpack_kin(kin)
    A = arms[0]
    links = _arm_links_geometric(A["lengths"])
    t = arm_terms(q_a, dq_a, A["base"], links)
    phi = object_pose(q_a, kin)[2]
    Da, _ = grasp_matrix(phi, A["grasp"])
    return np.linalg.solve(Da, t.J @ np.asarray(dq_a, dtype=float))


def dependent_velocity(q_a, dq_a, q_b, kin):
    """Arm b's joint rates dq_b = J_b^-1 D_b xdot_o (3,) [rad/s] consistent with dq_a."""
    _, arms = unpack_kin(kin)
    B = arms[1]
    links = _arm_links_geometric(B["lengths"])
    Jb = arm_terms(q_b, np.zeros(3), B["base"], links).J
    phi = object_pose(q_a, kin)[2]
    Db, _ = grasp_matrix(phi, B["grasp"])
    return np.linalg.solve(Jb, Db @ object_velocity(q_a, dq_a, kin))


def forward_dynamics(q_a, dq_a, q_b, dq_b, tau, d_t, d_o, kin, theta):
    """Closed-chain forward dynamics by a full-coordinate multiplier solve.

    Unknowns z = [ddq_a, ddq_b, ddx_o, F_a, F_b] (15); equations
      M_a ddq_a + J_a^T F_a               = tau_a - c_a - G_a - d_a
      M_b ddq_b + J_b^T F_b               = tau_b - c_b - G_b - d_b
      M_o ddx_o - D_a^T F_a - D_b^T F_b   = -G_o - d_o
      J_i ddq_i - D_i ddx_o               = Ddot_i xdot_o - Jdot_i dq_i  (i = a, b)
    with xdot_o = D_a^-1 J_a dq_a.  The state should satisfy the position and
    velocity closure (see dependent_newton, dependent_velocity).

    Parameters
    ----------
    q_a, dq_a, q_b, dq_b : (3,) joint angles [rad] and rates [rad/s]
    tau, d_t : (6,) joint torques / joint disturbances [N m], arm a then b
    d_o : (3,) object disturbance (fx, fy, mz) [N, N, N m]
    kin : (24,), theta : (20,) -- see the module docstring.

    Returns
    -------
    dict with
      'ddq_a', 'ddq_b' (3,) [rad/s^2]; 'ddx_o' (3,) [m/s^2, m/s^2, rad/s^2];
      'F' (2, 3) wrenches applied to the object, row 0 = arm a [N, N, N m];
      'f' (3,) internal force in the object frame [N, N, N m];
      'x_o', 'dx_o' (3,) object pose and velocity (from arm a);
      'velocity_residual' (3,) J_b dq_b - D_b dx_o (should be ~0).
    """
    g, arms = unpack_kin(kin)
    la, lb, m_o, I_o = unpack_theta(theta, kin)
    tau = np.asarray(tau, dtype=float)
    d_t = np.asarray(d_t, dtype=float)
    d_o = np.asarray(d_o, dtype=float)
    q_a, dq_a, q_b, dq_b = (np.asarray(v, dtype=float) for v in (q_a, dq_a, q_b, dq_b))

    ta = arm_terms(q_a, dq_a, arms[0]["base"], la, g)
    tb = arm_terms(q_b, dq_b, arms[1]["base"], lb, g)
    x_o = pose_compose(ta.ee, pose_inverse(arms[0]["grasp"]))
    phi = x_o[2]
    Da, ra = grasp_matrix(phi, arms[0]["grasp"])
    Db, rb = grasp_matrix(phi, arms[1]["grasp"])
    dx_o = np.linalg.solve(Da, ta.J @ dq_a)
    w = dx_o[2]
    Ddot_a = np.array([-w * w * ra[0], -w * w * ra[1], 0.0])
    Ddot_b = np.array([-w * w * rb[0], -w * w * rb[1], 0.0])

    Mo = np.diag([m_o, m_o, I_o])
    Go = -m_o * np.array([g[0], g[1], 0.0])

    K = np.zeros((15, 15))
    rhs = np.zeros(15)
    # arm a
    K[0:3, 0:3] = ta.M
    K[0:3, 9:12] = ta.J.T
    rhs[0:3] = tau[0:3] - ta.c - ta.G - d_t[0:3]
    # arm b
    K[3:6, 3:6] = tb.M
    K[3:6, 12:15] = tb.J.T
    rhs[3:6] = tau[3:6] - tb.c - tb.G - d_t[3:6]
    # object
    K[6:9, 6:9] = Mo
    K[6:9, 9:12] = -Da.T
    K[6:9, 12:15] = -Db.T
    rhs[6:9] = -Go - d_o
    # acceleration constraints
    K[9:12, 0:3] = ta.J
    K[9:12, 6:9] = -Da
    rhs[9:12] = Ddot_a - ta.Jdot_dq
    K[12:15, 3:6] = tb.J
    K[12:15, 6:9] = -Db
    rhs[12:15] = Ddot_b - tb.Jdot_dq

    z = np.linalg.solve(K, rhs)
    Fa, Fb = z[9:12], z[12:15]
    Rt = np.eye(3)
    Rt[:2, :2] = _rot(phi)
    f = 0.5 * Rt.T @ (Da.T @ Fa - Db.T @ Fb)
    return dict(ddq_a=z[0:3], ddq_b=z[3:6], ddx_o=z[6:9],
                F=np.vstack([Fa, Fb]), f=f, x_o=x_o, dx_o=dx_o,
                velocity_residual=tb.J @ dq_b - Db @ dx_o)


def energy(q_a, dq_a, q_b, dq_b, kin, theta):
    """(kinetic, potential) [J] of both arms and the object.

    Kinetic energy summed link by link, 1/2 m |v_c|^2 + 1/2 I_c w^2 (not via
    M), plus 1/2 xdot_o^T M_o xdot_o with xdot_o from arm a.  Potential
    U = -sum m g . p_c over all links and the object (zero at the origin).
    """
    g, arms = unpack_kin(kin)
    la, lb, m_o, I_o = unpack_theta(theta, kin)
    T = 0.0
    U = 0.0
    for q, dq, arm, links in ((q_a, dq_a, arms[0], la), (q_b, dq_b, arms[1], lb)):
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        pj, phi, pc = link_kinematics(q, arm["base"], links)
        w = 0.0
        v_p = np.zeros(2)
        for k in range(len(q)):
            w += dq[k]
            v_c = v_p + w * _perp(pc[k] - pj[k])
            v_p = v_p + w * _perp(pj[k + 1] - pj[k])
            m, Ic = links[k, 1], links[k, 3]
            T += 0.5 * m * v_c @ v_c + 0.5 * Ic * w * w
            U -= m * g @ pc[k]
    x_o = object_pose(q_a, kin)
    dx_o = object_velocity(q_a, dq_a, kin)
    T += 0.5 * (m_o * dx_o[:2] @ dx_o[:2] + I_o * dx_o[2] ** 2)
    U -= m_o * g @ x_o[:2]
    return float(T), float(U)


def power(dq_a, dq_b, dx_o, tau, d_t, d_o):
    """Power [W] of the applied torques and disturbances.

    dE/dt = dq_a^T (tau_a - d_a) + dq_b^T (tau_b - d_b) - dx_o^T d_o
    (constraint wrenches do no net work).
    """
    dq = np.concatenate([np.asarray(dq_a, float), np.asarray(dq_b, float)])
    return float(dq @ (np.asarray(tau, float) - np.asarray(d_t, float))
                 - np.asarray(dx_o, float) @ np.asarray(d_o, float))
