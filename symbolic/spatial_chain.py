"""The spatial closed chain of N = 2..4 serial arms (n_i ≥ 6 joints each) and one object.

Coordinates (docs/redundancy.md): arm a's n_a joints and every other arm's held joints (its
n_i − 6 redundancy parameters, the description's "held") are the independent coordinates q;
every other arm's six solved joints are the carried coordinates q_c, an INPUT (the runtime
carries them and corrects them by Newton on ``closure_residual``, one square 6×6 system per
arm), so no expression here solves the closure. Every formula below holds on the closure manifold.
Joint-space rows are in arm order (arm a's joints, then arm b's, …).

- ẋ_o = V q̇ with V = D_a⁻¹J_a (6 × n_q, zero beyond arm a's columns); arm i ≥ 2 follows from
  J_i,s q̇_i,s + J_i,h q̇_i,h = D_i ẋ_o: its rows of T are its held coordinates' selectors E_i and
  T_i,s = J_i,s⁻¹(D_iV − J_i,hE_i) (J_i,s, J_i,h the tip Jacobian's solved and held columns).
- A = D⁺J_t, D⁺ = (1/N)[D_a⁻¹, …] (equal shares), so AT = V.
- H = M̄T, N = M̄Ṫ + C_tT + AᵀM_oȦT + AᵀC_oAT, G = AᵀG_o + G_t (the paper's "G_o + G_t" does not
  type-check; C_o ≠ 0 in 3-D), Bᵀ = J_tᵀP, E = TᵀH. With AT = V, ȦT + AṪ = V̇, so
  N = [C_a; …; M_iṪ_i + C_iT_i; …] + Aᵀ(M_oV̇ + C_oV) needs neither Ȧ nor M̄.
- Ṫ_i and V̇ come from differentiating the identities D_aV = J_a and J_iT_i = D_iV along the
  motion (D depends on the object's orientation: the paper's eq. 7 leaves Ḋ out):
  V̇ = D_a⁻¹(J̇_a − Ḋ_aV),  Ṫ_i,s = J_i,s⁻¹(Ḋ_iV + D_iV̇ − J̇_iT_i) (held rows of Ṫ_i are zero).

The closed-loop tick's kernels (forward dynamics, the plant's q̈, WΘ̂ and Wᵀs) never form an
Ṫ, V̇, J̇ or regressor matrix: the J̇w they need are the tips' accelerations of Newton–Euler
passes (``SpatialArm.tip_motion``), each J_i,s is factored once (``spatial_linalg.QR``) for T_i,s,
the bias accelerations and F_i, and F_a comes from the object's equation (D_a⁻ᵀ in closed form).
The terms kernel keeps the matrix forms; tests hold the two to each other.
"""
from dataclasses import dataclass

import casadi as ca

from . import spatial_object as so
from .closed_chain import Symbols
from .spatial_arm import N_LINK_PARAMETERS, Placement, SpatialArm
from .spatial_linalg import QR, Cholesky, solve3

__all__ = ["ARMS", "TASK_DIM", "PLACEMENT_KEYS", "MAX_ARMS", "ArmLayout", "ChainLayout", "kin_names",
           "theta_names", "validate_description", "spatial_symbols", "SpatialClosedChain", "rotation_error",
           "pose_error_jacobian", "pose_error_step", "rotation_alignment", "arm_from_vectors", "n_origins",
           "kin_fixed", "folded_kin", "select_columns", "scatter"]

#: the arms' tags, in order (arm a carries the object pose)
ARMS = ("a", "b", "c", "d")
MAX_ARMS = len(ARMS)
TASK_DIM = 6
PLACEMENT_KEYS = ("x", "y", "z", "R00", "R01", "R02", "R10", "R11", "R12", "R20", "R21", "R22")
_LINK_KEYS = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
_OBJECT_KEYS = _LINK_KEYS
#: today's model, where a name list is asked for without a description: two 6-joint arms
_DEFAULT_ARM_JOINTS = (6, 6)


def _parts(n):
    """The kin blocks of an n-joint arm: base, joint1..n, tip, grasp (12 entries each)."""
    return ("base",) + tuple(f"joint{k}" for k in range(1, n + 1)) + ("tip", "grasp")


def n_origins(n):
    """Values of an n-joint arm's optional "origins": joint1..n and tip placements (12 each),
    its URDF chain's own geometry, folded into the kernels as constants (``folded_kin``)."""
    return 12 * (n + 1)


@dataclass(frozen=True)
class ArmLayout:
    """One arm of a description: ``tag``, its validated ``joints`` (name, type, axis), its
    ``held`` joints (0-based, sorted) and ``solved`` joints (the other six)."""

    tag: str
    joints: tuple
    held: tuple
    solved: tuple

    @property
    def n(self):
        return len(self.joints)


