"""Spatial scenarios: two 6-DOF arms from URDF chains carrying one object (docs/spatial.md).

A scenario is spatial when its ``[[arms]]`` name URDF files (``urdf``, ``base_link``,
``tip_link``, ``base``, ``grasp``, ``start``); ``[world] gravity`` then has 3 numbers and
``[object] inertia`` 6 (``[ixx, iyy, izz, ixy, ixz, iyz]`` about the COM, object axes), with the
COM at ``[object] com`` in the object frame (where the grasps and the path are given). The
experiment sections have the planar keys with 6 channels per wrench and per arm, and the
trajectory is the SE(3) path of ``symbolic/spatial_path.py`` (starting at the object's pose at
arm a's ``start``). Parsing reads the URDF chains (``pycoop.urdf``) and loads no library.

The model library of a spatial scenario is keyed by the content hash of its description (the
joint structure; placements and inertias are kernel inputs): ``model_library_for`` finds it in
the cache (``pycoop.build.cache_folder``) or, where CasADi is installed, generates and compiles
it there once.
"""
import copy
import sys
from pathlib import Path

import numpy as np

from . import urdf
from .errors import ScenarioError

__all__ = ["SPATIAL_SCHEMA", "is_spatial", "build_arms", "description", "pack_kin", "pack_theta",
           "model_library_for", "path_parameters", "PATH_NAMES", "ESTIMATE_FACTOR", "resolve_estimates"]

#: parameters of the path kernel (symbolic/spatial_path.py), in order
PATH_NAMES = ("start_x", "start_y", "start_z", "roll", "pitch", "yaw", "radius", "height", "period",
              "amplitude_x", "amplitude_y", "amplitude_z", "harmonic_x", "harmonic_y", "harmonic_z")
#: an "auto" initial estimate of the object's mass and inertia: this × the object's own
ESTIMATE_FACTOR = 1.25
#: adapted by default: the mass and the inertia about the object frame; the first moment m·c
#: (``object.mcx``, ``object.mcy``, ``object.mcz``) is adapted when ``control.adapt`` lists it
_OBJECT_ADAPT = ["object.m", "object.Ixx", "object.Ixy", "object.Iyy", "object.Ixz", "object.Iyz", "object.Izz"]


