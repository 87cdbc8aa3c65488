"""Start postures chosen for the user: both arms' joints at an object pose, by inverse kinematics.

Given the object's pose (``[object] start``, or the pose at arm a's own ``start``) and the grasps,
each arm's tip must sit at pose(object) · grasp_i. :func:`place` solves that by Newton from many
seeds spread over the joint ranges — arm a with the model's ``desired`` kernel (its inverse-
kinematics step), arm b with the ``closure`` kernel (the closure's step at arm a's joints), the
kernels every run uses — keeps the solutions within the URDF position limits, and picks the pair
farthest from a singularity: the pair whose smaller σ_min(J_a), σ_min(J_b) at the start is
largest, unless the desired path from there over one trajectory period fails the feasibility
check (:func:`pycoop.feasibility.feasibility`); then the next, up to :data:`PATH_CANDIDATES`
pairs, and of those the one whose path can be followed, then stays within the URDF limits, then
keeps the larger smallest σ_min along it. Placements are remembered in this process (a
sweep re-validates its scenario at every point).

Before any solve it refuses what cannot work, naming the key: grasps that coincide, bases on top
of each other, a grasp farther from its arm's base than the chain can reach (by how much).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from . import _abi, mechanisms
from .errors import ScenarioError
from .feasibility import feasibility, jacobians
from .mechanisms.spatial import rpy
from .model import Model, library_for, pack_kin, pack_theta
from .schema import AUTO
from .urdf import pose_matrix

__all__ = ["PATH_CANDIDATES", "SEEDS", "GRASP_CLEARANCE", "BASE_CLEARANCE", "Placement", "place", "placement_of",
           "reach_bound", "with_chosen_starts"]

#: Pairs (best at the start) whose paths are compared, followed in steps of PATH_STEP [s]
PATH_CANDIDATES, PATH_STEP = 3, 0.02
#: Seeds of each arm's Newton (deterministic: spread over the joint ranges, from a fixed generator)
SEEDS = 48
#: Grasp points closer than this [m] coincide: two tips cannot hold the object at one point
GRASP_CLEARANCE = 0.01
#: Bases closer than this [m] overlap (about the width of a small arm's base)
BASE_CLEARANCE = 0.1
#: Newton on a pose converged at this |step| [rad, m]; at most this many iterations, steps of
#: at most MAX_STEP rad (a damped start from a far seed)
_TOLERANCE, _ITERATIONS, _MAX_STEP = 1e-12, 60, 0.5
_ARM = ("a", "b")


@dataclass(frozen=True)
class Placement:
    """Chosen starts: ``q_a`` (arm a's ``start``), ``q_b`` (arm b's, the seed of its closure),
    their ``sigma`` = (σ_min(J_a), σ_min(J_b)), the object pose used ([x, y, z, roll, pitch,
    yaw]) and how many within-limit pairs were compared."""

    q_a: np.ndarray
    q_b: np.ndarray
    sigma: tuple
    object_pose: tuple
    candidates: int

    def toml_lines(self):
        """The chosen starts as TOML lines to paste into each ``[[arms]]`` table."""
        fmt = lambda q: "[" + ", ".join(f"{round(float(v), 6) + 0.0:.6f}" for v in q) + "]"
        return [f"# object at {fmt(self.object_pose)}: σ_min(J_a) {self.sigma[0]:.3g}, σ_min(J_b) "
                f"{self.sigma[1]:.3g} at the start (chosen of {self.candidates} pairs within the joint limits)",
                "# in arms[0]'s [[arms]] table (arm a):", f"start = {fmt(self.q_a)}",
                "# in arms[1]'s [[arms]] table (arm b):", f"start = {fmt(self.q_b)}"]


def reach_bound(chain):
    """An upper bound [m] of the distance from ``base_link`` to the tip over all joint values:
    the lengths of the chain's fixed offsets (joint origins and tip) added, plus each prismatic
    joint's largest travel."""
    total = sum(float(np.linalg.norm(j.origin[:3, 3])) for j in chain.joints) + float(np.linalg.norm(chain.tip[:3, 3]))
    for joint, upper, lower in zip(chain.joints, chain.joint_limits()["upper"], chain.joint_limits()["lower"]):
        if joint.type == "prismatic":
            total += max(abs(upper), abs(lower))
    return total


def _targets(scenario, object_pose):
    """Each arm's tip pose (4×4, world) at the object pose: pose(object) · grasp_i."""
    obj = pose_matrix(object_pose, "object.start")
    return [obj @ pose_matrix(arm.grasp, f"arms[{i}].grasp") for i, arm in enumerate(scenario.arms)]