@dataclass(frozen=True)
class ChainLayout:
    """Where every coordinate lives (docs/redundancy.md).

    ``coordinates[i]``: the indices in q of arm i's coordinates (arm a: all its joints, in order;
    arm i ≥ 2: its held joints); ``carried[i]``: the slice of q_c holding arm i's solved joints
    (None for arm a); ``offsets[i]``: arm i's first row in arm order."""

    arms: tuple

    @property
    def n_arms(self):
        return len(self.arms)

    @property
    def arm_joints(self):
        return [arm.n for arm in self.arms]

    @property
    def n_joints(self):
        return sum(self.arm_joints)

    @property
    def n_coordinates(self):
        return self.arms[0].n + sum(len(arm.held) for arm in self.arms[1:])

    @property
    def n_carried(self):
        return TASK_DIM * (self.n_arms - 1)

    @property
    def offsets(self):
        out, start = [], 0
        for arm in self.arms:
            out.append(start)
            start += arm.n
        return out

    @property
    def coordinates(self):
        out, start = [list(range(self.arms[0].n))], self.arms[0].n
        for arm in self.arms[1:]:
            out.append(list(range(start, start + len(arm.held))))
            start += len(arm.held)
        return out

    @property
    def carried(self):
        return [None] + [slice(TASK_DIM * (i - 1), TASK_DIM * i) for i in range(1, self.n_arms)]

    @property
    def coordinate_joint(self):
        """coordinate_joint[k]: the arm-order joint of coordinate k (q[k] for k < n_q, else
        q_c[k − n_q])."""
        out = []
        for i, arm in enumerate(self.arms):
            out += [self.offsets[i] + k for k in (range(arm.n) if i == 0 else arm.held)]
        for i, arm in enumerate(self.arms[1:], start=1):
            out += [self.offsets[i] + k for k in arm.solved]
        return out


def _arm_joints(description):
    return _DEFAULT_ARM_JOINTS if description is None else validate_description(description).arm_joints


def kin_names(description=None):
    """The kin names of docs/model-layout.md, in order (no description: two 6-joint arms, 219)."""
    return ("gravity_x", "gravity_y", "gravity_z") + tuple(
        f"{tag}.{part}.{key}" for tag, n in zip(ARMS, _arm_joints(description)) for part in _parts(n)
        for key in PLACEMENT_KEYS)


def theta_names(description=None):
    """The Θ names of docs/model-layout.md, in order (no description: two 6-joint arms, 130)."""
    return tuple(f"{tag}.link{k}.{key}" for tag, n in zip(ARMS, _arm_joints(description))
                 for k in range(1, n + 1) for key in _LINK_KEYS) + tuple(f"object.{key}" for key in _OBJECT_KEYS)


def _held(arm, n, where):
    """The validated "held" list of an n-joint arm (absent: [])."""
    held = arm.get("held", [])
    if not isinstance(held, (list, tuple)) or not all(isinstance(k, int) and not isinstance(k, bool)
                                                      for k in held):
        raise ValueError(f"{where}: 'held' must be a list of joint indices (0-based), got {held!r}")
    if len(held) != n - TASK_DIM:
        raise ValueError(f"{where}: {n} moving joints need {n - TASK_DIM} held joints (n − {TASK_DIM}, "
                         f"the redundancy), 'held' lists {len(held)}: {list(held)!r}")
    if list(held) != sorted(set(held)) or any(not 0 <= k < n for k in held):
        raise ValueError(f"{where}: 'held' must be distinct sorted indices in 0..{n - 1}, got {list(held)!r}")
    return tuple(held)


def validate_description(description):
    """Check a spatial description (docs/model-layout.md) and return its ``ChainLayout``.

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
    if not isinstance(arms, (list, tuple)) or not 2 <= len(arms) <= MAX_ARMS:
        raise ValueError(f"description: expected 'arms' with 2 to {MAX_ARMS} entries (arm a first), got "
                         f"{len(arms) if isinstance(arms, (list, tuple)) else arms!r}")
    out = []
    for tag, arm in zip(ARMS, arms):
        if not isinstance(arm, dict):
            raise ValueError(f"description arm {tag}: expected a dict, got {arm!r:.80}")
        where = f"description arm {tag} ({arm.get('urdf', '?')})"
        if arm.get("tag") != tag:
            raise ValueError(f"{where}: expected tag {tag!r}, got {arm.get('tag')!r}")
        joints = arm.get("joints")
        if not isinstance(joints, (list, tuple)) or len(joints) < TASK_DIM:
            raise ValueError(f"{where}: expected at least {TASK_DIM} moving joints (the task dimension), got "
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
        n = len(clean)
        origins = arm.get("origins")
        if origins is not None and (not isinstance(origins, (list, tuple)) or len(origins) != n_origins(n)
                                    or not all(isinstance(v, (int, float)) and abs(v) < float("inf")
                                               for v in origins)):
            raise ValueError(f"{where}: 'origins' must be {n_origins(n)} finite numbers (joint1..{n} and tip "
                             f"placements, 12 each), got {origins!r:.80}")
        held = _held(arm, n, where)
        out.append(ArmLayout(tag, tuple(clean), held, tuple(k for k in range(n) if k not in held)))
    return ChainLayout(tuple(out))


def _kin_offsets(layout):
    """Each arm's first kin entry (after gravity and the arms before it)."""
    out, start = [], 3
    for arm in layout.arms:
        out.append(start)
        start += 12 * len(_parts(arm.n))
    return out


