"""Start postures chosen for the user: every arm's joints at an object pose, by inverse kinematics.

Given the object's pose (``[object] start``, or the pose at arm a's own ``start``) and the grasps,
each arm's tip must sit at pose(object) · grasp_i. :func:`place` solves that by Newton from many
seeds spread over the joint ranges — arm a with the model's ``desired`` kernel (its inverse-
kinematics step), every other arm with the ``closure`` kernel (the closure's step at arm a's
joints, each arm its own block), the kernels every run uses — keeps the solutions within the
URDF position limits, and picks the placement farthest from a singularity: for each of arm a's
postures every other arm's solution with the largest σ_min of its Jacobian (of the joints that
carry its grasp: an arm's held joints sit at the middle of their ranges, docs/redundancy.md),
then the posture whose smallest σ_min over the arms is largest, unless the desired path from
there over one trajectory period fails the feasibility check
(:func:`pycoop.feasibility.feasibility`); then the next, up to :data:`PATH_CANDIDATES`, and of
those the one whose path can be followed, then stays within the URDF limits, then keeps the
larger smallest σ_min along it. Placements are remembered in this process (a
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
from .urdf import TAGS, pose_matrix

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
_ARM = TAGS   # the arms' tags, arm a first


@dataclass(frozen=True)
class Placement:
    """Chosen starts: ``starts`` (every arm's ``start``, arm order: arm a's joints, then each other
    arm's seed of its closure with its held joints' values), their ``sigma`` (σ_min of each arm's
    Jacobian of the joints that carry its grasp), the object pose used ([x, y, z, roll, pitch,
    yaw]) and how many within-limit placements were compared."""

    starts: tuple
    sigma: tuple
    object_pose: tuple
    candidates: int

    @property
    def q_a(self):
        """Arm a's start."""
        return self.starts[0]

    @property
    def q_b(self):
        """Arm b's start (the seed of its closure)."""
        return self.starts[1]

    def toml_lines(self):
        """The chosen starts as TOML lines to paste into each ``[[arms]]`` table."""
        fmt = lambda q: "[" + ", ".join(f"{round(float(v), 6) + 0.0:.6f}" for v in q) + "]"
        sigmas = ", ".join(f"σ_min(J_{tag}) {value:.3g}" for tag, value in zip(_ARM, self.sigma))
        lines = [f"# object at {fmt(self.object_pose)}: {sigmas} at the start (chosen of {self.candidates} "
                 "placements within the joint limits)"]
        for i, start in enumerate(self.starts):
            lines += [f"# in arms[{i}]'s [[arms]] table (arm {_ARM[i]}):", f"start = {fmt(start)}"]
        return lines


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
    bases = [pose_matrix(arm.base, f"arms[{i}].base") for i, arm in enumerate(scenario.arms)]
    for i in range(len(g)):
        for j in range(i + 1, len(g)):
            if np.linalg.norm(g[i] - g[j]) < GRASP_CLEARANCE:
                raise ScenarioError(f"{src}: arms[{i}].grasp and arms[{j}].grasp coincide "
                                    f"({np.linalg.norm(g[i] - g[j]):.3g} m apart, less than {GRASP_CLEARANCE:g} m): "
                                    "the two tips cannot hold the object at one point")
            gap = float(np.linalg.norm(bases[i][:3, 3] - bases[j][:3, 3]))
            if gap < BASE_CLEARANCE:
                raise ScenarioError(f"{src}: arms[{i}].base and arms[{j}].base overlap ({gap:.3g} m apart, less "
                                    f"than {BASE_CLEARANCE:g} m); move one of them")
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


def _held_values(chain, held):
    """The values a placement gives an arm's held joints: the middle of each one's URDF range
    (±π where wider)."""
    limits = chain.joint_limits()
    low, high = np.maximum(limits["lower"], -np.pi), np.minimum(limits["upper"], np.pi)
    return (0.5 * (low + high))[list(held)]


def _closure_newton(solve, qc, count):
    """Each carried arm's solved joints after Newton on its own block of the closure (6 entries:
    a block depends on its arm's joints only) from ``qc``, as ``_newton`` judges one pose: a list
    with None where that arm's Newton fails or ends at a half turn."""
    qc = qc.copy()
    done, failed = [None] * count, [False] * count
    for _ in range(_ITERATIONS):
        out = solve(qc)
        for b in range(count):
            if done[b] is not None or failed[b]:
                continue
            block = slice(6 * b, 6 * b + 6)
            step = out["step"][block]
            if not np.all(np.isfinite(step)):
                failed[b] = True
                continue
            size = float(np.max(np.abs(step)))
            qc[block] -= step if size <= _MAX_STEP else step * (_MAX_STEP / size)
            if size <= _TOLERANCE:
                if float(out["alignment"][b]) > _abi.MIN_ALIGNMENT:
                    done[b] = qc[block].copy()
                else:
                    failed[b] = True
        if all(d is not None or f for d, f in zip(done, failed)):
            break
    return done


def _arm_joints(solved, held, held_values, solution):
    """An arm's joints from its solved joints' values and its held joints' values."""
    out = np.empty(len(solved) + len(held))
    out[list(solved)], out[list(held)] = solution, held_values
    return out