def _refuse_impossible(scenario, object_pose):
    """ScenarioError for coinciding grasps, overlapping bases or a grasp out of reach."""
    src = scenario.source
    g = [np.asarray(arm.grasp[:3], float) for arm in scenario.arms]
    if np.linalg.norm(g[0] - g[1]) < GRASP_CLEARANCE:
        raise ScenarioError(f"{src}: arms[0].grasp and arms[1].grasp coincide ({np.linalg.norm(g[0] - g[1]):.3g} m "
                            f"apart, less than {GRASP_CLEARANCE:g} m): the two tips cannot hold the object at one "
                            "point")
    bases = [pose_matrix(arm.base, f"arms[{i}].base") for i, arm in enumerate(scenario.arms)]
    gap = float(np.linalg.norm(bases[0][:3, 3] - bases[1][:3, 3]))
    if gap < BASE_CLEARANCE:
        raise ScenarioError(f"{src}: arms[0].base and arms[1].base overlap ({gap:.3g} m apart, less than "
                            f"{BASE_CLEARANCE:g} m); move one of them")
    for i, (target, base, chain) in enumerate(zip(_targets(scenario, object_pose), bases, scenario.chains)):
        distance, reach = float(np.linalg.norm(target[:3, 3] - base[:3, 3])), reach_bound(chain)
        if distance > reach:
            raise ScenarioError(f"{src}: arms[{i}] (arm {_ARM[i]}) cannot reach its grasp at the object pose "
                                f"{list(object_pose)}: the grasp point is {distance:.4g} m from its base, the chain "
                                f"reaches at most {reach:.4g} m ({distance - reach:.4g} m out of reach); change "
                                f"object.start, arms[{i}].base or arms[{i}].grasp")


def _seeds(chain, count, rng):
    """``count`` joint vectors spread over the chain's position ranges (±π where wider)."""
    limits = chain.joint_limits()
    low, high = np.maximum(limits["lower"], -np.pi), np.minimum(limits["upper"], np.pi)
    return low + (high - low) * rng.random((count, len(low)))


def _newton(solve, q):
    """q after Newton with ``solve(q)`` the kernel's outputs at q (its ``step``, each applied at most
    _MAX_STEP long), or None if it fails or ends at a tip turned by a half turn from its target
    (the kernel's ``alignment`` at or below the runtime's ``MIN_ALIGNMENT``: another root of the
    same pose error, docs/conventions.md)."""
    for _ in range(_ITERATIONS):
        out = solve(q)
        step = out["step"]
        if not np.all(np.isfinite(step)):
            return None
        size = float(np.max(np.abs(step)))
        q = q - (step if size <= _MAX_STEP else step * (_MAX_STEP / size))
        if size <= _TOLERANCE:   # the alignment at the point before this last step, ≤ _TOLERANCE away
            return q if float(out["alignment"][0]) > _abi.MIN_ALIGNMENT else None
    return None


def _within_limits(chain, q):
    """q with each revolute joint moved by whole turns into its URDF range (nearest 0), or None."""
    limits = chain.joint_limits()
    out = np.array(q, dtype=float)
    for j, joint in enumerate(chain.joints):
        low, high = limits["lower"][j], limits["upper"][j]
        if joint.type == "revolute":
            wrapped = np.remainder(out[j] + np.pi, 2 * np.pi) - np.pi
            turns = [wrapped + 2 * np.pi * k for k in (0, -1, 1, -2, 2)]
            fits = [v for v in turns if low <= v <= high]
            if not fits:
                return None
            out[j] = fits[0]
        elif not low <= out[j] <= high:
            return None
    return out


def _distinct(solutions):
    out = []
    for q in solutions:
        if all(np.max(np.abs(q - other)) > 1e-6 for other in out):
            out.append(q)
    return out


