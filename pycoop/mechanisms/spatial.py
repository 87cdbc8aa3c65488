"""The spatial kind: 2 to 4 serial arms from URDF chains carrying one object (docs/spatial.md).

A scenario is spatial when its ``[[arms]]`` name URDF files (``urdf``, ``base_link``,
``tip_link``, ``base``, ``grasp``, ``start``, ``held``) and its ``[world] gravity`` has 3 numbers;
each arm has 6 or more joints, and an arm with more holds the extra ones (its redundancy
parameters, ``held``) at their start values (docs/redundancy.md);
``[object] inertia`` has 6 (``[ixx, iyy, izz, ixy, ixz, iyz]`` about the COM, object axes). The
experiment sections have the planar keys with 6 channels per wrench and per arm, and the
trajectory is the SE(3) path of ``symbolic/spatial_path.py`` (starting at the object's pose at
arm a's ``start``). Parsing reads the URDF chains (``pycoop.urdf``) and loads no library.

The model library of a spatial scenario is keyed by the content hash of its description (the
joint structure; placements and inertias are kernel inputs): ``model_library_for`` finds it in
the cache (``pycoop.build.cache_folder``) or, where CasADi is installed, generates and compiles
it there once. Its kernels take arm b's joints as an input: the runtime's Newton closes the
chain from a warm start.
"""
import copy
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from .. import _abi, build, model_cache, urdf
from ..errors import ScenarioError
from ..generate import CASADI_HINT, description_hash, write_model
from ..limits import MAX_ARMS, every_arm, short_repr
from ..schema import AUTO, EXPERIMENT, REQUIRED, Scenario, UrdfArm, arm_tables, check_control, spec, table
from ..units import ForceChannel
from .base import Mechanism, fill, force_reference
from .planar import SCHEMA as PLANAR_SCHEMA

__all__ = ["KIND", "SCHEMA", "build_arms", "description", "pack_kin", "pack_theta", "model_library_for",
           "path_parameters", "reference_struct", "rpy", "FOURIER_SIZE", "PATH_NAMES", "ESTIMATE_FACTOR", "resolve_estimates"]

#: the path's Fourier series (symbolic/spatial_path.py): its axes and harmonics per axis
FOURIER_AXES = ("x", "y", "z", "rx", "ry", "rz")
FOURIER_HARMONICS = 3
#: the number of ``[trajectory] fourier`` coefficients
FOURIER_SIZE = 2 * FOURIER_HARMONICS * len(FOURIER_AXES)
#: parameters of the path kernel (symbolic/spatial_path.py), in order
PATH_NAMES = ("start_x", "start_y", "start_z", "roll", "pitch", "yaw", "radius", "height", "period",
              "amplitude_x", "amplitude_y", "amplitude_z", "harmonic_x", "harmonic_y", "harmonic_z") + tuple(
    f"fourier_{axis}_{term}{k}" for axis in FOURIER_AXES for k in range(1, FOURIER_HARMONICS + 1)
    for term in ("sin", "cos"))
#: an "auto" initial estimate of the object's mass and inertia: this × the object's own
ESTIMATE_FACTOR = 1.25
#: adapted by default: the mass and the inertia about the object frame; the first moment m·c
#: (``object.mcx``, ``object.mcy``, ``object.mcz``) is adapted when ``control.adapt`` lists it
_OBJECT_ADAPT = ["object.m", "object.Ixx", "object.Ixy", "object.Iyy", "object.Ixz", "object.Iyz", "object.Izz"]


