"""The spatial closed chain of two 6-joint arms and one object (eq. 16 of the paper, corrected).

Arm a's joints q are the independent coordinates; arm b's joints q_c are an INPUT (the runtime
carries them and corrects them by Newton on ``closure_residual``), so no expression here
solves the closure. Every formula below holds on the closure manifold.

- ẋ_o = V q̇ with V = D_a⁻¹J_a (= A T); T = [I; T₁], T₁ = J_b⁻¹D_bV (eq. 5 corrected: ẋ = J_t q̇_t).
- A = D⁺J_t, D⁺ = ½[D_a⁻¹, D_b⁻¹].
- H = M̄T, N = M̄Ṫ + C_tT + AᵀM_oȦT + AᵀC_oAT, G = AᵀG_o + G_t (the paper's "G_o + G_t" does not
  type-check; C_o ≠ 0 in 3-D), Bᵀ = J_tᵀP, E = TᵀH. With AT = V, ȦT + AṪ = V̇, so
  N = [0; M_bṪ₁] + [C_a; C_bT₁] + Aᵀ(M_oV̇ + C_oV) needs neither Ȧ nor M̄.
- Ṫ₁ and V̇ come from differentiating the identities D_aV = J_a and J_bT₁ = D_bV along the
  motion (D depends on the object's orientation: the paper's eq. 7 leaves Ḋ out):
  V̇ = D_a⁻¹(J̇_a − Ḋ_aV),  Ṫ₁ = J_b⁻¹(Ḋ_bV + D_bV̇ − J̇_bT₁).
"""

import casadi as ca

from . import spatial_object as so
from .closed_chain import Symbols
from .spatial_arm import N_LINK_PARAMETERS, Placement, SpatialArm

__all__ = ["ARMS", "N_JOINTS", "TASK_DIM", "PLACEMENT_KEYS", "kin_names", "theta_names",
           "validate_description", "spatial_symbols", "SpatialClosedChain", "rotation_error",
           "pose_error_jacobian", "arm_from_vectors", "spd_solve", "N_ORIGINS", "kin_fixed", "folded_kin"]

