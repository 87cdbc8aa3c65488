"""Scenario files (TOML): two arms, one object, and the experiment around them.

The fixed tables ``[world]``, ``[[arms]]`` (with ``[[arms.links]]``) and ``[object]`` describe
the mechanism; ``[control]``, ``[sim]``, ``[trajectory]``, ``[desired_force]``,
``[disturbance]`` and ``[estimates]`` describe the experiment. Which kind of mechanism a file
is (``pycoop.mechanisms.detect``) decides its schema: every key, its unit and its default
(``SCHEMA`` is the planar one; docs/scenarios.md has both). Values are validated once, at load.

Parsing is pure: it needs no compiled library or manifest, and chooses nothing left "auto"
(``pycoop.defaults.resolve`` does, above the model). Whether the start of the trajectory can be
grasped (reachable, not singular) is checked where a model is built (``pycoop.Model(scenario)``,
and so ``simulate`` and the CLI), not here.
"""
import re
import tomllib
from importlib import resources
from pathlib import Path

from . import mechanisms
from .errors import ScenarioError
from .limits import MAX_FILE_BYTES, MAX_KEY_PARTS, MAX_NESTING, short_repr
from .mechanisms.planar import SCHEMA, theta_names
from .schema import AUTO, EXPERIMENT, MECHANISM_SECTIONS, Scenario

__all__ = ["Scenario", "load_scenario", "builtin_scenarios", "resolve_overrides", "theta_names", "SCHEMA", "AUTO"]


def _build(raw, name, source, base_dir=""):
    """The Scenario of a raw (parsed) scenario, validated by the kind it is (``mechanisms.detect``)."""
    known = {"world", "arms", "object"} | set(EXPERIMENT)
    unknown = sorted(set(raw) - known)
    if unknown:
        raise ScenarioError(f"{source}: unknown section [{unknown[0]}]; known: {', '.join(sorted(known))}")
    return mechanisms.detect(raw).build(raw, name, source, base_dir)


def resolve_overrides(overrides, schema=SCHEMA):
    """Map keyword overrides to ``section.key``.

    Parameters
    ----------
    overrides : dict
        Keys ``control__kp`` or ``"control.kp"``, or a bare key that belongs to exactly one
        section of ``schema`` (``kp``, ``duration``, ``force_delay``); values as given.
    schema : dict
        The schema bare keys are looked up in: the scenario's own (``Scenario.schema``; default
        the planar one).

    Returns
    -------
    dict
        {"section.key": value}, for ``Scenario.with_overrides``.

    Raises
    ------
    ScenarioError
        For a bare key that no section or several sections hold.
    """
    sections = MECHANISM_SECTIONS + EXPERIMENT
    out = {}
    for key, value in overrides.items():
        if "." in key or "__" in key:
            section, _, name = key.replace("__", ".").partition(".")
            out[f"{section}.{name}"] = value
            continue
        owners = [s for s in sections if key in schema[s]]
        if len(owners) != 1:
            if owners:
                raise ScenarioError(f"override {key!r}: ambiguous key (in {', '.join(owners)}); write section__key: "
                                    + " or ".join(f"{s}__{key}" for s in owners))
            close = [f"{s}__{k}" for s in sections for k in schema[s] if key in k or k in key]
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
