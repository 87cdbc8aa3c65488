"""One spatial serial arm (six revolute or prismatic joints) on CasADi SX.

Forward kinematics, the tip Jacobian and recursive Newton–Euler dynamics with the inertial
parameters as symbols. Everything is recursive over the links, so the expressions grow like
the number of joints n (no expanded Lagrangian, no symbolic mass matrix differentiated in q).

Conventions (docs/conventions.md, Spatial):
- every link frame is the frame of its (moving) joint; joint k's placement (``Placement``) is
  its origin in the frame of moving link k − 1 (base_link for k = 1), with fixed joints folded in;
- spatial vectors are (linear, angular); a link's twist is (velocity of its frame origin, ω) in
  link axes; its 10 parameters are Pinocchio's dynamic parameters (m, m·c, inertia about the
  link-frame origin in link axes: Ixx, Ixy, Iyy, Ixz, Iyz, Izz);
- the Jacobian is the geometric Jacobian of the tip frame origin in world axes (Pinocchio's
  LOCAL_WORLD_ALIGNED, rotated by the base pose).

References
----------
R. Featherstone, *Rigid Body Dynamics Algorithms*, Springer 2008 (RNEA, spatial algebra).
G. Niemeyer, J.-J. Slotine, "Performance in adaptive manipulator control", IJRR 10(2), 1991
(a Newton–Euler pass with a reference velocity giving M q̈_r + C(q, q̇) q̇_r + G).
"""
from dataclasses import dataclass

import casadi as ca

__all__ = ["Placement", "Frame", "SpatialArm", "ArmMotion", "axis_rotation", "symmetric_bilinear",
           "N_LINK_PARAMETERS"]

N_LINK_PARAMETERS = 10


@dataclass(frozen=True)
class Placement:
    """A rigid transform: ``p`` (SX 3, m) and ``R`` (SX 3×3) of a frame in its parent."""

    p: ca.SX
    R: ca.SX

    @classmethod
    def from_vector(cls, v):
        """From the 12-entry kin block (x, y, z, R00, R01, …, R22; R row-major)."""
        if v.numel() != 12:
            raise ValueError(f"a placement needs 12 entries (x, y, z, R row-major), got {v.numel()}")
        # CasADi reshapes column-major: columns of the 3×3 are rows of R
        return cls(v[0:3], ca.reshape(v[3:12], 3, 3).T)

    def compose(self, child):
        """This ∘ child: the child frame in this frame's parent."""
        return Placement(self.p + self.R @ child.p, self.R @ child.R)


@dataclass(frozen=True)
class Frame:
    """World pose of a frame: origin ``p`` (m) and rotation ``R``, as SX."""

    p: ca.SX
    R: ca.SX


def axis_rotation(axis, angle):
    """Rotation by ``angle`` (rad, SX) about a constant unit ``axis`` (3 floats), by Rodrigues'
    formula, with the entries whose coefficients vanish left out (R_ij = c δ_ij + s [a]×_ij +
    (1 − c) a_i a_j)."""
    c, s = ca.cos(angle), ca.sin(angle)
    a = [float(x) for x in axis]
    skew = [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]]
    rows = []
    for i in range(3):
        row = []
        for j in range(3):
            outer = a[i] * a[j]
            # diagonal: a_i² + (1 − a_i²) c; off-diagonal: a_i a_j (1 − c) + [a]×_ij s
            coefficient_c = (1.0 - outer) if i == j else -outer
            term = ca.SX(0)
            if outer != 0.0:
                term = term + outer
            if coefficient_c != 0.0:
                term = term + coefficient_c * c
            if skew[i][j] != 0.0:
                term = term + skew[i][j] * s
            row.append(term)
        rows.append(ca.horzcat(*row))
    return ca.vertcat(*rows)


