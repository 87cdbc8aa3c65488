"""The planar kind: two three-link arms in the vertical plane carrying one object.

Its tables: ``[world] gravity`` (2 numbers), ``[[arms]]`` with ``base``, ``grasp``, ``elbow`` and
three ``[[arms.links]]`` (or a URDF chain that is such an arm, ``pycoop.urdf_planar``), and
``[object]`` mass and inertia. Its model is the built-in planar library, whose kernels close the
chain in closed form (the elbow branch) and give arm a's desired joints in closed form too.
The kin and Θ layouts (names, order) are the library manifest's (docs/model-layout.md).
"""
import math
from pathlib import Path

import numpy as np

from .. import _abi
from .._library import model_library
from ..errors import ScenarioError
from ..limits import short_repr
from ..schema import (AUTO, EXPERIMENT, REQUIRED, Arm, Link, Scenario, check_control, check_value, spec, table,
                      arm_tables)
from ..units import ForceChannel
from ..urdf_planar import planar_links
from .base import Mechanism, force_reference

__all__ = ["KIND", "SCHEMA", "LINK_THETA", "theta_names", "kin_names", "pack_kin", "pack_theta",
           "reference_struct", "start_pose"]

SCHEMA = {
    "world": {
        "gravity": spec([0.0, 0.0], "vec2", None, "acceleration of gravity in the plane, m/s^2"),
    },
    "arm": {
        "base": spec(REQUIRED, "vec3", None, "pose of the first joint: x (m), y (m), theta (rad)"),
        "grasp": spec(REQUIRED, "vec3", None, "end-effector frame in the object frame: x, y (m), angle (rad)"),
        "elbow": spec(1, "int", "sign", "inverse-kinematics branch: sign of sin(q2) at the start"),
    },
    "link": {
        "length": spec(REQUIRED, "real", "pos", "joint to joint, m"),
        "mass": spec(REQUIRED, "real", "pos", "kg"),
        "com": spec(REQUIRED, "real", None, "centre of mass from its joint along the link, m"),
        "inertia": spec(REQUIRED, "real", "pos", "about the centre of mass, kg m^2"),
    },
    "object": {
        "mass": spec(REQUIRED, "real", "pos", "kg"),
        "inertia": spec(REQUIRED, "real", "pos", "about the centre of mass, kg m^2"),
    },
    "control": {
        "rate": spec(1000.0, "real", "pos", "control rate, Hz"),
        "kp": spec(0.5, "gain", "nonneg", "proportional internal-force gain (dimensionless)"),
        "ki": spec(20.0, "gain", "pos", "integral internal-force gain, 1/s"),
        "force_delay": spec(0.0, "real", "nonneg", "delay of the force measurement, s (rounded to periods)"),
        "lambda_p": spec(AUTO, "gain", "pos", "Λ_p: position-error weight in q̇_r, 1/s; auto: derived from the "
                         "mechanism"),
        "gamma": spec(AUTO, "real", "nonneg", "γ: velocity-error gain, N m s/rad; auto: derived from the mechanism"),
        "adaptation_gain": spec(AUTO, "reals", "pos", "Γ on the adapted entries: one number, or one per entry of "
                                "adapt; auto: derived from the mechanism and the estimates"),
        "adapt": spec(["object.m", "object.I"], "names", None, "entries of Θ that are adapted"),
        "robust": spec("saturation", "str", ("saturation", "off"), "robust term: δd ⊙ sat(T e_v/ε) or off"),
        "boundary_layer": spec(AUTO, "real", "pos", "ε of the saturation, rad/s; auto: derived from the mechanism"),
        "arm_disturbance_bound": spec([2.5, 2.5, 0.0], "vec3", "nonneg", "δd per arm joint, N m"),
        "object_disturbance_bound": spec([2.5, 2.5, 0.0], "vec3", "nonneg", "δd_o on the object, N, N, N m"),
        "adaptation_sign": spec(1, "int", "sign", "+1: Θ̂' = +Γ Wᵀ T e_v (correct); -1: the paper's sign"),
    },
    "sim": {
        "duration": spec(12.0, "real", "pos", "simulated time, s"),
        "substeps": spec(1, "int", "pos", "RK4 steps per control period"),
        "max_speed": spec(100.0, "real", "pos", "divergence bound on |q̇|, rad/s"),
        "max_force": spec(1.0e5, "real", "pos", "divergence bound on |f|, N"),
    },
    "limits": {
        "speed": spec("auto", "limit", "pos", "controller: a measured |q̇| above this is refused, rad/s "
                      "(auto: 1.5 × the URDF's velocity limits, else 10 × the path's (spatial) or 2 × "
                      "sim.max_speed (planar))"),
        "force": spec("auto", "limit", "pos", "controller: a measured |f| above this is refused, N, N m "
                      "(auto: 10 × what the path needs (spatial), 2 × sim.max_force (planar))"),
        "torque": spec("auto", "limits", "pos", "controller: |τ| saturated to this, N m: one number, one per "
                       "joint (both arms) or per joint of arm a then b (auto: the URDF's effort limits, "
                       "else derived, pycoop.limits)"),
        "position": spec("auto", "limits", "pos", "controller: a measured |q| above this is refused, rad (m): one "
                         "number, one per joint (both arms) or per joint of arm a then b (auto: the URDF's "
                         "range + 0.1, else 100)"),
        "closure": spec("auto", "limit", "pos", "controller (spatial): arm b's measured joints farther off the "
                        "closure are refused, max |residual| in m and rad (auto: 0.1)"),
    },
    "trajectory": {
        "center": spec([0.0, 0.5], "vec2", None, "centre of the ellipse x²/2 + y² = r², m"),
        "radius": spec(0.1, "real", "nonneg", "r, m"),
        "period": spec(6.0, "real", "pos", "s"),
        "orientation": spec(0.0, "real", None, "object angle φ_d, rad"),
        "orientation_amplitude": spec(0.0, "real", None, "excitation φ_d + a sin(2πt/period), rad"),
    },
    "desired_force": {
        "offset": spec([10.0, 10.0, 0.0], "vec3", None, "internal force f_d (object frame), N, N, N m"),
        "amplitude": spec([2.0, 2.0, 0.0], "vec3", None, "N, N, N m"),
        "period": spec(6.0, "real", "pos", "s"),
    },
    "disturbance": {
        "arm_offset": spec([0.0, 0.0, 0.0], "vec3", None, "d_a = d_b joint disturbance, N m"),
        "arm_amplitude": spec([0.0, 0.0, 0.0], "vec3", None, "N m"),
        "object_offset": spec([0.0, 0.0, 0.0], "vec3", None, "d_o on the object, N, N, N m"),
        "object_amplitude": spec([0.0, 0.0, 0.0], "vec3", None, "N, N, N m"),
        "period": spec(4.0, "real", "pos", "s"),
    },
    "estimates": {
        "object_mass": spec(10.0, "real", "pos", "initial estimate of the object's mass, kg"),
        "object_inertia": spec(2.0, "real", "pos", "initial estimate of the object's inertia, kg m^2"),
        "arm_scale": spec(1.0, "real", "pos", "initial arm parameters = true × arm_scale"),
    },
}
#: Θ of one link, in the generated layout's order: m (kg), m·c (kg m), I about the joint (kg m²)
LINK_THETA = ("m", "mc", "I")
JOINTS = 3