def _spatial_schema():
    """The planar SCHEMA with the spatial mechanism tables and 6 channels per wrench and per arm."""
    from .scenario import AUTO, REQUIRED, SCHEMA, _k
    six = lambda spec, default=None: dict(spec, kind="vec6", default=[0.0] * 6 if default is None else default)
    schema = copy.deepcopy(SCHEMA)
    schema["world"] = {"gravity": _k([0.0, 0.0, -9.81], "vec3", None, "acceleration of gravity, world axes, m/s^2")}
    schema["arm"] = {
        "urdf": _k(REQUIRED, "path", None, "the arm's URDF file, relative to the scenario file or absolute"),
        "base_link": _k("base_link", "text", None, "the chain starts at this URDF link"),
        "tip_link": _k("tool0", "text", None, "the chain ends at this URDF link (the end-effector frame)"),
        "base": _k(REQUIRED, "vec6", None, "pose of base_link in the world: x y z (m) roll pitch yaw (rad)"),
        "grasp": _k(REQUIRED, "vec6", None, "tip frame in the object frame: x y z (m) roll pitch yaw (rad)"),
        "start": _k(AUTO, "vec6", None, "arm a: the initial joints; arm b: the seed of its closure (rad, m); "
                    "auto: chosen by inverse kinematics at object.start (pycoop.placement)"),
    }
    schema["object"] = {
        "mass": _k(REQUIRED, "real", "pos", "kg"),
        "inertia": _k(REQUIRED, "vec6", None, "ixx iyy izz ixy ixz iyz about the COM, object axes, kg m^2"),
        "com": _k([0.0, 0.0, 0.0], "vec3", None, "the centre of mass in the object frame (where the grasps and "
                  "the path are given), m"),
        "start": _k(AUTO, "vec6", None, "the object's pose at t = 0, x y z (m) roll pitch yaw (rad), from which "
                    "both arms' starts are chosen; auto: the pose at arms[0].start"),
    }
    control = schema["control"]
    for key in ("kp", "ki", "lambda_p"):
        control[key] = dict(control[key], kind="gain6")
    # the force PI from the rate and the force delay (pycoop.tuning.force_gains), as the motion gains
    control["kp"] = dict(control["kp"], default=AUTO, doc=control["kp"]["doc"] + "; auto: half its limit 1")
    control["ki"] = dict(control["ki"], default=AUTO, doc=control["ki"]["doc"] + "; auto: a third of its "
                         "sampled-data limit at the rate and force delay")
    control["arm_disturbance_bound"] = six(control["arm_disturbance_bound"])
    control["object_disturbance_bound"] = six(control["object_disturbance_bound"])
    control["adapt"] = dict(control["adapt"], default=list(_OBJECT_ADAPT))
    schema["trajectory"] = {
        "radius": _k(0.05, "real", "nonneg", "r of the ellipse x²/2 + y² = r² the object frame's origin leaves "
                     "its start on, m"),
        "height": _k(0.02, "real", None, "h: the curve's z excursion h sin(2s), m"),
        "period": _k(6.0, "real", "pos", "s"),
        "amplitude": _k([0.15, 0.15, 0.15], "vec3", None, "rotation amplitude about the object's x, y, z axes, rad "
                        "(about all three, so that every entry of the inertia tensor shows in the motion)"),
        "harmonics": _k([1.0, 2.0, 3.0], "vec3", "pos", "k of each axis' rotation a sin(k 2πt/period); distinct "
                        "integers excite the whole inertia tensor and keep the motion periodic"),
    }
    fd = schema["desired_force"]
    fd["offset"] = six(fd["offset"])
    fd["amplitude"] = six(fd["amplitude"])
    for key in ("offset", "amplitude"):
        fd[key]["doc"] = "internal wrench f_d (object frame): fx fy fz (N) mx my mz (N m)"
    dist = schema["disturbance"]
    for key in ("arm_offset", "arm_amplitude", "object_offset", "object_amplitude"):
        dist[key] = six(dist[key])
    schema["estimates"]["object_mass"] = _k(AUTO, "real", "pos", "initial estimate of the object's mass, kg; auto: "
                                            f"{ESTIMATE_FACTOR:g} × [object] mass")
    schema["estimates"]["object_inertia"] = _k(AUTO, "vec6", None,
                                               "initial estimate of the object's inertia (as [object] inertia), kg m^2; "
                                               f"auto: {ESTIMATE_FACTOR:g} × [object] inertia")
    schema["estimates"]["object_com"] = _k(AUTO, "vec3", None, "initial estimate of the object's centre of mass "
                                           "(as [object] com), m; auto: [object] com, so that the auto estimate "
                                           f"is {ESTIMATE_FACTOR:g} × the object's 10 parameters")
    return schema


def resolve_estimates(estimates, mass, inertia, com=(0.0, 0.0, 0.0)):
    """``[estimates]`` with an "auto" object mass or inertia replaced by ESTIMATE_FACTOR × the
    object's own (a start off by a known amount, which the adaptation visibly corrects, and close
    enough that the arms stay on their path while it does; set your best estimate for a robot) and
    an "auto" COM by the object's own (so Θ̂₀'s object block is ESTIMATE_FACTOR × Θ's; a COM that is
    not known is better given as 0, the object frame, with ``object.mcx`` … adapted)."""
    from .scenario import AUTO
    out = dict(estimates)
    if out["object_com"] == AUTO:
        out["object_com"] = tuple(float(v) for v in com)
    if out["object_mass"] == AUTO:
        out["object_mass"] = ESTIMATE_FACTOR * float(mass)
    if out["object_inertia"] == AUTO:
        out["object_inertia"] = tuple(ESTIMATE_FACTOR * float(v) for v in inertia)
    return out


SPATIAL_SCHEMA = _spatial_schema()


def is_spatial(raw):
    """True if a raw scenario's arms name URDF files and its gravity is not planar (2 numbers:
    planar arms written as URDF, ``pycoop.urdf_planar``)."""
    arms = raw.get("arms") if isinstance(raw, dict) else None
    world = raw.get("world") if isinstance(raw, dict) else None
    gravity = world.get("gravity") if isinstance(world, dict) else None
    planar = isinstance(gravity, (list, tuple)) and len(gravity) == 2
    return not planar and isinstance(arms, list) and any(isinstance(a, dict) and "urdf" in a for a in arms)