def kin_fixed(description):
    """The kin values the description folds into the kernels (its arms' "origins"), None
    where kin stays an input; None if nothing is folded."""
    layout = validate_description(description)
    fixed = [None] * len(kin_names(description))
    for start, arm in zip(_kin_offsets(layout), description["arms"]):
        if arm.get("origins") is not None:
            start += 12                       # after this arm's base
            fixed[start:start + len(arm["origins"])] = [float(v) for v in arm["origins"]]
    return fixed if any(v is not None for v in fixed) else None


def folded_kin(description, kin):
    """``kin`` (SX) with the entries ``kin_fixed`` gives replaced by those constants: CasADi
    then drops every product with a structural zero or one of the URDF geometry (about a third
    of the instructions of two UR5s). The kernels keep kin as an input; the runtime refuses a kin
    whose folded entries differ (checks.c)."""
    fixed = kin_fixed(description)
    if fixed is None:
        return kin
    return ca.vertcat(*[kin[k] if v is None else ca.SX(v) for k, v in enumerate(fixed)])


def spatial_symbols(description=None):
    """The SX inputs of a spatial model's functions (contract names and sizes: q and dq n_q,
    qc n_c); no description: two 6-joint arms."""
    layout = None if description is None else validate_description(description)
    n_q, n_c = (6, 6) if layout is None else (layout.n_coordinates, layout.n_carried)
    return Symbols(ca.SX.sym("q", n_q), ca.SX.sym("qc", n_c), ca.SX.sym("dq", n_q),
                   ca.SX.sym("kin", len(kin_names(description))), ca.SX.sym("theta", len(theta_names(description))))


def pose_error_step(target, rotation, factored_jac, residual):
    """(∂residual/∂q)⁻¹ residual for the pose error (position error, ``rotation_error``) of a
    tip with Jacobian J, without factoring ∂residual/∂q = diag(1, R_tSR_tᵀ)J
    (``pose_error_jacobian``, S = ½(tr(M)·1 − M), M = R_tᵀR): J⁻¹(e_p, R_tS⁻¹R_tᵀe_r), with J's
    factorisation (``spatial_linalg.QR``) reused and S⁻¹ by ``spatial_linalg.solve3``."""
    m = target.T @ rotation
    half = 0.5 * (ca.trace(m) * ca.SX.eye(3) - m)
    moved = target @ solve3(half, target.T @ residual[3:6])
    return factored_jac.solve(ca.vertcat(residual[0:3], moved))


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


def arm_from_vectors(joints, kin_block, inertial):
    """(SpatialArm, grasp Placement) of one n-joint arm from its 12(n + 3)-entry kin block (base,
    joint1..n, tip, grasp; 12 entries each) and its 10n inertial parameters."""
    n = len(joints)
    blocks = [Placement.from_vector(kin_block[12 * i:12 * (i + 1)]) for i in range(len(_parts(n)))]
    arm = SpatialArm(joints, base=blocks[0], placements=blocks[1:1 + n], tip=blocks[1 + n], inertial=inertial)
    return arm, blocks[-1]


def _arms(layout, kin, theta):
    out, start = [], 0
    for offset, arm in zip(_kin_offsets(layout), layout.arms):
        links = N_LINK_PARAMETERS * arm.n
        out.append(arm_from_vectors(list(arm.joints), kin[offset:offset + 12 * len(_parts(arm.n))],
                                    theta[start:start + links]))
        start += links
    return out


def select_columns(matrix, indices):
    """The columns ``indices`` of ``matrix`` (the matrix itself where they are all of them)."""
    return matrix if list(indices) == list(range(matrix.shape[1])) else ca.horzcat(*[matrix[:, k] for k in indices])


def _pad_columns(matrix, n):
    """``matrix`` with zero columns appended up to n columns."""
    return matrix if matrix.shape[1] == n else ca.horzcat(matrix, ca.SX(matrix.shape[0], n - matrix.shape[1]))


def scatter(n, entries):
    """An n-vector (SX) with ``entries`` {index: SX scalar} and structural zeros elsewhere."""
    return ca.vertcat(*[entries.get(k, ca.SX(1, 1)) for k in range(n)])


