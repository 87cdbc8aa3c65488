"""Scenario files (TOML): two arms, one object, and the experiment around them.

The fixed tables ``[world]``, ``[[arms]]`` (with ``[[arms.links]]``) and ``[object]`` describe
the mechanism; ``[control]``, ``[sim]``, ``[trajectory]``, ``[desired_force]``,
``[disturbance]`` and ``[estimates]`` describe the experiment. Every key, its unit and
its default is in ``SCHEMA`` (and in docs/scenarios.md). Values are validated once, at load.

Parsing is pure: it needs no compiled library or manifest. Whether the start of the
trajectory can be grasped (reachable, not singular) is checked where a model is built
(``pycoop.Model(scenario)``, and so ``simulate`` and the CLI), not here.
"""
import copy
import math
import re
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from .errors import ScenarioError
from .limits import MAX_FILE_BYTES, MAX_KEY_PARTS, MAX_NESTING, short_repr

__all__ = ["Scenario", "load_scenario", "builtin_scenarios", "resolve_overrides", "theta_names", "SCHEMA", "AUTO"]


# kind: "vec<N>" (N reals), "gain" (a real or one per force channel), "real", "int", "str",
# "names" (list of strings); check: "pos" (> 0), "nonneg" (>= 0), "sign" (+1 or -1), None
def _k(default, kind, check, doc):
    return {"default": default, "kind": kind, "check": check, "doc": doc}