def _schema():
    """The planar schema with the spatial mechanism tables and 6 channels per wrench and per arm."""
    six = lambda spec, default=None: dict(spec, kind="vec6", default=[0.0] * 6 if default is None else default)
    per_joint = lambda spec: dict(spec, kind="reals", default=0.0, doc=spec["doc"] + " (a number for every joint, "
                                  "one per joint of an arm for every arm, or one per joint of every arm in arm order)")
    schema = copy.deepcopy(PLANAR_SCHEMA)
    schema["world"] = {"gravity": spec([0.0, 0.0, -9.81], "vec3", None, "acceleration of gravity, world axes, m/s^2")}
    schema["arm"] = {
        "urdf": spec(REQUIRED, "path", None, "the arm's URDF file, relative to the scenario file or absolute"),
        "base_link": spec("base_link", "text", None, "the chain starts at this URDF link"),
        "tip_link": spec("tool0", "text", None, "the chain ends at this URDF link (the end-effector frame)"),
        "base": spec(REQUIRED, "vec6", None, "pose of base_link in the world: x y z (m) roll pitch yaw (rad)"),
        "grasp": spec(REQUIRED, "vec6", None, "tip frame in the object frame: x y z (m) roll pitch yaw (rad)"),
        "start": spec(AUTO, "joints", None, "one value per joint: arm a's initial joints, the other arms' seeds "
                    "of their closure and their held joints' values (rad, m); auto: chosen by inverse kinematics "
                    "at object.start (pycoop.placement)"),
        "held": spec(AUTO, "names", None, "an arm with more than 6 joints: the URDF names of its n − 6 held "
                   "joints (its redundancy parameters, held at their start values); auto: the joints after "
                   "the second (a 7-joint arm's third, the upper arm's roll of the common 7-joint arms)"),
    }
    schema["object"] = {
        "mass": spec(REQUIRED, "real", "pos", "kg"),
        "inertia": spec(REQUIRED, "vec6", None, "ixx iyy izz ixy ixz iyz about the COM, object axes, kg m^2"),
        "com": spec([0.0, 0.0, 0.0], "vec3", None, "the centre of mass in the object frame (where the grasps and "
                    "the path are given), m"),
        "start": spec(AUTO, "vec6", None, "the object's pose at t = 0, x y z (m) roll pitch yaw (rad), from which "
                    "both arms' starts are chosen; auto: the pose at arms[0].start"),
    }
    control = schema["control"]
    # sized by the arms (checked once they are read: ``_check_sizes``)
    for key in ("kp", "ki", "lambda_p"):
        control[key] = dict(control[key], kind="reals")
    # the force PI from the rate and the force delay (pycoop.tuning.force_gains), as the motion gains
    control["kp"] = dict(control["kp"], default=AUTO, doc=control["kp"]["doc"] + "; auto: half its limit 1")
    control["ki"] = dict(control["ki"], default=AUTO, doc=control["ki"]["doc"] + "; auto: a third of its "
                         "sampled-data limit at the rate and force delay")
    control["arm_disturbance_bound"] = per_joint(control["arm_disturbance_bound"])
    control["object_disturbance_bound"] = six(control["object_disturbance_bound"])
    control["adapt"] = dict(control["adapt"], default=list(_OBJECT_ADAPT))
    schema["trajectory"] = {
        "radius": spec(0.05, "real", "nonneg", "r of the ellipse x²/2 + y² = r² the object frame's origin "
                       "leaves its start on, m"),
        "height": spec(0.02, "real", None, "h: the curve's z excursion h sin(2s), m"),
        "period": spec(6.0, "real", "pos", "s"),
        "amplitude": spec([0.15, 0.15, 0.15], "vec3", None, "rotation amplitude about the object's x, y, z axes, rad "
                        "(about all three, so that every entry of the inertia tensor shows in the motion)"),
        "harmonics": spec([1.0, 2.0, 3.0], "vec3", "pos", "k of each axis' rotation a sin(k 2πt/period); distinct "
                        "integers excite the whole inertia tensor and keep the motion periodic"),
        "fourier": spec([0.0] * FOURIER_SIZE, "reals", None,
                        f"{FOURIER_SIZE} coefficients of a Fourier series a_k sin(k s) + b_k (cos(k s) - 1), "
                        "s = 2πt/period, added to the path: axis by axis x, y, z (the origin's offset, m) and "
                        "rx, ry, rz (rotation about the object's axes, rad), per axis k = 1, 2, 3 with a_k "
                        "then b_k (docs/identify.md); all zero: the path above"),
    }
    fd = schema["desired_force"]
    for key in ("offset", "amplitude"):
        fd[key] = dict(fd[key], kind="reals", default=[0.0] * 6,
                       doc="internal wrench f_d (object frame): fx fy fz (N) mx my mz (N m); with more than two "
                           "arms one such 6-vector per arm after arm a (docs/redundancy.md), or one for all")
    dist = schema["disturbance"]
    for key in ("arm_offset", "arm_amplitude"):
        dist[key] = per_joint(dist[key])
    for key in ("object_offset", "object_amplitude"):
        dist[key] = six(dist[key])
    schema["estimates"]["object_mass"] = spec(AUTO, "real", "pos", "initial estimate of the object's mass, kg; auto: "
                                            f"{ESTIMATE_FACTOR:g} × [object] mass")
    schema["estimates"]["object_inertia"] = spec(AUTO, "vec6", None,
                                               "initial estimate of the object's inertia (as [object] inertia), kg m^2; "
                                               f"auto: {ESTIMATE_FACTOR:g} × [object] inertia")
    schema["estimates"]["object_com"] = spec(AUTO, "vec3", None, "initial estimate of the object's centre of mass "
                                             "(as [object] com), m; auto: [object] com, so that the auto estimate "
                                             f"is {ESTIMATE_FACTOR:g} × the object's 10 parameters")
    return schema