class SpatialClosedChain:
    """Symbolic closed-chain model; attributes are SX expressions of ``Symbols``.

    Parameters
    ----------
    description : dict  the spatial description (docs/model-layout.md)
    sym : Symbols  (``spatial_symbols(description)``)
    """

    def __init__(self, description, sym):
        self.sym = sym
        self.layout = lay = validate_description(description)
        if sym.q.numel() != lay.n_coordinates or sym.qc.numel() != lay.n_carried:
            raise ValueError(f"symbols: q {sym.q.numel()} and qc {sym.qc.numel()} entries, the description needs "
                             f"{lay.n_coordinates} and {lay.n_carried} (spatial_symbols(description))")
        kin = folded_kin(description, sym.kin)
        built = _arms(lay, kin, sym.theta)
        self.arms, self.grasps = tuple(a for a, _ in built), tuple(g for _, g in built)
        self.n_arms, self.n_q = lay.n_arms, lay.n_coordinates
        self.gravity = kin[0:3]
        self.object = so.SpatialObject(sym.theta[-so.N_OBJECT_PARAMETERS:])
        q, qc, dq = sym.q, sym.qc, sym.dq
        n_a = self.arms[0].n
        self.joint_q = tuple(self._joint_vector(i, q, qc) for i in range(self.n_arms))
        self.qt = ca.vertcat(*self.joint_q)

        # kinematics; the object pose from arm a: pose(tip_a) · grasp_a⁻¹
        self._fk = fk = tuple(arm.forward_kinematics(qi) for arm, qi in zip(self.arms, self.joint_q))
        self.tips = tuple(f[1] for f in fk)
        tip_a, grasp_a = self.tips[0], self.grasps[0]
        self.rotation = tip_a.R @ grasp_a.R.T
        self.position = tip_a.p - self.rotation @ grasp_a.p
        self.radii = tuple(self.rotation @ g.p for g in self.grasps)
        targets = [self.rotation @ g.R for g in self.grasps]
        self.residuals = [ca.vertcat(self.tips[i].p - (self.position + self.radii[i]),
                                     rotation_error(targets[i], self.tips[i].R)) for i in range(1, self.n_arms)]
        self.closure_residual = ca.vertcat(*self.residuals)
        self.jac = tuple(arm.jacobian(qi, *f) for arm, qi, f in zip(self.arms, self.joint_q, fk))
        self.closure_alignment = ca.vertcat(*[rotation_alignment(targets[i], self.tips[i].R)
                                              for i in range(1, self.n_arms)])

        # velocity maps
        self.D = tuple(so.grasp_matrix(r) for r in self.radii)
        self.Dinv = tuple(so.grasp_matrix_inverse(r) for r in self.radii)
        # ẋ_o = V q̇, V = D_a⁻¹J_a: arm a's Jacobian of the object frame's origin (det V = det J_a);
        # D_iV, its Jacobian of grasp i's point p_o + r_i
        self.Va = self.arms[0].jacobian(self.joint_q[0], *fk[0], point=self.position)
        self.V = _pad_columns(self.Va, self.n_q)
        # per arm i ≥ 2: J_i,s factored once for every solve, T_i,s = J_i,s⁻¹(D_iV − J_i,hE_i)
        self.qr, self.Ts = [None], [None]
        for i in range(1, self.n_arms):
            arm = lay.arms[i]
            self.qr.append(QR(select_columns(self.jac[i], arm.solved)))
            grasp_jacobian = self.arms[0].jacobian(self.joint_q[0], *fk[0], point=self.position + self.radii[i])
            blocks = [self.qr[i].solve(grasp_jacobian)]
            for j in range(1, self.n_arms):
                held = lay.arms[j].held
                if held:
                    blocks.append(-self.qr[i].solve(select_columns(self.jac[i], held)) if j == i
                                  else ca.SX(TASK_DIM, len(held)))
            self.Ts.append(ca.horzcat(*blocks))
        self.Tarm = tuple(self._arm_rows(i) for i in range(self.n_arms))
        self.T = ca.vertcat(*self.Tarm)
        solved_rates = [None] + [self.Ts[i] @ dq for i in range(1, self.n_arms)]
        self.dqc = ca.vertcat(*solved_rates[1:])
        self.joint_dq = tuple(self._joint_rates(i, dq, solved_rates[i]) for i in range(self.n_arms))
        self.twist = self.Va @ self.joint_dq[0]
        self.omega = self.twist[3:6]
        self.Jt = ca.diagcat(*self.jac)
        # D⁺J_t, D⁺ = (1/N)[D_a⁻¹, …]: equal shares
        self.A = (1.0 / self.n_arms) * ca.horzcat(self.Va, *[self.Dinv[i] @ self.jac[i]
                                                            for i in range(1, self.n_arms)])
        self.P = so.internal_basis(self.rotation, self.radii)
        self.Pplus = so.internal_projector(self.rotation, self.radii)
        # Bᵀ = J_tᵀP: channel j's column block is V_aᵀR̃ in arm a's rows, −(D_j⁻¹J_j)ᵀR̃ in arm j's
        # (P's blocks D_i⁻ᵀR̃, V = D_a⁻¹J_a): no 6N × 6(N−1) product
        rt = so.object_rotation(self.rotation)
        self.Bt = ca.horzcat(*[ca.vertcat(self.Va.T, *[-(self.Dinv[i] @ self.jac[i]).T if i == j
                                                       else ca.SX(self.arms[i].n, TASK_DIM)
                                                       for i in range(1, self.n_arms)]) @ rt
                               for j in range(1, self.n_arms)])

        # the parts' dynamics
        self.M = tuple(arm.mass_matrix(qi) for arm, qi in zip(self.arms, self.joint_q))
        self.Mo = self.object.mass_matrix(self.rotation)
        self.Go = self.object.gravity(self.rotation, self.gravity)
        self.Gt = ca.vertcat(*[arm.gravity_torque(qi, self.gravity) for arm, qi in zip(self.arms, self.joint_q)])
        self.G = self.A.T @ self.Go + self.Gt
        # M_iT_i and M_oV are kept: E's products, reused by H and by the grasp wrenches
        self.MT = [None] + [self.M[i] @ self.Tarm[i] for i in range(1, self.n_arms)]
        self.MoV = self.Mo @ self.V
        self.Ma = self.M[0] if n_a == self.n_q else ca.diagcat(self.M[0], ca.SX(self.n_q - n_a, self.n_q - n_a))
        e = self.Ma
        for i in range(1, self.n_arms):
            e = e + self.Tarm[i].T @ self.MT[i]
        self.E = e + self.V.T @ self.MoV

    # ------------------------------------------------------------------ coordinates
    def _joint_vector(self, i, q, qc):
        """Arm i's joint positions (arm order) from the coordinates."""
        lay = self.layout
        if i == 0:
            return q[0:self.arms[0].n] if self.arms[0].n < q.numel() else q
        arm, carried = lay.arms[i], lay.carried[i]
        if not arm.held:
            return qc[carried]
        entries = {k: q[c] for k, c in zip(arm.held, lay.coordinates[i])}
        entries.update({k: qc[carried.start + m] for m, k in enumerate(arm.solved)})
        return scatter(arm.n, entries)

    def _joint_rates(self, i, w, solved=None):
        """Arm i's rows of T w (n_i) for an n_q-vector w (``solved``: T_i,s w, if already formed)."""
        lay = self.layout
        if i == 0:
            return w[0:self.arms[0].n] if self.arms[0].n < w.numel() else w
        solved = self.Ts[i] @ w if solved is None else solved
        arm = lay.arms[i]
        if not arm.held:
            return solved
        entries = {k: w[c] for k, c in zip(arm.held, lay.coordinates[i])}
        entries.update({k: solved[m] for m, k in enumerate(arm.solved)})
        return scatter(arm.n, entries)

    def _solved_rows(self, i, x):
        """Arm i's solved entries of an n_i-row x."""
        solved = self.layout.arms[i].solved
        return x if len(solved) == x.shape[0] else ca.vertcat(*[x[k, :] for k in solved])

    def _arm_rows(self, i):
        """Arm i's rows of T (n_i × n_q): arm a's [1 0]; arm i's held rows select its coordinates,
        its solved rows are T_i,s."""
        lay, n_q = self.layout, self.n_q
        if i == 0:
            return _pad_columns(ca.SX.eye(self.arms[0].n), n_q)
        arm = lay.arms[i]
        if not arm.held:
            return self.Ts[i]
        rows = {}
        for k, c in zip(arm.held, lay.coordinates[i]):
            row = ca.SX(1, n_q)
            row[0, c] = 1
            rows[k] = row
        rows.update({k: self.Ts[i][m, :] for m, k in enumerate(arm.solved)})
        return ca.vertcat(*[rows[k] for k in range(arm.n)])

    def _solved_to_joints(self, i, x):
        """An n_i-row matrix with arm i's solved rows ``x`` (6 rows) and zero held rows."""
        arm = self.layout.arms[i]
        if not arm.held:
            return x
        rows = {k: x[m, :] for m, k in enumerate(arm.solved)}
        return ca.vertcat(*[rows.get(k, ca.SX(1, x.shape[1])) for k in range(arm.n)])

    def _mass_solved(self, i):
        """M_i's solved columns (n_i × 6): M_i times a vector zero at the held joints."""
        return select_columns(self.M[i], self.layout.arms[i].solved)

    # ------------------------------------------------------------------ rates
    def _jdot_matrix(self, i):
        """J̇_i (6 × n_i) along the motion (arm i moves at its rows of T q̇)."""
        return self.arms[i].jacobian_rate_matrix(self.joint_q[i], self.joint_dq[i], *self._fk[i])

    def _jdot(self, i, w):
        """J̇_i w (6)."""
        return self._jdot_matrix(i) @ w

    def _ddot(self, i, x):
        """Ḋ_i x (6) for a twist x."""
        return so.grasp_matrix_rate(self.radii[i], self.omega) @ x

    def motion_rates(self, w):
        """([Ṫ_i,s w for arms i ≥ 2], V̇w) for an n_q-vector w (module docstring), with no
        derivative of a solve."""
        w_a = self._joint_rates(0, w)
        vw = self.Va @ w_a
        vdot_w = self.Dinv[0] @ (self._jdot(0, w_a) - self._ddot(0, vw))
        tdot_w = [self.qr[i].solve(self._ddot(i, vw) + self.D[i] @ vdot_w - self._jdot(i, self._joint_rates(i, w)))
                  for i in range(1, self.n_arms)]
        return tdot_w, vdot_w

    def motion_rate_matrices(self):
        """([Ṫ_i,s for arms i ≥ 2] (6 × n_q each), V̇ (6 × n_q)), column k = motion_rates(e_k)."""
        jdot = [self._jdot_matrix(i) for i in range(self.n_arms)]
        ddot = [so.grasp_matrix_rate(r, self.omega) for r in self.radii]
        vdot = _pad_columns(self.Dinv[0] @ (jdot[0] - ddot[0] @ self.Va), self.n_q)
        tdot = [self.qr[i].solve(ddot[i] @ self.V + self.D[i] @ vdot - jdot[i] @ self.Tarm[i])
                for i in range(1, self.n_arms)]
        return tdot, vdot

    # ------------------------------------------------------------------ model terms
    def terms(self):
        """dict of H (n_t × n_q), N (n_t × n_q), Tdot (n_t × n_q) and the parts they are made of."""
        n_a, n_q = self.arms[0].n, self.n_q
        tdot, vdot = self.motion_rate_matrices()
        coriolis = [arm.coriolis_matrix(qi, vi) for arm, qi, vi in zip(self.arms, self.joint_q, self.joint_dq)]
        co = self.object.coriolis_matrix(self.rotation, self.omega)
        h = ca.vertcat(_pad_columns(self.M[0], n_q), *self.MT[1:]) + self.A.T @ self.MoV
        rows = [_pad_columns(coriolis[0], n_q)] + [
            self._mass_solved(i) @ tdot[i - 1] + coriolis[i] @ self.Tarm[i] for i in range(1, self.n_arms)]
        nn = ca.vertcat(*rows) + self.A.T @ (self.Mo @ vdot + co @ self.V)
        tdot_t = ca.vertcat(ca.SX.zeros(n_a, n_q), *[self._solved_to_joints(i, tdot[i - 1])
                                                     for i in range(1, self.n_arms)])
        return {"H": h, "N": nn, "Tdot": tdot_t}

    def _grasp_bias(self, i, x):
        """Ḋ_i x (6) for a twist x = (v, w): (w × ṙ_i, 0), ṙ_i = ω × r_i."""
        return ca.vertcat(ca.cross(x[3:6], ca.cross(self.omega, self.radii[i])), ca.SX.zeros(3))

    def _held_accelerations(self, i, ddq):
        """Arm i's joint vector with its held coordinates' entries of ``ddq`` (n_q) and zero
        solved entries; None for a 6-joint arm (a pass at q̈_r = 0)."""
        arm = self.layout.arms[i]
        if not arm.held:
            return None
        return scatter(arm.n, {k: ddq[c] for k, c in zip(arm.held, self.layout.coordinates[i])})

    def reference_motion(self, dqr, ddqr):
        """The Newton–Euler passes of the reference motion (q̇_r, q̈_r) without J̇ matrices.

        Arm a's pass gives its tip's J_a q̇_r and J_a q̈_r + J̇_a q̇_r, hence the object's
        ẋ_r = Vq̇_r = D_a⁻¹J_aq̇_r and ẍ_r = Vq̈_r + V̇q̇_r = D_a⁻¹(J_aq̈_r + J̇_aq̇_r − Ḋ_aẋ_r); arm i's
        pass (velocity its rows of T q̇, reference T_iq̇_r, its held joints at q̈_r, its solved ones
        at 0) gives J_i,hq̈_r,h + J̇_iT_iq̇_r, then its solved joints' reference acceleration
        J_i,s⁻¹(D_iẍ_r + Ḋ_iẋ_r − J_i,hq̈_r,h − J̇_iT_iq̇_r) is added to its accelerations.

        Returns
        -------
        dict
            ``motions`` (every arm's ``ArmMotion``), ``twist`` ẋ_r and ``acceleration`` ẍ_r (6).
        """
        g = self.gravity
        arm_a = self.arms[0]
        motion_a = arm_a.forward_pass(self.joint_q[0], self.joint_dq[0], self._joint_rates(0, dqr),
                                      self._joint_rates(0, ddqr), g)
        twist_a, acc_a = arm_a.tip_motion(motion_a, self._fk[0][0], g)
        twist = self.Dinv[0] @ twist_a
        acc = self.Dinv[0] @ (acc_a - self._grasp_bias(0, twist))
        motions = [motion_a]
        for i in range(1, self.n_arms):
            arm = self.arms[i]
            motion = arm.forward_pass(self.joint_q[i], self.joint_dq[i], self._joint_rates(i, dqr),
                                      self._held_accelerations(i, ddqr), g)
            _, acc_i = arm.tip_motion(motion, self._fk[i][0], g)
            ddqr_s = self.qr[i].solve(self.D[i] @ acc + self._grasp_bias(i, twist) - acc_i)
            motions.append(arm.add_joint_accelerations(motion, self._solved_to_joints(i, ddqr_s)))
        return {"motions": tuple(motions), "twist": twist, "acceleration": acc}

    def inverse_dynamics(self, dqr, ddqr, reference=None):
        """H q̈_r + N q̇_r + G (n_t) without forming H or N: one Slotine–Li Newton–Euler pass per
        arm (``reference_motion``) plus Aᵀ(M_o ẍ_r + C_o(ω) ẋ_r + G_o)."""
        ref = reference or self.reference_motion(dqr, ddqr)
        taus = [arm.torques(m) for arm, m in zip(self.arms, ref["motions"])]
        wrench = (self.Mo @ ref["acceleration"] + self.object.coriolis(self.rotation, self.omega, ref["twist"])
                  + self.Go)
        return ca.vertcat(*taus) + self.A.T @ wrench

    def regressor_transpose(self, dqr, ddqr, e_v, reference=None):
        """Wᵀs (p) for s = T e_v, W the regressor of ``inverse_dynamics``, without W: per arm
        ``torque_regressor_transpose`` with s_i its rows of T e_v, and the object's with its
        twist A s = V e_v (A T = V)."""
        ref = reference or self.reference_motion(dqr, ddqr)
        e_a = self._joint_rates(0, e_v)
        obj = self.object.regressor_transpose(self.rotation, self.omega, self.Va @ e_a, ref["acceleration"],
                                              ref["twist"], self.gravity)
        parts = [self.arms[0].torque_regressor_transpose(ref["motions"][0], e_a)]
        parts += [self.arms[i].torque_regressor_transpose(ref["motions"][i], self._joint_rates(i, e_v))
                  for i in range(1, self.n_arms)]
        return ca.vertcat(*parts, obj)

    def regressor(self, dqr, ddqr):
        """W (n_t × p) with W Θ = H q̈_r + N q̇_r + G (the dynamics are linear in Θ)."""
        return ca.jacobian(self.inverse_dynamics(dqr, ddqr), self.sym.theta)

    def free_motion(self):
        """The passes at q̈ = 0 and the bias accelerations (cached): q̈_i,s = T_i,sq̈ + c_i,
        ẍ_o = Vq̈ + c_o, with c_o = D_a⁻¹(J̇_aq̇_a − Ḋ_aẋ_o) and c_i = J_i,s⁻¹(D_ic_o + Ḋ_iẋ_o − J̇_iq̇_i),
        J̇q̇ from each arm's pass (no J̇ matrix); h_i = arm i's inverse dynamics at q̈_i = 0."""
        if getattr(self, "_free", None) is None:
            g = self.gravity
            motions = [arm.forward_pass(qi, vi, gravity=g) for arm, qi, vi in
                       zip(self.arms, self.joint_q, self.joint_dq)]
            accs = [arm.tip_motion(m, f[0], g)[1] for arm, m, f in zip(self.arms, motions, self._fk)]
            c_o = self.Dinv[0] @ (accs[0] - self._grasp_bias(0, self.twist))
            c = [None] + [self.qr[i].solve(self.D[i] @ c_o + self._grasp_bias(i, self.twist) - accs[i])
                          for i in range(1, self.n_arms)]
            self._free = {"h": tuple(arm.torques(m) for arm, m in zip(self.arms, motions)), "c_o": c_o, "c": c}
        return self._free

    def _slice(self, i):
        start = self.layout.offsets[i]
        return slice(start, start + self.arms[i].n)

    def forward_dynamics(self, tau, d_t, d_o):
        """q̈ (n_q), f (6(N−1)), F (6N), ∂q̈/∂τ (n_q × n_t) of the plant.

        q̈ = E⁻¹Tᵀ(τ − d_t − N q̇ − G + Aᵀd_o) (E = TᵀH is SPD: Cholesky, its inverse kept for
        ∂q̈/∂τ = E⁻¹Tᵀ): TᵀBᵀ = 0 removes the internal wrenches. d_o is a wrench applied to the
        object (docs/conventions.md: m v̇ − m g = Σ f_i + d_o). Arm i ≥ 2's solved joints' equations
        give its grasp wrench, J_i,sᵀF_i = (τ_i − d_i − M_iq̈_i − h_i)_s (J_i,s's QR reused), the
        object's gives arm a's, D_aᵀF_a = M_oẍ_o + C_oẋ_o + G_o − d_o − Σ_{i≥2} D_iᵀF_i (D_a⁻ᵀ in
        closed form), and f_j = (1/N)R̃ᵀ(Σ_i D_iᵀF_i − N D_jᵀF_j) (``spatial_object``).
        """
        parts = self._reduced_rhs(tau, d_t, d_o)
        inverse = Cholesky(self.E).inverse()
        ddq = inverse @ parts["rhs"]
        n_a = self.arms[0].n
        ddq_dtau = ca.horzcat(inverse if n_a == self.n_q else inverse[:, 0:n_a],
                              *[inverse @ self.Tarm[i].T for i in range(1, self.n_arms)])
        wrenches = [self.qr[i].solve_transpose(self._solved_rows(i, parts["r"][i] - self.MT[i] @ ddq))
                    for i in range(1, self.n_arms)]
        load = self.MoV @ ddq + parts["w"]
        moved = [self.D[i].T @ wrench for i, wrench in enumerate(wrenches, start=1)]
        others = moved[0]
        for m in moved[1:]:
            others = others + m
        wrench_a = self.Dinv[0].T @ (load - others)
        rt = so.object_rotation(self.rotation)
        share = 1.0 / self.n_arms
        internal = [share * (rt.T @ (load - self.n_arms * m)) for m in moved]
        return ddq, ca.vertcat(*internal), ca.vertcat(wrench_a, *wrenches), ddq_dtau

    def joint_accelerations(self, tau, d_t, d_o):
        """q̈ (n_q) alone (the plant's right-hand side)."""
        return Cholesky(self.E).solve(self._reduced_rhs(tau, d_t, d_o)["rhs"])

    def _reduced_rhs(self, tau, d_t, d_o):
        """r_a = τ_a − d_a − h_a, r_i = τ_i − d_i − h_i − M_i,sc_i (arm i ≥ 2), the object's
        w = M_oc_o + C_oẋ_o + G_o − d_o (its Newton–Euler at q̈ = 0, d_o applied with
        docs/conventions.md's sign) and rhs = Tᵀ(τ − d − N q̇ − G) = Σ_i T_iᵀr_i − Vᵀw."""
        free = self.free_motion()
        sl = self._slice(0)
        r = [tau[sl] - d_t[sl] - free["h"][0]]
        for i in range(1, self.n_arms):
            sl = self._slice(i)
            r.append(tau[sl] - d_t[sl] - free["h"][i] - self._mass_solved(i) @ free["c"][i])
        w = (self.Mo @ free["c_o"] + self.object.coriolis(self.rotation, self.omega, self.twist) + self.Go
             - d_o)
        n_a = self.arms[0].n
        rhs = r[0] if n_a == self.n_q else ca.vertcat(r[0], ca.SX(self.n_q - n_a, 1))
        for i in range(1, self.n_arms):
            rhs = rhs + self.Tarm[i].T @ r[i]
        return {"r": r, "w": w, "rhs": rhs - self.V.T @ w}

    def energies(self):
        """Kinetic and potential energy of every arm and the object (J)."""
        kinetic, potential = self.object.energies(self.position, self.rotation, self.twist, self.gravity)
        for arm, qi, vi in zip(self.arms, self.joint_q, self.joint_dq):
            k, p = arm.energies(qi, vi, self.gravity)
            kinetic, potential = kinetic + k, potential + p
        return kinetic, potential

    def closure_step(self):
        """(∂residual/∂q_c)⁻¹ residual (n_c), arm by arm: q_c ← q_c − step is Newton on the closure."""
        return ca.vertcat(*[pose_error_step(self.rotation @ self.grasps[i].R, self.tips[i].R, self.qr[i],
                                            self.residuals[i - 1]) for i in range(1, self.n_arms)])

    def health(self):
        """One entry per arm: |det J_a| (as |det V|, det D_a = 1; |det J_a,s| where arm a is
        redundant), then every other arm's |det J_i,s| from its QR (Π r_kk); m³ for six revolute
        joints, zero at a singular arm."""
        solved_a = self.layout.arms[0].solved
        return ca.vertcat(ca.fabs(ca.det(select_columns(self.Va, solved_a))), *[self.qr[i].abs_det()
                                                                        for i in range(1, self.n_arms)])
