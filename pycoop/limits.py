"""Limits that keep the controller safe on a robot, and the bounds on every count and size.

Two kinds of numbers live here:

* the controller's **plausibility and torque limits** (the ``[limits]`` section of a scenario,
  packed into ``pycoop_controller_params.max_speed``, ``max_force``, ``max_torque``; ``"auto"``
  derives them from the scenario, wide enough never to act on a run that works):
  ``limits.speed`` (a measured |q̇_i| above it is refused, rad/s), ``limits.force`` (a measured
  |f_i| above it is refused, N / N m) and ``limits.torque`` (|τ_i| is saturated to it, N m,
  with the force integral held while saturated);
* **bounds on counts and sizes**, checked before anything is allocated or looped over:
  ticks of a run, scenario file size, TOML nesting depth, and the length of a value echoed in
  an error message.

See docs/faults.md.
"""
import math

from .errors import ScenarioError

__all__ = ["MAX_TICKS", "MAX_FILE_BYTES", "MAX_NESTING", "MAX_ECHO", "SPEED_FACTOR", "FORCE_FACTOR",
           "TORQUE_FACTOR", "TORQUE_ACCELERATION", "derived_limits", "controller_limits", "tick_count",
           "check_int", "short_repr"]

#: most control ticks of one run (duration × rate): the trace of 5e6 ticks is about 1.5 GB
MAX_TICKS = 5_000_000
#: largest scenario file read, bytes
MAX_FILE_BYTES = 1 << 20
#: deepest nesting of TOML tables and arrays in a scenario
MAX_NESTING = 32
#: characters of a value's repr shown in an error message
MAX_ECHO = 80
#: auto limits: max_speed = SPEED_FACTOR × sim.max_speed, max_force = FORCE_FACTOR × sim.max_force
#: (a measurement the divergence bound would stop a simulation at is still accepted)
SPEED_FACTOR = FORCE_FACTOR = 2.0
#: auto torque limit: TORQUE_FACTOR × the torque that holds the load beyond the joint at
#: |g| + TORQUE_ACCELERATION m/s² and sim.max_force on the joint's full lever (``derived_limits``)
TORQUE_FACTOR, TORQUE_ACCELERATION = 2.0, 10.0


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


def derived_limits(scenario, n_joints=3):
    """The ``"auto"`` limits of a scenario: consistent with its divergence bounds ``sim.max_speed``
    and ``sim.max_force``, so that they never act before a simulation would stop anyway (on a
    robot, set ``limits.torque`` to the actuators' limits).

    Parameters
    ----------
    scenario : Scenario
    n_joints : int
        Joints per arm.

    Returns
    -------
    dict
        ``max_speed`` (rad/s) = SPEED_FACTOR × sim.max_speed; ``max_force`` = FORCE_FACTOR ×
        sim.max_force; ``max_torque`` (2n values, N m, arm a then b): for joint j of an arm,
        TORQUE_FACTOR × [L_j (M_j (|g| + TORQUE_ACCELERATION) + F) + F + δd_j + |d_j|], with
        L_j the lever (links j..n and the grasp offset, m), M_j the links beyond j and the
        object (kg), F = sim.max_force (the largest force and moment a run may reach), δd_j and
        |d_j| the arm's disturbance bound and largest disturbance (N m). For the seed, about
        1e3 to 1e4 times the largest torque its run uses.
    """
    sim, c, dist = scenario.sections["sim"], scenario.sections["control"], scenario.sections["disturbance"]
    g = math.hypot(*scenario.gravity)
    force = sim["max_force"]
    torques = []
    for i, arm in enumerate(scenario.arms):
        if scenario.kind == "spatial":
            # levers: the distances from joint to joint (and to the tip frame) of the URDF chain
            chain = scenario.chains[i]
            frames = [j.origin for j in chain.joints[1:]] + [chain.tip]
            lengths = [math.sqrt(sum(float(v) ** 2 for v in frame[:3, 3])) for frame in frames]
            masses = [float(link.mass) for link in chain.links]
            grasp = math.sqrt(sum(float(v) ** 2 for v in arm.grasp[:3]))
        else:
            lengths = [float(link.length) for link in arm.links]
            masses = [float(link.mass) for link in arm.links]
            grasp = math.hypot(arm.grasp[0], arm.grasp[1])
        for j in range(n_joints):
            lever = sum(lengths[j:]) + grasp
            load = sum(masses[j:]) + scenario.object_mass
            arm_terms = abs(c["arm_disturbance_bound"][j]) + abs(dist["arm_offset"][j]) + abs(dist["arm_amplitude"][j])
            torques.append(TORQUE_FACTOR * (lever * (load * (g + TORQUE_ACCELERATION) + force) + force + arm_terms))
    return {"max_speed": SPEED_FACTOR * sim["max_speed"], "max_force": FORCE_FACTOR * sim["max_force"],
            "max_torque": tuple(torques)}


def controller_limits(scenario, n_joints=3):
    """The limits the controller runs with: the scenario's ``[limits]``, ``"auto"`` entries derived.

    Returns
    -------
    dict
        ``max_speed`` (rad/s), ``max_force``, ``max_torque`` (2n values, N m).

    Raises
    ------
    ScenarioError
        For a ``max_torque`` list of neither n nor 2n values.
    """
    given = scenario.sections.get("limits", {})
    auto = derived_limits(scenario, n_joints)
    out = {}
    for key in ("max_speed", "max_force", "max_torque"):
        value = given.get(key.replace("max_", ""), "auto")
        out[key] = auto[key] if value == "auto" else value
    torque = out["max_torque"]
    if not isinstance(torque, tuple):
        torque = (float(torque),) * (2 * n_joints)
    elif len(torque) == n_joints:
        torque = tuple(torque) * 2
    elif len(torque) != 2 * n_joints:
        raise ScenarioError(f"{scenario.source}: limits.torque: expected one number, {n_joints} (per joint, "
                            f"both arms) or {2 * n_joints} (arm a then b), got {len(torque)}")
    out["max_torque"] = tuple(float(v) for v in torque)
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