def resolve_estimates(estimates, mass, inertia, com=(0.0, 0.0, 0.0)):
    """``[estimates]`` with an "auto" object mass or inertia replaced by ESTIMATE_FACTOR × the
    object's own (a start off by a known amount, which the adaptation visibly corrects, and close
    enough that the arms stay on their path while it does; set your best estimate for a robot) and
    an "auto" COM by the object's own (so Θ̂₀'s object block is ESTIMATE_FACTOR × Θ's; a COM that is
    not known is better given as 0, the object frame, with ``object.mcx`` … adapted)."""
    out = dict(estimates)
    if out["object_com"] == AUTO:
        out["object_com"] = tuple(float(v) for v in com)
    if out["object_mass"] == AUTO:
        out["object_mass"] = ESTIMATE_FACTOR * float(mass)
    if out["object_inertia"] == AUTO:
        out["object_inertia"] = tuple(ESTIMATE_FACTOR * float(v) for v in inertia)
    return out


SCHEMA = _schema()


def is_spatial(raw):
    """True if a raw scenario's arms name URDF files and its gravity is not planar (2 numbers:
    planar arms written as URDF, ``pycoop.urdf_planar``)."""
    arms = raw.get("arms") if isinstance(raw, dict) else None
    world = raw.get("world") if isinstance(raw, dict) else None
    gravity = world.get("gravity") if isinstance(world, dict) else None
    planar = isinstance(gravity, (list, tuple)) and len(gravity) == 2
    return not planar and isinstance(arms, list) and any(isinstance(a, dict) and "urdf" in a for a in arms)


def held_joints(chain, held, where):
    """The 0-based indices of an arm's held joints (docs/redundancy.md): the names ``held`` lists,
    or for "auto" the n − 6 joints after the second; ScenarioError naming ``where`` unless they
    are n − 6 distinct joints of the chain."""
    names = [j.name for j in chain.joints]
    extra = len(names) - urdf.TASK_DIM
    if held == AUTO:
        return tuple(range(2, 2 + extra))
    unknown = [h for h in held if h not in names]
    if unknown:
        raise ScenarioError(f"{where}.held: {unknown[0]!r} is not a moving joint of its chain; expected names "
                            f"from {', '.join(names)}")
    if len(set(held)) != len(held) or len(held) != extra:
        raise ScenarioError(f"{where}.held: expected {extra} distinct joint names (the chain has {len(names)} "
                            f"moving joints, the task needs 6), got {list(held)}")
    return tuple(sorted(names.index(h) for h in held))


def build_arms(arms, base_dir, source):
    """(UrdfArm, Chain) of each arm: the URDF path resolved against ``base_dir``, the chain read, its
    start (one value per joint) and held joints checked."""
    out = []
    for i, arm in enumerate(arms):
        path = Path(arm["urdf"])
        if not path.is_absolute():
            path = Path(base_dir) / path
        where = f"{source}: arms[{i}]"
        chain = urdf.read_chain(path, arm["base_link"], arm["tip_link"], where)
        if arm["start"] != AUTO and len(arm["start"]) != len(chain.joints):
            raise ScenarioError(f"{where}.start: expected {len(chain.joints)} values (one per moving joint of its "
                                f"chain), got {len(arm['start'])}")
        held = tuple(chain.joints[k].name for k in held_joints(chain, arm["held"], where))
        out.append((UrdfArm(str(path), arm["base_link"], arm["tip_link"], arm["base"], arm["grasp"], arm["start"],
                            held), chain))
    return out


def coordinates(scenario):
    """(q, qc) of the arms' starts: the independent coordinates (arm a's joints, then every other
    arm's held joints) and the carried ones (every other arm's solved joints), docs/redundancy.md."""
    held = held_indices(scenario)
    starts = [np.array(arm.start, dtype=float) for arm in scenario.arms]
    q = [starts[0]] + [start[list(h)] for start, h in zip(starts[1:], held[1:])]
    qc = [np.delete(start, list(h)) for start, h in zip(starts[1:], held[1:])]
    return np.concatenate(q), np.concatenate(qc)