REQUIRED = object()
#: The value of a gain left to ``pycoop.defaults`` (derived from the mechanism and its rate).
AUTO = "auto"
SCHEMA = {
    "world": {
        "gravity": _k([0.0, 0.0], "vec2", None, "acceleration of gravity in the plane, m/s^2"),
    },
    "arm": {
        "base": _k(REQUIRED, "vec3", None, "pose of the first joint: x (m), y (m), theta (rad)"),
        "grasp": _k(REQUIRED, "vec3", None, "end-effector frame in the object frame: x, y (m), angle (rad)"),
        "elbow": _k(1, "int", "sign", "inverse-kinematics branch: sign of sin(q2) at the start"),
    },
    "link": {
        "length": _k(REQUIRED, "real", "pos", "joint to joint, m"),
        "mass": _k(REQUIRED, "real", "pos", "kg"),
        "com": _k(REQUIRED, "real", None, "centre of mass from its joint along the link, m"),
        "inertia": _k(REQUIRED, "real", "pos", "about the centre of mass, kg m^2"),
    },
    "object": {
        "mass": _k(REQUIRED, "real", "pos", "kg"),
        "inertia": _k(REQUIRED, "real", "pos", "about the centre of mass, kg m^2"),
    },
    "control": {
        "rate": _k(1000.0, "real", "pos", "control rate, Hz"),
        "kp": _k(0.5, "gain", "nonneg", "proportional internal-force gain (dimensionless)"),
        "ki": _k(20.0, "gain", "pos", "integral internal-force gain, 1/s"),
        "force_delay": _k(0.0, "real", "nonneg", "delay of the force measurement, s (rounded to periods)"),
        "lambda_p": _k(AUTO, "gain", "pos", "Λ_p: position-error weight in q̇_r, 1/s; auto: derived from the mechanism"),
        "gamma": _k(AUTO, "real", "nonneg", "γ: velocity-error gain, N m s/rad; auto: derived from the mechanism"),
        "adaptation_gain": _k(AUTO, "reals", "pos", "Γ on the adapted entries: one number, or one per entry of adapt; "
                                                   "auto: derived from the mechanism and the estimates"),
        "adapt": _k(["object.m", "object.I"], "names", None, "entries of Θ that are adapted"),
        "robust": _k("saturation", "str", ("saturation", "off"), "robust term: δd ⊙ sat(T e_v/ε) or off"),
        "boundary_layer": _k(AUTO, "real", "pos", "ε of the saturation, rad/s; auto: derived from the mechanism"),
        "arm_disturbance_bound": _k([2.5, 2.5, 0.0], "vec3", "nonneg", "δd per arm joint, N m"),
        "object_disturbance_bound": _k([2.5, 2.5, 0.0], "vec3", "nonneg", "δd_o on the object, N, N, N m"),
        "adaptation_sign": _k(1, "int", "sign", "+1: Θ̂' = +Γ Wᵀ T e_v (correct); -1: the paper's sign"),
    },
    "sim": {
        "duration": _k(12.0, "real", "pos", "simulated time, s"),
        "substeps": _k(1, "int", "pos", "RK4 steps per control period"),
        "max_speed": _k(100.0, "real", "pos", "divergence bound on |q̇|, rad/s"),
        "max_force": _k(1.0e5, "real", "pos", "divergence bound on |f|, N"),
    },
    "limits": {
        "speed": _k("auto", "limit", "pos", "controller: a measured |q̇| above this is refused, rad/s "
                        "(auto: 1.5 × the URDF's velocity limits, else 10 × the path's (spatial) or 2 × "
                        "sim.max_speed (planar))"),
        "force": _k("auto", "limit", "pos", "controller: a measured |f| above this is refused, N, N m "
                        "(auto: 10 × what the path needs (spatial), 2 × sim.max_force (planar))"),
        "torque": _k("auto", "limits", "pos", "controller: |τ| saturated to this, N m: one number, one per "
                         "joint (both arms) or per joint of arm a then b (auto: the URDF's effort limits, "
                         "else derived, pycoop.limits)"),
        "position": _k("auto", "limits", "pos", "controller: a measured |q| above this is refused, rad (m): one "
                           "number, one per joint (both arms) or per joint of arm a then b (auto: the URDF's "
                           "range + 0.1, else 100)"),
        "closure": _k("auto", "limit", "pos", "controller (spatial): arm b's measured joints farther off the "
                          "closure are refused, max |residual| in m and rad (auto: 0.1)"),
    },
    "trajectory": {
        "center": _k([0.0, 0.5], "vec2", None, "centre of the ellipse x²/2 + y² = r², m"),
        "radius": _k(0.1, "real", "nonneg", "r, m"),
        "period": _k(6.0, "real", "pos", "s"),
        "orientation": _k(0.0, "real", None, "object angle φ_d, rad"),
        "orientation_amplitude": _k(0.0, "real", None, "excitation φ_d + a sin(2πt/period), rad"),
    },
    "desired_force": {
        "offset": _k([10.0, 10.0, 0.0], "vec3", None, "internal force f_d (object frame), N, N, N m"),
        "amplitude": _k([2.0, 2.0, 0.0], "vec3", None, "N, N, N m"),
        "period": _k(6.0, "real", "pos", "s"),
    },
    "disturbance": {
        "arm_offset": _k([0.0, 0.0, 0.0], "vec3", None, "d_a = d_b joint disturbance, N m"),
        "arm_amplitude": _k([0.0, 0.0, 0.0], "vec3", None, "N m"),
        "object_offset": _k([0.0, 0.0, 0.0], "vec3", None, "d_o on the object, N, N, N m"),
        "object_amplitude": _k([0.0, 0.0, 0.0], "vec3", None, "N, N, N m"),
        "period": _k(4.0, "real", "pos", "s"),
    },
    "estimates": {
        "object_mass": _k(10.0, "real", "pos", "initial estimate of the object's mass, kg"),
        "object_inertia": _k(2.0, "real", "pos", "initial estimate of the object's inertia, kg m^2"),
        "arm_scale": _k(1.0, "real", "pos", "initial arm parameters = true × arm_scale"),
    },
}
EXPERIMENT = ("control", "sim", "trajectory", "desired_force", "disturbance", "estimates", "limits")
#: Θ of one link, in the generated layout's order: m (kg), m·c (kg m), I about the joint (kg m²)
LINK_THETA = ("m", "mc", "I")


@dataclass(frozen=True)
class Link:
    length: float
    mass: float
    com: float
    inertia: float


@dataclass(frozen=True)
class Arm:
    base: tuple
    grasp: tuple
    elbow: int
    links: tuple


