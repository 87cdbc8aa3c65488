"""Whether a spatial scenario's desired motion can be followed at all, checked before a run.

Along the whole desired path (:func:`pycoop.desired_path.sample_path`, from t = 0 to the end of
``sim.duration``), at every sample:

- arm a's inverse kinematics and arm b's closure are solved on the branch followed from the
  arms' ``start`` (a failure names the time and the arm; a root with a tip turned by π from
  its target is refused by the runtime itself, ``PYCOOP_ERR_HALF_TURN``);
- each arm's smallest singular value σ_min of its geometric tip Jacobian (linear rows in m/rad,
  angular rows in rad/rad) is at least :data:`SIGMA_MARGIN`;
- every joint lies within its URDF position limits, and where the URDF gives them its speed
  within the velocity limit and the torque the path needs within the effort limit.

The torque the path needs is the closed chain's inverse dynamics with the desired internal
wrench, τ = H q̈_d + N q̇_d + G + Bᵀ f_d (the model's ``terms`` at the desired state; f_d from the
runtime's reference): the torque of a controller that tracks exactly, with no disturbance.

:func:`feasibility` returns a :class:`FeasibilityReport`: ``ok`` when nothing fails; its
``problems`` say what fails, where (time, arm, joint), by how much and which keys to change.
Its ``verdict``: "infeasible" where the path leaves reach or comes nearer a singularity than the
margin (the closed loop cannot follow it: Newton fails, or the torques spike), "over limits" where
the arms can follow it but some joint exceeds a URDF limit (our plant enforces none, so a run
still means something; a real arm could not do it), else "feasible".
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import _abi, mechanisms
from .desired_path import PathFailure, joint_rates, sample_path
from .model import Model
from .urdf import TAGS

__all__ = ["SIGMA_MARGIN", "SAMPLE_STEP", "Problem", "FeasibilityReport", "feasibility", "jacobians",
           "path_dynamics"]

#: Smallest σ_min(J_i) (m/rad for the linear rows) a path may reach. Near a singularity the joint
#: rates grow as 1/σ_min and the internal-force error of the closed loop faster: along the
#: two-UR5 path (dual-ur5, period 2.5 s, radii 0.05 to 0.08 m) the largest error after the first
#: 2 s is 0.027 N at σ_min(J_b) 0.075, 0.076 N at 0.047, 0.14 N at 0.034, 1.2 N at 0.011 and 37 N at
#: 0.0027 (radius 0.08: arm b's wrist 0.042 rad from singular). 0.04 is where that error crosses 1 %
#: of the 10 N squeeze; for a UR5 it keeps the wrist about 0.2 rad away from singular.
SIGMA_MARGIN = 0.04
#: Time between the samples checked [s] (the path itself is followed in steps of at most 5 ms).
SAMPLE_STEP = 0.01

_ARM = TAGS   # the arms' tags, arm a first
#: problems that make a path impossible to follow (the others exceed a URDF limit)
_FATAL = ("reach", "singular")
#: keys that move the path or the arms' posture along it
_PATH_KEYS = ("trajectory.radius", "trajectory.height", "trajectory.amplitude")


@dataclass(frozen=True)
class Problem:
    """One way the path is infeasible, at its worst sample.

    Attributes
    ----------
    kind : str
        "reach" (inverse kinematics or closure fails), "singular" (σ_min below the margin),
        "position", "velocity" or "effort" (a URDF limit exceeded).
    t : float
        Time [s] of the worst (or first failing) sample.
    arm : str
        "a" or "b".
    joint : int or None
        Joint index from the base (0-based), where one joint is at fault.
    value, limit : float
        The value reached and the bound it breaks (σ_min, rad or m, rad/s, N m).
    first : float
        The first time [s] the bound is broken.
    keys : tuple of str
        Scenario keys to change.
    message : str
    joint_name, unit : str
        The URDF joint's name and the unit of ``value`` (limit problems; else "").
    """

    kind: str
    t: float
    arm: str
    joint: int | None
    value: float
    limit: float
    first: float
    keys: tuple
    message: str
    joint_name: str = ""
    unit: str = ""

    def as_dict(self):
        return {"kind": self.kind, "t_s": self.t, "first_s": self.first, "arm": self.arm, "joint": self.joint,
                "joint_name": self.joint_name, "value": self.value, "limit": self.limit, "unit": self.unit,
                "keys": list(self.keys), "message": self.message}


@dataclass(frozen=True)
class FeasibilityReport:
    """The verdict on a scenario's desired path (``ok``), what fails, and the closest approaches.

    ``sigma_min`` maps each arm ("a", "b") to (σ_min, t [s]) at its smallest along the path;
    ``usage`` maps "position", "velocity", "effort" to the largest fraction of a URDF limit any
    joint reaches (position: of the distance from the range's middle to its end; NaN where no
    joint has that limit); ``t_end`` is the last time checked [s] (the path up to its first
    failure where it fails)."""

    source: str
    ok: bool
    problems: tuple
    sigma_min: dict
    usage: dict
    t_end: float
    margin: float
    samples: int = 0
    notes: tuple = field(default=())

    @property
    def verdict(self):
        if any(p.kind in _FATAL for p in self.problems):
            return "infeasible"
        return "over limits" if self.problems else "feasible"

    @property
    def followable(self):
        """Whether the arms can follow the path (no reach or singularity problem)."""
        return self.verdict != "infeasible"

    def lines(self):
        """Human-readable lines: the verdict, then one per problem (the joints of one arm over one
        kind of URDF limit in one line)."""
        head = (f"{self.source}: the desired path is {self.verdict} up to t = {self.t_end:.4g} s "
                f"({self.samples} samples): "
                + ", ".join(f"σ_min(J_{arm}) {value:.3g} at t = {at:.4g} s" for arm, (value, at) in self.sigma_min.items())
                + f" (margin {self.margin:g})") if self.samples else \
            f"{self.source}: the desired path is {self.verdict}"
        out, groups = [head], {}
        for p in self.problems:
            groups.setdefault((p.arm, p.kind) if p.kind in _WHAT else id(p), []).append(p)
        for group in groups.values():
            out.append(group[0].message if len(group) == 1 else _joined(self.source, group))
        return out + list(self.notes)

    def as_dict(self):
        """JSON-ready: verdict, problems, closest approaches."""
        return {"verdict": self.verdict, "ok": self.ok, "followable": self.followable, "t_end_s": self.t_end,
                "samples": self.samples, "sigma_margin": self.margin,
                "sigma_min": {arm: {"value": v, "t_s": t} for arm, (v, t) in self.sigma_min.items()},
                "limit_usage": dict(self.usage), "problems": [p.as_dict() for p in self.problems],
                "notes": list(self.notes)}


def _skew(r):
    """[r]× of each row of r (k, 3): (k, 3, 3)."""
    z = np.zeros(len(r))
    return np.stack([np.stack([z, -r[:, 2], r[:, 1]], -1), np.stack([r[:, 2], z, -r[:, 0]], -1),
                     np.stack([-r[:, 1], r[:, 0], z], -1)], 1)


def jacobians(scenario, A, rotation):
    """Each arm's geometric tip Jacobian J_i (k, 6, n_i), world axes, from the model's A = D⁺J_t
    (k, 6, n_t; equal shares D⁺ = (1/N)[D_a⁻¹, …], docs/redundancy.md) and the object's rotation
    (k, 3, 3): J_i = D_i (N A_i) with D_i = [[1, −[r_i]×], [0, 1]], r_i = R_o g_i
    (docs/conventions.md, grasp maps; g_i: ``scenario``'s grasps)."""
    count = len(scenario.arms)
    per_arm = [len(c.joints) for c in scenario.chains] or [A.shape[2] // count] * count   # planar: equal arms
    offsets = np.cumsum([0] + per_arm)
    out = []
    for i, arm in enumerate(scenario.arms):
        r = rotation @ np.asarray(arm.grasp[:3], dtype=float)
        block = count * A[:, :, offsets[i]:offsets[i + 1]]
        jac = block.copy()
        jac[:, :3] -= _skew(r) @ block[:, 3:]
        out.append(jac)
    return out


def path_dynamics(model, path):
    """What the desired motion ``path`` (:class:`pycoop.desired_path.PathSamples`) asks of both
    arms: a dict of ``jacobians`` (J_a, J_b, each (k, 6, n)), ``dq`` (k, 2n) both arms' joint
    rates (q̇ = T q̇_d) and ``tau`` (k, 2n) [N m] the inverse dynamics with the desired internal
    wrench, τ = H q̈_d + N q̇_d + G + Bᵀ f_d (f_d from the runtime's reference at each time)."""
    k = len(path.t)
    terms = model.create_data().kernel("terms").batch((path.q_a, path.q_b, path.dq_a, model.kin, model.theta()), k)
    reference = model.mechanism.reference_struct(model.scenario, model)
    f_d = np.array([_abi.reference_at(reference, model.n_force, ti)[3] for ti in path.t])
    tau = (np.einsum("kij,kj->ki", terms["H"], path.ddq_a) + np.einsum("kij,kj->ki", terms["N"], path.dq_a)
           + terms["G"] + np.einsum("kji,kj->ki", terms["B"], f_d))
    return {"jacobians": jacobians(model.scenario, terms["A"], path.rotation), "tau": tau,
            "dq": joint_rates(model, path, terms), "f_d": f_d}


def _joint_name(chain, j):
    return chain.joints[j].name if j < len(chain.joints) else str(j)


_UNITS = {"position": ("rad", "m"), "velocity": ("rad/s", "m/s"), "effort": ("N m", "N")}
_WHAT = {"position": "position", "velocity": "speed", "effort": "torque"}


def _joined(source, group):
    """One line for the limit problems of one arm and kind (several joints)."""
    p0 = group[0]
    i = _ARM.index(p0.arm)
    joints = "; ".join(f"joint {p.joint + 1} ({p.joint_name!r}) {p.value:.4g} {p.unit} at t = {p.t:.4g} s, limit "
                       f"{p.limit:.4g}" for p in group)
    return (f"{source}: arms[{i}] (arm {p0.arm}): the {_WHAT[p0.kind]} of {len(group)} joints goes beyond their "
            f"URDF limits: {joints} (first at t = {min(p.first for p in group):.4g} s); change {', '.join(p0.keys)}")


def _limit_problems(scenario, t, values, arm, kind, bound_low, bound_high, keys):
    """The worst violation of [bound_low, bound_high] per joint of one arm, as Problems."""
    i = _ARM.index(arm)
    chain = scenario.chains[i]
    out = []
    for j in range(values.shape[1]):
        low, high = bound_low[j], bound_high[j]
        over = np.maximum(values[:, j] - high, low - values[:, j])
        bad = over > 0
        if not bad.any():
            continue
        worst = int(np.argmax(over))
        first = float(t[int(np.argmax(bad))])
        value = float(values[worst, j])
        limit = float(high if value > high else low)
        unit, name = _UNITS[kind][chain.joints[j].type == "prismatic"], _joint_name(chain, j)
        out.append(Problem(kind, float(t[worst]), arm, j, value, limit, first, keys,
                           f"{scenario.source}: arms[{i}] (arm {arm}) joint {j + 1} ({name!r}): its {_WHAT[kind]} "
                           f"reaches {value:.4g} {unit} at t = {t[worst]:.4g} s, beyond its URDF limit "
                           f"{limit:.4g} {unit} (first at t = {first:.4g} s); change {', '.join(keys)}", name, unit))
    return out


def _usage(values, low, high):
    """Largest fraction of the limit any joint reaches (NaN where no joint has one)."""
    finite = np.isfinite(low) & np.isfinite(high) & (high > low)
    if not finite.any():
        return float("nan")
    middle, half = 0.5 * (low[finite] + high[finite]), 0.5 * (high[finite] - low[finite])
    return float(np.max(np.abs(values[:, finite] - middle) / half))


def feasibility(scenario, model=None, margin=SIGMA_MARGIN, step=SAMPLE_STEP, duration=None, max_step=0.005):
    """Check a spatial scenario's desired path before a run (module docstring).

    Parameters
    ----------
    scenario : Scenario
        A spatial scenario (its ``[trajectory]``, ``[desired_force]``, arms and ``sim.duration``).
    model : pycoop.Model, optional
        Its model (built if not given).
    margin : float
        Smallest σ_min of each arm's tip Jacobian allowed (m/rad; default :data:`SIGMA_MARGIN`).
    step : float
        Time between checked samples [s].
    duration : float, optional
        How long a path to check [s] (default: ``sim.duration``).
    max_step : float
        Largest step [s] the branch is followed in (:func:`pycoop.desired_path.sample_path`).

    Returns
    -------
    FeasibilityReport
    """
    mechanisms.require(scenario, "sampled_path", "feasibility")
    if not (isinstance(margin, (int, float)) and margin >= 0):
        raise ValueError(f"margin: expected a non-negative σ_min (m/rad), got {margin!r}")
    if not (isinstance(step, (int, float)) and step > 0):
        raise ValueError(f"step: expected a positive number of seconds, got {step!r}")
    model = model or Model(scenario)
    duration = float(scenario.sections["sim"]["duration"] if duration is None else duration)
    count = max(2, int(np.ceil(duration / step)) + 1)
    times = np.linspace(0.0, duration, count)
    problems = []
    try:
        path = sample_path(model, times, max_step)
    except PathFailure as exc:
        i = _ARM.index(exc.arm)
        keys = _PATH_KEYS + (f"arms[{i}].base", f"arms[{i}].start")
        problems.append(Problem("reach", exc.t, exc.arm, None, float("nan"), float("nan"), exc.t, keys,
                                f"{exc}; change {', '.join(keys)}"))
        times = times[times < exc.t]
        if times.size == 0:
            return FeasibilityReport(scenario.source, False, tuple(problems),
                                     {arm: (float("nan"), 0.0) for arm in _ARM[:len(scenario.arms)]}, {}, 0.0, margin)
        path = sample_path(model, times, max_step)
    t, k, n = path.t, len(path.t), model.n
    along = path_dynamics(model, path)
    jac, tau, dq_all = along["jacobians"], along["tau"], along["dq"]
    q_all = model.arm_order(path.q_a, path.q_b)                 # every arm's joints, arm order
    offsets = np.cumsum((0,) + model.n_joints_per_arm)
    solved = model.mechanism.solved_joints(scenario)
    sigma, usage = {}, {"position": [], "velocity": [], "effort": []}
    for i, arm in enumerate(_ARM[:model.n_arms]):
        # the Jacobian of the joints that carry the grasp (an arm's held joints stay where they are)
        s = np.linalg.svd(jac[i][:, :, list(solved[i])], compute_uv=False)[:, -1]
        worst = int(np.argmin(s))
        sigma[arm] = (float(s[worst]), float(t[worst]))
        low = s < margin
        if low.any():
            keys = _PATH_KEYS + (f"arms[{i}].base", f"arms[{i}].start")
            first = float(t[int(np.argmax(low))])
            problems.append(Problem("singular", float(t[worst]), arm, None, float(s[worst]), margin, first, keys,
                                    f"{scenario.source}: arms[{i}] (arm {arm}) passes near a singularity: "
                                    f"σ_min(J_{arm}) {s[worst]:.3g} at t = {t[worst]:.4g} s, below the margin "
                                    f"{margin:g} (first at t = {first:.4g} s); change {', '.join(keys)}"))
        limits = scenario.chains[i].joint_limits()
        cols = slice(offsets[i], offsets[i + 1])
        for kind, values, low_b, high_b, keys in (
                ("position", q_all[:, cols], limits["lower"], limits["upper"],
                 (f"arms[{i}].start", f"arms[{i}].base") + _PATH_KEYS),
                ("velocity", dq_all[:, cols], -limits["velocity"], limits["velocity"],
                 ("trajectory.period",) + _PATH_KEYS),
                ("effort", tau[:, cols], -limits["effort"], limits["effort"],
                 ("trajectory.period", "object.mass", "desired_force.offset", "desired_force.amplitude",
                  f"arms[{i}].base"))):
            problems += _limit_problems(scenario, t, values, arm, kind, low_b, high_b, keys)
            usage[kind].append(_usage(values, low_b, high_b))
    usage = {kind: float(np.nanmax(v)) if np.isfinite(v).any() else float("nan") for kind, v in usage.items()}
    reach = [p.t for p in problems if p.kind == "reach"]
    t_end = reach[0] if reach else float(t[-1])
    return FeasibilityReport(scenario.source, not problems, tuple(problems), sigma, usage, t_end, margin, k)
