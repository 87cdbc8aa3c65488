"""A validated scenario packed into the C structs of pycoop.h (the binding layer).

``pack(scenario, library)`` gives a ``Packed``: the controller's and the plant's parameter
structs, the model-sized arrays they point to (kept alive with them) and the model library.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import _abi, limits, mechanisms
from .errors import ScenarioError
from .desired_path import joint_rates, sample_path
from .mechanisms.base import fill
from .schema import AUTO
from .model import Model, library_for, pack_kin, pack_theta

__all__ = ["Packed", "pack", "start_pose", "initial_state", "closure_start"]


@dataclass
class Packed:
    """C parameter structs of one scenario and the arrays their pointers reach."""

    library: object
    controller: _abi.ControllerParams
    plant: _abi.PlantParams
    arrays: dict = field(default_factory=dict)


def _channels(value, count):
    return tuple(value) if isinstance(value, tuple) else (value,) * count


def pack(scenario, library=None):
    """``Packed`` C structs for a validated scenario (its model library by default).

    The scenario's "auto" starts and gains must have been chosen (:func:`pycoop.defaults.resolve`;
    ``simulate`` and ``Controller`` call it); the limits left "auto" are derived here.
    """
    auto = [f"control.{key}" for key, value in scenario.sections["control"].items() if value == AUTO]
    if auto:
        raise ScenarioError(f"{scenario.source}: {', '.join(auto)} = \"auto\": resolve the scenario before "
                            "packing it (pycoop.defaults.resolve)")
    library = library or library_for(scenario)
    c, sim = scenario.sections["control"], scenario.sections["sim"]
    dist, est = scenario.sections["disturbance"], scenario.sections["estimates"]
    period = _period(scenario)
    if not c["force_delay"] / period <= _abi.MAX_DELAY:
        raise ScenarioError(f"{scenario.source}: control.force_delay: at most {_abi.MAX_DELAY} control "
                            f"periods ({_abi.MAX_DELAY * period:g} s), got {c['force_delay']!r}")
    delay = int(round(c["force_delay"] / period))
    substeps = limits.check_int(f"{scenario.source}: sim.substeps", sim["substeps"], 1, _abi.MAX_SUBSTEPS,
                                " RK4 steps per control period")
    names = tuple(library.manifest["theta_names"])
    per_entry = dict(zip(c["adapt"], c["adaptation_gain"] if isinstance(c["adaptation_gain"], tuple)
                         else [c["adaptation_gain"]] * len(c["adapt"])))
    arrays = {
        "kin": pack_kin(scenario, library),
        "theta0": pack_theta(scenario, est["object_mass"], est["object_inertia"], est["arm_scale"], library,
                             est.get("object_com")),
        "adaptation_gain": np.array([per_entry.get(nm, 0.0) for nm in names]),
        "theta": pack_theta(scenario, library=library),
    }
    p = _abi.as_pointer
    cp = _abi.ControllerParams()
    cp.model = library.table
    cp.kin, cp.theta0, cp.adaptation_gain = p(arrays["kin"]), p(arrays["theta0"]), p(arrays["adaptation_gain"])
    mech = mechanisms.of(scenario)
    model = Model(scenario, library=library)
    arms = model.n_joints_per_arm
    fill(cp.lambda_p, _channels(c["lambda_p"], model.n_coordinates))
    cp.gamma = c["gamma"]
    fill(cp.kp, _channels(c["kp"], model.n_force))
    fill(cp.ki, _channels(c["ki"], model.n_force))
    cp.boundary_layer = c["boundary_layer"] if c["robust"] == "saturation" else 0.0
    fill(cp.arm_disturbance_bound, _every_arm(scenario, "control.arm_disturbance_bound",
                                              c["arm_disturbance_bound"], arms))
    fill(cp.object_disturbance_bound, c["object_disturbance_bound"])
    cp.period, cp.delay_periods, cp.adaptation_sign = period, delay, c["adaptation_sign"]
    cp.reference = mech.reference_struct(scenario, model)
    speed_need = None
    auto_speed = scenario.sections.get("limits", {}).get("speed", "auto") == "auto"
    if mech.has("urdf_arms") and auto_speed and not limits.urdf_speeds_known(scenario):   # from the path
        speed_need = limits.path_speed(joint_rates(model, sample_path(model, limits.path_times(scenario))))
    bounds = limits.controller_limits(scenario, arms, speed_need)
    cp.max_speed, cp.max_force, cp.max_closure = bounds["max_speed"], bounds["max_force"], bounds["max_closure"]
    fill(cp.max_torque, bounds["max_torque"])
    fill(cp.max_position, bounds["max_position"])
    fill(cp.q_start, mech.start_q(scenario, model))
    pp = _abi.PlantParams()
    pp.model = library.table
    pp.kin, pp.theta = p(arrays["kin"]), p(arrays["theta"])
    d = pp.disturbance
    fill(d.arm_offset, _every_arm(scenario, "disturbance.arm_offset", dist["arm_offset"], arms))
    fill(d.arm_amplitude, _every_arm(scenario, "disturbance.arm_amplitude", dist["arm_amplitude"], arms))
    fill(d.object_offset, dist["object_offset"])
    fill(d.object_amplitude, dist["object_amplitude"])
    d.period = dist["period"]
    pp.substeps, pp.max_speed, pp.max_force = substeps, sim["max_speed"], sim["max_force"]
    packed = Packed(library, cp, pp, arrays)
    check(packed, scenario.source)
    return packed


def _every_arm(scenario, key, values, arm_joints):
    """A scenario's per-joint values (given once for an arm) for every arm's joints, arm order."""
    try:
        return limits.every_arm(values, arm_joints)
    except ValueError as exc:
        raise ScenarioError(f"{scenario.source}: {key}: {exc}") from None


def _period(scenario):
    """1 / control.rate, s, within the runtime's [PYCOOP_MIN_PERIOD, PYCOOP_MAX_PERIOD]."""
    rate = scenario.sections["control"]["rate"]
    if not 1.0 / _abi.MAX_PERIOD <= rate <= 1.0 / _abi.MIN_PERIOD:
        raise ScenarioError(f"{scenario.source}: control.rate: expected {1 / _abi.MAX_PERIOD:g} to "
                            f"{1 / _abi.MIN_PERIOD:g} Hz, got {rate!r}")
    return 1.0 / rate


def check(packed, source):
    """Refuse packed structs the runtime would refuse, with its message (the field and its range)."""
    for kind, params in (("controller", packed.controller), ("plant", packed.plant)):
        status, message = _abi.params_message(kind, params)
        if status:
            raise ScenarioError(f"{source}: {message} ({_abi.Status(status).name}; the {kind} parameters of "
                                "pycoop.h as `pycoop export-params` writes them)")


def start_pose(scenario, n_task=3):
    """Object pose at the trajectory's first point (t = 0), m, m, rad (a closed-form kind's)."""
    return mechanisms.of(scenario).start_pose(scenario)


def initial_state(scenario, library=None):
    """x0 = (q, q̇): arm a grasping the object at the trajectory's first point, at rest (a
    spatial scenario: arm a at its ``start``, where its path begins)."""
    model = Model(scenario, library=library)
    return np.concatenate([model.mechanism.start_q(scenario, model), np.zeros(model.n_coordinates)])


def closure_start(scenario, library=None):
    """qc0: the carried coordinates closing the chain at the start (spatial), or None where the kernels
    close it themselves (planar)."""
    model = Model(scenario, library=library)
    return model.mechanism.closure_start(scenario, model)