@dataclass(frozen=True)
class UrdfArm:
    """A spatial arm: a URDF chain placed in the world (see ``pycoop.spatial``)."""

    urdf: str
    base_link: str
    tip_link: str
    base: tuple
    grasp: tuple
    start: tuple


@dataclass(frozen=True)
class Scenario:
    """A validated scenario. ``sections`` maps experiment sections to {key: value}.

    ``kind`` is ``"planar"`` (arms of ``Link``s) or ``"spatial"`` (``UrdfArm``s, with their
    URDF ``chains`` read at load; see ``pycoop.spatial``)."""

    name: str
    source: str
    gravity: tuple
    arms: tuple
    object_mass: float
    object_inertia: object
    sections: dict = field(default_factory=dict)
    kind: str = "planar"
    chains: tuple = ()
    base_dir: str = ""
    #: spatial: ``[object] start`` as given ("auto" unless set) and the arms whose ``start`` was
    #: "auto" (their ``start`` above is the one ``pycoop.placement`` chose)
    object_start: object = AUTO
    auto_starts: tuple = ()
    #: spatial: the ``[estimates]`` keys given as "auto" (their value in ``sections`` is the
    #: one ``pycoop.spatial.resolve_estimates`` derived from ``[object]``)
    auto_estimates: tuple = ()
    #: spatial: ``[object] com``, the centre of mass in the object frame (m)
    object_com: tuple = (0.0, 0.0, 0.0)

    def get(self, section, key):
        return self.sections[section][key]

    @property
    def schema(self):
        """The schema this scenario was validated with (``SCHEMA`` or ``spatial.SPATIAL_SCHEMA``)."""
        return _schema(self.kind)

    @property
    def theta_names(self):
        """Names of this mechanism's Θ (see :func:`theta_names`)."""
        if self.kind == "spatial":
            from . import urdf
            return tuple(urdf.theta_names())
        return theta_names(self.arms)

    def with_overrides(self, overrides):
        """A new Scenario with ``{"section.key": value}`` applied and validated."""
        raw = copy.deepcopy(self._raw())
        schema = self.schema
        for dotted, value in overrides.items():
            section, _, key = dotted.partition(".")
            if section in ("world", "object") + EXPERIMENT:
                if key not in schema[section]:
                    raise ScenarioError(f"override {dotted!r}: unknown key {key!r} in [{section}]; "
                                        f"known: {', '.join(schema[section])}")
                raw.setdefault(section, {})[key] = value
            else:
                raise ScenarioError(f"override {dotted!r}: unknown section {section!r}; expected one of "
                                    f"{', '.join(('world', 'object') + EXPERIMENT)}")
        suffix = " with overrides"
        return _build(raw, self.name, self.source if self.source.endswith(suffix) else self.source + suffix,
                      self.base_dir)

    def _raw(self):
        raw = {"world": {"gravity": list(self.gravity)},
               "object": {"mass": self.object_mass, "inertia": copy.deepcopy(self.object_inertia)}}
        if self.kind == "spatial":
            raw["object"]["com"] = list(self.object_com)
            raw["arms"] = [{k: list(v) if isinstance(v, tuple) else v for k, v in vars(a).items()}
                           for a in self.arms]
            for i in self.auto_starts:
                raw["arms"][i]["start"] = AUTO
            if self.object_start != AUTO:
                raw["object"]["start"] = list(self.object_start)
        else:
            raw["arms"] = [{"base": list(a.base), "grasp": list(a.grasp), "elbow": a.elbow,
                            "links": [vars(link).copy() for link in a.links]} for a in self.arms]
        raw.update(copy.deepcopy(self.sections))
        for key in self.auto_estimates:
            raw["estimates"][key] = AUTO
        return raw


def _schema(kind):
    if kind == "spatial":
        from .spatial import SPATIAL_SCHEMA
        return SPATIAL_SCHEMA
    return SCHEMA


