"""Independent full-coordinate reference for the spatial two-arm closed chain (Pinocchio).

Written against docs/conventions.md only; it shares no derivation with ``symbolic/``. Each arm
is Pinocchio's model of its URDF (``pin.buildModelFromUrdf``), placed in the world at its base
pose; its mass matrix comes from CRBA, its velocity and gravity torques from RNEA
(``nonLinearEffects``), its tip Jacobian from ``computeFrameJacobian`` (LOCAL_WORLD_ALIGNED) and
J̇q̇ from the frame's classical acceleration. The object is a free rigid body. The closed chain is
a KKT solve over the 30 unknowns (q̈_a, q̈_b, object acceleration, F_a, F_b) with the two 6-D grasp
constraints, and arm b's joints come from Newton on the SE(3) closure error.

Units: metres, radians, kilograms, seconds; N, N m, kg m², J, W.

Conventions (docs/conventions.md, Spatial):

* poses ``[x, y, z, roll, pitch, yaw]``, R = Rz(yaw) Ry(pitch) Rx(roll); ``base`` is base_link in
  the world, ``grasp`` the tip frame in the object frame; the object's centre of mass sits at
  ``object_com`` in the object frame, its inertia ``[ixx, iyy, izz, ixy, ixz, iyz]`` is about the
  COM in object axes: Pinocchio's ``pin.Inertia(m, c, I_c)``, a spatial inertia at the frame's origin.
* twists and wrenches (linear, angular) in world axes; ẋ_o = (v, ω) of the object frame's origin;
  J_i the tip frame's geometric Jacobian in world axes; F_i the wrench arm i applies to the object
  at its grasp point.
* arm i: M_i q̈_i + C_i q̇_i + G_i + J_iᵀ F_i + d_i = τ_i;
  object: M_o a_o + c_o + G_o = D_aᵀ F_a + D_bᵀ F_b + d_o with a_o the frame origin's classical
  acceleration, from Pinocchio's spatial algebra in object axes: the body's wrench at its origin is
  I a + v ×* I v with its spatial acceleration a = (Rᵀv̇ − ω_b × ν_b, Rᵀω̇) (ν_b, ω_b its twist in
  object axes), rotated to world axes; G_o = −(I (Rᵀg, 0)) rotated to world axes;
  D_i = [[1, −[r_i]×], [0, 1]], r_i = R_o g_i. d_o is a wrench applied to the object at its
  frame's origin, as docs/conventions.md writes it ("m v̇ − m g = f_a + f_b (+ d_o)" at c = 0); the
  planar model keeps the paper's sign (d_o beside G_o).
* internal wrench f = ½ R̃ᵀ (D_aᵀ F_a − D_bᵀ F_b), R̃ = blockdiag(R_o, R_o) (object frame, at its
  origin).
* reduced form (paper eq. 16, docs/conventions.md's D⁺ = ½[D_a⁻¹, D_b⁻¹]):
  τ = H q̈ + N q̇ + G + Bᵀ f + d with H = M_t T + Aᵀ M_o D_a⁻¹ J_a, G = G_t + Aᵀ G_o,
  Aᵀ = J_tᵀ D⁺ᵀ, Bᵀ = [J_aᵀ D_a⁻ᵀ R̃; −J_bᵀ D_b⁻ᵀ R̃] (the P that makes F = D⁺ᵀ F_o + P f hold with
  the f above), d = d_t − Aᵀ d_o, T = [1; J_b⁻¹ D_b D_a⁻¹ J_a].
"""
from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np
import pinocchio as pin

__all__ = [
    "rpy_matrix",
    "pose_se3",
    "skew",
    "grasp_map",
    "kin_names",
    "theta_names",
    "ArmModel",
    "Accelerations",
    "ReducedTerms",
    "State",
    "SpatialReference",
    "random_states",
]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


