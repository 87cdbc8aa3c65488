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

The closed-loop tick's kernels (forward dynamics, the plant's q̈, WΘ̂ and Wᵀs) never form an
Ṫ₁, V̇, J̇ or regressor matrix: the J̇w they need are the tips' accelerations of Newton–Euler
passes (``SpatialArm.tip_motion``), J_b is factored once (``spatial_linalg.QR``) for T₁, the
bias accelerations and F_b, and F_a comes from the object's equation (D_a⁻ᵀ in closed form).
The terms kernel keeps the matrix forms; tests hold the two to each other.
"""

import casadi as ca

from . import spatial_object as so
from .closed_chain import Symbols
from .spatial_arm import N_LINK_PARAMETERS, Placement, SpatialArm
from .spatial_linalg import QR, Cholesky, solve3

__all__ = ["ARMS", "N_JOINTS", "TASK_DIM", "PLACEMENT_KEYS", "kin_names", "theta_names",
           "validate_description", "spatial_symbols", "SpatialClosedChain", "rotation_error",
           "pose_error_jacobian", "pose_error_step", "rotation_alignment", "arm_from_vectors", "N_ORIGINS",
           "kin_fixed", "folded_kin"]

ARMS = ("a", "b")
N_JOINTS = 6
TASK_DIM = 6
PLACEMENT_KEYS = ("x", "y", "z", "R00", "R01", "R02", "R10", "R11", "R12", "R20", "R21", "R22")
_PARTS = ("base",) + tuple(f"joint{k}" for k in range(1, N_JOINTS + 1)) + ("tip", "grasp")
#: Values of an arm's optional "origins" in a description: joint1..6 and tip placements (12 each),
#: its URDF chain's own geometry, folded into the kernels as constants (``folded_kin``).
N_ORIGINS = 12 * (N_JOINTS + 1)
_LINK_KEYS = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
_OBJECT_KEYS = _LINK_KEYS


def kin_names():
    """The 219 kin names of docs/model-layout.md, in order."""
    return ("gravity_x", "gravity_y", "gravity_z") + tuple(
        f"{tag}.{part}.{key}" for tag in ARMS for part in _PARTS for key in PLACEMENT_KEYS)


def theta_names():
    """The 130 Θ names of docs/model-layout.md, in order."""
    return tuple(f"{tag}.link{k}.{key}" for tag in ARMS for k in range(1, N_JOINTS + 1)
                 for key in _LINK_KEYS) + tuple(f"object.{key}" for key in _OBJECT_KEYS)


def validate_description(description):
    """Check a spatial description (docs/model-layout.md) and return its two joint lists.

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


def pose_error_step(target, rotation, factored_jac, residual):
    """(∂residual/∂q)⁻¹ residual for the pose error (position error, ``rotation_error``) of a
    tip with Jacobian J, without factoring ∂residual/∂q = diag(1, R_tSR_tᵀ)J
    (``pose_error_jacobian``, S = ½(tr(M)·1 − M), M = R_tᵀR): J⁻¹(e_p, R_tS⁻¹R_tᵀe_r), with J's
    factorisation (``spatial_linalg.QR``) reused and S⁻¹ by ``spatial_linalg.solve3``."""
    m = target.T @ rotation
    half = 0.5 * (ca.trace(m) * ca.SX.eye(3) - m)
    moved = target @ solve3(half, target.T @ residual[3:6])
    return factored_jac.solve(ca.vertcat(residual[0:3], moved))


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


def rotation_alignment(target, rotation):
    """cos θ = (tr(R_tᵀR) − 1)/2 of the angle θ from the target to R: 1 at R = R_t, −1 at a half
    turn. ``rotation_error`` (|·| = sin θ) vanishes at both, so a zero residual is the wanted
    root only where this is positive."""
    return 0.5 * (ca.trace(target.T @ rotation) - 1)