def _check_value(value, spec, where):
    kind, check = spec["kind"], spec["check"]
    if spec["default"] is AUTO and value == AUTO:
        return AUTO
    def fail(expected):
        also = f" (or {AUTO!r}: derived from the mechanism)" if spec["default"] is AUTO else ""
        raise ScenarioError(f"{where}: expected {expected}{also}, got {short_repr(value)}")
    def real(v):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or isinstance(v, int) and abs(v) > 1e308 \
                or not math.isfinite(v):
            fail("a finite number")
        if check == "pos" and v <= 0:
            fail("a positive number")
        if check == "nonneg" and v < 0:
            fail("a non-negative number")
        return float(v)
    if kind.startswith("vec"):
        size = int(kind[3:])
        if not isinstance(value, (list, tuple)) or len(value) != size:
            fail(f"a list of {size} numbers")
        return tuple(real(v) for v in value)
    if kind.startswith("gain"):
        size = int(kind[4:] or 3)
        if isinstance(value, (list, tuple)):
            if len(value) != size:
                fail(f"a number or a list of {size} numbers (one per channel)")
            return tuple(real(v) for v in value)
        return real(value)
    if kind in ("path", "text"):
        if not isinstance(value, str) or not value:
            fail("a file path" if kind == "path" else "a name")
        return value
    if kind == "real":
        return real(value)
    if kind in ("limit", "limits") and value == "auto":
        return value
    if kind == "limit":
        return real(value)
    if kind == "limits":
        if isinstance(value, (list, tuple)):
            if not 0 < len(value) <= 2 * 6:
                fail("'auto', a number or a list of up to 12 numbers")
            return tuple(real(v) for v in value)
        return real(value)
    if kind == "reals":
        if isinstance(value, (list, tuple)) and len(value) > 1000:
            fail("at most 1000 numbers")
        return tuple(real(v) for v in value) if isinstance(value, (list, tuple)) else real(value)
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int) and not (
                isinstance(value, float) and value.is_integer()) or abs(value) > 2 ** 63:
            fail("an integer (of at most 64 bits)")
        value = int(value)
        if check == "sign" and value not in (1, -1):
            fail("+1 or -1")
        if check == "pos" and value <= 0:
            fail("a positive integer")
        return value
    if kind == "str":
        if value not in check:
            fail(f"one of {', '.join(map(repr, check))}")
        return value
    if kind == "names":
        if not isinstance(value, (list, tuple)) or len(value) > 1000 or not all(isinstance(v, str) for v in value):
            fail("a list of (at most 1000) names")
        return tuple(value)
    raise AssertionError(kind)


def _table(raw, schema_name, where, source, kind="planar"):
    schema = _schema(kind)[schema_name]
    if not isinstance(raw, dict):
        raise ScenarioError(f"{source}: [{where}] must be a table")
    unknown = sorted(set(raw) - set(schema))
    if unknown:
        raise ScenarioError(f"{source}: unknown key {where}.{unknown[0]}; known keys: {', '.join(schema)}")
    out = {}
    for key, spec in schema.items():
        if key in raw:
            out[key] = _check_value(raw[key], spec, f"{source}: {where}.{key}")
        elif spec["default"] is REQUIRED:
            raise ScenarioError(f"{source}: missing key {where}.{key} ({spec['doc']})")
        else:
            out[key] = _check_value(spec["default"], spec, f"{where}.{key}")
    return out


