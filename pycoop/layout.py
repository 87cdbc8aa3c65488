"""Pack a planar Scenario into the ``kin`` and ``theta`` vectors of the generated functions.

The layouts (names, order) come from the model's manifest written by ``pycoop generate``;
the default is the built-in planar model.
"""
import numpy as np

from ._library import model_library
from .errors import ScenarioError

__all__ = ["kin_names", "theta_names", "pack_kin", "pack_theta", "check_adapted"]


def kin_names(library=None):
    return tuple((library or model_library()).manifest["kin_names"])


def theta_names(library=None):
    """Names of Θ: ``<arm>.link<k>.{m, mc, I}`` (kg, kg m, kg m² about the joint), ``object.{m, I}``."""
    return tuple((library or model_library()).manifest["theta_names"])


def pack_kin(scenario, library=None):
    """kin vector (gravity, then per arm base, grasp, elbow, lengths).

    The scenario's grasp is [x, y, angle] (m, m, rad); kin carries the grasp offset and the
    angle's cosine and sine (``<arm>.grasp_cos``, ``<arm>.grasp_sin``), which the runtime
    requires to be a unit vector to 1e-12.
    """
    values = {"gravity_x": scenario.gravity[0], "gravity_y": scenario.gravity[1]}
    for tag, arm in zip("ab", scenario.arms):
        for key, v in zip(("base_x", "base_y", "base_theta"), arm.base):
            values[f"{tag}.{key}"] = v
        gx, gy, angle = arm.grasp
        values.update({f"{tag}.grasp_x": gx, f"{tag}.grasp_y": gy,
                       f"{tag}.grasp_cos": np.cos(angle), f"{tag}.grasp_sin": np.sin(angle)})
        values[f"{tag}.elbow"] = arm.elbow
        for k, link in enumerate(arm.links):
            values[f"{tag}.length{k + 1}"] = link.length
    return np.array([values[n] for n in kin_names(library)], dtype=float)


def pack_theta(scenario, object_mass=None, object_inertia=None, arm_scale=1.0, library=None):
    """Θ of the scenario (true values unless overridden): per link m, m·c, I_c + m c²."""
    values = {"object.m": scenario.object_mass if object_mass is None else object_mass,
              "object.I": scenario.object_inertia if object_inertia is None else object_inertia}
    for tag, arm in zip("ab", scenario.arms):
        for k, link in enumerate(arm.links):
            key = f"{tag}.link{k + 1}"
            values[key + ".m"] = arm_scale * link.mass
            values[key + ".mc"] = arm_scale * link.mass * link.com
            values[key + ".I"] = arm_scale * (link.inertia + link.mass * link.com ** 2)
    return np.array([values[n] for n in theta_names(library)], dtype=float)


def check_adapted(names, where):
    """Raise ScenarioError unless ``names`` are distinct entries of Θ."""
    known = theta_names()
    for name in names:
        if name not in known:
            raise ScenarioError(f"{where}: unknown parameter {name!r}; expected names from {', '.join(known)}")
    if len(set(names)) != len(names):
        raise ScenarioError(f"{where}: repeated names in {list(names)}")