# --------------------------------------------------------------------------
# small SE(3) helpers
# --------------------------------------------------------------------------
def rpy_matrix(rpy):
    """R = Rz(yaw) Ry(pitch) Rx(roll) (URDF fixed-axis convention), (3, 3)."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry @ rx


def pose_se3(pose, name="pose"):
    """pin.SE3 of a pose [x, y, z, roll, pitch, yaw] (m, rad)."""
    pose = np.asarray(pose, dtype=float)
    if pose.shape != (6,) or not np.all(np.isfinite(pose)):
        raise ValueError(f"{name}: expected 6 finite numbers [x, y, z, roll, pitch, yaw], got {pose!r}")
    return pin.SE3(rpy_matrix(pose[3:]), pose[:3].copy())


def skew(v):
    """[v]× (3, 3) with [v]× w = v × w."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def grasp_map(r):
    """D = [[1, −[r]×], [0, 1]] (6, 6): the tip twist from the object twist, r the COM→grasp vector."""
    D = np.eye(6)
    D[:3, 3:] = -skew(r)
    return D


def _vec(name, v, n):
    a = np.asarray(v, dtype=float)
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: expected {n} finite numbers, got shape {a.shape}")
    return a


# --------------------------------------------------------------------------
# one arm
# --------------------------------------------------------------------------
class ArmModel:
    """One serial arm: Pinocchio's model of a URDF chain, placed in the world.

    Joints of the URDF that are not on the chain base_link → tip_link are locked at their neutral
    value (``pin.buildReducedModel``); base_link is moved to ``base_pose`` by folding the placement
    into the joints and frames attached to the universe, so ``data.oMf`` and LOCAL_WORLD_ALIGNED
    quantities are in world coordinates and the model's gravity is the world's.

    Parameters
    ----------
    urdf : str or Path, the URDF file.
    base_link, tip_link : str, link names; the tip link's frame is the end-effector frame.
    base_pose : (6,) pose of base_link in the world [m, rad].
    gravity : (3,) acceleration of gravity, world axes [m/s²].
    tag : str, for messages ("a", "b").
    """

    def __init__(self, urdf, base_link, tip_link, base_pose, gravity, tag="arm"):
        self.tag = tag
        self.urdf = Path(urdf)
        if not self.urdf.is_file():
            raise FileNotFoundError(f"arm {tag}: URDF file {self.urdf} does not exist")
        full = pin.buildModelFromUrdf(str(self.urdf))
        for link in (base_link, tip_link):
            if not full.existFrame(link, pin.FrameType.BODY):
                raise ValueError(f"arm {tag}: {self.urdf.name} has no link named {link!r}")
        base_joint = full.frames[full.getFrameId(base_link, pin.FrameType.BODY)].parentJoint
        tip_joint = full.frames[full.getFrameId(tip_link, pin.FrameType.BODY)].parentJoint
        upstream = set(full.supports[base_joint])
        chain = [j for j in full.supports[tip_joint] if j not in upstream]
        if base_joint not in full.supports[tip_joint]:
            raise ValueError(f"arm {tag}: in {self.urdf.name}, {tip_link!r} is not downstream of {base_link!r}")
        for j in chain:
            if full.joints[j].nq != 1 or full.joints[j].nv != 1:
                raise ValueError(f"arm {tag}: joint {full.names[j]!r} of {self.urdf.name} has nq = "
                                 f"{full.joints[j].nq}, nv = {full.joints[j].nv}; expected a 1-DOF "
                                 "revolute or prismatic joint")
        lock = [j for j in range(1, full.njoints) if j not in chain]
        model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
        self.joint_names = [model.names[j] for j in range(1, model.njoints)]
        self.n = model.nv
        base_id = model.getFrameId(base_link, pin.FrameType.BODY)
        if model.frames[base_id].parentJoint != 0:
            raise ValueError(f"arm {tag}: {base_link!r} moves after locking the joints off the chain")
        self.base_pose = pose_se3(base_pose, f"arm {tag} base")
        world = self.base_pose * model.frames[base_id].placement.inverse()
        for j in range(1, model.njoints):
            if model.parents[j] == 0:
                model.jointPlacements[j] = world * model.jointPlacements[j]
        for k in range(1, len(model.frames)):
            if model.frames[k].parentJoint == 0:
                model.frames[k].placement = world * model.frames[k].placement
        model.gravity = pin.Motion(np.concatenate([_vec("gravity", gravity, 3), np.zeros(3)]))
        self.model = model
        self.data = model.createData()
        self.base_frame = base_id
        self.tip_frame = model.getFrameId(tip_link, pin.FrameType.BODY)

    # -- layout (docs/model-layout.md) ----------------------------------------
    def kin_blocks(self):
        """[(name, pin.SE3)] of ``base``, ``joint1..n`` and ``tip`` as docs/model-layout.md defines them.

        base: base_link in the world; joint k: moving joint k's origin in the frame of the previous
        moving link (base_link for k = 1), fixed joints folded in (Pinocchio's jointPlacements);
        tip: the tip frame in moving link n's frame.
        """
        m = self.model
        blocks = [("base", self.base_pose)]
        for j in range(1, m.njoints):
            placement = m.jointPlacements[j]
            if m.parents[j] == 0:      # undo the world placement folded in at construction
                placement = self.base_pose.inverse() * placement
            blocks.append((f"joint{j}", placement))
        blocks.append(("tip", m.frames[self.tip_frame].placement))
        return blocks

    def link_parameters(self):
        """(n, 10) rows [m, m cx, m cy, m cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz] per moving link, about the
        link frame origin in link axes (Pinocchio's dynamic parameters; fixed links merged)."""
        return np.array([self.model.inertias[j].toDynamicParameters() for j in range(1, self.model.njoints)])

    # -- kinematics -------------------------------------------------------
    def tip_pose(self, q):
        """World pose of the tip frame, pin.SE3."""
        q = _vec(f"q_{self.tag}", q, self.n)
        pin.framesForwardKinematics(self.model, self.data, q)
        return pin.SE3(self.data.oMf[self.tip_frame])

    def jacobian(self, q, frame=_LWA):
        """Tip Jacobian (6, n), rows (linear, angular); LOCAL_WORLD_ALIGNED (world axes) by default."""
        q = _vec(f"q_{self.tag}", q, self.n)
        return pin.computeFrameJacobian(self.model, self.data, q, self.tip_frame, frame).copy()

    def terms(self, q, dq):
        """Dynamic terms at (q, q̇).

        Returns
        -------
        dict with M (n, n) [kg m²]; h (n,) = C q̇ + G [N m]; G (n,) [N m]; J (6, n);
        Jdot_dq (6,) J̇ q̇ = classical tip acceleration at q̈ = 0 [m/s², rad/s²]; pose (pin.SE3).
        """
        m, d = self.model, self.data
        q = _vec(f"q_{self.tag}", q, self.n)
        dq = _vec(f"dq_{self.tag}", dq, self.n)
        M = pin.crba(m, d, q).copy()
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(m, d, q, dq).copy()
        G = pin.computeGeneralizedGravity(m, d, q).copy()
        pin.forwardKinematics(m, d, q, dq, np.zeros(self.n))
        pin.updateFramePlacements(m, d)
        a0 = pin.getFrameClassicalAcceleration(m, d, self.tip_frame, _LWA).vector.copy()
        pose = pin.SE3(d.oMf[self.tip_frame])
        J = pin.computeFrameJacobian(m, d, q, self.tip_frame, _LWA).copy()
        return dict(M=M, h=h, G=G, J=J, Jdot_dq=a0, pose=pose)

    def tip_acceleration(self, q, dq, ddq):
        """Classical acceleration of the tip frame (linear of its origin, angular), world axes (6,)."""
        pin.forwardKinematics(self.model, self.data, q, dq, ddq)
        pin.updateFramePlacements(self.model, self.data)
        return pin.getFrameClassicalAcceleration(self.model, self.data, self.tip_frame, _LWA).vector.copy()

    def energy(self, q, dq):
        """(kinetic ½ q̇ᵀ M q̇, potential −Σ m_k g·c_k) of the arm's moving links [J]."""
        T = pin.computeKineticEnergy(self.model, self.data, q, dq)
        U = pin.computePotentialEnergy(self.model, self.data, q)
        return float(T), float(U)

    def inverse_kinematics(self, target, q_seed, tol=1e-13, max_iter=60):
        """Joints putting the tip frame at ``target`` (pin.SE3), by Newton from ``q_seed``.

        Newton on e(q) = log6(tip(q)⁻¹ target) with the exact Jacobian −Jlog6 J_local (6-DOF arms),
        steps limited to 0.5 rad. Converges to ‖e‖ < tol or raises RuntimeError naming the arm.
        """
        if self.n != 6:
            raise ValueError(f"arm {self.tag}: inverse kinematics needs 6 joints, the chain has {self.n}")
        m, d = self.model, self.data
        q = _vec(f"q_{self.tag} seed", q_seed, 6).copy()
        err = np.inf
        for _ in range(max_iter):
            pin.framesForwardKinematics(m, d, q)
            iMd = d.oMf[self.tip_frame].actInv(target)
            e = pin.log6(iMd).vector
            err = float(np.linalg.norm(e))
            if err < tol:
                return q
            J = -pin.Jlog6(iMd.inverse()) @ pin.computeFrameJacobian(m, d, q, self.tip_frame,
                                                                      pin.ReferenceFrame.LOCAL)
            step = -np.linalg.solve(J, e)
            s = np.max(np.abs(step))
            if s > 0.5:
                step *= 0.5 / s
            q = q + step
        raise RuntimeError(f"arm {self.tag}: inverse kinematics did not converge in {max_iter} "
                           f"iterations (last |log6 error| = {err:.3e}, tolerance {tol:.1e})")


