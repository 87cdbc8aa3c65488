"""Limits that keep the controller safe on a robot, and the bounds on every count and size.

Two kinds of numbers live here:

* the controller's **plausibility and torque limits** (the ``[limits]`` section of a scenario,
  packed into ``pycoop_controller_params.max_speed``, ``max_force``, ``max_torque``,
  ``max_position``, ``max_closure``; ``"auto"`` derives them from the scenario: from the URDF's
  joint limits where it gives them, physical bounds the robot cannot pass, else wide enough never
  to act on a run that works): ``limits.speed`` (a measured |q̇_i| above it is refused, rad/s),
  ``limits.force`` (a measured |f_i| above it is refused, N / N m), ``limits.torque`` (|τ_i| is
  saturated to it, N m, with the force integral held while saturated), ``limits.position`` (a
  measured |q_i| above it is refused, rad or m) and ``limits.closure`` (spatial: arm b's measured
  joints farther than this off the closure are refused, m and rad);
* **bounds on counts and sizes**, checked before anything is allocated or looped over:
  ticks of a run, points of a sweep, scenario and URDF file sizes, TOML nesting depth and dotted
  key length, and the length of a value echoed in an error message.

See docs/faults.md.
"""
import math

import numpy as np

from .errors import ScenarioError

__all__ = ["MAX_TICKS", "MAX_FILE_BYTES", "MAX_NESTING", "MAX_ECHO", "MAX_SWEEP_POINTS", "MAX_KEY_PARTS",
           "MAX_URDF_BYTES", "MAX_ARM_JOINTS", "MAX_ARMS", "SPEED_FACTOR", "FORCE_FACTOR",
           "TORQUE_FACTOR", "TORQUE_ACCELERATION", "URDF_SPEED_FACTOR", "POSITION_MARGIN", "POSITION_BOUND",
           "CLOSURE_BOUND", "PATH_FACTOR", "path_times", "path_speed", "urdf_speeds_known", "force_need",
           "derived_limits", "controller_limits", "every_arm", "tick_count", "check_int", "short_repr"]

#: most control ticks of one run (duration × rate): the trace of 5e6 ticks is about 1.5 GB
MAX_TICKS = 5_000_000
#: largest scenario file read, bytes
MAX_FILE_BYTES = 1 << 20
#: deepest nesting of TOML tables and arrays in a scenario
MAX_NESTING = 32
#: characters of a value's repr shown in an error message
MAX_ECHO = 80
#: most points of one sweep (grid sizes × samples): the finished rows stay in memory (a few kB each)
MAX_SWEEP_POINTS = 1_000_000
#: most parts of one dotted TOML key (``a.b.c``), checked before the file is parsed
MAX_KEY_PARTS = MAX_NESTING
#: largest URDF file read, bytes (example-robot-data's largest, tiago_dual.urdf, has 0.21 MB)
MAX_URDF_BYTES = 4 << 20
#: Most moving joints a spatial arm's URDF chain may have (at least the task dimension, 6).
MAX_ARM_JOINTS = 10
#: Most arms a spatial scenario may have (the runtime's PYCOOP_MAX_ARMS)
MAX_ARMS = 4
#: planar auto limits: max_speed = SPEED_FACTOR × sim.max_speed, max_force = FORCE_FACTOR × sim.max_force
#: (a measurement the divergence bound would stop a simulation at is still accepted)
SPEED_FACTOR = FORCE_FACTOR = 2.0
#: auto torque limit: TORQUE_FACTOR × the torque that holds the load beyond the joint at
#: |g| + TORQUE_ACCELERATION m/s² and sim.max_force on the joint's full lever (``derived_limits``)
TORQUE_FACTOR, TORQUE_ACCELERATION = 2.0, 10.0
#: auto speed limit where the URDF gives every joint's velocity limit: URDF_SPEED_FACTOR × the
#: largest of them (a joint measured faster than its motor can turn it is a bad reading)
URDF_SPEED_FACTOR = 1.5
#: spatial auto limits where the URDF gives no velocity limit, and of the force (which no URDF
#: bounds): PATH_FACTOR × what the desired path needs (``path_speed``, ``force_need``)
PATH_FACTOR = 10.0
#: auto position limit of a joint with a finite URDF range [lower, upper]: max(|lower|, |upper|) +
#: POSITION_MARGIN (rad or m); symmetric, so that a reading wrapped to [−π, π] stays inside it
POSITION_MARGIN = 0.1
#: auto position limit of a joint without a finite range (planar arms, continuous joints), rad or m:
#: 16 turns, and a bound under which wrapping an angle loses less than 3e-14 rad
POSITION_BOUND = 100.0
#: auto closure limit (spatial): arm b's measured joints this far off the closure (max |residual|,
#: m and rad: 10 cm, 5.7°) cannot be holding the object the model describes; compliant grasps
#: open less (MuJoCo's default soft welds, tests/test_mujoco_plant.py: residuals up to 8 mm and
#: 56 mrad, both welds' openings and their lever together)
CLOSURE_BOUND = 0.1