def theta_names(arms):
    """Names of Θ of a planar mechanism with these arms, in the order of the generated layout.

    Parameters
    ----------
    arms : sequence of Arm
        ``Scenario.arms``: arm ``a``, then ``b``.

    Returns
    -------
    tuple of str
        Per arm and link k = 1..n: ``<arm>.link<k>.m`` (kg), ``.mc`` (m·c, kg m) and ``.I``
        (about the joint, kg m²); then ``object.m`` (kg) and ``object.I`` (kg m²). Derived from
        the description alone (no manifest); the tests compare it with the manifest's
        ``theta_names``.
    """
    return tuple(f"{chr(ord('a') + i)}.link{k + 1}.{key}" for i, arm in enumerate(arms)
                 for k in range(len(arm.links)) for key in LINK_THETA) + ("object.m", "object.I")


def kin_names(library=None):
    """Names of kin in the library's order (default: the built-in planar model)."""
    return tuple((library or model_library()).manifest["kin_names"])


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
    names = (library or model_library()).manifest["theta_names"]
    return np.array([values[n] for n in names], dtype=float)


def reference_struct(scenario):
    """The ``pycoop_reference`` of a scenario: desired object path and internal force."""
    tr = scenario.sections["trajectory"]
    r = _abi.Reference()
    r.center[:], r.radius, r.period = tr["center"], tr["radius"], tr["period"]
    r.orientation, r.orientation_amplitude = tr["orientation"], tr["orientation_amplitude"]
    force_reference(r, scenario)
    return r


def start_pose(scenario, n_task=3):
    """Object pose at the trajectory's first point (t = 0), m, m, rad (the runtime's reference)."""
    return _abi.reference_at(reference_struct(scenario), n_task, 0.0)[0]