ARMS = ("a", "b")
N_JOINTS = 6
TASK_DIM = 6
PLACEMENT_KEYS = ("x", "y", "z", "R00", "R01", "R02", "R10", "R11", "R12", "R20", "R21", "R22")
_PARTS = ("base",) + tuple(f"joint{k}" for k in range(1, N_JOINTS + 1)) + ("tip", "grasp")
#: Values of an arm's optional "origins" in a description: joint1..6 and tip placements (12 each),
#: its URDF chain's own geometry, folded into the kernels as constants (``folded_kin``).
N_ORIGINS = 12 * (N_JOINTS + 1)
_LINK_KEYS = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
_OBJECT_KEYS = ("m", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


def kin_names():
    """The 219 kin names of spatial_layout.md, in order."""
    return ("gravity_x", "gravity_y", "gravity_z") + tuple(
        f"{tag}.{part}.{key}" for tag in ARMS for part in _PARTS for key in PLACEMENT_KEYS)


def theta_names():
    """The 127 Θ names of spatial_layout.md, in order."""
    return tuple(f"{tag}.link{k}.{key}" for tag in ARMS for k in range(1, N_JOINTS + 1)
                 for key in _LINK_KEYS) + tuple(f"object.{key}" for key in _OBJECT_KEYS)


def validate_description(description):
    """Check a spatial description (spatial_layout.md) and return its two joint lists.

    Raises
    ------
    ValueError
        naming the arm and joint and what was expected.
    """
    if not isinstance(description, dict) or description.get("kind") != "spatial":
        raise ValueError("description: expected a dict with kind = 'spatial'")
    if description.get("task_dim") != TASK_DIM:
        raise ValueError(f"description: task_dim must be {TASK_DIM}, got {description.get('task_dim')!r}")
    arms = description.get("arms")
    if not isinstance(arms, (list, tuple)) or len(arms) != 2:
        raise ValueError("description: expected 'arms' with exactly two entries (arm a, then arm b)")
    out = []
    for tag, arm in zip(ARMS, arms):
        where = f"description arm {tag} ({arm.get('urdf', '?')})"
        if arm.get("tag") != tag:
            raise ValueError(f"{where}: expected tag {tag!r}, got {arm.get('tag')!r}")
        joints = arm.get("joints")
        if not isinstance(joints, (list, tuple)) or len(joints) != N_JOINTS:
            raise ValueError(f"{where}: expected {N_JOINTS} moving joints, got "
                             f"{len(joints) if isinstance(joints, (list, tuple)) else joints!r}")
        clean = []
        for joint in joints:
            name = joint.get("name", "?")
            if joint.get("type") not in ("revolute", "prismatic"):
                raise ValueError(f"{where}, joint {name!r}: type must be 'revolute' or 'prismatic', "
                                 f"got {joint.get('type')!r}")
            axis = [float(x) for x in joint.get("axis", ())]
            norm = sum(x * x for x in axis) ** 0.5
            if len(axis) != 3 or abs(norm - 1.0) > 1e-9:
                raise ValueError(f"{where}, joint {name!r}: axis must be a unit 3-vector, "
                                 f"got {joint.get('axis')!r}")
            clean.append({"name": name, "type": joint["type"], "axis": axis})
        origins = arm.get("origins")
        if origins is not None and (not isinstance(origins, (list, tuple)) or len(origins) != N_ORIGINS
                                    or not all(isinstance(v, (int, float)) and abs(v) < float("inf")
                                               for v in origins)):
            raise ValueError(f"{where}: 'origins' must be {N_ORIGINS} finite numbers (joint1..6 and tip "
                             f"placements, 12 each), got {origins!r:.80}")
        out.append(clean)
    return out


def kin_fixed(description):
    """The 219 kin values the description folds into the kernels (its arms' "origins"), None
    where kin stays an input; None if nothing is folded."""
    validate_description(description)
    fixed = [None] * len(kin_names())
    block = 12 * len(_PARTS)
    for i, arm in enumerate(description["arms"]):
        if arm.get("origins") is not None:
            start = 3 + block * i + 12    # after gravity, the arms before and this arm's base
            fixed[start:start + N_ORIGINS] = [float(v) for v in arm["origins"]]
    return fixed if any(v is not None for v in fixed) else None


def folded_kin(description, kin):
    """``kin`` (SX 219) with the entries ``kin_fixed`` gives replaced by those constants: CasADi
    then drops every product with a structural zero or one of the URDF geometry (about a third
    of the instructions of two UR5s). The kernels keep kin as an input; the runtime refuses a kin
    whose folded entries differ (checks.c)."""
    fixed = kin_fixed(description)
    if fixed is None:
        return kin
    return ca.vertcat(*[kin[k] if v is None else ca.SX(v) for k, v in enumerate(fixed)])


def spatial_symbols():
    """The SX inputs of a spatial model's functions (contract names and sizes)."""
    return Symbols.create(N_JOINTS, len(kin_names()), len(theta_names()))


def arm_from_vectors(joints, kin_block, inertial):
    """(SpatialArm, grasp Placement) of one arm from its 108-entry kin block (base, joint1..6,
    tip, grasp; 12 entries each) and its 60 inertial parameters."""
    blocks = [Placement.from_vector(kin_block[12 * i:12 * (i + 1)]) for i in range(len(_PARTS))]
    arm = SpatialArm(joints, base=blocks[0], placements=blocks[1:1 + N_JOINTS], tip=blocks[1 + N_JOINTS],
                     inertial=inertial)
    return arm, blocks[-1]


def rotation_error(target, rotation):
    """vee(½(R_tᵀR − RᵀR_t)) rotated to world axes by R_t (rad): for R = R_t exp([δ]×),
    ≈ R_t δ, the rotation vector from the target to R in world axes."""
    s = 0.5 * (target.T @ rotation - rotation.T @ target)
    return target @ ca.vertcat(s[2, 1], s[0, 2], s[1, 0])


def pose_error_jacobian(target, rotation, jac):
    """∂(position error, rotation_error(target, R))/∂q (6×n) for a tip with Jacobian ``jac``
    (target fixed): the position rows are J's, and with M = R_tᵀR, dR = [ω]×R,
    d rotation_error = R_t ½(tr(M)·1 − M) R_tᵀ ω."""
    m = target.T @ rotation
    k = 0.5 * (ca.trace(m) * ca.SX.eye(3) - m)
    return ca.vertcat(jac[0:3, :], target @ k @ target.T @ jac[3:6, :])


def spd_solve(matrix, rhs):
    """matrix⁻¹ rhs for a symmetric positive definite ``matrix`` (n×n SX; its lower triangle is
    read) by Cholesky, L Lᵀ = matrix, and two triangular solves: no pivoting is needed for an SPD
    matrix, and it takes about a third of the instructions of ``ca.solve``'s QR (n = 6: 242
    against 664 for one right-hand side)."""
    n = matrix.shape[0]
    low = [[None] * n for _ in range(n)]
    for j in range(n):
        acc = matrix[j, j]
        for k in range(j):
            acc = acc - low[j][k] * low[j][k]
        low[j][j] = ca.sqrt(acc)
        inverse = 1 / low[j][j]
        for i in range(j + 1, n):
            acc = matrix[i, j]
            for k in range(j):
                acc = acc - low[i][k] * low[j][k]
            low[i][j] = acc * inverse
    columns = []
    for c in range(rhs.shape[1]):
        y = [None] * n
        for i in range(n):
            acc = rhs[i, c]
            for k in range(i):
                acc = acc - low[i][k] * y[k]
            y[i] = acc / low[i][i]
        x = [None] * n
        for i in reversed(range(n)):
            acc = y[i]
            for k in range(i + 1, n):
                acc = acc - low[k][i] * x[k]
            x[i] = acc / low[i][i]
        columns.append(ca.vertcat(*x))
    return ca.horzcat(*columns)


def _arms(description, kin, theta):
    joints = validate_description(description)
    block = 12 * len(_PARTS)
    links = N_LINK_PARAMETERS * N_JOINTS
    return [arm_from_vectors(joints[i], kin[3 + block * i:3 + block * (i + 1)],
                             theta[links * i:links * (i + 1)]) for i in range(2)]


class SpatialClosedChain:
    """Symbolic closed-chain model; attributes are SX expressions of ``Symbols``.

    Parameters
    ----------
    description : dict  the spatial description (spatial_layout.md)
    sym : Symbols
    """

    def __init__(self, description, sym):
        self.sym = sym
        kin = folded_kin(description, sym.kin)
        (arm_a, grasp_a), (arm_b, grasp_b) = _arms(description, kin, sym.theta)
        self.arms, self.grasps = (arm_a, arm_b), (grasp_a, grasp_b)
        self.gravity = kin[0:3]
        self.object = so.SpatialObject(sym.theta[-so.N_OBJECT_PARAMETERS:])
        q, qc, dq = sym.q, sym.qc, sym.dq
        self.qt = ca.vertcat(q, qc)

        # kinematics; the object pose from arm a: pose(tip_a) · grasp_a⁻¹
        self._fk = fk = (arm_a.forward_kinematics(q), arm_b.forward_kinematics(qc))
        self.tips = (fk[0][1], fk[1][1])
        tip_a = self.tips[0]
        self.rotation = tip_a.R @ grasp_a.R.T
        self.position = tip_a.p - self.rotation @ grasp_a.p
        self.radii = tuple(self.rotation @ g.p for g in self.grasps)
        target_rotation = self.rotation @ grasp_b.R
        target_position = self.position + self.radii[1]
        self.closure_residual = ca.vertcat(self.tips[1].p - target_position,
                                           rotation_error(target_rotation, self.tips[1].R))
        self.jac = tuple(arm.jacobian(qi, *f) for arm, qi, f in zip(self.arms, (q, qc), fk))
        self.closure_jacobian = pose_error_jacobian(target_rotation, self.tips[1].R, self.jac[1])

        # velocity maps
        self.D = tuple(so.grasp_matrix(r) for r in self.radii)
        self.Dinv = tuple(so.grasp_matrix_inverse(r) for r in self.radii)
        self.V = self.Dinv[0] @ self.jac[0]                 # ẋ_o = V q̇
        self.T1 = ca.solve(self.jac[1], self.D[1] @ self.V)
        self.T = ca.vertcat(ca.SX.eye(N_JOINTS), self.T1)
        self.dqc = self.T1 @ dq
        self.twist = self.V @ dq
        self.omega = self.twist[3:6]
        self.Jt = ca.diagcat(*self.jac)
        self.A = so.generalized_inverse(self.radii) @ self.Jt
        self.P = so.internal_basis(self.rotation, self.radii)
        self.Pplus = so.internal_projector(self.rotation, self.radii)
        self.Bt = self.Jt.T @ self.P

        # the parts' dynamics
        self.Ma, self.Mb = arm_a.mass_matrix(q), arm_b.mass_matrix(qc)
        self.Mo = self.object.mass_matrix(self.rotation)
        self.Go = self.object.gravity(self.gravity)
        self.Gt = ca.vertcat(arm_a.gravity_torque(q, self.gravity), arm_b.gravity_torque(qc, self.gravity))
        self.G = self.A.T @ self.Go + self.Gt
        self.E = self.Ma + self.T1.T @ self.Mb @ self.T1 + self.V.T @ self.Mo @ self.V

    # ------------------------------------------------------------------ rates
    def _jdot_matrix(self, i):
        """J̇_i (6×n) along the motion (arm b moves at q̇_c = T₁q̇)."""
        qi, rate = ((self.sym.q, self.sym.dq), (self.sym.qc, self.dqc))[i]
        return self.arms[i].jacobian_rate_matrix(qi, rate, *self._fk[i])

    def _jdot(self, i, w):
        """J̇_i w (6)."""
        return self._jdot_matrix(i) @ w

    def _ddot(self, i, x):
        """Ḋ_i x (6) for a twist x."""
        return so.grasp_matrix_rate(self.radii[i], self.omega) @ x

    def motion_rates(self, w):
        """(Ṫ₁w, V̇w) for an n-vector w (module docstring), with no derivative of a solve."""
        vw, t1w = self.V @ w, self.T1 @ w
        vdot_w = self.Dinv[0] @ (self._jdot(0, w) - self._ddot(0, vw))
        t1dot_w = ca.solve(self.jac[1], self._ddot(1, vw) + self.D[1] @ vdot_w - self._jdot(1, t1w))
        return t1dot_w, vdot_w

    def motion_rate_matrices(self):
        """(Ṫ₁, V̇) as n×n matrices, column j = motion_rates(e_j)."""
        n = N_JOINTS
        jdot = [self._jdot_matrix(i) for i in range(2)]
        ddot = [so.grasp_matrix_rate(r, self.omega) for r in self.radii]
        vdot = self.Dinv[0] @ (jdot[0] - ddot[0] @ self.V)
        t1dot = ca.solve(self.jac[1], ddot[1] @ self.V + self.D[1] @ vdot - jdot[1] @ self.T1)
        return t1dot, vdot

    # ------------------------------------------------------------------ model terms
    def terms(self):
        """dict of H (2n×n), N (2n×n), Tdot (2n×n) and the parts they are made of."""
        n = N_JOINTS
        t1dot, vdot = self.motion_rate_matrices()
        ca_, cb = self.arms[0].coriolis_matrix(self.sym.q, self.sym.dq), \
            self.arms[1].coriolis_matrix(self.sym.qc, self.dqc)
        co = self.object.coriolis_matrix(self.rotation, self.omega)
        h = ca.vertcat(self.Ma, self.Mb @ self.T1) + self.A.T @ (self.Mo @ self.V)
        nn = ca.vertcat(ca_, self.Mb @ t1dot + cb @ self.T1) + self.A.T @ (self.Mo @ vdot + co @ self.V)
        tdot = ca.vertcat(ca.SX.zeros(n, n), t1dot)
        return {"H": h, "N": nn, "Tdot": tdot}

    def inverse_dynamics(self, dqr, ddqr):
        """H q̈_r + N q̇_r + G (2n) without forming H or N: one Slotine–Li Newton–Euler pass per
        arm (reference velocity Tq̇_r, reference acceleration Tq̈_r + Ṫq̇_r) plus
        Aᵀ(M_o(Vq̈_r + V̇q̇_r) + C_o(ω) V q̇_r + G_o)."""
        q, qc, dq, g = self.sym.q, self.sym.qc, self.sym.dq, self.gravity
        t1dot_w, vdot_w = self.motion_rates(dqr)
        tau_a = self.arms[0].slotine_li(q, dq, dqr, ddqr, g)
        tau_b = self.arms[1].slotine_li(qc, self.dqc, self.T1 @ dqr, self.T1 @ ddqr + t1dot_w, g)
        wrench = (self.Mo @ (self.V @ ddqr + vdot_w)
                  + self.object.coriolis(self.rotation, self.omega, self.V @ dqr) + self.Go)
        return ca.vertcat(tau_a, tau_b) + self.A.T @ wrench

    def regressor(self, dqr, ddqr):
        """W (2n×p) with W Θ = H q̈_r + N q̇_r + G (the dynamics are linear in Θ)."""
        return ca.jacobian(self.inverse_dynamics(dqr, ddqr), self.sym.theta)

    def forward_dynamics(self, tau, d_t, d_o):
        """q̈ (n), f (6), F (12), ∂q̈/∂τ (n×2n) of the plant.

        q̈ = E⁻¹Tᵀ(τ − d_t − N q̇ − G + Aᵀd_o) (E = TᵀH is SPD: solved by Cholesky): TᵀBᵀ = 0
        removes the internal wrench. d_o is a
        wrench applied to the object (SPATIAL.md: m v̇ − m g = f_a + f_b + d_o). Written per
        part (Tᵀx = x_a + T₁ᵀx_b, TᵀAᵀ = Vᵀ), with N q̇ from Newton–Euler passes at
        q̈ = 0 (arm b at q̈_c = Ṫ₁q̇). Each arm's equation then gives its grasp wrench,
        J_iᵀF_i = τ_i − d_i − M_iq̈_i − C_iq̇_i − G_i, and f = P⁺F.
        """
        n = N_JOINTS
        r_a, r_b, rhs = self._reduced_rhs(tau, d_t, d_o)
        tt = ca.horzcat(ca.SX.eye(n), self.T1.T)
        solved = spd_solve(self.E, ca.horzcat(rhs, tt))
        ddq, ddq_dtau = solved[:, 0], solved[:, 1:]
        rest_a = r_a - self.Ma @ ddq
        rest_b = r_b - self.Mb @ (self.T1 @ ddq)
        grasp_wrench = ca.vertcat(ca.solve(self.jac[0].T, rest_a), ca.solve(self.jac[1].T, rest_b))
        return ddq, self.Pplus @ grasp_wrench, grasp_wrench, ddq_dtau

    def joint_accelerations(self, tau, d_t, d_o):
        """q̈ (n) alone (the plant's right-hand side)."""
        return spd_solve(self.E, self._reduced_rhs(tau, d_t, d_o)[2])

    def _reduced_rhs(self, tau, d_t, d_o):
        """(r_a, r_b, Tᵀ(τ − d − N q̇ − G)) with r_i = τ_i − d_i − (arm i's Newton–Euler at q̈_r = 0,
        arm b at q̈_c = Ṫ₁q̇)."""
        n = N_JOINTS
        q, qc, dq, g = self.sym.q, self.sym.qc, self.sym.dq, self.gravity
        qc0, xo0 = self.motion_rates(dq)
        r_a = tau[:n] - d_t[:n] - self.arms[0].inverse_dynamics(q, dq, ca.DM.zeros(n), g)
        r_b = tau[n:] - d_t[n:] - self.arms[1].inverse_dynamics(qc, self.dqc, qc0, g)
        # the object's Newton–Euler at q̈ = 0, with d_o applied to it (SPATIAL.md's sign)
        wrench = self.Mo @ xo0 + self.object.coriolis(self.rotation, self.omega, self.twist) + self.Go - d_o
        return r_a, r_b, r_a + self.T1.T @ r_b - self.V.T @ wrench

    def energies(self):
        """Kinetic and potential energy of both arms and the object (J)."""
        kinetic, potential = self.object.energies(self.position, self.rotation, self.twist, self.gravity)
        for arm, qi, vi in zip(self.arms, (self.sym.q, self.sym.qc), (self.sym.dq, self.dqc)):
            k, p = arm.energies(qi, vi, self.gravity)
            kinetic, potential = kinetic + k, potential + p
        return kinetic, potential

    def closure_step(self):
        """(∂residual/∂q_c)⁻¹ residual: q_c ← q_c − step is Newton on the closure."""
        return ca.solve(self.closure_jacobian, self.closure_residual)

    def health(self):
        """[|det J_a|, |det J_b|] (m³ for six revolute joints): zero at a singular arm."""
        return ca.vertcat(*[ca.fabs(ca.det(j)) for j in self.jac])