def _check_sizes(sections, chains, held, source):
    """The experiment sections with their arm-sized keys checked against the arms: Λ_p one per
    independent coordinate, the force gains and f_d one per internal-wrench channel (or one
    6-vector repeated for every arm after arm a), the per-joint values (limits.every_arm);
    ScenarioError naming the key and the sizes expected."""
    joints = [len(c.joints) for c in chains]
    n_q, n_force = joints[0] + sum(len(h) for h in held[1:]), urdf.TASK_DIM * (len(chains) - 1)
    out = {name: dict(values) for name, values in sections.items()}

    def channels(section, key, allow_number):
        value = out[section][key]
        if value == AUTO or (allow_number and not isinstance(value, tuple)):
            return
        if not isinstance(value, tuple) or len(value) not in (urdf.TASK_DIM, n_force):
            raise ScenarioError(f"{source}: {section}.{key}: expected {'a number or ' if allow_number else ''}"
                                f"{urdf.TASK_DIM} numbers (one per channel){'' if n_force == 6 else f' or {n_force} (6 per arm after arm a)'}"
                                f", got {short_repr(value)}")
        out[section][key] = value * (n_force // len(value))
    for key in ("kp", "ki"):
        channels("control", key, True)
    for key in ("offset", "amplitude"):
        channels("desired_force", key, False)
    fourier = out["trajectory"]["fourier"]
    if not isinstance(fourier, tuple) or len(fourier) != FOURIER_SIZE:
        raise ScenarioError(f"{source}: trajectory.fourier: expected {FOURIER_SIZE} numbers (a_1 b_1 a_2 b_2 a_3 "
                            f"b_3 for each of x, y, z, rx, ry, rz), got {short_repr(fourier)}")
    lam = out["control"]["lambda_p"]
    if isinstance(lam, tuple) and len(lam) != n_q:
        raise ScenarioError(f"{source}: control.lambda_p: expected a number or {n_q} numbers (one per independent "
                            f"coordinate: arm a's {joints[0]} joints and the other arms' held joints), got {short_repr(lam)}")
    for section, key in (("control", "arm_disturbance_bound"), ("disturbance", "arm_offset"),
                         ("disturbance", "arm_amplitude")):
        value = out[section][key]
        if isinstance(value, tuple):
            try:
                every_arm(value, joints)
            except ValueError as exc:
                raise ScenarioError(f"{source}: {section}.{key}: {exc}") from None
    return out


def held_indices(scenario):
    """Per arm the 0-based indices of its held joints."""
    return [tuple(sorted([j.name for j in chain.joints].index(h) for h in arm.held))
            for arm, chain in zip(scenario.arms, scenario.chains)]


def description(scenario):
    """The structure of a spatial scenario's model: per arm its joints' types and axes, its URDF
    chain's joint and tip placements ("origins", folded into the kernels as constants) and its
    held joints (where it has any) — what the generated code depends on, and so the cache key
    (file, joint and link names, the inertial parameters, bases, grasps and gravity are left
    out: they are kernel inputs)."""
    full = urdf.description(scenario.chains, held_indices(scenario))
    zero = [0.0] * 6
    arms = []
    for arm, chain in zip(full["arms"], scenario.chains):
        n = len(chain.joints)
        one = {"tag": arm["tag"], "joints": [{"type": j["type"], "axis": j["axis"]} for j in arm["joints"]],
               "origins": [float(v) for v in urdf.arm_kin(chain, zero, zero)[12:12 + 12 * (n + 1)]]}
        if arm["held"]:
            one["held"] = arm["held"]
        arms.append(one)
    return {"kind": full["kind"], "task_dim": full["task_dim"], "arms": arms}


def pack_kin(scenario):
    """kin: gravity, then per arm its base, joint frames, tip and grasp frames (219 for two 6-joint arms)."""
    blocks = [np.asarray(scenario.gravity, dtype=float)]
    blocks += [urdf.arm_kin(chain, arm.base, arm.grasp) for arm, chain in zip(scenario.arms, scenario.chains)]
    return np.concatenate(blocks)


def pack_theta(scenario, object_mass=None, object_inertia=None, arm_scale=1.0, object_com=None):
    """Θ: per arm and link Pinocchio's 10 dynamic parameters (× arm_scale), then the object's about
    its frame (``urdf.object_theta``); 130 for two 6-joint arms."""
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
    """The path kernel's parameters (``PATH_NAMES``): the object's start pose, then the
    trajectory's keys."""
    tr = scenario.sections["trajectory"]
    return np.concatenate([start_position, rpy(start_rotation), [tr["radius"], tr["height"], tr["period"]],
                           tr["amplitude"], tr["harmonics"], tr["fourier"]])


def model_library_for(scenario, progress=None, out=None, name=None, prefix=None):
    """The compiled model of a spatial scenario: from the cache, or generated and compiled there
    (needs CasADi: ``pip install "pycoop[generate]"``), saying so on stderr; a cached folder that
    is incomplete, damaged or does not load is rebuilt (``pycoop.model_cache``). ``out``,
    ``name``, ``prefix``: another folder, model name and symbol prefix (default: the cache's,
    ``s<hash>``)."""
    desc = description(scenario)
    digest = description_hash(desc)
    name = name or f"s{digest[:10]}"
    prefix = prefix or f"pycoop_{name}_"
    build.check_prefix(prefix)
    folder = Path(out) if out is not None else build.cache_folder(digest, prefix)
    say = progress or (lambda text: print(f"pycoop: {text}", file=sys.stderr, flush=True))

    def write(tmp):
        try:
            import casadi  # noqa: F401
        except ImportError:
            raise ScenarioError(f"{scenario.source}: its model is not in the cache ({folder}) and generating it "
                                f"needs CasADi: {CASADI_HINT}") from None
        say(f"generating the model of {scenario.source} (first use; takes about a minute)")
        write_model(tmp, name, prefix, desc, progress=say, shown=folder)

    return model_cache.cached_library(folder, digest, write, say)


def reference_struct(scenario, model):
    """The ``pycoop_reference`` of a spatial scenario: the path kernel's parameters (its start:
    the object's pose at arm a's ``start``) and the desired internal wrench."""
    q = coordinates(scenario)[0]
    (position, rotation), _ = model.object_state(q, np.zeros(q.size))
    r = _abi.Reference()
    fill(r.path, path_parameters(scenario, position, rotation))
    force_reference(r, scenario)
    r.period = scenario.sections["trajectory"]["period"]
    return r


def _check_starts(object_start, starts, source):
    """ScenarioError unless the starts can be chosen (``pycoop.placement``): every "auto" arm
    start where ``[object] start`` is given, and arm a's own start where it is not."""
    if object_start != AUTO:
        given = [f"arms[{i}].start" for i, start in enumerate(starts) if start != AUTO]
        if given:
            raise ScenarioError(f"{source}: object.start chooses every arm's start; remove {' and '.join(given)} "
                                '(or set it to "auto")')
    elif starts[0] == AUTO:
        raise ScenarioError(f'{source}: arms[0].start = "auto" needs the object\'s pose: [object] start = '
                            "[x, y, z, roll, pitch, yaw] (m, rad), or arms[0].start = [one value per joint]")


class Spatial(Mechanism):
    name = "spatial"
    capabilities = frozenset({"newton_closure", "sampled_path", "frames_3d", "placement", "urdf_arms",
                              "mujoco_plant", "generated_model"})
    schema = SCHEMA
    channels = tuple(ForceChannel(f"f{a}", "N") for a in "xyz") + tuple(ForceChannel(f"m{a}", "N m") for a in "xyz")
    object_inertia_entries = ("Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")   # as [object] inertia

    def claims(self, raw):
        return is_spatial(raw)

    def channels_for(self, n_force):
        # two arms: one squeeze wrench; more: one 6-vector per arm after arm a (docs/redundancy.md)
        blocks = n_force // len(self.channels)
        if n_force == len(self.channels):
            return self.channels
        if n_force % len(self.channels) or not 2 <= blocks < MAX_ARMS:
            return None
        return tuple(replace(ch, arm=tag) for tag in urdf.TAGS[1:1 + blocks] for ch in self.channels)

    def build(self, raw, name, source, base_dir=""):
        sect = lambda section, where: table(raw.get(section, {}), SCHEMA[section], where, source)
        world = sect("world", "world")
        if "object" not in raw:
            raise ScenarioError(f"{source}: missing table [object]")
        obj = sect("object", "object")
        urdf.object_theta(obj["mass"], obj["inertia"], f"{source}: object", obj["com"])
        arms = []
        for i, arm_raw in enumerate(arm_tables(raw, source, most=MAX_ARMS)):
            if not isinstance(arm_raw, dict) or "urdf" not in arm_raw:
                raise ScenarioError(f"{source}: arms[{i}]: expected a URDF arm (urdf, base_link, tip_link, base, "
                                    "grasp, start) like the other arm")
            arms.append(table(arm_raw, SCHEMA["arm"], f"arms[{i}]", source))
        placed = build_arms(arms, base_dir or ".", source)
        sections = _check_sizes({s: sect(s, s) for s in EXPERIMENT}, [c for _, c in placed],
                                [a.held for a, _ in placed], source)
        auto_estimates = tuple(k for k, v in sections["estimates"].items() if v == AUTO)
        sections["estimates"] = resolve_estimates(sections["estimates"], obj["mass"], obj["inertia"], obj["com"])
        check_control(sections["control"], tuple(urdf.theta_names(tuple(c for _, c in placed))), source)
        _check_starts(obj["start"], [arm["start"] for arm in arms], source)
        return Scenario(name, source, KIND, world["gravity"], tuple(a for a, _ in placed), obj["mass"],
                        obj["inertia"], sections, tuple(c for _, c in placed), str(base_dir), obj["start"],
                        auto_estimates=auto_estimates, object_com=tuple(obj["com"]))

    def raw_tables(self, scenario):
        raw = {"world": {"gravity": list(scenario.gravity)},
               "object": {"mass": scenario.object_mass, "inertia": copy.deepcopy(scenario.object_inertia),
                          "com": list(scenario.object_com)},
               "arms": [{k: list(v) if isinstance(v, tuple) else v for k, v in vars(a).items()}
                        for a in scenario.arms]}
        for i in scenario.auto_starts:
            raw["arms"][i]["start"] = AUTO
        if scenario.object_start != AUTO:
            raw["object"]["start"] = list(scenario.object_start)
        return raw

    def theta_names(self, scenario):
        return tuple(urdf.theta_names(scenario.chains))

    def unresolved(self, scenario):
        return tuple(f"arms[{i}].start" for i, arm in enumerate(scenario.arms) if arm.start == AUTO)

    def joints(self, scenario):
        return len(scenario.chains[0].joints)

    def sizes(self, scenario):
        held = held_indices(scenario)
        return len(scenario.chains[0].joints) + sum(len(h) for h in held[1:]), \
            sum(len(chain.joints) for chain in scenario.chains)

    def solved_joints(self, scenario):
        return [tuple(j for j in range(len(chain.joints)) if j not in held)
                for chain, held in zip(scenario.chains, held_indices(scenario))]

    def library_for(self, scenario, out=None, name=None, prefix=None):
        return model_library_for(scenario, out=out, name=name, prefix=prefix)

    def pack_kin(self, scenario, library):
        return pack_kin(scenario)

    def pack_theta(self, scenario, object_mass, object_inertia, arm_scale, library, object_com=None):
        return pack_theta(scenario, object_mass, object_inertia, arm_scale, object_com)

    def warm_start(self, scenario, n):
        # the carried coordinates: every other arm's solved joints (docs/redundancy.md)
        return coordinates(scenario)[1]

    def object_state(self, out):
        return (out["position"], out["rotation"]), out["twist"]

    def reference_struct(self, scenario, model):
        return reference_struct(scenario, model)

    def start_q(self, scenario, model):
        return coordinates(scenario)[0]

    def closure_start(self, scenario, model):
        return model.dependent(coordinates(scenario)[0])

    def levers(self, scenario, i):
        # the distances from joint to joint (and to the tip frame) of the URDF chain
        chain = scenario.chains[i]
        frames = [j.origin for j in chain.joints[1:]] + [chain.tip]
        lengths = [math.sqrt(sum(float(v) ** 2 for v in frame[:3, 3])) for frame in frames]
        return lengths, [float(link.mass) for link in chain.links], \
            math.sqrt(sum(float(v) ** 2 for v in scenario.arms[i].grasp[:3]))

    def object_poses_3d(self, pose):
        return pose

    def arm_points(self, scenario, model, q_a, q_b):
        pts = model.frames(q_a, q_b)                               # (k, 3, Σ(n_i + 2)), arm by arm
        offsets = np.cumsum([0] + [len(chain.joints) + 2 for chain in scenario.chains])
        return np.stack([pts[:, :, offsets[i]:offsets[i + 1]] for i in range(len(scenario.chains))]
                        ).transpose(0, 1, 3, 2)

    def scene(self, scenario):
        grasps = [np.asarray(arm.grasp[:3], dtype=float) for arm in scenario.arms]
        return [arm.base for arm in scenario.arms], np.asarray(scenario.gravity, dtype=float), grasps


KIND = Spatial()