def place(scenario, object_pose=None, q_a=None, seeds=SEEDS, library=None):
    """Both arms' starts at ``object_pose`` (module docstring).

    Parameters
    ----------
    scenario : Scenario
        A spatial scenario (its arms, grasps and joint limits).
    object_pose : sequence of 6 float, optional
        The object's pose [x, y, z, roll, pitch, yaw] (m, rad); default: ``[object] start``.
    q_a : sequence of 6 float, optional
        Arm a's joints, kept (the object pose is then the one they hold); only arm b is chosen.
    seeds : int
        Newton seeds per arm.
    library : ModelLibrary, optional
        The compiled model (default: the scenario's, from the cache).

    Returns
    -------
    Placement

    Raises
    ------
    ScenarioError
        Coinciding grasps, overlapping bases, a grasp out of reach, or no solution within the
        joint limits, naming the arm and the keys to change.
    """
    mechanisms.require(scenario, "placement", "place")
    library = library or library_for(scenario)
    kin, theta = pack_kin(scenario, library), pack_theta(scenario, library=library)
    desired, closure, terms = (library.kernel(name) for name in ("desired", "closure", "terms"))
    if q_a is not None:
        q_a = np.array(q_a, dtype=float)
        held = library.kernel("object_state")(q_a, np.zeros(len(q_a)), kin)
        object_pose = (*held["position"], *rpy(held["rotation"]))
    elif object_pose is None:
        object_pose = scenario.object_start
    object_pose = tuple(float(v) for v in object_pose)
    pose_matrix(object_pose, "object.start")
    _refuse_impossible(scenario, object_pose)
    obj = pose_matrix(object_pose)
    position, rotation, zero = obj[:3, 3].copy(), obj[:3, :3].copy(), np.zeros(6)
    rng = np.random.default_rng(0)
    src, chains = scenario.source, scenario.chains
    if q_a is None:
        arm_a = _distinct(q for q in (_newton(lambda q: desired(position, rotation, zero, zero, q, kin), seed)
                                      for seed in _seeds(chains[0], seeds, rng)) if q is not None)
        within_a = _distinct(q for q in (_within_limits(chains[0], q) for q in arm_a) if q is not None)
    else:
        arm_a = within_a = [q_a]
    if not within_a:
        what = "no solution" if not arm_a else f"{len(arm_a)} solutions, none within its URDF position limits"
        raise ScenarioError(f"{src}: arms[0] (arm a) cannot take its grasp at the object pose {list(object_pose)}: "
                            f"{what} from {seeds} seeds (the pose may be within reach but not at the grasp's "
                            "orientation); change object.start, arms[0].base or arms[0].grasp")
    seeds_b = _seeds(chains[1], seeds, rng)
    pairs, found_b = [], 0
    for qa in within_a:
        arm_b = _distinct(q for q in (_newton(lambda qc: closure(qa, qc, kin), seed) for seed in seeds_b)
                          if q is not None)
        found_b += len(arm_b)
        for q_b in _distinct(q for q in (_within_limits(chains[1], q) for q in arm_b) if q is not None):
            out = terms(qa, q_b, zero, kin, theta)
            jac = jacobians(scenario, out["A"].reshape(1, 6, -1), rotation[None])
            sigma = tuple(float(np.linalg.svd(j[0], compute_uv=False)[-1]) for j in jac)
            pairs.append((min(sigma), sigma, qa, q_b))
    if not pairs:
        what = "no solution" if not found_b else f"{found_b} solutions, none within its URDF position limits"
        raise ScenarioError(f"{src}: arms[1] (arm b) cannot take its grasp at the object pose {list(object_pose)}: "
                            f"{what} from {seeds} seeds at any of arm a's {len(within_a)} postures; change "
                            "object.start, arms[1].base or arms[1].grasp")
    pairs.sort(key=lambda p: -p[0])
    scored = []
    for pair in pairs[:PATH_CANDIDATES]:
        scored.append((_path_score(scenario, library, pair[2], pair[3]), pair))
        if scored[-1][0][1]:   # feasible from here: the best start that is
            break
    best = max(scored, key=lambda item: item[0])[1]
    return Placement(best[2], best[3], best[1], object_pose, len(pairs))


def _path_score(scenario, library, q_a, q_b):
    """(followable, within limits, smallest σ_min along the path) of one trajectory period from
    these starts: larger is better."""
    arms = tuple(replace(arm, start=tuple(float(v) for v in q)) for arm, q in zip(scenario.arms, (q_a, q_b)))
    candidate = replace(scenario, arms=arms)
    try:
        report = feasibility(candidate, Model(candidate, library=library), step=PATH_STEP,
                             duration=scenario.sections["trajectory"]["period"], max_step=PATH_STEP)
    except ScenarioError:
        return (False, False, 0.0)
    return (report.followable, report.ok, min(v for v, _ in report.sigma_min.values()))



_CHOSEN = {}


def placement_of(scenario, **where):
    """:func:`place` of ``scenario`` at ``where``, once per mechanism, path and pose in a process."""
    key = (tuple(pack_kin(scenario)), tuple(str(c.urdf) for c in scenario.chains),
           tuple(scenario.sections["trajectory"].values()), tuple(where.get("q_a") or ()), scenario.object_start)
    if key not in _CHOSEN:
        _CHOSEN[key] = place(scenario, **where)
    return _CHOSEN[key]


def with_chosen_starts(scenario):
    """``scenario`` with each arm's "auto" ``start`` chosen by :func:`place`: at ``[object] start``
    (both arms "auto"), or at the object pose arm a's own ``start`` holds (arm b "auto"); the
    scenario's kind has checked at load that these are the only two cases."""
    starts = [arm.start for arm in scenario.arms]
    chosen = placement_of(scenario) if scenario.object_start != AUTO else placement_of(scenario, q_a=starts[0])
    auto = tuple(i for i, start in enumerate(starts) if start == AUTO)
    values = (chosen.q_a, chosen.q_b)
    arms = tuple(replace(arm, start=tuple(float(v) for v in values[i])) if i in auto else arm
                 for i, arm in enumerate(scenario.arms))
    return replace(scenario, arms=arms, auto_starts=auto)
