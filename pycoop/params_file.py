"""Plain-text parameter files for C programs: ``pycoop export-params SCENARIO --out FILE``.

The file names its model (``model NAME HASH PREFIX``) and the size and SHA-256 of its library
(``library BYTES SHA256``: ``pycoop_rt_loop --model`` checks them before loading it), then holds the C structs
``pycoop_controller_params`` and ``pycoop_plant_params`` of pycoop.h, one line per field
(``controller.FIELD`` / ``plant.FIELD``, nested structs as ``controller.reference.FIELD`` and
``plant.disturbance.FIELD``), in the header's order — the model-sized arrays (kin, Θ) with the
model's lengths, the fixed arrays whole at their capacities (PYCOOP_MAX_COORDINATES per
coordinate, PYCOOP_MAX_JOINTS per joint, PYCOOP_MAX_FORCE per force channel, PYCOOP_MAX_TASK per
object wrench entry) — then ``x0``: the initial state (q, q̇) of the independent coordinates, and
``qc0``: the carried coordinates at the start. Each line is the name and its values separated by
blanks; reals are written with ``repr`` (17 significant digits, exact round trip through
strtod); ``#`` starts a comment line. The C reader is cbuild/examples/params_file.c; the
format is documented in cbuild/examples/params_file.h and docs/embedding.md ("The parameter file").
"""
import ctypes
from pathlib import Path

from ._library import library_digest
from ._pack import closure_start, initial_state, pack
from .defaults import resolve
from .model import Model

__all__ = ["write_params", "format_params", "read_params"]

FORMAT = "pycoop-params 1"


def _lines(struct, prefix, arrays):
    """(name, values) per field; pointer fields take their values from ``arrays`` by field name."""
    for name, ctype in struct._fields_:
        if name == "model":
            continue
        value = getattr(struct, name)
        key = f"{prefix}.{name}"
        if name in arrays and isinstance(value, ctypes._Pointer):
            yield key, [float(v) for v in arrays[name]]
        elif isinstance(value, ctypes.Structure):
            yield from _lines(value, key, arrays)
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
    scenario = resolve(scenario)
    packed = pack(scenario)
    x0 = initial_state(scenario, packed.library)
    qc0 = closure_start(scenario, packed.library)
    if qc0 is None:   # the planar closure is in closed form: the carried coordinates at the start
        qc0 = Model(scenario, library=packed.library).dependent(x0[:len(x0) // 2])
    out = [f"# {FORMAT}: scenario {scenario.name!r} ({scenario.source})",
           "# one field of pycoop.h's structs per line: NAME VALUES...; x0 = (q, dq) of the independent coordinates, "
           "qc0 the carried ones",
           "# written by `pycoop export-params`; read by cbuild/examples/params_file.c",
           f"# model library: {packed.library.path}",
           f"model {packed.library.name} {packed.library.hash} {packed.library.prefix}",
           "library {} {}".format(*library_digest(packed.library.path))]
    for key, values in _lines(packed.controller, "controller", packed.arrays):
        out.append(f"{key} {_text(values)}")
    for key, values in _lines(packed.plant, "plant", packed.arrays):
        out.append(f"{key} {_text(values)}")
    out.append(f"x0 {_text(float(v) for v in x0)}")
    out.append(f"qc0 {_text(float(v) for v in qc0)}")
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
        if parts[0] in ("model", "library"):
            out[parts[0]] = parts[1:]
            continue
        out[parts[0]] = [int(v) if parts[0].endswith(("delay_periods", "adaptation_sign", "substeps")) else float(v)
                         for v in parts[1:]]
    return out