def _build(raw, name, source, base_dir=""):
    known = {"world", "arms", "object"} | set(EXPERIMENT)
    unknown = sorted(set(raw) - known)
    if unknown:
        raise ScenarioError(f"{source}: unknown section [{unknown[0]}]; known: {', '.join(sorted(known))}")
    from .spatial import is_spatial
    if is_spatial(raw):
        return _build_spatial(raw, name, source, base_dir)
    arms = raw.get("arms") if isinstance(raw.get("arms"), list) else []
    inertia = raw.get("object", {}).get("inertia") if isinstance(raw.get("object"), dict) else None
    if any(isinstance(arm, dict) and "urdf" in arm for arm in arms) and (
            isinstance(inertia, list) or any(isinstance(arm, dict) and "start" in arm for arm in arms)):
        raise ScenarioError(f"{source}: world.gravity: expected a list of 3 numbers for spatial URDF arms (arms[].start, "
                            "a 6-number object.inertia); 2 numbers make the scenario planar (three-joint URDF arms)")
    world = _table(raw.get("world", {}), "world", "world", source)
    if "object" not in raw:
        raise ScenarioError(f"{source}: missing table [object]")
    obj = _table(raw["object"], "object", "object", source)
    arms_raw = _two_arms(raw, source)
    arms = []
    for i, arm_raw in enumerate(arms_raw):
        if not isinstance(arm_raw, dict):
            raise ScenarioError(f"{source}: arms[{i}]: expected a table ([[arms]]), got {short_repr(arm_raw)}")
        arm_raw = dict(arm_raw)
        if "urdf" in arm_raw:   # a planar arm written as URDF (pycoop.urdf_planar)
            arm_raw, links_raw = _planar_urdf_arm(arm_raw, base_dir, f"{source}: arms[{i}]")
        else:
            links_raw = arm_raw.pop("links", None)
        arm = _table(arm_raw, "arm", f"arms[{i}]", source)
        if not isinstance(links_raw, list) or len(links_raw) != 3:
            got = len(links_raw) if isinstance(links_raw, list) else 0
            raise ScenarioError(f"{source}: arms[{i}].links: expected exactly 3 [[arms.links]] tables, got {got}")
        links = tuple(Link(**_table(l, "link", f"arms[{i}].links[{k}]", source))
                      for k, l in enumerate(links_raw))
        arms.append(Arm(arm["base"], arm["grasp"], arm["elbow"], links))
    sections = {s: _table(raw.get(s, {}), s, s, source) for s in EXPERIMENT}
    _check_control(sections["control"], theta_names(arms), source)
    return Scenario(name, source, world["gravity"], tuple(arms), obj["mass"], obj["inertia"], sections)


def _two_arms(raw, source):
    """The raw [[arms]] list, refused unless it has exactly two entries."""
    arms_raw = raw.get("arms")
    if not isinstance(arms_raw, list) or len(arms_raw) != 2:
        got = len(arms_raw) if isinstance(arms_raw, list) else 0
        raise ScenarioError(f"{source}: arms: expected exactly 2 [[arms]] tables, got {got}")
    return arms_raw


def _planar_urdf_arm(arm_raw, base_dir, where):
    """A planar arm given by a URDF chain (``pycoop.urdf_planar``): its table with ``links`` and
    with joint 1's origin composed into ``base``."""
    from .urdf_planar import planar_links
    spec = SCHEMA["arm"]
    path = Path(_check_value(arm_raw.pop("urdf"), {"kind": "path", "check": None, "default": None}, f"{where}.urdf"))
    base_link = arm_raw.pop("base_link", "base_link")
    tip_link = arm_raw.pop("tip_link", "tool0")
    if "links" in arm_raw:
        raise ScenarioError(f"{where}: gives both urdf and links; expected one of them")
    if "base" not in arm_raw:
        raise ScenarioError(f"{where}: missing key base ({spec['base']['doc']})")
    base = _check_value(arm_raw["base"], spec["base"], f"{where}.base")
    links, arm_raw["base"] = planar_links(path if path.is_absolute() else Path(base_dir or ".") / path,
                                          str(base_link), str(tip_link), base, where)
    return arm_raw, links


