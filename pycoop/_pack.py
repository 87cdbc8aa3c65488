"""A validated scenario packed into the C structs of pycoop.h (the binding layer).

``pack(scenario, library)`` gives a ``Packed``: the controller's and the plant's parameter
structs, the model-sized arrays they point to (kept alive with them) and the model library.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import _abi, limits
from .errors import ScenarioError
from .model import Model, library_for, pack_kin, pack_theta

__all__ = ["Packed", "pack", "reference_struct", "spatial_reference_struct", "start_pose", "initial_state",
           "closure_start"]


@dataclass
class Packed:
    """C parameter structs of one scenario and the arrays their pointers reach."""

    library: object
    controller: _abi.ControllerParams
    plant: _abi.PlantParams
    arrays: dict = field(default_factory=dict)


def _channels(value, count):
    return tuple(value) if isinstance(value, tuple) else (value,) * count


def _fill(dst, values):
    values = list(values)
    dst[:len(values)] = values


def pack(scenario, library=None):
    """``Packed`` C structs for a validated scenario (its model library by default).

    Gains the scenario leaves "auto" are derived first (:func:`pycoop.defaults.resolve`).
    """
    from .defaults import resolve
    scenario = resolve(scenario)
    library = library or library_for(scenario)
    n, nt = int(library.manifest["n_joints"]), int(library.manifest["n_task"])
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
        "theta0": pack_theta(scenario, est["object_mass"], est["object_inertia"], est["arm_scale"], library),
        "adaptation_gain": np.array([per_entry.get(nm, 0.0) for nm in names]),
        "theta": pack_theta(scenario, library=library),
    }
    p = _abi.as_pointer
    cp = _abi.ControllerParams()
    cp.model = library.table
    cp.kin, cp.theta0, cp.adaptation_gain = p(arrays["kin"]), p(arrays["theta0"]), p(arrays["adaptation_gain"])
    _fill(cp.lambda_p, _channels(c["lambda_p"], n))
    cp.gamma = c["gamma"]
    _fill(cp.kp, _channels(c["kp"], nt))
    _fill(cp.ki, _channels(c["ki"], nt))
    cp.boundary_layer = c["boundary_layer"] if c["robust"] == "saturation" else 0.0
    _fill(cp.arm_disturbance_bound, c["arm_disturbance_bound"])
    _fill(cp.object_disturbance_bound, c["object_disturbance_bound"])
    cp.period, cp.delay_periods, cp.adaptation_sign = period, delay, c["adaptation_sign"]
    cp.reference = reference_struct(scenario) if scenario.kind == "planar" else \
        spatial_reference_struct(scenario, Model(scenario, library=library))
    speed_need = None
    auto_speed = scenario.sections.get("limits", {}).get("speed", "auto") == "auto"
    if scenario.kind == "spatial" and auto_speed and not limits.urdf_speeds_known(scenario):   # from the path
        from .desired_path import joint_rates, sample_path
        model = Model(scenario, library=library)
        speed_need = limits.path_speed(joint_rates(model, sample_path(model, limits.path_times(scenario))))
    bounds = limits.controller_limits(scenario, n, speed_need)
    cp.max_speed, cp.max_force, cp.max_closure = bounds["max_speed"], bounds["max_force"], bounds["max_closure"]
    _fill(cp.max_torque, bounds["max_torque"])
    _fill(cp.max_position, bounds["max_position"])
    _fill(cp.q_start, initial_state(scenario, library)[:n])
    pp = _abi.PlantParams()
    pp.model = library.table
    pp.kin, pp.theta = p(arrays["kin"]), p(arrays["theta"])
    d = pp.disturbance
    _fill(d.arm_offset, dist["arm_offset"])
    _fill(d.arm_amplitude, dist["arm_amplitude"])
    _fill(d.object_offset, dist["object_offset"])
    _fill(d.object_amplitude, dist["object_amplitude"])
    d.period = dist["period"]
    pp.substeps, pp.max_speed, pp.max_force = substeps, sim["max_speed"], sim["max_force"]
    packed = Packed(library, cp, pp, arrays)
    check(packed, scenario.source)
    return packed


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


def reference_struct(scenario):
    """The ``pycoop_reference`` of a scenario: desired object path and internal force."""
    tr, fd = scenario.sections["trajectory"], scenario.sections["desired_force"]
    r = _abi.Reference()
    r.center[:], r.radius, r.period = tr["center"], tr["radius"], tr["period"]
    r.orientation, r.orientation_amplitude = tr["orientation"], tr["orientation_amplitude"]
    _fill(r.force_offset, fd["offset"])
    _fill(r.force_amplitude, fd["amplitude"])
    r.force_period = fd["period"]
    return r


def spatial_reference_struct(scenario, model):
    """The ``pycoop_reference`` of a spatial scenario: the path kernel's parameters (its start:
    the object's pose at arm a's ``start``) and the desired internal wrench."""
    from .spatial import path_parameters
    fd = scenario.sections["desired_force"]
    (position, rotation), _ = model.object_state(np.array(scenario.arms[0].start, dtype=float), np.zeros(model.n))
    r = _abi.Reference()
    _fill(r.path, path_parameters(scenario, position, rotation))
    _fill(r.force_offset, fd["offset"])
    _fill(r.force_amplitude, fd["amplitude"])
    r.force_period = fd["period"]
    r.period = scenario.sections["trajectory"]["period"]
    return r


def start_pose(scenario, n_task=3):
    """Object pose at the trajectory's first point (t = 0), m, m, rad (the runtime's reference)."""
    return _abi.reference_at(reference_struct(scenario), n_task, 0.0)[0]


def initial_state(scenario, library=None):
    """x0 = (q, q̇): arm a grasping the object at the trajectory's first point, at rest (a
    spatial scenario: arm a at its ``start``, where its path begins)."""
    model = Model(scenario, library=library)
    n = model.n
    if model.iterative:
        return np.concatenate([np.array(scenario.arms[0].start, dtype=float), np.zeros(n)])
    q0 = model.desired(start_pose(scenario), np.zeros(3), np.zeros(3))[0]
    return np.concatenate([q0, np.zeros(n)])


def closure_start(scenario, library=None):
    """qc0: arm b's joints closing the chain at the start (spatial), or None (planar)."""
    if scenario.kind != "spatial":
        return None
    model = Model(scenario, library=library)
    return model.dependent(np.array(scenario.arms[0].start, dtype=float))