def desired_pose(scenario, t):
    """The object's desired pose, velocity and acceleration at time t (s) on the ellipse of
    ``[trajectory]`` (m, rad and their rates), as the runtime's reference has them."""
    tr = scenario.sections["trajectory"]
    w = 2.0 * math.pi / tr["period"]
    a, b, e = math.sqrt(2.0) * tr["radius"], tr["radius"], tr["orientation_amplitude"]
    c, s = math.cos(w * t), math.sin(w * t)
    pose = [tr["center"][0] - a * c, tr["center"][1] + b * s, tr["orientation"] + e * s]
    dpose = [a * w * s, b * w * c, e * w * c]
    ddpose = [a * w * w * c, -b * w * w * s, -e * w * w * s]
    return pose, dpose, ddpose


def reach_report(scenario):
    """'; arms[i] (arm x): its wrist is D m from its base, ...' for each arm out of reach, or ''.

    Planar 3-link arms with the end-effector frame fixed by the grasp: the wrist (joint 3)
    sits l3 behind the end effector, and links 1-2 reach wrists between |l1 - l2| and l1 + l2
    from the base."""
    pose = np.asarray(start_pose(scenario), float)
    if pose.size != 3 or any(len(arm.links) != 3 for arm in scenario.arms):
        return ""
    out = []
    for i, arm in enumerate(scenario.arms):
        c, s = math.cos(pose[2]), math.sin(pose[2])
        gx, gy, ga = arm.grasp
        ee = pose[:2] + np.array([c * gx - s * gy, s * gx + c * gy])
        angle = pose[2] + ga
        l1, l2, l3 = (link.length for link in arm.links)
        wrist = ee - l3 * np.array([math.cos(angle), math.sin(angle)])
        d = float(np.hypot(*(wrist - np.asarray(arm.base[:2], float))))
        if not (abs(l1 - l2) <= d <= l1 + l2):
            out.append(f"arms[{i}] (arm {chr(ord('a') + i)}) is out of reach: its wrist would be {d:.4g} m from "
                       f"its base {list(arm.base[:2])}, links 1-2 reach {abs(l1 - l2):.4g} to {l1 + l2:.4g} m")
    return ("; " + "; ".join(out)) if out else ""


def _urdf_arm(arm_raw, base_dir, where):
    """A planar arm given by a URDF chain (``pycoop.urdf_planar``): its table with ``links`` and
    with joint 1's origin composed into ``base``."""
    arm_spec = SCHEMA["arm"]
    path = Path(check_value(arm_raw.pop("urdf"), {"kind": "path", "check": None, "default": None}, f"{where}.urdf"))
    base_link = arm_raw.pop("base_link", "base_link")
    tip_link = arm_raw.pop("tip_link", "tool0")
    if "links" in arm_raw:
        raise ScenarioError(f"{where}: gives both urdf and links; expected one of them")
    if "base" not in arm_raw:
        raise ScenarioError(f"{where}: missing key base ({arm_spec['base']['doc']})")
    base = check_value(arm_raw["base"], arm_spec["base"], f"{where}.base")
    links, arm_raw["base"] = planar_links(path if path.is_absolute() else Path(base_dir or ".") / path,
                                          str(base_link), str(tip_link), base, where)
    return arm_raw, links