_POSE = ["x", "y", "z", "R00", "R01", "R02", "R10", "R11", "R12", "R20", "R21", "R22"]
_LINK = ["m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz"]


def kin_names(n=6):
    """Names of :meth:`SpatialReference.kin`, in order (docs/model-layout.md)."""
    blocks = ["base"] + [f"joint{k}" for k in range(1, n + 1)] + ["tip", "grasp"]
    return ["gravity_x", "gravity_y", "gravity_z"] + [f"{tag}.{b}.{c}" for tag in "ab" for b in blocks for c in _POSE]


def theta_names(n=6):
    """Names of :meth:`SpatialReference.theta`, in order (docs/model-layout.md)."""
    arms = [f"{tag}.link{k}.{c}" for tag in "ab" for k in range(1, n + 1) for c in _LINK]
    return arms + ["object." + c for c in ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")]


# --------------------------------------------------------------------------
# results
# --------------------------------------------------------------------------
class Accelerations(NamedTuple):
    """Closed-chain forward dynamics (world axes unless said).

    ddq_a, ddq_b : (6,) joint accelerations [rad/s² or m/s²].
    F : (2, 6) wrench (force, moment) each arm applies to the object at its grasp point [N, N m].
    f : (6,) internal wrench ½ R̃ᵀ (D_aᵀF_a − D_bᵀF_b), object frame, about the COM [N, N m].
    ddx_o : (6,) object acceleration (v̇_COM, ω̇) [m/s², rad/s²].
    """

    ddq_a: np.ndarray
    ddq_b: np.ndarray
    F: np.ndarray
    f: np.ndarray
    ddx_o: np.ndarray


class ReducedTerms(NamedTuple):
    """Terms of the reduced equation τ = H q̈ + N q̇ + G + Bᵀ f + d at a closed state (module doc).

    H (12, 6); Ndq (12,) the velocity-product torques N q̇ (N itself is not unique, N q̇ is);
    G (12,); Bt (12, 6) = Bᵀ; T (12, 6); Tdot_dq (12,) = Ṫ q̇ = (0, q̈_b at q̈_a = 0);
    A (6, 12) = D⁺ J_t, so d = d_t − Aᵀ d_o; dq_b (6,); dx_o (6,) object twist.
    """

    H: np.ndarray
    Ndq: np.ndarray
    G: np.ndarray
    Bt: np.ndarray
    T: np.ndarray
    Tdot_dq: np.ndarray
    A: np.ndarray
    dq_b: np.ndarray
    dx_o: np.ndarray


class State(NamedTuple):
    """A closed, velocity-consistent state with random inputs (see :func:`random_states`)."""

    q_a: np.ndarray
    q_b: np.ndarray
    dq_a: np.ndarray
    dq_b: np.ndarray
    tau: np.ndarray
    d_t: np.ndarray
    d_o: np.ndarray


# --------------------------------------------------------------------------
# the closed chain
# --------------------------------------------------------------------------
def _pair(name, v):
    if isinstance(v, (str, Path)):
        return v, v
    if len(v) != 2:
        raise ValueError(f"{name}: expected one value or a pair (arm a, arm b), got {v!r}")
    return tuple(v)


class SpatialReference:
    """Two 6-DOF arms rigidly holding one free rigid body; full coordinates, KKT solve.

    Parameters
    ----------
    urdf_a, urdf_b : URDF files of arm a and arm b.
    base_link, tip_link : str, or a pair (arm a, arm b).
    base_a, base_b : (6,) pose of each base_link in the world [m, rad].
    grasp_a, grasp_b : (6,) pose of each tip frame in the object frame [m, rad].
    object_mass : float [kg].
    object_inertia : (6,) [ixx, iyy, izz, ixy, ixz, iyz] about the COM, object axes [kg m²].
    gravity : (3,) world axes [m/s²].
    object_com : (3,) the COM in the object frame [m], default 0.

    Dynamics at a state whose closure residual exceeds ``closure_tolerance`` (1e-9, m and rad)
    are refused with a ValueError.
    """

    closure_tolerance = 1e-9

    def __init__(self, urdf_a, urdf_b, base_link, tip_link, base_a, base_b, grasp_a, grasp_b,
                 object_mass, object_inertia, gravity, object_com=(0.0, 0.0, 0.0)):
        bl, tl = _pair("base_link", base_link), _pair("tip_link", tip_link)
        self.gravity = _vec("gravity", gravity, 3)
        self.arms = (ArmModel(urdf_a, bl[0], tl[0], base_a, self.gravity, "a"),
                     ArmModel(urdf_b, bl[1], tl[1], base_b, self.gravity, "b"))
        for arm in self.arms:
            if arm.n != 6:
                raise ValueError(f"arm {arm.tag}: the spatial closed chain needs 6 joints, "
                                 f"{arm.urdf.name} has {arm.n} from {bl} to {tl}")
        self.grasp = (pose_se3(grasp_a, "grasp_a"), pose_se3(grasp_b, "grasp_b"))
        self.mass = float(object_mass)
        ixx, iyy, izz, ixy, ixz, iyz = _vec("object_inertia", object_inertia, 6)
        self.inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        if not self.mass > 0 or np.linalg.eigvalsh(self.inertia).min() <= 0:
            raise ValueError("object: expected a positive mass and a positive definite inertia tensor")
        self.com = _vec("object_com", object_com, 3)
        self.body = pin.Inertia(self.mass, self.com, self.inertia)

    # -- layout (docs/model-layout.md) ----------------------------------------
    def kin(self):
        """The 219-vector ``kin`` of docs/model-layout.md (names: :func:`kin_names`)."""
        out = [self.gravity]
        for arm, grasp in zip(self.arms, self.grasp):
            for _, X in arm.kin_blocks() + [("grasp", grasp)]:
                out += [X.translation, X.rotation.ravel()]      # R row-major
        return np.concatenate(out)

    def theta(self):
        """The 130-vector Θ of docs/model-layout.md (names: :func:`theta_names`); the object's block
        is Pinocchio's ``toDynamicParameters`` of its spatial inertia at the frame's origin."""
        obj = self.body.toDynamicParameters()
        return np.concatenate([self.arms[0].link_parameters().ravel(), self.arms[1].link_parameters().ravel(), obj])

    # -- kinematics -------------------------------------------------------
    def object_pose(self, q_a):
        """World pose of the object frame, pin.SE3: tip_a(q_a) · grasp_a⁻¹."""
        return self.arms[0].tip_pose(q_a) * self.grasp[0].inverse()

    def closure_residual(self, q_a, q_b):
        """log6(tip_b(q_b)⁻¹ · object_pose(q_a) · grasp_b) (6,), tip-b frame [m, rad]."""
        target = self.object_pose(q_a) * self.grasp[1]
        return pin.log6(self.arms[1].tip_pose(q_b).actInv(target)).vector.copy()

    def close(self, q_a, q_b_seed, tol=1e-13):
        """Arm b's joints closing the chain at q_a, by Newton from ``q_b_seed`` (branch of the seed)."""
        target = self.object_pose(q_a) * self.grasp[1]
        return self.arms[1].inverse_kinematics(target, q_b_seed, tol=tol)

    def _grasp_geometry(self, pose_o):
        R = pose_o.rotation
        r = [R @ g.translation for g in self.grasp]
        return R, r, [grasp_map(ri) for ri in r]

    def object_twist(self, q_a, dq_a):
        """ẋ_o = D_a⁻¹ J_a q̇_a = (v, ω) of the object frame's origin, world axes (6,)."""
        _, _, (Da, _) = self._grasp_geometry(self.object_pose(q_a))
        return np.linalg.solve(Da, self.arms[0].jacobian(q_a) @ _vec("dq_a", dq_a, 6))

    def dependent_rates(self, q_a, q_b, dq_a):
        """q̇_b = J_b⁻¹ D_b D_a⁻¹ J_a q̇_a (6,) for a closed (q_a, q_b)."""
        _, _, (_, Db) = self._grasp_geometry(self.object_pose(q_a))
        return np.linalg.solve(self.arms[1].jacobian(q_b), Db @ self.object_twist(q_a, dq_a))

    def T(self, q_a, q_b):
        """T = [1; J_b⁻¹ D_b D_a⁻¹ J_a] (12, 6)."""
        _, _, (Da, Db) = self._grasp_geometry(self.object_pose(q_a))
        T1 = np.linalg.solve(self.arms[1].jacobian(q_b), Db @ np.linalg.solve(Da, self.arms[0].jacobian(q_a)))
        return np.vstack([np.eye(6), T1])

    # -- dynamics ---------------------------------------------------------
    def _object_terms(self, pose_o, dx_o):
        """M_o (6, 6), c_o and G_o (6,) in world axes at the object frame's origin (module
        docstring), from Pinocchio's Inertia and Motion algebra in object axes."""
        R = pose_o.rotation
        Rt = np.zeros((6, 6))
        Rt[:3, :3] = Rt[3:, 3:] = R
        Mo = Rt @ self.body.matrix() @ Rt.T
        v = pin.Motion(R.T @ dx_o[:3], R.T @ dx_o[3:])
        # classical acceleration 0: spatial acceleration (−ω_b × ν_b, 0)
        a = pin.Motion(-np.cross(v.angular, v.linear), np.zeros(3))
        co = Rt @ (self.body * a + v.cross(self.body * v)).vector
        Go = -Rt @ (self.body * pin.Motion(R.T @ self.gravity, np.zeros(3))).vector
        return Mo, co, Go

    def _setup(self, q_a, q_b, dq_a):
        q_a, q_b, dq_a = _vec("q_a", q_a, 6), _vec("q_b", q_b, 6), _vec("dq_a", dq_a, 6)
        residual = np.linalg.norm(self.closure_residual(q_a, q_b))
        if residual > self.closure_tolerance:
            raise ValueError(f"q_b does not close the chain at q_a: |closure residual| = {residual:.2e} "
                             f"> {self.closure_tolerance:.0e} (use close(q_a, seed))")
        ta = self.arms[0].terms(q_a, dq_a)
        pose_o = ta["pose"] * self.grasp[0].inverse()
        R, (ra, rb), (Da, Db) = self._grasp_geometry(pose_o)
        dx_o = np.linalg.solve(Da, ta["J"] @ dq_a)
        Jb = self.arms[1].jacobian(q_b)
        dq_b = np.linalg.solve(Jb, Db @ dx_o)
        tb = self.arms[1].terms(q_b, dq_b)
        w = dx_o[3:]
        Ddot = [np.concatenate([np.cross(w, np.cross(w, r)), np.zeros(3)]) for r in (ra, rb)]
        return dict(ta=ta, tb=tb, pose_o=pose_o, R=R, D=(Da, Db), dx_o=dx_o, dq_b=dq_b, Ddot=Ddot)

    def forward_dynamics(self, q_a, q_b, dq_a, tau, d_t=None, d_o=None):
        """Closed-chain forward dynamics by the 30 × 30 KKT solve.

        Unknowns z = (q̈_a, q̈_b, a_o, F_a, F_b); equations
          M_a q̈_a + J_aᵀ F_a                 = τ_a − h_a − d_a
          M_b q̈_b + J_bᵀ F_b                 = τ_b − h_b − d_b
          M_o a_o − D_aᵀ F_a − D_bᵀ F_b       = −c_o − G_o + d_o
          J_i q̈_i − D_i a_o                   = Ḋ_i ẋ_o − J̇_i q̇_i      (i = a, b)
        with ẋ_o = D_a⁻¹ J_a q̇_a and q̇_b = J_b⁻¹ D_b ẋ_o (so only q̇_a is an input).

        Parameters
        ----------
        q_a, q_b : (6,) joints of a closed configuration (see :meth:`close`).
        dq_a : (6,) arm a's joint rates.
        tau : (12,) joint torques, arm a then arm b [N m].
        d_t : (12,) joint disturbances [N m], default 0.
        d_o : (6,) object disturbance wrench (force, moment at the object frame's origin, world
            axes), default 0.

        Returns
        -------
        Accelerations
        """
        s = self._setup(q_a, q_b, dq_a)
        tau = _vec("tau", tau, 12)
        d_t = np.zeros(12) if d_t is None else _vec("d_t", d_t, 12)
        d_o = np.zeros(6) if d_o is None else _vec("d_o", d_o, 6)
        ta, tb, (Da, Db) = s["ta"], s["tb"], s["D"]
        Mo, co, Go = self._object_terms(s["pose_o"], s["dx_o"])
        K = np.zeros((30, 30))
        rhs = np.zeros(30)
        K[0:6, 0:6], K[0:6, 18:24] = ta["M"], ta["J"].T
        rhs[0:6] = tau[:6] - ta["h"] - d_t[:6]
        K[6:12, 6:12], K[6:12, 24:30] = tb["M"], tb["J"].T
        rhs[6:12] = tau[6:] - tb["h"] - d_t[6:]
        K[12:18, 12:18], K[12:18, 18:24], K[12:18, 24:30] = Mo, -Da.T, -Db.T
        rhs[12:18] = -co - Go + d_o
        K[18:24, 0:6], K[18:24, 12:18] = ta["J"], -Da
        rhs[18:24] = s["Ddot"][0] - ta["Jdot_dq"]
        K[24:30, 6:12], K[24:30, 12:18] = tb["J"], -Db
        rhs[24:30] = s["Ddot"][1] - tb["Jdot_dq"]
        z = np.linalg.solve(K, rhs)
        Fa, Fb = z[18:24], z[24:30]
        R = s["R"]
        Rt = np.zeros((6, 6))
        Rt[:3, :3] = Rt[3:, 3:] = R
        f = 0.5 * Rt.T @ (Da.T @ Fa - Db.T @ Fb)
        return Accelerations(z[0:6], z[6:12], np.vstack([Fa, Fb]), f, z[12:18])

    def reduced_terms(self, q_a, q_b, dq_a):
        """H, N q̇, G, Bᵀ, T, Ṫ q̇, A of the reduced equation (module docstring), by full coordinates."""
        s = self._setup(q_a, q_b, dq_a)
        ta, tb, (Da, Db), R = s["ta"], s["tb"], s["D"], s["R"]
        Mo, co, Go = self._object_terms(s["pose_o"], s["dx_o"])
        Jb = tb["J"]
        AT_o = np.linalg.solve(Da, ta["J"])                       # ẋ_o = AT_o q̇_a
        T = np.vstack([np.eye(6), np.linalg.solve(Jb, Db @ AT_o)])
        a0 = np.linalg.solve(Da, ta["Jdot_dq"] - s["Ddot"][0])   # a_o at q̈_a = 0
        ddq_b0 = np.linalg.solve(Jb, Db @ a0 + s["Ddot"][1] - tb["Jdot_dq"])
        Tdot_dq = np.concatenate([np.zeros(6), ddq_b0])
        Mt = np.zeros((12, 12))
        Mt[:6, :6], Mt[6:, 6:] = ta["M"], tb["M"]
        At = 0.5 * np.vstack([ta["J"].T @ np.linalg.inv(Da).T, Jb.T @ np.linalg.inv(Db).T])  # Aᵀ
        c_t = np.concatenate([ta["h"] - ta["G"], tb["h"] - tb["G"]])
        G_t = np.concatenate([ta["G"], tb["G"]])
        H = Mt @ T + At @ Mo @ AT_o
        Ndq = Mt @ Tdot_dq + c_t + At @ (Mo @ a0 + co)
        G = G_t + At @ Go
        Rt = np.zeros((6, 6))
        Rt[:3, :3] = Rt[3:, 3:] = R
        Bt = np.vstack([ta["J"].T @ np.linalg.solve(Da.T, Rt), -Jb.T @ np.linalg.solve(Db.T, Rt)])
        return ReducedTerms(H, Ndq, G, Bt, T, Tdot_dq, At.T, s["dq_b"], s["dx_o"])

    def energy(self, q_a, q_b, dq_a):
        """(kinetic, potential) [J] of both arms and the object; U = −Σ m g·c (zero at the origin).

        Arms through Pinocchio's computeKineticEnergy / computePotentialEnergy; the object
        ½ vᵀ I v (Pinocchio's ``vtiv``, object axes) − m g·(p_o + R_o c).
        """
        q_a, q_b, dq_a = _vec("q_a", q_a, 6), _vec("q_b", q_b, 6), _vec("dq_a", dq_a, 6)
        dx_o = self.object_twist(q_a, dq_a)
        dq_b = self.dependent_rates(q_a, q_b, dq_a)
        Ta, Ua = self.arms[0].energy(q_a, dq_a)
        Tb, Ub = self.arms[1].energy(q_b, dq_b)
        pose_o = self.object_pose(q_a)
        R = pose_o.rotation
        To = 0.5 * self.body.vtiv(pin.Motion(R.T @ dx_o[:3], R.T @ dx_o[3:]))
        Uo = -self.mass * self.gravity @ (pose_o.translation + R @ self.com)
        return float(Ta + Tb + To), float(Ua + Ub + Uo)

    def power(self, q_a, q_b, dq_a, tau, d_t=None, d_o=None):
        """dE/dt [W] = q̇_aᵀ(τ_a − d_a) + q̇_bᵀ(τ_b − d_b) + ẋ_oᵀ d_o (grasp wrenches do no net work)."""
        d_t = np.zeros(12) if d_t is None else _vec("d_t", d_t, 12)
        d_o = np.zeros(6) if d_o is None else _vec("d_o", d_o, 6)
        dq = np.concatenate([_vec("dq_a", dq_a, 6), self.dependent_rates(q_a, q_b, dq_a)])
        return float(dq @ (_vec("tau", tau, 12) - d_t) + self.object_twist(q_a, dq_a) @ d_o)

    def sigma_min(self, q_a, q_b):
        """Smallest singular value of J_a and of J_b (2,) (mixed m/rad units)."""
        return np.array([np.linalg.svd(arm.jacobian(q), compute_uv=False)[-1]
                         for arm, q in zip(self.arms, (q_a, q_b))])


# --------------------------------------------------------------------------
# random states
# --------------------------------------------------------------------------
def random_states(ref, q_a0, q_b0, count, seed=0, spread=0.25, speed=0.5, torque=10.0,
                  disturbance=1.0, sigma_min=0.05, max_tries=20):
    """Closed, velocity-consistent states around a nominal closed configuration.

    q_a = q_a0 + U(−spread, spread) per joint [rad]; q_b by :meth:`SpatialReference.close` from
    q_b0 (the nominal branch; a sample whose q_b moved more than 1 rad in a joint from q_b0 is a
    branch jump and is rejected, as is one where Newton fails or σ_min(J_a) or σ_min(J_b) is
    below ``sigma_min``); q̇_a ~ N(0, speed) [rad/s], τ ~ N(0, torque) [N m],
    d_t ~ N(0, disturbance) [N m], d_o ~ N(0, disturbance) [N, N m]. Seeded, so reproducible.

    Returns
    -------
    list of :class:`State`
    """
    rng = np.random.default_rng(seed)
    q_a0, q_b0 = _vec("q_a0", q_a0, 6), _vec("q_b0", q_b0, 6)
    out = []
    tries = 0
    while len(out) < count:
        tries += 1
        if tries > max_tries * count:
            raise RuntimeError(f"random_states: only {len(out)} of {count} states in {tries - 1} tries; "
                               "reduce spread or sigma_min")
        q_a = q_a0 + rng.uniform(-spread, spread, 6)
        try:
            q_b = ref.close(q_a, q_b0)
        except RuntimeError:
            continue
        if np.max(np.abs(q_b - q_b0)) > 1.0 or ref.sigma_min(q_a, q_b).min() < sigma_min:
            continue
        dq_a = rng.normal(0.0, speed, 6)
        out.append(State(q_a, q_b, dq_a, ref.dependent_rates(q_a, q_b, dq_a),
                         rng.normal(0.0, torque, 12), rng.normal(0.0, disturbance, 12),
                         rng.normal(0.0, disturbance, 6)))
    return out