def place(scenario, object_pose=None, q_a=None, seeds=SEEDS, library=None):
    """Every arm's start at ``object_pose`` (module docstring).

    Parameters
    ----------
    scenario : Scenario
        A spatial scenario (its arms, grasps and joint limits).
    object_pose : sequence of 6 float, optional
        The object's pose [x, y, z, roll, pitch, yaw] (m, rad); default: ``[object] start``.
    q_a : sequence of float, optional
        Arm a's joints, kept (the object pose is then the one they hold); only the other arms
        are chosen.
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
    src, chains = scenario.source, scenario.chains
    solved = scenario.mechanism.solved_joints(scenario)
    held = [tuple(j for j in range(len(c.joints)) if j not in s) for c, s in zip(chains, solved)]
    held_values = [_held_values(chain, h) for chain, h in zip(chains, held)]
    # the independent coordinates after arm a's joints: the other arms' held joints
    rest = np.concatenate([np.zeros(0)] + held_values[1:])
    n_a, others = len(chains[0].joints), len(chains) - 1
    if q_a is not None:
        q_a = np.array(q_a, dtype=float)
        kept = library.kernel("object_state")(np.concatenate([q_a, rest]), np.zeros(n_a + rest.size), kin)
        object_pose = (*kept["position"], *rpy(kept["rotation"]))
    elif object_pose is None:
        object_pose = scenario.object_start
    object_pose = tuple(float(v) for v in object_pose)
    pose_matrix(object_pose, "object.start")
    _refuse_impossible(scenario, object_pose)
    obj = pose_matrix(object_pose)
    position, rotation, zero = obj[:3, 3].copy(), obj[:3, :3].copy(), np.zeros(6)
    rng = np.random.default_rng(0)
    if q_a is None:
        seeds_a = _seeds(chains[0], seeds, rng)
        seeds_a[:, list(held[0])] = held_values[0]
        arm_a = _distinct(q[:n_a] for q in (_newton(lambda q: desired(position, rotation, zero, zero, q, kin),
                                                    np.concatenate([seed, rest])) for seed in seeds_a)
                          if q is not None)
        within_a = _distinct(q for q in (_within_limits(chains[0], q) for q in arm_a) if q is not None)
    else:
        arm_a = within_a = [q_a]
    if not within_a:
        what = "no solution" if not arm_a else f"{len(arm_a)} solutions, none within its URDF position limits"
        raise ScenarioError(f"{src}: arms[0] (arm a) cannot take its grasp at the object pose {list(object_pose)}: "
                            f"{what} from {seeds} seeds (the pose may be within reach but not at the grasp's "
                            "orientation); change object.start, arms[0].base or arms[0].grasp")
    seeds_c = [_seeds(chain, seeds, rng)[:, list(s)] for chain, s in zip(chains[1:], solved[1:])]
    placements, found = [], [0] * others
    for qa in within_a:
        q = np.concatenate([qa, rest])
        candidates = [[] for _ in range(others)]
        for k in range(seeds):
            for b, solution in enumerate(_closure_newton(lambda qc: closure(q, qc, kin),
                                                         np.concatenate([sc[k] for sc in seeds_c]), others)):
                if solution is not None:
                    found[b] += 1
                    joints = _within_limits(chains[b + 1], _arm_joints(solved[b + 1], held[b + 1],
                                                                       held_values[b + 1], solution))
                    if joints is not None:
                        candidates[b].append(joints)
        candidates = [_distinct(c) for c in candidates]
        if not all(candidates):
            continue
        # each carried arm's best candidate by its own σ_min (its block of A depends on its joints only)
        choice = [c[0] for c in candidates]
        sigma = [0.0] * (others + 1)
        for b, options in enumerate(candidates):
            scored = []
            for option in options:
                trial = choice[:b] + [option] + choice[b + 1:]
                qc = np.concatenate([t[list(s)] for t, s in zip(trial, solved[1:])])
                out = terms(q, qc, np.zeros(q.size), kin, theta)
                jac = jacobians(scenario, out["A"].reshape(1, 6, -1), rotation[None])
                sig = [float(np.linalg.svd(j[0][:, list(s)], compute_uv=False)[-1]) for j, s in zip(jac, solved)]
                scored.append((sig[b + 1], sig[0], option))
            best = max(scored, key=lambda item: item[0])
            choice[b], sigma[b + 1], sigma[0] = best[2], best[0], best[1]
        placements.append((min(sigma), tuple(sigma), (qa, *choice)))
    if not placements:
        worst = int(np.argmin(found)) + 1
        what = "no solution" if not found[worst - 1] else \
            f"{found[worst - 1]} solutions, none within its URDF position limits"
        raise ScenarioError(f"{src}: arms[{worst}] (arm {_ARM[worst]}) cannot take its grasp at the object pose "
                            f"{list(object_pose)}: {what} from {seeds} seeds at any of arm a's {len(within_a)} "
                            f"postures; change object.start, arms[{worst}].base or arms[{worst}].grasp")
    placements.sort(key=lambda p: -p[0])
    scored = []
    for candidate in placements[:PATH_CANDIDATES]:
        scored.append((_path_score(scenario, library, candidate[2]), candidate))
        if scored[-1][0][1]:   # feasible from here: the best start that is
            break
    best = max(scored, key=lambda item: item[0])[1]
    return Placement(best[2], best[1], object_pose, len(placements))


def _path_score(scenario, library, starts):
    """(followable, within limits, smallest σ_min along the path) of one trajectory period from
    these starts: larger is better."""
    arms = tuple(replace(arm, start=tuple(float(v) for v in q)) for arm, q in zip(scenario.arms, starts))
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
    values = chosen.starts
    arms = tuple(replace(arm, start=tuple(float(v) for v in values[i])) if i in auto else arm
                 for i, arm in enumerate(scenario.arms))
    return replace(scenario, arms=arms, auto_starts=auto)
