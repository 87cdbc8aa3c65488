"""Pairs of different 6-DOF arms from example-robot-data carrying a box, for the spatial tests.

Each pair (``PAIRS``) fixes the URDFs and chains, the bases, the grasps, the box (a solid box's
inertia about its COM, principal axes along the object axes) and a nominal object pose. The arms'
start postures are found by :func:`start_postures`: Pinocchio's kinematics of each chain, Newton
on the tip's SE(3) error from 64 seeds spread over the joint limits (continuous joints through
``pin.integrate``), solutions outside the URDF limits dropped, and of the rest the one with the
largest smallest singular value of the tip Jacobian (the branch farthest from a singularity).
Nothing here comes from pycoop's own kinematics, so a wrong start shows as a closure failure in
pycoop, not as a silently agreeing pair.

:func:`write_pair` writes a scenario file with every gain left "auto" (``extra`` appends TOML).

Pairs:

- ``ur10_kinova``: a UR10 facing a Kinova Jaco2 j2s6s200 across a 2 kg box (0.3 × 0.2 × 0.15 m),
  gripped at its two end faces;
- ``z1_ur3``: a Unitree Z1 beside a UR3, both facing +x, a 1 kg box (0.15 × 0.2 × 0.1 m) in front
  of them gripped at its ±y faces;
- ``ur5_ur10``: a UR5 facing a UR10 across a 4 kg box (0.3 × 0.2 × 0.15 m).
"""
from __future__ import annotations

from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

import numpy as np

__all__ = ["ArmSpec", "Pair", "PAIRS", "robots_folder", "start_postures", "write_pair"]

_ROBOTS = "cmeel.prefix/share/example-robot-data/robots"


def robots_folder():
    """example-robot-data's robots/ folder (FileNotFoundError when the package is missing)."""
    try:
        path = Path(metadata.distribution("example-robot-data").locate_file(_ROBOTS))
    except metadata.PackageNotFoundError:
        raise FileNotFoundError("example-robot-data is not installed (pip install example-robot-data)") from None
    if not path.is_dir():
        raise FileNotFoundError(f"example-robot-data is installed but {_ROBOTS} is missing")
    return path


@dataclass(frozen=True)
class ArmSpec:
    """One arm: URDF (relative to robots/), chain ends, base pose and grasp ([x y z roll pitch yaw])."""

    urdf: str
    base_link: str
    tip_link: str
    base: tuple
    grasp: tuple


