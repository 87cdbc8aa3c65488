"""The scenario's data model: key specs, value checks and the validated ``Scenario``.

A kind of mechanism (``pycoop.mechanisms``) writes its schema with :func:`spec` and parses its
tables with :func:`table`; the experiment sections (``EXPERIMENT``) are common to every kind,
with the kind's own defaults and channel counts. Nothing here knows a kind: a ``Scenario``
asks its ``mechanism`` for what depends on one.
"""
import copy
import math
from dataclasses import dataclass, field, replace

from .errors import ScenarioError
from .limits import MAX_ARM_JOINTS, short_repr

__all__ = ["Scenario", "Link", "Arm", "UrdfArm", "spec", "check_value", "table", "arm_tables", "check_control",
           "check_adapted", "AUTO", "REQUIRED", "EXPERIMENT", "MECHANISM_SECTIONS"]

#: The value of a key left to the mechanism: derived from it (gains, limits, starts, estimates).
AUTO = "auto"
#: The default of a key a scenario must give.
REQUIRED = object()
#: The sections of the experiment (every kind has them).
EXPERIMENT = ("control", "sim", "trajectory", "desired_force", "disturbance", "estimates", "limits")
#: The sections of the mechanism that ``Scenario.with_overrides`` may change.
MECHANISM_SECTIONS = ("world", "object")


def spec(default, kind, check, doc):
    """One key of a schema.

    ``kind``: "vec<N>" (N reals), "gain<N>" (a real or one per force channel; "gain": 3),
    "joints" (a list of 1 to MAX_ARM_JOINTS reals, one per joint of an arm),
    "real", "int", "str", "names" (list of strings), "path", "text", "limit" (a real or "auto"),
    "limits" (one or up to 12 reals, or "auto"), "reals"; ``check``: "pos" (> 0), "nonneg"
    (>= 0), "sign" (+1 or -1), a tuple of allowed strings ("str"), or None."""
    return {"default": default, "kind": kind, "check": check, "doc": doc}


def check_value(value, spec, where):
    """``value`` checked against one key's ``spec`` and converted (tuples for lists), or
    ScenarioError naming ``where`` and what was expected."""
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
    if kind == "joints":
        if not isinstance(value, (list, tuple)) or not 0 < len(value) <= MAX_ARM_JOINTS:
            fail(f"a list of 1 to {MAX_ARM_JOINTS} numbers (one per joint)")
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


def table(raw, schema, where, source):
    """One raw table checked against ``schema`` (a section of a kind's schema): every key known,
    the required ones present, defaults filled in; ScenarioError naming ``source`` and the key."""
    if not isinstance(raw, dict):
        raise ScenarioError(f"{source}: [{where}] must be a table")
    unknown = sorted(set(raw) - set(schema))
    if unknown:
        raise ScenarioError(f"{source}: unknown key {where}.{unknown[0]}; known keys: {', '.join(schema)}")
    out = {}
    for key, one in schema.items():
        if key in raw:
            out[key] = check_value(raw[key], one, f"{source}: {where}.{key}")
        elif one["default"] is REQUIRED:
            raise ScenarioError(f"{source}: missing key {where}.{key} ({one['doc']})")
        else:
            out[key] = check_value(one["default"], one, f"{where}.{key}")
    return out


def arm_tables(raw, source, most=2):
    """The raw [[arms]] list, refused unless it has from 2 to ``most`` entries."""
    arms_raw = raw.get("arms")
    if not isinstance(arms_raw, list) or not 2 <= len(arms_raw) <= most:
        got = len(arms_raw) if isinstance(arms_raw, list) else 0
        expected = "exactly 2" if most == 2 else f"2 to {most}"
        raise ScenarioError(f"{source}: arms: expected {expected} [[arms]] tables, got {got}")
    return arms_raw


def check_control(control, names, source):
    """Raise ScenarioError unless control.adapt names entries of Θ (``names``) once each and
    control.adaptation_gain has one number or one per adapted entry."""
    check_adapted(control["adapt"], names, f"{source}: control.adapt")
    gain = control["adaptation_gain"]
    if isinstance(gain, tuple) and len(gain) != len(control["adapt"]):
        raise ScenarioError(f"{source}: control.adaptation_gain: expected one number or {len(control['adapt'])} "
                            f"(one per entry of control.adapt), got {len(gain)}")