def _build_spatial(raw, name, source, base_dir):
    """A spatial Scenario (URDF arms): the mechanism tables, the URDF chains, the experiment."""
    from . import spatial, urdf
    table = lambda section, where: _table(raw.get(section, {}), section, where, source, "spatial")
    world = table("world", "world")
    if "object" not in raw:
        raise ScenarioError(f"{source}: missing table [object]")
    obj = table("object", "object")
    urdf.object_theta(obj["mass"], obj["inertia"], f"{source}: object", obj["com"])
    arms_raw = _two_arms(raw, source)
    arms = []
    for i, arm_raw in enumerate(arms_raw):
        if not isinstance(arm_raw, dict) or "urdf" not in arm_raw:
            raise ScenarioError(f"{source}: arms[{i}]: expected a URDF arm (urdf, base_link, tip_link, base, "
                                "grasp, start) like the other arm")
        arms.append(_table(arm_raw, "arm", f"arms[{i}]", source, "spatial"))
    placed = spatial.build_arms(arms, base_dir or ".", source)
    sections = {s: _table(raw.get(s, {}), s, s, source, "spatial") for s in EXPERIMENT}
    auto_estimates = tuple(k for k, v in sections["estimates"].items() if v == AUTO)
    sections["estimates"] = spatial.resolve_estimates(sections["estimates"], obj["mass"], obj["inertia"],
                                                      obj["com"])
    _check_control(sections["control"], tuple(urdf.theta_names()), source)
    scenario = Scenario(name, source, world["gravity"], tuple(a for a, _ in placed), obj["mass"], obj["inertia"],
                        sections, "spatial", tuple(c for _, c in placed), str(base_dir), obj["start"],
                        auto_estimates=auto_estimates, object_com=tuple(obj["com"]))
    if obj["start"] != AUTO or any(a.start == AUTO for a in scenario.arms):
        from .placement import with_chosen_starts
        scenario = with_chosen_starts(scenario)
    return scenario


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


def _check_control(control, names, source):
    """Raise ScenarioError unless control.adapt names entries of Θ (``names``) once each and
    control.adaptation_gain has one number or one per adapted entry."""
    _check_adapted(control["adapt"], names, f"{source}: control.adapt")
    gain = control["adaptation_gain"]
    if isinstance(gain, tuple) and len(gain) != len(control["adapt"]):
        raise ScenarioError(f"{source}: control.adaptation_gain: expected one number or {len(control['adapt'])} "
                            f"(one per entry of control.adapt), got {len(gain)}")


def _check_adapted(names, known, where):
    """Raise ScenarioError unless ``names`` are distinct entries of ``known`` (the Θ names)."""
    for name in names:
        if name not in known:
            raise ScenarioError(f"{where}: unknown parameter {name!r}; expected names from {', '.join(known)}")
    if len(set(names)) != len(names):
        raise ScenarioError(f"{where}: repeated names in {list(names)}")


def resolve_overrides(overrides):
    """Map keyword overrides to ``section.key``.

    Parameters
    ----------
    overrides : dict
        Keys ``control__kp`` or ``"control.kp"``, or a bare key that belongs to exactly one
        section (``kp``, ``duration``, ``force_delay``); values as given.

    Returns
    -------
    dict
        {"section.key": value}, for ``Scenario.with_overrides``.

    Raises
    ------
    ScenarioError
        For a bare key that no section or several sections hold.
    """
    out = {}
    for key, value in overrides.items():
        if "." in key or "__" in key:
            section, _, name = key.replace("__", ".").partition(".")
            out[f"{section}.{name}"] = value
            continue
        owners = [s for s in ("world", "object") + EXPERIMENT if key in SCHEMA[s]]
        if len(owners) != 1:
            if owners:
                raise ScenarioError(f"override {key!r}: ambiguous key (in {', '.join(owners)}); write section__key: "
                                    + " or ".join(f"{s}__{key}" for s in owners))
            close = [f"{s}__{k}" for s in ("world", "object") + EXPERIMENT for k in SCHEMA[s]
                     if key in k or k in key]
            hint = f"; did you mean {' or '.join(close)}?" if close else ""
            raise ScenarioError(f"override {key!r}: unknown key; write section__key, e.g. control__kp{hint}")
        out[f"{owners[0]}.{key}"] = value
    return out


def builtin_scenarios():
    """Names of the scenarios shipped with pycoop."""
    return sorted(p.stem for p in resources.files("pycoop.scenarios").iterdir() if p.name.endswith(".toml"))