def short_repr(value, limit=MAX_ECHO):
    """``repr(value)`` cut to ``limit`` characters (with its length said), for error messages."""
    text = repr(value)
    if len(text) <= limit:
        return text
    size = f", {len(value)} items" if hasattr(value, "__len__") else ""
    return f"{text[:limit]}... ({len(text)} characters{size})"


def check_int(where, value, low, high, unit=""):
    """``value`` as an int within [low, high] or ScenarioError naming ``where`` and the range.

    Used before an int reaches a C ``int`` field, which ctypes would silently truncate."""
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ScenarioError(f"{where}: expected an integer from {low} to {high}{unit}, got {short_repr(value)}")
    return int(value)


def _max_abs(values):
    return max((abs(float(v)) for v in values), default=0.0)


def path_times(scenario):
    """Times (s) that sample one period of a spatial scenario's path every 5 ms at most, for
    :func:`path_speed`."""
    period = scenario.sections["trajectory"]["period"]
    return np.linspace(0.0, period, 1 + int(np.ceil(period / 0.005)))


def path_speed(rates):
    """The largest joint speed (rad/s or m/s) of either arm along a spatial path, from both arms'
    joint rates at :func:`path_times` (:func:`pycoop.desired_path.joint_rates`, (k, 2n))."""
    return float(np.max(np.abs(rates)))


def urdf_speeds_known(scenario):
    """True where every joint of a spatial scenario's two arms has a URDF velocity limit."""
    return all(math.isfinite(v) and v > 0 for chain in scenario.chains[:2] for v in chain.joint_limits()["velocity"])


def force_need(scenario):
    """The internal wrench (N, N m) a spatial scenario's path needs: max_k |f_d,k| (offset +
    amplitude) + (m_o (|g| + TORQUE_ACCELERATION) + max δd_o + max |d_o|) × max(1 m, r), with r
    the largest grasp distance from the object's centre (m): the squeeze asked for plus the
    object's load and disturbance, as a force and as a moment about a grasp."""
    fd = scenario.sections["desired_force"]
    c, dist = scenario.sections["control"], scenario.sections["disturbance"]
    lever = max([1.0] + [math.sqrt(sum(float(v) ** 2 for v in arm.grasp[:3])) for arm in scenario.arms])
    load = scenario.object_mass * (math.hypot(*scenario.gravity) + TORQUE_ACCELERATION) + \
        _max_abs(c["object_disturbance_bound"]) + _max_abs(dist["object_offset"]) + _max_abs(dist["object_amplitude"])
    wrench = max(abs(float(o)) + abs(float(a)) for o, a in zip(fd["offset"], fd["amplitude"]))
    return wrench + load * lever