def _cross(a, b):
    return ca.vertcat(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _motion_cross(v, u):
    """Spatial motion cross product v × u for (linear, angular) pairs."""
    (v_lin, v_ang), (u_lin, u_ang) = v, u
    return _cross(v_ang, u_lin) + _cross(v_lin, u_ang), _cross(v_ang, u_ang)


def _shifted(motion, v, u, a):
    """a + v × u of one link (a where u is v)."""
    if motion.same:
        return a
    vu_lin, vu_ang = _motion_cross(v, u)
    return a[0] + vu_lin, a[1] + vu_ang


def _bilinear(x, y):
    """∂(xᵀI y)/∂Π (10) for the spatial inertia I of parameters Π = (m, h, Ixx, Ixy, Iyy, Ixz,
    Iyz, Izz) and motion vectors x, y (linear, angular): m x_l·y_l, h (x_l × y_a + y_l × x_a),
    then the inertia tensor's bilinear form in x_a, y_a."""
    (xl, xa), (yl, ya) = x, y
    return ca.vertcat(ca.dot(xl, yl), _cross(xl, ya) + _cross(yl, xa), symmetric_bilinear(xa, ya))


def symmetric_bilinear(x, y):
    """∂(xᵀI y)/∂(Ixx, Ixy, Iyy, Ixz, Iyz, Izz) for a symmetric 3×3 I (6)."""
    return ca.vertcat(x[0] * y[0], x[0] * y[1] + x[1] * y[0], x[1] * y[1], x[0] * y[2] + x[2] * y[0],
                      x[1] * y[2] + x[2] * y[1], x[2] * y[2])


def _skew(r):
    z = ca.SX(0)
    return ca.vertcat(ca.horzcat(z, -r[2], r[1]), ca.horzcat(r[2], z, -r[0]), ca.horzcat(-r[1], r[0], z))


def _scaled(axis, value):
    """Constant axis times an SX scalar, zero entries left structural zeros."""
    return ca.vertcat(*[ca.SX(0) if x == 0.0 else float(x) * value for x in axis])


@dataclass(frozen=True)
class ArmMotion:
    """Per-link motion of a Newton–Euler forward pass (link axes, (linear, angular) pairs):
    ``transforms`` (``link_transforms``), twists ``v``, reference twists ``u`` (``u`` is ``v``
    where ``same``) and reference accelerations ``a`` (gravity included as −g)."""

    transforms: list
    v: list
    u: list
    a: list
    same: bool


@dataclass(frozen=True)
class _Inertia:
    """Spatial inertia of one link about its frame origin, from its 10 parameters."""

    m: ca.SX
    h: ca.SX      # m·c (3)
    I: ca.SX      # 3×3 about the origin

    @classmethod
    def from_parameters(cls, pi):
        ixx, ixy, iyy, ixz, iyz, izz = (pi[k] for k in range(4, 10))
        inertia = ca.vertcat(ca.horzcat(ixx, ixy, ixz), ca.horzcat(ixy, iyy, iyz), ca.horzcat(ixz, iyz, izz))
        return cls(pi[0], pi[1:4], inertia)

    def times(self, lin, ang):
        """I·(ν, ω) = (m ν − h × ω, I ω + h × ν)."""
        return self.m * lin - _cross(self.h, ang), self.I @ ang + _cross(self.h, lin)

    def bias_wrench(self, v, a):
        """I a + v ×* (I v) for a twist v = (v_l, ω) and acceleration a = (a_l, a_ω), with the
        origin's classical acceleration c = a_l + ω × v_l: (m c − h × a_ω − ω × (h × ω),
        Ī a_ω + h × c + ω × Ī ω)."""
        (v_lin, omega), (a_lin, a_ang) = v, a
        classical = a_lin + _cross(omega, v_lin)
        f_lin = self.m * classical - _cross(self.h, a_ang) - _cross(omega, _cross(self.h, omega))
        f_ang = self.I @ a_ang + _cross(self.h, classical) + _cross(omega, self.I @ omega)
        return f_lin, f_ang


class SpatialArm:
    """Symbolic model of one arm.

    Parameters
    ----------
    joints : list of dict
        The description's joints (``type`` "revolute" or "prismatic", ``axis`` a unit 3-vector in
        the joint frame, ``name``).
    base : Placement
        Pose of base_link in the world.
    placements : list of Placement
        Origin of moving joint k in the frame of moving link k − 1 (fixed joints folded in).
    tip : Placement
        The tip frame in the frame of the last moving link.
    inertial : SX (10 n,)
        Per link m (kg), m·c (kg m), Ixx, Ixy, Iyy, Ixz, Iyz, Izz (kg m², about the link-frame
        origin, link axes).
    """

    def __init__(self, joints, base, placements, tip, inertial):
        if len(joints) != len(placements):
            raise ValueError(f"{len(joints)} joints but {len(placements)} joint placements")
        if inertial.numel() != N_LINK_PARAMETERS * len(joints):
            raise ValueError(f"expected {N_LINK_PARAMETERS * len(joints)} inertial parameters, "
                             f"got {inertial.numel()}")
        self.joints = joints
        self.types = [j["type"] for j in joints]
        self.axes = [[float(x) for x in j["axis"]] for j in joints]
        self.base, self.placements, self.tip = base, placements, tip
        self.inertial = inertial
        self.inertias = [_Inertia.from_parameters(inertial[N_LINK_PARAMETERS * k:N_LINK_PARAMETERS * (k + 1)])
                         for k in range(len(joints))]

    @property
    def n(self):
        return len(self.joints)

    # ----------------------------------------------------------------- kinematics
    def link_transforms(self, q):
        """Placement of every moving link in its parent link (joint motion included)."""
        out = []
        for k, (kind, axis, plc) in enumerate(zip(self.types, self.axes, self.placements)):
            if kind == "revolute":
                out.append(Placement(plc.p, plc.R @ axis_rotation(axis, q[k])))
            else:
                out.append(Placement(plc.p + plc.R @ _scaled(axis, q[k]), plc.R))
        return out

    def forward_kinematics(self, q):
        """World frames of the moving links (list of ``Frame``) and of the tip (``Frame``)."""
        world = self.base
        frames = []
        for local in self.link_transforms(q):
            world = world.compose(local)
            frames.append(Frame(world.p, world.R))
        tip = world.compose(self.tip)
        return frames, Frame(tip.p, tip.R)

    def jacobian(self, q, frames=None, tip=None, point=None):
        """Geometric Jacobian (6×n) of the tip frame origin, rows (v, ω) in world axes; with
        ``point`` (SX 3, world, m), of that point moving with the last link instead (the tip's
        Jacobian moved by D⁻¹ = [[1, [r]×], [0, 1]], r = point − tip: one cross product a column
        instead of two)."""
        if frames is None:
            frames, tip = self.forward_kinematics(q)
        point = tip.p if point is None else point
        columns = []
        for kind, axis, frame in zip(self.types, self.axes, frames):
            z = frame.R @ ca.DM(axis)
            if kind == "revolute":
                columns.append(ca.vertcat(_cross(z, point - frame.p), z))
            else:
                columns.append(ca.vertcat(z, ca.SX.zeros(3)))
        return ca.horzcat(*columns)

    def jacobian_rate_matrix(self, q, dq, frames=None, tip=None):
        """J̇(q, q̇) (6×n), the time derivative of ``jacobian`` along q̇, in closed form.

        World link rates ω_k = ω_{k−1} + z_k q̇_k (revolute), ṗ_k = ṗ_{k−1} + ω_{k−1} × (p_k − p_{k−1})
        (+ z_k q̇_k, prismatic), ż_k = ω_k × z_k; a revolute column differentiates to
        (ż_k × (p_t − p_k) + z_k × (ṗ_t − ṗ_k), ż_k), a prismatic one to (ż_k, 0).
        """
        if frames is None:
            frames, tip = self.forward_kinematics(q)
        omega, velocity, previous = ca.SX.zeros(3), ca.SX.zeros(3), self.base.p
        rates = []
        for k, (kind, axis, frame) in enumerate(zip(self.types, self.axes, frames)):
            z = frame.R @ ca.DM(axis)
            velocity = velocity + _cross(omega, frame.p - previous)
            if kind == "revolute":
                omega = omega + z * dq[k]
            else:
                velocity = velocity + z * dq[k]
            rates.append((z, _cross(omega, z), velocity))
            previous = frame.p
        tip_velocity = velocity + _cross(omega, tip.p - previous)
        columns = []
        for kind, frame, (z, z_dot, v) in zip(self.types, frames, rates):
            if kind == "revolute":
                columns.append(ca.vertcat(_cross(z_dot, tip.p - frame.p) + _cross(z, tip_velocity - v), z_dot))
            else:
                columns.append(ca.vertcat(z_dot, ca.SX.zeros(3)))
        return ca.horzcat(*columns)

    def jacobian_rate(self, q, dq, w):
        """J̇(q, q̇) w (6)."""
        return self.jacobian_rate_matrix(q, dq) @ w

    # ----------------------------------------------------------------- dynamics
    def forward_pass(self, q, dq, dqr=None, ddqr=None, gravity=None):
        """The forward half of a Newton–Euler pass: per-link twists, reference twists and
        reference accelerations (``ArmMotion``).

        Per link, with the body Jacobian J_i: v_i = J_i q̇, u_i = J_i q̇_r, a_i = J_i q̈_r + J̇_i q̇_r
        with gravity as a base acceleration −g; J̇_i q̇_r follows a_i = X a_λ + S q̈_r + u_i × S q̇.
        ``dqr`` None: u is v (plain inverse dynamics, ``ArmMotion.same``); ``ddqr`` None: q̈_r = 0.

        Parameters
        ----------
        q, dq : SX (n,)  rad or m, and their rates
        dqr, ddqr : SX (n,) or None  reference velocity and acceleration
        gravity : SX (3,) or None  acceleration of gravity in world axes (m/s²); None for 0
        """
        zero = ca.SX.zeros(3)
        v_lin, v_ang = zero, zero
        u_lin, u_ang = zero, zero
        a_lin = zero if gravity is None else -(self.base.R.T @ gravity)
        a_ang = zero
        same = dqr is None
        transforms = self.link_transforms(q)
        vs, us, accs = [], [], []
        for k, (kind, axis, x) in enumerate(zip(self.types, self.axes, transforms)):
            rt = x.R.T
            # motion transform parent -> child: ν' = Rᵀ(ν + ω × p), ω' = Rᵀω
            v_lin, v_ang = rt @ (v_lin + _cross(v_ang, x.p)), rt @ v_ang
            if not same:
                u_lin, u_ang = rt @ (u_lin + _cross(u_ang, x.p)), rt @ u_ang
            a_lin, a_ang = rt @ (a_lin + _cross(a_ang, x.p)), rt @ a_ang
            s_dq = _scaled(axis, dq[k])
            s_dqr = s_dq if same else _scaled(axis, dqr[k])
            s_ddqr = zero if ddqr is None else _scaled(axis, ddqr[k])
            if kind == "revolute":   # S = (0, axis)
                v_ang = v_ang + s_dq
                u_lin, u_ang = (v_lin, v_ang) if same else (u_lin, u_ang + s_dqr)
                # u × S q̇ with S q̇ = (0, s): (u_lin × s, u_ang × s)
                a_lin = a_lin + _cross(u_lin, s_dq)
                a_ang = a_ang + s_ddqr + _cross(u_ang, s_dq)
            else:                    # S = (axis, 0)
                v_lin = v_lin + s_dq
                u_lin, u_ang = (v_lin, v_ang) if same else (u_lin + s_dqr, u_ang)
                # u × S q̇ with S q̇ = (s, 0): (u_ang × s, 0)
                a_lin = a_lin + s_ddqr + _cross(u_ang, s_dq)
            vs.append((v_lin, v_ang))
            us.append((u_lin, u_ang))
            accs.append((a_lin, a_ang))
        return ArmMotion(transforms, vs, us, accs, same)

    def add_joint_accelerations(self, motion, ddq):
        """``motion`` with J_i q̈ added to every reference acceleration (the forward pass is
        linear in q̈_r): a pass at q̈_r = 0 gives the tip's J̇q̇_r first, from which q̈_r follows."""
        accs = [(a_lin + b_lin, a_ang + b_ang) for (a_lin, a_ang), (b_lin, b_ang)
                in zip(motion.a, self._link_motions(motion.transforms, ddq))]
        return ArmMotion(motion.transforms, motion.v, motion.u, accs, motion.same)

    def _link_motions(self, transforms, x):
        """J_i x (link axes, (linear, angular)) of every link for a joint-space vector x: the
        velocity recursion X ν_λ + S x_i without the rest of a forward pass."""
        zero = ca.SX.zeros(3)
        lin, ang = zero, zero
        out = []
        for k, (kind, axis, t) in enumerate(zip(self.types, self.axes, transforms)):
            rt = t.R.T
            lin, ang = rt @ (lin + _cross(ang, t.p)), rt @ ang
            if kind == "revolute":
                ang = ang + _scaled(axis, x[k])
            else:
                lin = lin + _scaled(axis, x[k])
            out.append((lin, ang))
        return out

    def tip_motion(self, motion, frames, gravity=None):
        """(J q̇_r, J q̈_r + J̇ q̇_r) (6 each, world axes) of the tip, J the geometric tip Jacobian
        (``jacobian``) and J̇ its rate along q̇, from the last link of a forward pass.

        J = R̃B with B the tip frame's body Jacobian and R̃ = blockdiag(R, R) its world rotation,
        so J̇q̇_r + Jq̈_r = R̃(a + ω_b × u) blockwise (Ṙ = R[ω_b]×). ``gravity`` the pass's (m/s²,
        world): its base acceleration −g is taken out again."""
        r6, p = frames[-1].R, self.tip.p
        (_, v_ang), (u_lin, u_ang), (a_lin, a_ang) = motion.v[-1], motion.u[-1], motion.a[-1]
        omega = r6 @ v_ang
        twist_lin, twist_ang = r6 @ (u_lin + _cross(u_ang, p)), r6 @ u_ang
        acc_lin = r6 @ (a_lin + _cross(a_ang, p)) + _cross(omega, twist_lin)
        acc_ang = r6 @ a_ang + _cross(omega, twist_ang)
        if gravity is not None:
            acc_lin = acc_lin + gravity
        return ca.vertcat(twist_lin, twist_ang), ca.vertcat(acc_lin, acc_ang)

    def _wrenches(self, motion):
        """Link wrenches f_i = I_i a_i + B(v_i) u_i, B(v) u = v ×* (I u) + I (v × u), as
        I (a + v × u) + v ×* (I u): two inertia products. For u = v (inverse dynamics) written
        with the classical acceleration c = a_l + ω × v_l of the origin (m v_l × v_l = 0 and the
        Jacobi identity): f = (m c − h × a_ω − ω × (h × ω), Ī a_ω + h × c + ω × Ī ω)."""
        wrenches = []
        for inertia, v, u, a in zip(self.inertias, motion.v, motion.u, motion.a):
            if motion.same:
                wrenches.append(inertia.bias_wrench(v, a))
                continue
            f_lin, f_ang = inertia.times(*_shifted(motion, v, u, a))
            iu_lin, iu_ang = inertia.times(*u)
            f_lin = f_lin + _cross(v[1], iu_lin)
            f_ang = f_ang + _cross(v[1], iu_ang) + _cross(v[0], iu_lin)
            wrenches.append((f_lin, f_ang))
        return wrenches

    def torques(self, motion):
        """Joint torques (n) of a forward pass: the backward half, τ_k = S_kᵀ(f_k + children)."""
        n = self.n
        zero = ca.SX.zeros(3)
        wrenches = self._wrenches(motion)
        tau = [None] * n
        child_lin, child_ang = zero, zero
        for k in reversed(range(n)):
            f_lin, f_ang = wrenches[k]
            f_lin, f_ang = f_lin + child_lin, f_ang + child_ang
            axis = ca.DM(self.axes[k])
            tau[k] = ca.dot(axis, f_ang if self.types[k] == "revolute" else f_lin)
            # force transform child -> parent: f' = R f, n' = R n + p × (R f)
            x = motion.transforms[k]
            child_lin = x.R @ f_lin
            child_ang = x.R @ f_ang + _cross(x.p, child_lin)
        return ca.vertcat(*tau)

    def torque_regressor_transpose(self, motion, s):
        """Yᵀs (10n) for the torques τ = YΠ of ``torques(motion)``, Π this arm's parameters,
        without Y: sᵀτ = Σ σ_iᵀf_i with σ_i = J_i s (a forward pass of s), and
        σᵀf = φ(σ, a + v × u) − φ(v × σ, u), φ(x, y) = xᵀI y linear in the 10 parameters
        (σᵀ(v ×* w) = −(v × σ)ᵀw)."""
        out = []
        for sigma, v, u, a in zip(self._link_motions(motion.transforms, s), motion.v, motion.u, motion.a):
            out.append(_bilinear(sigma, _shifted(motion, v, u, a)) - _bilinear(_motion_cross(v, sigma), u))
        return ca.vertcat(*out)

    def slotine_li(self, q, dq, dqr, ddqr, gravity):
        """M(q) q̈_r + C(q, q̇) q̇_r + G(q) (n), one Newton–Euler pass with two velocities.

        Per link, with the body Jacobian J_i (twist v_i = J_i q̇, reference twist u_i = J_i q̇_r)
        and the reference acceleration a_i = J_i q̈_r + J̇_i q̇_r (gravity as a base acceleration
        −g), the link wrench is  f_i = I_i a_i + B(v_i) u_i,  B(v) = v×* I + I v×.
        B is skew, so Ṁ − 2C = Σ (J̇ᵀIJ − JᵀIJ̇) − 2 JᵀBJ is skew; B(v) v = v×* I v, so
        q̇_r = q̇ gives inverse dynamics (``dqr is dq``: one velocity pass).

        Parameters
        ----------
        q, dq, dqr, ddqr : SX (n,)  rad or m, and their rates
        gravity : SX (3,) or None  acceleration of gravity in world axes (m/s²); None for 0
        """
        return self.torques(self.forward_pass(q, dq, None if dqr is dq else dqr, ddqr, gravity))

    def inverse_dynamics(self, q, dq, ddq, gravity):
        """τ = M q̈ + C q̇ + G (n)."""
        return self.slotine_li(q, dq, dq, ddq, gravity)

    def mass_matrix(self, q):
        """M(q) (n×n) by the composite-rigid-body algorithm.

        Composite inertias (m, h, I about the link origin) move to the parent frame, for a child
        at (R, p), as m' = m, h' = Rh + m p, I' = R I Rᵀ − m[p]×[p]× − [p]×[Rh]× − [Rh]×[p]×
        (linear in the parameters, no division; with [a]×[b]× = b aᵀ − (a·b)·1 the last two are
        2(p·h)·1 − p hᵀ − h pᵀ, and only the six distinct entries of the symmetric I' are
        formed); then F = I^c_i S_i is carried towards the base and M_ij = S_jᵀF.
        """
        n = self.n
        transforms = self.link_transforms(q)
        composite = [_Inertia(x.m, x.h, x.I) for x in self.inertias]
        for k in reversed(range(1, n)):
            c, x = composite[k], transforms[k]
            h = x.R @ c.h
            px = _skew(x.p)
            rotated = x.R @ c.I
            moved = ca.SX(3, 3)
            for i in range(3):
                for j in range(i + 1):
                    entry = ca.dot(rotated[i, :].T, x.R[j, :].T) - x.p[i] * h[j] - h[i] * x.p[j]
                    moved[i, j] = moved[j, i] = entry
            moved = moved - c.m * (px @ px) + 2 * ca.dot(x.p, h) * ca.SX.eye(3)
            parent = composite[k - 1]
            composite[k - 1] = _Inertia(parent.m + c.m, parent.h + h + c.m * x.p, parent.I + moved)
        mass = ca.SX.zeros(n, n)
        for i in range(n):
            axis = ca.DM(self.axes[i])
            zero = ca.SX.zeros(3)
            f_lin, f_ang = composite[i].times(zero, axis) if self.types[i] == "revolute" \
                else composite[i].times(axis, zero)
            for j in reversed(range(i + 1)):
                if j < i:   # wrench of link j + 1 moved to link j's frame
                    x = transforms[j + 1]
                    f_lin = x.R @ f_lin
                    f_ang = x.R @ f_ang + _cross(x.p, f_lin)
                mass[i, j] = ca.dot(ca.DM(self.axes[j]), f_ang if self.types[j] == "revolute" else f_lin)
                mass[j, i] = mass[i, j]
        return mass

    def coriolis_matrix(self, q, dq):
        """C(q, q̇) (n×n) of ``slotine_li`` (Ṁ − 2C skew), linear in the reference velocity."""
        w = ca.SX.sym("w", self.n)
        return ca.jacobian(self.slotine_li(q, dq, w, ca.DM.zeros(self.n), None), w)

    def gravity_torque(self, q, gravity):
        """G(q) (n): joint torques holding the arm against gravity (N m or N)."""
        zero = ca.DM.zeros(self.n)
        return self.slotine_li(q, zero, zero, zero, gravity)

    def energies(self, q, dq, gravity):
        """Kinetic and potential energy (J), linear in the inertial parameters.

        Kinetic ½ Σ v_iᵀ I_i v_i of the link twists; potential −Σ gᵀ(m_i p_i + R_i h_i)."""
        kinetic, potential = 0, 0
        world = self.base
        transforms = self.link_transforms(q)
        for inertia, x, (v_lin, v_ang) in zip(self.inertias, transforms, self._link_motions(transforms, dq)):
            h_lin, h_ang = inertia.times(v_lin, v_ang)
            kinetic += 0.5 * (ca.dot(v_lin, h_lin) + ca.dot(v_ang, h_ang))
            world = world.compose(x)
            potential -= ca.dot(gravity, inertia.m * world.p + world.R @ inertia.h)
        return kinetic, potential
