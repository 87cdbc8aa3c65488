"""A validated scenario written back as a TOML file that ``load_scenario`` reads to the same scenario.

``simulate`` saves the run's scenario (overrides applied, URDF paths absolute) as
``scenario.toml`` beside ``trajectory.npz``, so a run folder says which mechanism moved and
``pycoop view`` can draw it. The writer covers the values a scenario holds: numbers, strings,
booleans, lists of them, and tables (a planar arm's links as inline tables).
"""
import json
import math
import re
from pathlib import Path

__all__ = ["scenario_toml", "write_scenario"]

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(name):
    return name if _BARE_KEY.match(name) else json.dumps(name)


def _value(value, where):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)          # the shortest text that reads back to the same double
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)   # a TOML basic string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v, where) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(v, f'{where}.{k}')}" for k, v in value.items()) + "}"
    if hasattr(value, "item") and getattr(value, "ndim", None) == 0:   # a numpy scalar
        return _value(value.item(), where)
    raise TypeError(f"{where}: cannot write {type(value).__name__} {value!r} to TOML")


def scenario_toml(scenario):
    """The TOML text of ``scenario`` (a :class:`pycoop.scenario.Scenario`): every section with
    the values the run used, one ``[[arms]]`` table per arm."""
    raw = scenario._raw()
    lines = [f"# scenario {scenario.name!r} as run (from {scenario.source}); "
             "pycoop simulate reads this file back"]
    for section, table in raw.items():
        if section == "arms":
            continue
        lines += ["", f"[{_key(section)}]"]
        lines += [f"{_key(k)} = {_value(v, f'{section}.{k}')}" for k, v in table.items()]
    for i, arm in enumerate(raw["arms"]):
        lines += ["", "[[arms]]"]
        lines += [f"{_key(k)} = {_value(v, f'arms[{i}].{k}')}" for k, v in arm.items()]
    return "\n".join(lines) + "\n"


def write_scenario(scenario, path):
    """Write :func:`scenario_toml` of ``scenario`` to ``path``; return the path."""
    path = Path(path)
    path.write_text(scenario_toml(scenario), encoding="utf-8")
    return path
