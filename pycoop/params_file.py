"""Plain-text parameter files for C programs: ``pycoop export-params SCENARIO --out FILE``.

The file holds the C structs ``pycoop_controller_params`` and ``pycoop_plant_params`` of
pycoop.h, one line per field (``controller.FIELD`` / ``plant.FIELD``, nested structs as
``controller.reference.FIELD`` and ``plant.disturbance.FIELD``), in the header's order, then
``x0``: the initial state (q, q̇) of arm a. Each line is the name and its values separated by
blanks; reals are written with ``repr`` (17 significant digits, exact round trip through
strtod); ``#`` starts a comment line. The C reader is cbuild/examples/params_file.c; the
format is documented in cbuild/examples/params_file.h and the README ("Embedding").
"""
import ctypes
from pathlib import Path

__all__ = ["write_params", "format_params", "read_params"]

FORMAT = "pycoop-params 1"


def _lines(struct, prefix):
    for name, ctype in struct._fields_:
        value = getattr(struct, name)
        key = f"{prefix}.{name}"
        if isinstance(value, ctypes.Structure):
            yield from _lines(value, key)
        elif isinstance(value, ctypes.Array):
            yield key, [float(v) for v in value]
        elif isinstance(value, int):
            yield key, [int(value)]
        else:
            yield key, [float(value)]


def _text(values):
    return " ".join(str(v) if isinstance(v, int) else repr(float(v)) for v in values)


def format_params(scenario):
    """The parameter file of ``scenario`` (a Scenario, path or built-in name) as a string."""
    from .scenario import load_scenario
    from .simulation import build_params, initial_state
    scenario = load_scenario(scenario)
    cp, pp = build_params(scenario)
    x0 = initial_state(scenario)
    out = [f"# {FORMAT}: scenario {scenario.name!r} ({scenario.source})",
           "# one field of pycoop.h's structs per line: NAME VALUES...; x0 = (q, dq) of arm a",
           "# written by `pycoop export-params`; read by cbuild/examples/params_file.c"]
    for key, values in _lines(cp, "controller"):
        out.append(f"{key} {_text(values)}")
    for key, values in _lines(pp, "plant"):
        out.append(f"{key} {_text(values)}")
    out.append(f"x0 {_text(float(v) for v in x0)}")
    return "\n".join(out) + "\n"


def write_params(scenario, path):
    """Write the parameter file of ``scenario`` to ``path``; returns the Path."""
    path = Path(path)
    path.write_text(format_params(scenario))
    return path


def read_params(path):
    """{name: list of values} of a parameter file (ints for the int fields)."""
    out = {}
    for line in Path(path).read_text().splitlines():
        parts = line.split()
        if not parts or parts[0].startswith("#"):
            continue
        if parts[0] in out:
            raise ValueError(f"{path}: field {parts[0]!r} given twice")
        out[parts[0]] = [int(v) if parts[0].endswith(("delay_periods", "adaptation_sign", "substeps")) else float(v)
                         for v in parts[1:]]
    return out