def arm_points(arm, q):
    """Base, joint origins and tip (k, n + 1, 3; z = 0) of a planar ``arm`` (``scenario.Arm``) at
    joints ``q`` (k, n; relative angles, rad): link i runs ``length`` along the angle base θ + q_1 + … + q_i."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    lengths = np.array([link.length for link in arm.links])
    angles = arm.base[2] + np.cumsum(q, axis=1)
    steps = lengths * np.stack([np.cos(angles), np.sin(angles)], axis=-1).transpose(2, 0, 1)
    xy = np.concatenate([np.zeros((2, q.shape[0], 1)), np.cumsum(steps, axis=2)], axis=2)
    xy += np.asarray(arm.base[:2], dtype=float)[:, None, None]
    return np.concatenate([xy, np.zeros((1,) + xy.shape[1:])]).transpose(1, 2, 0)


def _rot_z(phi):
    c, s = np.cos(phi), np.sin(phi)
    out = np.zeros(np.shape(phi) + (3, 3))
    out[..., 0, 0], out[..., 0, 1], out[..., 1, 0], out[..., 1, 1], out[..., 2, 2] = c, -s, s, c, 1.0
    return out


class Planar(Mechanism):
    name = "planar"
    capabilities = frozenset({"closed_form_desired"})
    schema = SCHEMA
    channels = (ForceChannel("fx", "N"), ForceChannel("fy", "N"), ForceChannel("mz", "N m"))
    object_inertia_entries = ("I",)

    def claims(self, raw):
        return True   # every scenario the other kinds leave (pycoop.mechanisms.detect asks it last)

    def build(self, raw, name, source, base_dir=""):
        arms = raw.get("arms") if isinstance(raw.get("arms"), list) else []
        inertia = raw.get("object", {}).get("inertia") if isinstance(raw.get("object"), dict) else None
        if any(isinstance(arm, dict) and "urdf" in arm for arm in arms) and (
                isinstance(inertia, list) or any(isinstance(arm, dict) and "start" in arm for arm in arms)):
            raise ScenarioError(f"{source}: world.gravity: expected a list of 3 numbers for spatial URDF arms "
                                "(arms[].start, a 6-number object.inertia); 2 numbers make the scenario planar "
                                "(three-joint URDF arms)")
        world = table(raw.get("world", {}), SCHEMA["world"], "world", source)
        if "object" not in raw:
            raise ScenarioError(f"{source}: missing table [object]")
        obj = table(raw["object"], SCHEMA["object"], "object", source)
        arms = []
        for i, arm_raw in enumerate(arm_tables(raw, source)):
            if not isinstance(arm_raw, dict):
                raise ScenarioError(f"{source}: arms[{i}]: expected a table ([[arms]]), got {short_repr(arm_raw)}")
            arm_raw = dict(arm_raw)
            if "urdf" in arm_raw:
                arm_raw, links_raw = _urdf_arm(arm_raw, base_dir, f"{source}: arms[{i}]")
            else:
                links_raw = arm_raw.pop("links", None)
            arm = table(arm_raw, SCHEMA["arm"], f"arms[{i}]", source)
            if not isinstance(links_raw, list) or len(links_raw) != JOINTS:
                got = len(links_raw) if isinstance(links_raw, list) else 0
                raise ScenarioError(f"{source}: arms[{i}].links: expected exactly 3 [[arms.links]] tables, got {got}")
            links = tuple(Link(**table(link, SCHEMA["link"], f"arms[{i}].links[{k}]", source))
                          for k, link in enumerate(links_raw))
            arms.append(Arm(arm["base"], arm["grasp"], arm["elbow"], links))
        sections = {s: table(raw.get(s, {}), SCHEMA[s], s, source) for s in EXPERIMENT}
        check_control(sections["control"], theta_names(arms), source)
        return Scenario(name, source, KIND, world["gravity"], tuple(arms), obj["mass"], obj["inertia"], sections)

    def raw_tables(self, scenario):
        return {"world": {"gravity": list(scenario.gravity)},
                "object": {"mass": scenario.object_mass, "inertia": scenario.object_inertia},
                "arms": [{"base": list(a.base), "grasp": list(a.grasp), "elbow": a.elbow,
                          "links": [vars(link).copy() for link in a.links]} for a in scenario.arms]}

    def theta_names(self, scenario):
        return theta_names(scenario.arms)

    def unresolved(self, scenario):
        return ()

    def joints(self, scenario):
        return len(scenario.arms[0].links)

    def library_for(self, scenario):
        return model_library()

    def pack_kin(self, scenario, library):
        return pack_kin(scenario, library)

    def pack_theta(self, scenario, object_mass, object_inertia, arm_scale, library, object_com=None):
        return pack_theta(scenario, object_mass, object_inertia, arm_scale, library)

    def warm_start(self, scenario, n):
        return np.zeros(n)

    def object_state(self, out):
        return out["pose"], out["dpose"]

    def reference_struct(self, scenario, model):
        return reference_struct(scenario)

    def start_q(self, scenario, model):
        return model.desired(start_pose(scenario), np.zeros(3), np.zeros(3))[0]

    def closure_start(self, scenario, model):
        return None

    def start_pose(self, scenario):
        return start_pose(scenario)

    def reach_report(self, scenario):
        return reach_report(scenario)

    def desired_pose(self, scenario, t):
        return desired_pose(scenario, t)

    def levers(self, scenario, i):
        arm = scenario.arms[i]
        return ([float(link.length) for link in arm.links], [float(link.mass) for link in arm.links],
                math.hypot(arm.grasp[0], arm.grasp[1]))

    def object_poses_3d(self, pose):
        return np.column_stack([pose[:, :2], np.zeros(len(pose))]), _rot_z(pose[:, 2])

    def arm_points(self, scenario, model, q_a, q_b):
        return np.stack([arm_points(arm, q) for arm, q in zip(scenario.arms, (q_a, q_b))])

    def scene(self, scenario):
        bases = [[arm.base[0], arm.base[1], 0.0, 0.0, 0.0, arm.base[2]] for arm in scenario.arms]
        grasps = [np.array([arm.grasp[0], arm.grasp[1], 0.0]) for arm in scenario.arms]
        return bases, np.append(np.asarray(scenario.gravity, dtype=float), 0.0), grasps


KIND = Planar()