def derived_limits(scenario, arm_joints=(3, 3), speed_need=None):
    """The ``"auto"`` limits of a scenario: the URDF's joint limits where its arms' URDFs give them
    (velocity, effort, position), else a multiple of what the desired path needs (spatial) or
    consistent with the divergence bounds ``sim.max_speed`` and ``sim.max_force`` (planar), so
    that they never act on a run that works.

    Parameters
    ----------
    scenario : Scenario
    arm_joints : sequence of int, or int
        Joints of each arm, in arm order (``Model.n_joints_per_arm``); an int: that many in each
        of two arms.
    speed_need : float, optional
        A spatial scenario's :func:`path_speed`, rad/s (needed where ``urdf_speeds_known`` is not
        and ``limits.speed`` is "auto").

    Returns
    -------
    dict
        ``max_speed`` (rad/s): URDF_SPEED_FACTOR × the largest URDF velocity limit where every
        joint of both arms has one, else (spatial) PATH_FACTOR × ``speed_need`` (NaN without it),
        else (planar) SPEED_FACTOR × sim.max_speed; ``max_force``: (spatial) PATH_FACTOR × ``force_need``,
        (planar) FORCE_FACTOR × sim.max_force;
        ``max_torque`` (a value per joint, N m, arm order): the joint's
        URDF effort limit where it has one, else, for joint j of an arm, TORQUE_FACTOR ×
        [L_j (M_j (|g| + TORQUE_ACCELERATION) + F) + F + δd_j + |d_j|], with L_j the lever
        (links j..n and the grasp offset, m), M_j the links beyond j and the object (kg), F =
        sim.max_force (the largest force and moment a run may reach), δd_j and |d_j| the arm's
        disturbance bound and largest disturbance (N m) (for the seed, about 1e3 to 1e4 times the
        largest torque its run uses); ``max_position`` (2n values): max(|lower|, |upper|) +
        POSITION_MARGIN of a joint with a finite URDF range, else POSITION_BOUND (a value per joint);
        ``max_closure`` = CLOSURE_BOUND.
    """
    sim, c, dist = scenario.sections["sim"], scenario.sections["control"], scenario.sections["disturbance"]
    arm_joints = _arm_joints(arm_joints)
    g = math.hypot(*scenario.gravity)
    force = sim["max_force"]
    torques = []
    per_joint = [every_arm(v, arm_joints) for v in (c["arm_disturbance_bound"], dist["arm_offset"],
                                                    dist["arm_amplitude"])]
    for i, n_joints in enumerate(arm_joints):
        lengths, masses, grasp = scenario.mechanism.levers(scenario, i)
        for j in range(n_joints):
            lever = sum(lengths[j:]) + grasp
            load = sum(masses[j:]) + scenario.object_mass
            k = len(torques)   # this joint in arm order
            arm_terms = sum(abs(values[k]) for values in per_joint)
            torques.append(TORQUE_FACTOR * (lever * (load * (g + TORQUE_ACCELERATION) + force) + force + arm_terms))
    position = [POSITION_BOUND] * sum(arm_joints)
    speed, force = SPEED_FACTOR * sim["max_speed"], FORCE_FACTOR * sim["max_force"]
    if scenario.mechanism.has("urdf_arms"):
        urdf = list(zip(arm_joints, [chain.joint_limits() for chain in scenario.chains[:len(arm_joints)]]))
        velocity = [float(v) for n, lim in urdf for v in lim["velocity"][:n]]
        effort = [float(v) for n, lim in urdf for v in lim["effort"][:n]]
        ranges = [(float(lo), float(hi)) for n, lim in urdf for lo, hi in zip(lim["lower"][:n], lim["upper"][:n])]
        if urdf_speeds_known(scenario):
            speed = URDF_SPEED_FACTOR * max(velocity)
        else:   # NaN: not derived without speed_need (then limits.speed must be given)
            speed = math.nan if speed_need is None else PATH_FACTOR * speed_need
        force = PATH_FACTOR * force_need(scenario)
        torques = [e if math.isfinite(e) and e > 0 else t for e, t in zip(effort, torques)]
        position = [max(abs(lo), abs(hi)) + POSITION_MARGIN if math.isfinite(lo) and math.isfinite(hi)
                    else POSITION_BOUND for lo, hi in ranges]
    return {"max_speed": speed, "max_force": force, "max_torque": tuple(torques),
            "max_position": tuple(position), "max_closure": CLOSURE_BOUND}