@dataclass(frozen=True)
class Pair:
    """Two arms, the box (kg, [a, b, c] m), the object's nominal pose (m, rad) and the squeeze: the
    internal wrench f_d that presses the grasps together (object frame; N, N m)."""

    name: str
    arms: tuple
    mass: float
    size: tuple
    pose: tuple
    squeeze: tuple = (10.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    def inertia(self):
        """[ixx, iyy, izz, ixy, ixz, iyz] of the solid box about its COM, kg m²."""
        a, b, c = self.size
        k = self.mass / 12.0
        return [k * (b * b + c * c), k * (a * a + c * c), k * (a * a + b * b), 0.0, 0.0, 0.0]


_HALF_PI = float(np.pi / 2)
PAIRS = {
    "ur10_kinova": Pair(
        "ur10_kinova",
        (ArmSpec("ur_description/urdf/ur10_robot.urdf", "base_link", "tool0",
                 (-0.75, 0.0, 0.0, 0.0, 0.0, 0.0), (-0.15, 0.0, 0.0, 0.0, _HALF_PI, 0.0)),
         ArmSpec("kinova_description/robots/kinova.urdf", "j2s6s200_link_base", "j2s6s200_end_effector",
                 (0.5, 0.0, 0.0, 0.0, 0.0, float(np.pi)), (0.15, 0.0, 0.0, 0.0, _HALF_PI, float(np.pi)))),
        2.0, (0.3, 0.2, 0.15), (0.0, 0.0, 0.35, 0.0, 0.0, 0.0)),
    "z1_ur3": Pair(
        "z1_ur3",
        (ArmSpec("z1_description/urdf/z1.urdf", "link00", "link06",
                 (0.0, 0.3, 0.0, 0.0, 0.0, 0.0), (0.0, 0.1, 0.0, -_HALF_PI, 0.0, 0.0)),
         ArmSpec("ur_description/urdf/ur3_robot.urdf", "base_link", "tool0",
                 (0.12, -0.25, 0.0, 0.0, 0.0, 0.0), (0.0, -0.1, 0.0, _HALF_PI, 0.0, 0.0))),
        1.0, (0.15, 0.2, 0.1), (0.32, 0.0, 0.25, 0.0, 0.0, 0.0), (0.0, -10.0, 0.0, 0.0, 0.0, 0.0)),
    "ur5_ur10": Pair(
        "ur5_ur10",
        (ArmSpec("ur_description/urdf/ur5_robot.urdf", "base_link", "tool0",
                 (-0.6, 0.0, 0.0, 0.0, 0.0, 0.0), (-0.15, 0.0, 0.0, 0.0, _HALF_PI, 0.0)),
         ArmSpec("ur_description/urdf/ur10_robot.urdf", "base_link", "tool0",
                 (0.8, 0.0, 0.0, 0.0, 0.0, float(np.pi)), (0.15, 0.0, 0.0, 0.0, _HALF_PI, float(np.pi)))),
        4.0, (0.3, 0.2, 0.15), (0.05, 0.05, 0.3, 0.1, -0.05, 0.15)),
}


class _Chain:
    """Pinocchio's model of one arm's chain (joints off it locked at neutral), base placed."""

    def __init__(self, spec):
        import pinocchio as pin
        from reference_spatial import pose_se3
        full = pin.buildModelFromUrdf(str(robots_folder() / spec.urdf))
        base_joint = full.frames[full.getFrameId(spec.base_link)].parentJoint
        tip_joint = full.frames[full.getFrameId(spec.tip_link)].parentJoint
        chain = [j for j in full.supports[tip_joint] if j not in set(full.supports[base_joint])]
        lock = [j for j in range(1, full.njoints) if j not in chain]
        self.model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
        self.data = self.model.createData()
        self.tip = self.model.getFrameId(spec.tip_link)
        base = self.model.getFrameId(spec.base_link)
        self.world = pose_se3(spec.base) * self.model.frames[base].placement.inverse()
        self.continuous = [self.model.joints[j].nq == 2 for j in range(1, self.model.njoints)]
        lo, hi = self.model.lowerPositionLimit, self.model.upperPositionLimit
        self.limits = []
        k = 0
        for cont in self.continuous:                  # per joint angle: (low, high) in rad
            self.limits.append((-np.pi, np.pi) if cont else (float(lo[k]), float(hi[k])))
            k += 2 if cont else 1

    def config(self, angles):
        """Pinocchio's q of joint angles (cos, sin for a continuous joint)."""
        out = []
        for a, cont in zip(angles, self.continuous):
            out += [np.cos(a), np.sin(a)] if cont else [a]
        return np.array(out)

    def angles(self, q):
        out, k = [], 0
        for cont in self.continuous:
            out.append(float(np.arctan2(q[k + 1], q[k])) if cont else float(q[k]))
            k += 2 if cont else 1
        return np.array(out)

    def tip_pose(self, q):
        import pinocchio as pin
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.world * self.data.oMf[self.tip]

    def sigma_min(self, q):
        import pinocchio as pin
        J = pin.computeFrameJacobian(self.model, self.data, q, self.tip, pin.ReferenceFrame.LOCAL)
        return float(np.linalg.svd(J, compute_uv=False)[-1])

    def solve(self, target, angles, iterations=80):
        """Joint angles putting the tip at ``target`` by Newton from ``angles``, or None."""
        import pinocchio as pin
        q = self.config(angles)
        for _ in range(iterations):
            err = self.tip_pose(q).actInv(target)
            e = pin.log6(err).vector
            if np.linalg.norm(e) < 1e-12:
                return self.angles(q)
            J = pin.Jlog6(err) @ pin.computeFrameJacobian(self.model, self.data, q, self.tip, pin.ReferenceFrame.LOCAL)
            step = np.linalg.lstsq(J, e, rcond=None)[0]
            s = np.max(np.abs(step))
            q = pin.integrate(self.model, q, step * (0.5 / s if s > 0.5 else 1.0))
        return None


def start_postures(pair, seeds=64, rng_seed=0):
    """Each arm's joint angles (rad) holding the box at the pair's nominal pose: the solution
    within the URDF limits with the largest σ_min(J) over ``seeds`` Newton starts per arm."""
    import pinocchio as pin  # noqa: F401
    from reference_spatial import pose_se3
    rng = np.random.default_rng(rng_seed)
    out = []
    for spec in pair.arms:
        chain = _Chain(spec)
        target = pose_se3(pair.pose) * pose_se3(spec.grasp)
        best, best_sigma = None, -1.0
        for _ in range(seeds):
            seed = np.array([rng.uniform(max(lo, -np.pi), min(hi, np.pi)) for lo, hi in chain.limits])
            sol = chain.solve(target, seed)
            if sol is None:
                continue
            sol = np.array([np.arctan2(np.sin(a), np.cos(a)) if lo <= -np.pi and hi >= np.pi else a
                            for a, (lo, hi) in zip(sol, chain.limits)])
            if any(not (lo - 1e-9 <= a <= hi + 1e-9) for a, (lo, hi) in zip(sol, chain.limits)):
                continue
            sigma = chain.sigma_min(chain.config(sol))
            if sigma > best_sigma:
                best, best_sigma = sol, sigma
        if best is None:
            raise RuntimeError(f"{pair.name}: no posture of {spec.urdf} within its limits reaches the grasp")
        out.append((best, best_sigma))
    return out


#: start postures found by start_postures (rounded to 1e-4 rad; arm a's is its start, arm b's the
#: seed of its closure), with each arm's σ_min(J) there
STARTS = {
    "ur10_kinova": ([-0.3287, -1.2889, 2.2865, 2.144, -1.2421, 1.5708],      # σ_min 0.306
                    [-3.1136, 3.2555, 1.4607, 3.1416, 1.7948, -3.1136]),     # σ_min 0.200
    "z1_ur3": ([-0.6361, 1.9495, -0.7779, -1.1716, 0.6361, -1.5708],         # σ_min 0.148
               [-1.9068, -2.2809, -1.7991, 0.9384, -1.2348, -3.1416]),       # σ_min 0.128
    "ur5_ur10": ([-0.2259, -1.2089, 2.0514, 2.2453, -1.1954, 1.6905],        # σ_min 0.247
                 [-0.4891, -1.5406, 2.116, -0.5132, 0.9326, -1.7079]),       # σ_min 0.313
}

#: the path the tests run: the default shape, rotating about all three object axes
TRAJECTORY = """
[trajectory]
radius = 0.05
height = 0.02
period = 4.0
amplitude = [0.1, 0.1, 0.1]
harmonics = [1.0, 2.0, 3.0]
"""


def write_pair(folder, name, extra="", starts=None):
    """Write ``folder/NAME.toml`` for pair ``name`` with every gain "auto" and its squeeze as the
    desired internal force; returns its path."""
    pair = PAIRS[name]
    starts = starts or STARTS.get(name) or [s for s, _ in start_postures(pair)]
    vec = lambda v: "[" + ", ".join(repr(round(float(x), 6)) for x in v) + "]"
    robots = robots_folder()
    text = "[world]\ngravity = [0.0, 0.0, -9.81]\n"
    for spec, start in zip(pair.arms, starts):
        text += (f'\n[[arms]]\nurdf = "{(robots / spec.urdf).as_posix()}"\nbase_link = "{spec.base_link}"\n'
                 f'tip_link = "{spec.tip_link}"\nbase = {vec(spec.base)}\ngrasp = {vec(spec.grasp)}\n'
                 f"start = {vec(np.round(start, 4))}\n")
    text += (f"\n[object]\nmass = {pair.mass!r}\ninertia = {vec(pair.inertia())}\n"
             f"\n[desired_force]\noffset = {vec(pair.squeeze)}\n{extra}")
    path = Path(folder) / f"{name}.toml"
    path.write_text(text)
    return path