def load_scenario(path_or_name):
    """Read and validate a scenario from a TOML path or a built-in name (e.g. ``"seed"``).

    Raises ScenarioError naming the key and the file for unknown or missing keys, wrong
    lengths, non-positive masses or lengths and unknown adapted parameters. Loads no
    library: an unreachable or singular start is refused where a model is built
    (``pycoop.Model``, ``simulate``, the CLI).
    """
    if isinstance(path_or_name, Scenario):
        return path_or_name
    text = str(path_or_name)
    path = Path(text)
    if path.suffix != ".toml" and not path.exists() and text in builtin_scenarios():
        res = resources.files("pycoop.scenarios") / f"{text}.toml"
        source, data, name = f"<builtin {text}>", res.read_text(), text
        base_dir = str(resources.files("pycoop.scenarios"))
    elif text and path.is_file():
        source, data, name = str(path), _read_text(path), path.stem
        base_dir = str(path.resolve().parent)
    elif text and path.exists():
        raise ScenarioError(f"scenario {text!r}: not a file (a directory?); expected a TOML file or a built-in "
                            f"({', '.join(builtin_scenarios())})")
    else:
        raise ScenarioError(f"scenario {short_repr(text)}: no such file, and not a built-in "
                            f"({', '.join(builtin_scenarios())})")
    _check_key_parts(data, source)
    try:
        raw = tomllib.loads(data)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML: {exc}") from exc
    except RecursionError:
        raise ScenarioError(f"{source}: tables or arrays nested too deeply (at most {MAX_NESTING} levels)") from None
    _check_nesting(raw, source)
    return _build(raw, name, source, base_dir)


def _read_text(path):
    """The UTF-8 text of a scenario file, refused (naming the file) above MAX_FILE_BYTES or undecodable."""
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise ScenarioError(f"{path}: {size} bytes, more than the {MAX_FILE_BYTES} a scenario file may have")
    with open(path, "rb") as fh:
        data = fh.read(MAX_FILE_BYTES + 1)
    if len(data) > MAX_FILE_BYTES:
        raise ScenarioError(f"{path}: more than the {MAX_FILE_BYTES} bytes a scenario file may have")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not a UTF-8 text file (byte {exc.start}: {exc.reason}); a scenario "
                            "is a TOML file") from None


# one part of a TOML key: bare, a basic string (escapes allowed) or a literal string; a dotted
# key is parts joined by '.' (possessive matches and a start at a part's first character keep the
# scan linear in the text)
_KEY_PART = r"""(?:[A-Za-z0-9_-]++|"(?:[^"\\\n]|\\.)*+"|'[^'\n]*+')"""
_DOTTED_KEY = re.compile(rf"(?<![A-Za-z0-9_-]){_KEY_PART}(?:[ \t]*+\.[ \t]*+{_KEY_PART})++")


def _check_key_parts(text, source):
    """ScenarioError when a dotted key has more than MAX_KEY_PARTS parts, found in the text
    before it is parsed (the TOML parser takes time quadratic in a key's parts)."""
    for match in _DOTTED_KEY.finditer(text):
        if match.group().count(".") >= MAX_KEY_PARTS:
            parts = len(re.findall(_KEY_PART, match.group()))
            if parts > MAX_KEY_PARTS:
                line = text.count("\n", 0, match.start()) + 1
                raise ScenarioError(f"{source}:{line}: a dotted key of {parts} parts, more than the "
                                    f"{MAX_KEY_PARTS} a scenario may have (it starts {match.group()[:40]!r})")


def _check_nesting(raw, source):
    """ScenarioError when tables/arrays nest deeper than MAX_NESTING (iterative: no recursion)."""
    stack = [(raw, 1)]
    while stack:
        value, depth = stack.pop()
        if depth > MAX_NESTING:
            raise ScenarioError(f"{source}: tables or arrays nested deeper than {MAX_NESTING} levels")
        children = value.values() if isinstance(value, dict) else value if isinstance(value, list) else ()
        stack.extend((child, depth + 1) for child in children if isinstance(child, (dict, list)))
