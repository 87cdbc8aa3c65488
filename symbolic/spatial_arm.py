"""One spatial serial arm (six revolute or prismatic joints) on CasADi SX.

Forward kinematics, the tip Jacobian and recursive Newton–Euler dynamics with the inertial
parameters as symbols. Everything is recursive over the links, so the expressions grow like
the number of joints n (no expanded Lagrangian, no symbolic mass matrix differentiated in q).

Conventions (SPATIAL.md):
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

__all__ = ["Placement", "Frame", "SpatialArm", "axis_rotation", "N_LINK_PARAMETERS"]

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


def _skew(r):
    z = ca.SX(0)
    return ca.vertcat(ca.horzcat(z, -r[2], r[1]), ca.horzcat(r[2], z, -r[0]), ca.horzcat(-r[1], r[0], z))


def _scaled(axis, value):
    """Constant axis times an SX scalar, zero entries left structural zeros."""
    return ca.vertcat(*[ca.SX(0) if x == 0.0 else float(x) * value for x in axis])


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

    def jacobian(self, q, frames=None, tip=None):
        """Geometric Jacobian (6×n) of the tip frame origin, rows (v, ω) in world axes."""
        if frames is None:
            frames, tip = self.forward_kinematics(q)
        columns = []
        for kind, axis, frame in zip(self.types, self.axes, frames):
            z = frame.R @ ca.DM(axis)
            if kind == "revolute":
                columns.append(ca.vertcat(_cross(z, tip.p - frame.p), z))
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
    def slotine_li(self, q, dq, dqr, ddqr, gravity):
        """M(q) q̈_r + C(q, q̇) q̇_r + G(q) (n), one Newton–Euler pass with two velocities.

        Per link, with the body Jacobian J_i (twist v_i = J_i q̇, reference twist u_i = J_i q̇_r)
        and the reference acceleration a_i = J_i q̈_r + J̇_i q̇_r (gravity as a base acceleration
        −g), the link wrench is  f_i = I_i a_i + B(v_i) u_i,  B(v) = v×* I + I v×.
        B is skew, so Ṁ − 2C = Σ (J̇ᵀIJ − JᵀIJ̇) − 2 JᵀBJ is skew; B(v) v = v×* I v, so
        q̇_r = q̇ gives inverse dynamics. J̇_i q̇_r follows a_i = X a_λ + S q̈_r + u_i × S q̇.

        Parameters
        ----------
        q, dq, dqr, ddqr : SX (n,)  rad or m, and their rates
        gravity : SX (3,) or None  acceleration of gravity in world axes (m/s²); None for 0
        """
        n = self.n
        zero = ca.SX.zeros(3)
        v_lin, v_ang = zero, zero
        u_lin, u_ang = zero, zero
        a_lin = zero if gravity is None else -(self.base.R.T @ gravity)
        a_ang = zero
        transforms = self.link_transforms(q)
        wrenches = []
        for k, (kind, axis, x) in enumerate(zip(self.types, self.axes, transforms)):
            rt = x.R.T
            # motion transform parent -> child: ν' = Rᵀ(ν + ω × p), ω' = Rᵀω
            v_lin, v_ang = rt @ (v_lin + _cross(v_ang, x.p)), rt @ v_ang
            u_lin, u_ang = rt @ (u_lin + _cross(u_ang, x.p)), rt @ u_ang
            a_lin, a_ang = rt @ (a_lin + _cross(a_ang, x.p)), rt @ a_ang
            s_dq, s_dqr, s_ddqr = (_scaled(axis, value[k]) for value in (dq, dqr, ddqr))
            if kind == "revolute":   # S = (0, axis)
                v_ang, u_ang = v_ang + s_dq, u_ang + s_dqr
                # u × S q̇ with S q̇ = (0, s): (u_lin × s, u_ang × s)
                a_lin = a_lin + _cross(u_lin, s_dq)
                a_ang = a_ang + s_ddqr + _cross(u_ang, s_dq)
            else:                    # S = (axis, 0)
                v_lin, u_lin = v_lin + s_dq, u_lin + s_dqr
                # u × S q̇ with S q̇ = (s, 0): (u_ang × s, 0)
                a_lin = a_lin + s_ddqr + _cross(u_ang, s_dq)
            inertia = self.inertias[k]
            f_lin, f_ang = inertia.times(a_lin, a_ang)
            # B(v) u = v ×* (I u) + I (v × u)
            iu_lin, iu_ang = inertia.times(u_lin, u_ang)
            vu_lin = _cross(v_ang, u_lin) + _cross(v_lin, u_ang)
            vu_ang = _cross(v_ang, u_ang)
            ivu_lin, ivu_ang = inertia.times(vu_lin, vu_ang)
            f_lin = f_lin + _cross(v_ang, iu_lin) + ivu_lin
            f_ang = f_ang + _cross(v_ang, iu_ang) + _cross(v_lin, iu_lin) + ivu_ang
            wrenches.append((f_lin, f_ang))
        tau = [None] * n
        child_lin, child_ang = zero, zero
        for k in reversed(range(n)):
            f_lin, f_ang = wrenches[k]
            f_lin, f_ang = f_lin + child_lin, f_ang + child_ang
            axis = ca.DM(self.axes[k])
            tau[k] = ca.dot(axis, f_ang if self.types[k] == "revolute" else f_lin)
            # force transform child -> parent: f' = R f, n' = R n + p × (R f)
            x = transforms[k]
            child_lin = x.R @ f_lin
            child_ang = x.R @ f_ang + _cross(x.p, child_lin)
        return ca.vertcat(*tau)

    def inverse_dynamics(self, q, dq, ddq, gravity):
        """τ = M q̈ + C q̇ + G (n)."""
        return self.slotine_li(q, dq, dq, ddq, gravity)

    def mass_matrix(self, q):
        """M(q) (n×n) by the composite-rigid-body algorithm.

        Composite inertias (m, h, I about the link origin) move to the parent frame, for a child
        at (R, p), as m' = m, h' = Rh + m p, I' = R I Rᵀ − m[p]×[p]× − [p]×[Rh]× − [Rh]×[p]×
        (linear in the parameters, no division); then F = I^c_i S_i is carried towards the base
        and M_ij = S_jᵀF.
        """
        n = self.n
        transforms = self.link_transforms(q)
        composite = [_Inertia(x.m, x.h, x.I) for x in self.inertias]
        for k in reversed(range(1, n)):
            c, x = composite[k], transforms[k]
            h = x.R @ c.h
            px, hx = _skew(x.p), _skew(h)
            moved = x.R @ c.I @ x.R.T - c.m * (px @ px) - px @ hx - hx @ px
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
        zero = ca.SX.zeros(3)
        v_lin, v_ang = zero, zero
        kinetic, potential = 0, 0
        world = self.base
        for k, (kind, axis, x) in enumerate(zip(self.types, self.axes, self.link_transforms(q))):
            rt = x.R.T
            v_lin, v_ang = rt @ (v_lin + _cross(v_ang, x.p)), rt @ v_ang
            if kind == "revolute":
                v_ang = v_ang + _scaled(axis, dq[k])
            else:
                v_lin = v_lin + _scaled(axis, dq[k])
            inertia = self.inertias[k]
            h_lin, h_ang = inertia.times(v_lin, v_ang)
            kinetic += 0.5 * (ca.dot(v_lin, h_lin) + ca.dot(v_ang, h_ang))
            world = world.compose(x)
            potential -= ca.dot(gravity, inertia.m * world.p + world.R @ inertia.h)
        return kinetic, potential