def every_arm(values, arm_joints):
    """Per-joint values given once for an arm, repeated for every arm in arm order (a tuple of
    sum(arm_joints) values); values already given for every joint pass as they are, a number is
    every joint's. ValueError
    unless there are sum(arm_joints) of them, or as many as each arm has joints."""
    arm_joints = _arm_joints(arm_joints)
    if isinstance(values, (int, float)):
        return (float(values),) * sum(arm_joints)
    values = tuple(values)
    if len(values) == sum(arm_joints):
        return values
    if all(n == len(values) for n in arm_joints):
        return values * len(arm_joints)
    raise ValueError(f"expected {sum(arm_joints)} values (every joint of arms of {list(arm_joints)} joints) or "
                     f"one per joint of an arm, the same for every arm, got {len(values)}")


def _arm_joints(arm_joints):
    """Joints per arm as a tuple (an int: that many in each of two arms)."""
    return (int(arm_joints),) * 2 if isinstance(arm_joints, int) else tuple(int(n) for n in arm_joints)


def controller_limits(scenario, arm_joints=(3, 3), speed_need=None):
    """The limits the controller runs with: the scenario's ``[limits]``, ``"auto"`` entries derived.

    Returns
    -------
    dict
        ``max_speed`` (rad/s), ``max_force``, ``max_torque`` (a value per joint, arm order, N m),
        ``max_position`` (the same, rad or m), ``max_closure`` (m and rad).

    Raises
    ------
    ScenarioError
        For a ``max_torque`` or ``max_position`` list of neither one value per arm joint (arms of
        equal length) nor one per joint of every arm.
    ValueError
        For an auto ``limits.speed`` that needs ``speed_need`` (a URDF without velocity limits)
        without it.
    """
    given = scenario.sections.get("limits", {})
    arm_joints = _arm_joints(arm_joints)
    auto = derived_limits(scenario, arm_joints, speed_need)
    out = {}
    for key in ("max_speed", "max_force", "max_torque", "max_position", "max_closure"):
        value = given.get(key.replace("max_", ""), "auto")
        out[key] = auto[key] if value == "auto" else value
    if math.isnan(out["max_speed"]):
        raise ValueError("controller_limits: an auto limits.speed of a URDF without velocity limits needs "
                         "speed_need (path_speed)")
    n_t = sum(arm_joints)
    for key in ("max_torque", "max_position"):
        values = out[key]
        if not isinstance(values, tuple):
            values = (float(values),) * n_t
        elif len(values) != n_t:
            try:
                values = every_arm(values, arm_joints)
            except ValueError:
                raise ScenarioError(f"{scenario.source}: limits.{key[4:]}: expected one number, "
                                    f"{arm_joints[0]} (per joint, every arm) or {n_t} (every joint, arm order), "
                                    f"got {len(values)}") from None
        out[key] = tuple(float(v) for v in values)
    return out


def tick_count(scenario):
    """round(sim.duration × control.rate), checked against MAX_TICKS before anything is allocated."""
    duration, rate = scenario.sections["sim"]["duration"], scenario.sections["control"]["rate"]
    ticks = duration * rate
    if not ticks <= MAX_TICKS:
        raise ScenarioError(f"{scenario.source}: sim.duration × control.rate = {duration:g} s × {rate:g} Hz = "
                            f"{ticks:.4g} ticks, more than the {MAX_TICKS} a run may have (its trace would "
                            f"need about {ticks * 300 / 2 ** 30:.3g} GiB); shorten sim.duration")
    return int(round(ticks))