def pose_error_jacobian(target, rotation, jac):
    """∂(position error, rotation_error(target, R))/∂q (6×n) for a tip with Jacobian ``jac``
    (target fixed): the position rows are J's, and with M = R_tᵀR, dR = [ω]×R,
    d rotation_error = R_t ½(tr(M)·1 − M) R_tᵀ ω."""
    m = target.T @ rotation
    k = 0.5 * (ca.trace(m) * ca.SX.eye(3) - m)
    return ca.vertcat(jac[0:3, :], target @ k @ target.T @ jac[3:6, :])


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
    description : dict  the spatial description (docs/model-layout.md)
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
        self.closure_alignment = rotation_alignment(target_rotation, self.tips[1].R)

        # velocity maps
        self.D = tuple(so.grasp_matrix(r) for r in self.radii)
        self.Dinv = tuple(so.grasp_matrix_inverse(r) for r in self.radii)
        # ẋ_o = V q̇, V = D_a⁻¹J_a: arm a's Jacobian of the object frame's origin (det V = det J_a);
        # D_bV, its Jacobian of grasp b's point p_o + r_b
        self.V = arm_a.jacobian(q, *fk[0], point=self.position)
        grasp_b_jacobian = arm_a.jacobian(q, *fk[0], point=self.position + self.radii[1])
        self.qr_b = QR(self.jac[1])                         # J_b, factored once for every solve
        self.T1 = self.qr_b.solve(grasp_b_jacobian)
        self.T = ca.vertcat(ca.SX.eye(N_JOINTS), self.T1)
        self.dqc = self.T1 @ dq
        self.twist = self.V @ dq
        self.omega = self.twist[3:6]
        self.Jt = ca.diagcat(*self.jac)
        self.A = 0.5 * ca.horzcat(self.V, self.Dinv[1] @ self.jac[1])     # D⁺J_t, D⁺ = ½[D_a⁻¹, D_b⁻¹]
        self.P = so.internal_basis(self.rotation, self.radii)
        self.Pplus = so.internal_projector(self.rotation, self.radii)
        # Bᵀ = J_tᵀP = [V; −D_b⁻¹J_b]ᵀR̃ (P's blocks D_i⁻ᵀR̃, V = D_a⁻¹J_a): no 12×12 product
        self.Bt = ca.vertcat(self.V.T, -(self.Dinv[1] @ self.jac[1]).T) @ so.object_rotation(self.rotation)

        # the parts' dynamics
        self.Ma, self.Mb = arm_a.mass_matrix(q), arm_b.mass_matrix(qc)
        self.Mo = self.object.mass_matrix(self.rotation)
        self.Go = self.object.gravity(self.rotation, self.gravity)
        self.Gt = ca.vertcat(arm_a.gravity_torque(q, self.gravity), arm_b.gravity_torque(qc, self.gravity))
        self.G = self.A.T @ self.Go + self.Gt
        # M_bT₁ and M_oV are kept: E's products, reused by H and by the grasp wrenches
        self.MbT1, self.MoV = self.Mb @ self.T1, self.Mo @ self.V
        self.E = self.Ma + self.T1.T @ self.MbT1 + self.V.T @ self.MoV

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
        t1dot_w = self.qr_b.solve(self._ddot(1, vw) + self.D[1] @ vdot_w - self._jdot(1, t1w))
        return t1dot_w, vdot_w

    def motion_rate_matrices(self):
        """(Ṫ₁, V̇) as n×n matrices, column j = motion_rates(e_j)."""
        n = N_JOINTS
        jdot = [self._jdot_matrix(i) for i in range(2)]
        ddot = [so.grasp_matrix_rate(r, self.omega) for r in self.radii]
        vdot = self.Dinv[0] @ (jdot[0] - ddot[0] @ self.V)
        t1dot = self.qr_b.solve(ddot[1] @ self.V + self.D[1] @ vdot - jdot[1] @ self.T1)
        return t1dot, vdot

    # ------------------------------------------------------------------ model terms
    def terms(self):
        """dict of H (2n×n), N (2n×n), Tdot (2n×n) and the parts they are made of."""
        n = N_JOINTS
        t1dot, vdot = self.motion_rate_matrices()
        ca_, cb = self.arms[0].coriolis_matrix(self.sym.q, self.sym.dq), \
            self.arms[1].coriolis_matrix(self.sym.qc, self.dqc)
        co = self.object.coriolis_matrix(self.rotation, self.omega)
        h = ca.vertcat(self.Ma, self.MbT1) + self.A.T @ self.MoV
        nn = ca.vertcat(ca_, self.Mb @ t1dot + cb @ self.T1) + self.A.T @ (self.Mo @ vdot + co @ self.V)
        tdot = ca.vertcat(ca.SX.zeros(n, n), t1dot)
        return {"H": h, "N": nn, "Tdot": tdot}

    def _grasp_bias(self, i, x):
        """Ḋ_i x (6) for a twist x = (v, w): (w × ṙ_i, 0), ṙ_i = ω × r_i."""
        return ca.vertcat(ca.cross(x[3:6], ca.cross(self.omega, self.radii[i])), ca.SX.zeros(3))

    def reference_motion(self, dqr, ddqr):
        """The Newton–Euler passes of the reference motion (q̇_r, q̈_r) without J̇ matrices.

        Arm a's pass gives its tip's J_a q̇_r and J_a q̈_r + J̇_a q̇_r, hence the object's
        ẋ_r = Vq̇_r = D_a⁻¹J_aq̇_r and ẍ_r = Vq̈_r + V̇q̇_r = D_a⁻¹(J_aq̈_r + J̇_aq̇_r − Ḋ_aẋ_r); arm b's
        pass at q̈_r = 0 (velocity q̇_c, reference T₁q̇_r) gives J̇_bT₁q̇_r, then
        q̈_rb = T₁q̈_r + Ṫ₁q̇_r = J_b⁻¹(D_bẍ_r + Ḋ_bẋ_r − J̇_bT₁q̇_r) is added to its accelerations.

        Returns
        -------
        dict
            ``motions`` (the two arms' ``ArmMotion``), ``twist`` ẋ_r and ``acceleration`` ẍ_r (6).
        """
        g = self.gravity
        arm_a, arm_b = self.arms
        motion_a = arm_a.forward_pass(self.sym.q, self.sym.dq, dqr, ddqr, g)
        twist_a, acc_a = arm_a.tip_motion(motion_a, self._fk[0][0], g)
        twist = self.Dinv[0] @ twist_a
        acc = self.Dinv[0] @ (acc_a - self._grasp_bias(0, twist))
        motion_b = arm_b.forward_pass(self.sym.qc, self.dqc, self.T1 @ dqr, None, g)
        _, acc_b = arm_b.tip_motion(motion_b, self._fk[1][0], g)
        ddqr_b = self.qr_b.solve(self.D[1] @ acc + self._grasp_bias(1, twist) - acc_b)
        return {"motions": (motion_a, arm_b.add_joint_accelerations(motion_b, ddqr_b)), "twist": twist,
                "acceleration": acc}

    def inverse_dynamics(self, dqr, ddqr, reference=None):
        """H q̈_r + N q̇_r + G (2n) without forming H or N: one Slotine–Li Newton–Euler pass per
        arm (``reference_motion``) plus Aᵀ(M_o ẍ_r + C_o(ω) ẋ_r + G_o)."""
        ref = reference or self.reference_motion(dqr, ddqr)
        taus = [arm.torques(m) for arm, m in zip(self.arms, ref["motions"])]
        wrench = (self.Mo @ ref["acceleration"] + self.object.coriolis(self.rotation, self.omega, ref["twist"])
                  + self.Go)
        return ca.vertcat(*taus) + self.A.T @ wrench

    def regressor_transpose(self, dqr, ddqr, e_v, reference=None):
        """Wᵀs (p) for s = T e_v, W the regressor of ``inverse_dynamics``, without W: per arm
        ``torque_regressor_transpose`` with s_a = e_v, s_b = T₁e_v, and the object's with its
        twist A s = V e_v (A T = V)."""
        ref = reference or self.reference_motion(dqr, ddqr)
        (motion_a, motion_b), (arm_a, arm_b) = ref["motions"], self.arms
        obj = self.object.regressor_transpose(self.rotation, self.omega, self.V @ e_v, ref["acceleration"],
                                              ref["twist"], self.gravity)
        return ca.vertcat(arm_a.torque_regressor_transpose(motion_a, e_v),
                          arm_b.torque_regressor_transpose(motion_b, self.T1 @ e_v), obj)

    def regressor(self, dqr, ddqr):
        """W (2n×p) with W Θ = H q̈_r + N q̇_r + G (the dynamics are linear in Θ)."""
        return ca.jacobian(self.inverse_dynamics(dqr, ddqr), self.sym.theta)

    def free_motion(self):
        """The passes at q̈ = 0 and the bias accelerations (cached): q̈_c = T₁q̈ + c_b,
        ẍ_o = Vq̈ + c_o, with c_o = D_a⁻¹(J̇_aq̇ − Ḋ_aẋ_o) and c_b = J_b⁻¹(D_bc_o + Ḋ_bẋ_o − J̇_bq̇_c),
        J̇q̇ from each arm's pass (no J̇ matrix); h_i = arm i's inverse dynamics at q̈_i = 0."""
        if getattr(self, "_free", None) is None:
            g = self.gravity
            arm_a, arm_b = self.arms
            motion_a = arm_a.forward_pass(self.sym.q, self.sym.dq, gravity=g)
            motion_b = arm_b.forward_pass(self.sym.qc, self.dqc, gravity=g)
            acc_a = arm_a.tip_motion(motion_a, self._fk[0][0], g)[1]
            acc_b = arm_b.tip_motion(motion_b, self._fk[1][0], g)[1]
            c_o = self.Dinv[0] @ (acc_a - self._grasp_bias(0, self.twist))
            c_b = self.qr_b.solve(self.D[1] @ c_o + self._grasp_bias(1, self.twist) - acc_b)
            self._free = {"h": (arm_a.torques(motion_a), arm_b.torques(motion_b)), "c_o": c_o, "c_b": c_b}
        return self._free

    def forward_dynamics(self, tau, d_t, d_o):
        """q̈ (n), f (6), F (12), ∂q̈/∂τ (n×2n) of the plant.

        q̈ = E⁻¹Tᵀ(τ − d_t − N q̇ − G + Aᵀd_o) (E = TᵀH is SPD: Cholesky, its inverse kept for
        ∂q̈/∂τ = E⁻¹Tᵀ): TᵀBᵀ = 0 removes the internal wrench. d_o is a wrench applied to the
        object (docs/conventions.md: m v̇ − m g = f_a + f_b + d_o). Arm b's equation gives its grasp
        wrench, J_bᵀF_b = τ_b − d_b − M_bq̈_c − h_b (J_b's QR reused), the object's gives arm a's,
        D_aᵀF_a = M_oẍ_o + C_oẋ_o + G_o − d_o − D_bᵀF_b (D_a⁻ᵀ in closed form), and
        f = P⁺F = ½R̃ᵀ(D_aᵀF_a − D_bᵀF_b).
        """
        n = N_JOINTS
        parts = self._reduced_rhs(tau, d_t, d_o)
        inverse = Cholesky(self.E).inverse()
        ddq = inverse @ parts["rhs"]
        ddq_dtau = ca.horzcat(inverse, inverse @ self.T1.T)
        wrench_b = self.qr_b.solve_transpose(parts["r_b"] - self.MbT1 @ ddq)
        load = self.MoV @ ddq + parts["w"]
        moved_b = self.D[1].T @ wrench_b
        wrench_a = self.Dinv[0].T @ (load - moved_b)
        rt = so.object_rotation(self.rotation)
        internal = 0.5 * (rt.T @ (load - 2 * moved_b))
        return ddq[:n], internal, ca.vertcat(wrench_a, wrench_b), ddq_dtau

    def joint_accelerations(self, tau, d_t, d_o):
        """q̈ (n) alone (the plant's right-hand side)."""
        return Cholesky(self.E).solve(self._reduced_rhs(tau, d_t, d_o)["rhs"])

    def _reduced_rhs(self, tau, d_t, d_o):
        """r_a = τ_a − d_a − h_a, r_b = τ_b − d_b − h_b − M_bc_b, the object's w = M_oc_o + C_oẋ_o +
        G_o − d_o (its Newton–Euler at q̈ = 0, d_o applied with docs/conventions.md's sign) and
        rhs = Tᵀ(τ − d − N q̇ − G) = r_a + T₁ᵀr_b − Vᵀw."""
        n = N_JOINTS
        free = self.free_motion()
        r_a = tau[:n] - d_t[:n] - free["h"][0]
        r_b = tau[n:] - d_t[n:] - free["h"][1] - self.Mb @ free["c_b"]
        w = (self.Mo @ free["c_o"] + self.object.coriolis(self.rotation, self.omega, self.twist) + self.Go
             - d_o)
        return {"r_b": r_b, "w": w, "rhs": r_a + self.T1.T @ r_b - self.V.T @ w}

    def energies(self):
        """Kinetic and potential energy of both arms and the object (J)."""
        kinetic, potential = self.object.energies(self.position, self.rotation, self.twist, self.gravity)
        for arm, qi, vi in zip(self.arms, (self.sym.q, self.sym.qc), (self.sym.dq, self.dqc)):
            k, p = arm.energies(qi, vi, self.gravity)
            kinetic, potential = kinetic + k, potential + p
        return kinetic, potential

    def closure_step(self):
        """(∂residual/∂q_c)⁻¹ residual: q_c ← q_c − step is Newton on the closure."""
        return pose_error_step(self.rotation @ self.grasps[1].R, self.tips[1].R, self.qr_b, self.closure_residual)

    def health(self):
        """[|det J_a|, |det J_b|] (m³ for six revolute joints): zero at a singular arm (J_a's as
        |det V|, det D_a = 1; J_b's from its QR, Π r_kk)."""
        return ca.vertcat(ca.fabs(ca.det(self.V)), self.qr_b.abs_det())