def check_adapted(names, known, where):
    """Raise ScenarioError unless ``names`` are distinct entries of ``known`` (the Θ names)."""
    for name in names:
        if name not in known:
            raise ScenarioError(f"{where}: unknown parameter {name!r}; expected names from {', '.join(known)}")
    if len(set(names)) != len(names):
        raise ScenarioError(f"{where}: repeated names in {list(names)}")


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
    """A spatial arm: a URDF chain placed in the world (see ``pycoop.mechanisms.spatial``)."""

    urdf: str
    base_link: str
    tip_link: str
    base: tuple
    grasp: tuple
    start: tuple
    #: the URDF names of its held joints (its redundancy parameters, held at their start values;
    #: docs/redundancy.md), or "auto"
    held: object = ()


@dataclass(frozen=True)
class Scenario:
    """A validated scenario. ``sections`` maps experiment sections to {key: value}.

    ``mechanism`` is its kind (``pycoop.mechanisms``: planar arms of ``Link``s, or spatial
    ``UrdfArm``s with their URDF ``chains`` read at load); ``kind`` is that kind's name."""

    name: str
    source: str
    mechanism: object
    gravity: tuple
    arms: tuple
    object_mass: float
    object_inertia: object
    sections: dict = field(default_factory=dict)
    chains: tuple = ()
    base_dir: str = ""
    #: spatial: ``[object] start`` as given ("auto" unless set) and the arms whose ``start`` was
    #: "auto" (their ``start`` above is the one ``pycoop.placement`` chose)
    object_start: object = AUTO
    auto_starts: tuple = ()
    #: the ``[estimates]`` keys given as "auto" (their value in ``sections`` is the one the
    #: mechanism derived from ``[object]``)
    auto_estimates: tuple = ()
    #: ``[object] com``, the centre of mass in the object frame (m), where the kind has one
    object_com: tuple = (0.0, 0.0, 0.0)

    @property
    def kind(self):
        """The name of this scenario's kind of mechanism ("planar", "spatial")."""
        return self.mechanism.name

    def get(self, section, key):
        return self.sections[section][key]

    @property
    def schema(self):
        """The schema this scenario was validated with (its kind's)."""
        return self.mechanism.schema

    @property
    def theta_names(self):
        """Names of this mechanism's Θ, in the generated layout's order."""
        return self.mechanism.theta_names(self)

    def with_overrides(self, overrides):
        """A new Scenario with ``{"section.key": value}`` applied and validated (by its own kind)."""
        raw = copy.deepcopy(self._raw())
        schema = self.schema
        for dotted, value in overrides.items():
            section, _, key = dotted.partition(".")
            if section in MECHANISM_SECTIONS + EXPERIMENT:
                if key not in schema[section]:
                    raise ScenarioError(f"override {dotted!r}: unknown key {key!r} in [{section}]; "
                                        f"known: {', '.join(schema[section])}")
                raw.setdefault(section, {})[key] = value
            else:
                raise ScenarioError(f"override {dotted!r}: unknown section {section!r}; expected one of "
                                    f"{', '.join(MECHANISM_SECTIONS + EXPERIMENT)}")
        suffix = " with overrides"
        new = self.mechanism.build(raw, self.name, self.source if self.source.endswith(suffix)
                                   else self.source + suffix, self.base_dir)
        if self.auto_starts and not any(d.partition(".")[0] in MECHANISM_SECTIONS for d in overrides):
            # starts chosen for this mechanism stay chosen while its tables are unchanged (an
            # override of [world] or [object], e.g. object.start, leaves them "auto" to choose again)
            new = replace(new, arms=self.arms, auto_starts=self.auto_starts)
        return new

    def _raw(self):
        raw = self.mechanism.raw_tables(self)
        raw.update(copy.deepcopy(self.sections))
        for key in self.auto_estimates:
            raw["estimates"][key] = AUTO
        return raw
