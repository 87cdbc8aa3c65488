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
           "MAX_URDF_BYTES", "MAX_ARM_JOINTS", "SPEED_FACTOR", "FORCE_FACTOR",
           "TORQUE_FACTOR", "TORQUE_ACCELERATION", "URDF_SPEED_FACTOR", "POSITION_MARGIN", "POSITION_BOUND",
           "CLOSURE_BOUND", "PATH_FACTOR", "path_times", "path_speed", "urdf_speeds_known", "force_need",
           "derived_limits", "controller_limits", "tick_count", "check_int", "short_repr"]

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


def derived_limits(scenario, n_joints=3, speed_need=None):
    """The ``"auto"`` limits of a scenario: the URDF's joint limits where its arms' URDFs give them
    (velocity, effort, position), else a multiple of what the desired path needs (spatial) or
    consistent with the divergence bounds ``sim.max_speed`` and ``sim.max_force`` (planar), so
    that they never act on a run that works.

    Parameters
    ----------
    scenario : Scenario
    n_joints : int
        Joints per arm.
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
        ``max_torque`` (2n values, N m, arm a then b): the joint's
        URDF effort limit where it has one, else, for joint j of an arm, TORQUE_FACTOR ×
        [L_j (M_j (|g| + TORQUE_ACCELERATION) + F) + F + δd_j + |d_j|], with L_j the lever
        (links j..n and the grasp offset, m), M_j the links beyond j and the object (kg), F =
        sim.max_force (the largest force and moment a run may reach), δd_j and |d_j| the arm's
        disturbance bound and largest disturbance (N m) (for the seed, about 1e3 to 1e4 times the
        largest torque its run uses); ``max_position`` (2n values): max(|lower|, |upper|) +
        POSITION_MARGIN of a joint with a finite URDF range, else POSITION_BOUND;
        ``max_closure`` = CLOSURE_BOUND.
    """
    sim, c, dist = scenario.sections["sim"], scenario.sections["control"], scenario.sections["disturbance"]
    g = math.hypot(*scenario.gravity)
    force = sim["max_force"]
    torques = []
    for i in range(len(scenario.arms)):
        lengths, masses, grasp = scenario.mechanism.levers(scenario, i)
        for j in range(n_joints):
            lever = sum(lengths[j:]) + grasp
            load = sum(masses[j:]) + scenario.object_mass
            arm_terms = abs(c["arm_disturbance_bound"][j]) + abs(dist["arm_offset"][j]) + abs(dist["arm_amplitude"][j])
            torques.append(TORQUE_FACTOR * (lever * (load * (g + TORQUE_ACCELERATION) + force) + force + arm_terms))
    position = [POSITION_BOUND] * (2 * n_joints)
    speed, force = SPEED_FACTOR * sim["max_speed"], FORCE_FACTOR * sim["max_force"]
    if scenario.mechanism.has("urdf_arms"):
        urdf = [chain.joint_limits() for chain in scenario.chains[:2]]
        velocity = [float(v) for lim in urdf for v in lim["velocity"][:n_joints]]
        effort = [float(v) for lim in urdf for v in lim["effort"][:n_joints]]
        ranges = [(float(lo), float(hi)) for lim in urdf for lo, hi in zip(lim["lower"][:n_joints],
                                                                           lim["upper"][:n_joints])]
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


def controller_limits(scenario, n_joints=3, speed_need=None):
    """The limits the controller runs with: the scenario's ``[limits]``, ``"auto"`` entries derived.

    Returns
    -------
    dict
        ``max_speed`` (rad/s), ``max_force``, ``max_torque`` (2n values, N m), ``max_position``
        (2n values, rad or m), ``max_closure`` (m and rad).

    Raises
    ------
    ScenarioError
        For a ``max_torque`` or ``max_position`` list of neither n nor 2n values.
    ValueError
        For an auto ``limits.speed`` that needs ``speed_need`` (a URDF without velocity limits)
        without it.
    """
    given = scenario.sections.get("limits", {})
    auto = derived_limits(scenario, n_joints, speed_need)
    out = {}
    for key in ("max_speed", "max_force", "max_torque", "max_position", "max_closure"):
        value = given.get(key.replace("max_", ""), "auto")
        out[key] = auto[key] if value == "auto" else value
    if math.isnan(out["max_speed"]):
        raise ValueError("controller_limits: an auto limits.speed of a URDF without velocity limits needs "
                         "speed_need (path_speed)")
    for key in ("max_torque", "max_position"):
        values = out[key]
        if not isinstance(values, tuple):
            values = (float(values),) * (2 * n_joints)
        elif len(values) == n_joints:
            values = tuple(values) * 2
        elif len(values) != 2 * n_joints:
            raise ScenarioError(f"{scenario.source}: limits.{key[4:]}: expected one number, {n_joints} (per "
                                f"joint, both arms) or {2 * n_joints} (arm a then b), got {len(values)}")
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