def build_arms(arms, base_dir, source):
    """(UrdfArm, Chain) of each arm: the URDF path resolved against ``base_dir``, the chain read."""
    from .scenario import UrdfArm
    out = []
    for i, arm in enumerate(arms):
        path = Path(arm["urdf"])
        if not path.is_absolute():
            path = Path(base_dir) / path
        chain = urdf.read_chain(path, arm["base_link"], arm["tip_link"], f"{source}: arms[{i}]")
        out.append((UrdfArm(str(path), arm["base_link"], arm["tip_link"], arm["base"], arm["grasp"], arm["start"]),
                    chain))
    return out


def description(scenario):
    """The structure of a spatial scenario's model: per arm its joints' types and axes and its URDF
    chain's joint and tip placements ("origins", folded into the kernels as constants) — what the
    generated code depends on, and so the cache key (file, joint and link names, the inertial
    parameters, bases, grasps and gravity are left out: they are kernel inputs)."""
    full = urdf.description(scenario.chains)
    zero = [0.0] * 6
    arms = [{"tag": arm["tag"], "joints": [{"type": j["type"], "axis": j["axis"]} for j in arm["joints"]],
             "origins": [float(v) for v in urdf.arm_kin(chain, zero, zero)[12:96]]}
            for arm, chain in zip(full["arms"], scenario.chains)]
    return {"kind": full["kind"], "task_dim": full["task_dim"], "arms": arms}


def pack_kin(scenario):
    """kin (219): gravity, then per arm base, joint1..6, tip and grasp frames."""
    blocks = [np.asarray(scenario.gravity, dtype=float)]
    blocks += [urdf.arm_kin(chain, arm.base, arm.grasp) for arm, chain in zip(scenario.arms, scenario.chains)]
    return np.concatenate(blocks)


def pack_theta(scenario, object_mass=None, object_inertia=None, arm_scale=1.0, object_com=None):
    """Θ (130): per arm and link Pinocchio's 10 dynamic parameters (× arm_scale), then the object's
    about its frame (``urdf.object_theta``)."""
    mass = scenario.object_mass if object_mass is None else object_mass
    inertia = scenario.object_inertia if object_inertia is None else object_inertia
    com = scenario.object_com if object_com is None else object_com
    arms = [arm_scale * urdf.arm_theta(chain) for chain in scenario.chains]
    return np.concatenate(arms + [urdf.object_theta(mass, inertia, f"{scenario.source}: object", com)])


def rpy(rotation):
    """roll, pitch, yaw of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r = np.asarray(rotation)
    return np.array([np.arctan2(r[2, 1], r[2, 2]), -np.arcsin(np.clip(r[2, 0], -1.0, 1.0)),
                     np.arctan2(r[1, 0], r[0, 0])])


def path_parameters(scenario, start_position, start_rotation):
    """The path kernel's 15 parameters: the object's start pose, then the trajectory's keys."""
    tr = scenario.sections["trajectory"]
    return np.concatenate([start_position, rpy(start_rotation),
                           [tr["radius"], tr["height"], tr["period"]], tr["amplitude"], tr["harmonics"]])


def model_library_for(scenario, progress=None, out=None, name=None, prefix=None):
    """The compiled model of a spatial scenario: from the cache, or generated and compiled there
    (needs CasADi: ``pip install "pycoop[generate]"``), saying so on stderr; a cached folder that
    is incomplete, damaged or does not load is rebuilt (``pycoop.model_cache``). ``out``,
    ``name``, ``prefix``: another folder, model name and symbol prefix (default: the cache's,
    ``s<hash>``)."""
    from . import build, model_cache
    desc = description(scenario)
    digest = build.description_hash(desc)
    name = name or f"s{digest[:10]}"
    prefix = prefix or f"pycoop_{name}_"
    build.check_prefix(prefix)
    folder = Path(out) if out is not None else build.cache_folder(digest, prefix)
    say = progress or (lambda text: print(f"pycoop: {text}", file=sys.stderr, flush=True))

    def write(tmp):
        from .generate import CASADI_HINT, write_model
        try:
            import casadi  # noqa: F401
        except ImportError:
            raise ScenarioError(f"{scenario.source}: its model is not in the cache ({folder}) and generating it "
                                f"needs CasADi: {CASADI_HINT}") from None
        say(f"generating the model of {scenario.source} (first use; takes about a minute)")
        write_model(tmp, name, prefix, desc, progress=say, shown=folder)

    return model_cache.cached_library(folder, digest, write, say)
