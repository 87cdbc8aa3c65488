"""The C ABI of pycoop.h, described by the runtime itself: struct mirrors, constants, statuses.

The runtime exports its ABI as tables expanded from the header's lists: every public struct
field by field with its offset, size, C element type and shape (``pycoop_layout``), the
header's constants (``pycoop_constants``), the status codes with names and messages
(``pycoop_statuses``) and the kernel slots (``pycoop_kernel_slot_names``). This module *builds*
its ctypes mirrors, its constants (``MAX_JOINTS``, ``MAX_DELAY``, ...), the IntEnum ``Status`` and
``KERNEL_SLOTS`` from those tables when the runtime is first loaded, and then checks every
mirror's offsets and sizes against the table (``check_layout``). Nothing here repeats a field,
a constant or a status number of the header: only the three small structs the tables
themselves are made of are written out (and checked like the rest), and the public functions'
signatures are declared (``_symbols``). These names are attributes of the module, built on
first use; importing the module loads no library.

It is the lowest layer of the native boundary: it also finds the compiled runtime
(``package_folder``, ``runtime_path``); pycoop/_library.py (the model libraries) sits above it.
"""
import ctypes
import enum
import json
import os
import sys
import threading
from pathlib import Path

import numpy as np

from ._version import __version__
from .errors import LibraryMismatchError

__all__ = ["runtime", "runtime_path", "package_folder", "shared_library", "REBUILD", "Status", "KERNEL_SLOTS",
           "status_message", "check_layout", "check_model_table", "params_message", "as_pointer", "wrap_angles",
           "reference_at", "INT_MIN", "INT_MAX", "MIRRORS", "MAX_ARMS", "MAX_COORDINATES", "MAX_CARRIED",
           "MAX_JOINTS", "MAX_FORCE", "MAX_TASK", "MAX_THETA", "MAX_DELAY", "MAX_PATH", "MAX_SUBSTEPS",
           "MIN_PERIOD", "MAX_PERIOD", "MAX_TICK_GAP", "START_TOLERANCE", "MIN_PSEUDO_INERTIA", "MIN_ALIGNMENT",
           "MODEL_ABI_VERSION", "Reference", "Disturbance", "ControllerParams", "Controller", "PlantParams", "Trace",
           "KernelEntry", "ModelTable"]

_HERE = Path(__file__).resolve().parent
REBUILD = "rebuild it with `pip install .` from the source tree"
_SUFFIXES = (".so", ".dylib", ".dll")
#: range of a C int (every int field is checked against it before packing)
INT_MIN, INT_MAX = -2 ** 31, 2 ** 31 - 1
#: the Python name of each public struct's mirror (C name -> class name)
MIRRORS = {"pycoop_kernel": "KernelEntry", "pycoop_model": "ModelTable", "pycoop_reference": "Reference",
           "pycoop_disturbance": "Disturbance", "pycoop_controller_params": "ControllerParams",
           "pycoop_controller": "Controller", "pycoop_plant_params": "PlantParams", "pycoop_trace": "Trace"}
_d, _i, _l = ctypes.c_double, ctypes.c_int, ctypes.c_long
_dp = ctypes.POINTER(ctypes.c_double)
_names = ctypes.POINTER(ctypes.c_char_p)
#: ctypes of each C element type the header's field lists use (as the runtime spells them, spaces
#: normalised by _type_key); a struct type is its mirror
_ELEMENT_TYPES = {"double": _d, "int": _i, "long": _l, "const char *": ctypes.c_char_p,
                  "const char * const *": _names, "const double *": _dp, "double *": _dp,
                  "const pycoop_model *": ctypes.c_void_p, "pycoop_kernel_eval": ctypes.c_void_p,
                  "const int *": ctypes.POINTER(_i)}
_lock = threading.RLock()
_state = {}
_cache = {}


def package_folder():
    """The folder holding the compiled runtime and the built-in models: this package's own, or —
    when pycoop is imported from a source checkout (say, Python started in its root) — the
    installed copy further down sys.path, provided it was built from this checkout's
    generated/ (same source hash); otherwise a LibraryMismatchError says what to do."""
    if "folder" in _cache:
        return _cache["folder"]
    if (_HERE / "models").is_dir():
        folder = _HERE
    else:
        found = [Path(entry or ".").resolve() / "pycoop" for entry in sys.path]
        found = [f for f in found if f != _HERE and (f / "models").is_dir()]
        if not found:
            raise LibraryMismatchError(f"pycoop is imported from {_HERE}, which holds no compiled library, and "
                                       f"no installed copy was found; {REBUILD}")
        folder = found[0]
        source = _HERE.parent / "generated" / "planar" / "manifest.json"
        installed = folder / "models" / "planar" / "manifest.json"
        if source.exists() and installed.exists():
            want = json.loads(source.read_text())["source_hash"]
            got = json.loads(installed.read_text())["source_hash"]
            if want != got:
                raise LibraryMismatchError(
                    f"pycoop is imported from the source tree {_HERE.parent}, whose generated/ ({want[:12]}) "
                    f"differs from the installed library in {folder} ({got[:12]}); {REBUILD}")
    _cache["folder"] = folder
    return folder


def shared_library(folder, stem):
    """The compiled library ``stem`` (``.so``, ``.dylib`` or ``.dll``) in ``folder``, or a
    LibraryMismatchError naming both."""
    for suffix in _SUFFIXES:
        path = Path(folder) / (stem + suffix)
        if path.exists():
            return path
    raise LibraryMismatchError(f"no compiled library {stem} in {folder}; {REBUILD}")


def runtime_path():
    """Path of the runtime library: $PYCOOP_LIBRARY, or the compiled copy (``package_folder``)."""
    env = os.environ.get("PYCOOP_LIBRARY")
    return Path(env) if env else shared_library(package_folder(), "libpycoop")


# ---- the structs the ABI tables are made of (the only mirrors written out here) ----
class _FieldLayout(ctypes.Structure):
    _fields_ = [("structure", ctypes.c_char_p), ("field", ctypes.c_char_p), ("offset", _l), ("size", _l),
                ("type", ctypes.c_char_p), ("shape", _l * 2)]


class _Constant(ctypes.Structure):
    _fields_ = [("name", ctypes.c_char_p), ("value", _d), ("integer", _i)]


class _StatusInfo(ctypes.Structure):
    _fields_ = [("code", _i), ("name", ctypes.c_char_p), ("message", ctypes.c_char_p)]


_TABLE_STRUCTS = {_FieldLayout: "pycoop_field_layout", _Constant: "pycoop_constant",
                  _StatusInfo: "pycoop_status_info"}
_TABLE_SYMBOLS = {"pycoop_version": (ctypes.c_char_p, []),
                  "pycoop_layout": (ctypes.POINTER(_FieldLayout), [ctypes.POINTER(_i)]),
                  "pycoop_constants": (ctypes.POINTER(_Constant), [ctypes.POINTER(_i)]),
                  "pycoop_statuses": (ctypes.POINTER(_StatusInfo), [ctypes.POINTER(_i)]),
                  "pycoop_status_message": (ctypes.c_char_p, [_i]),
                  "pycoop_kernel_slot_names": (_names, [ctypes.POINTER(_i)])}


def _table(function):
    """The rows of one of the runtime's ``(int *count)`` tables, as a list."""
    count = _i()
    rows = function(ctypes.byref(count))
    return [rows[k] for k in range(count.value)]


def _type_key(c_type):
    """A C type as written in the header's lists, spaces normalised: "const char *const *" ->
    "const char * const *"."""
    return " ".join(c_type.replace("*", " * ").split())


def _layout_rows(lib):
    """{C struct name: [(field, C type, (n1, n2)), ...]} in the runtime's order (each struct after
    the structs it contains), and {(struct, field): (offset, size)} with (struct, "") its sizeof."""
    fields, placed = {}, {}
    for row in _table(lib.pycoop_layout):
        struct, field = row.structure.decode(), row.field.decode()
        placed[(struct, field)] = (row.offset, row.size)
        if field:
            fields.setdefault(struct, []).append((field, row.type.decode(), (row.shape[0], row.shape[1])))
        else:
            fields.setdefault(struct, [])
    return fields, placed


def _build_mirrors(fields, path):
    """{C struct name: ctypes.Structure} built from the runtime's field lists."""
    built = {}
    for struct, rows in fields.items():
        members = []
        for field, c_type, (n1, n2) in rows:
            element = built.get(c_type) or _ELEMENT_TYPES.get(_type_key(c_type))
            if element is None:
                raise LibraryMismatchError(f"{path}: {struct}.{field} has the C type {c_type!r}, which this "
                                           f"package cannot mirror; {REBUILD}")
            if n2:
                element = element * n2
            if n1:
                element = element * n1
            members.append((field, element))
        built[struct] = type(MIRRORS.get(struct, "_" + struct), (ctypes.Structure,),
                             {"_fields_": members, "__doc__": f"ctypes mirror of {struct} (built from the runtime)"})
    return built


def _symbols(m):
    """restype and argtypes of the runtime's public functions, with the built mirrors ``m``."""
    c, pointer = ctypes.c_void_p, ctypes.POINTER
    cp, ctrl, pp = (pointer(m[name]) for name in ("pycoop_controller_params", "pycoop_controller",
                                                    "pycoop_plant_params"))
    return {
        "pycoop_model_check": (_i, [c]),
        "pycoop_model_check_message": (_i, [c, ctypes.c_char_p, ctypes.c_size_t]),
        "pycoop_controller_memory_size": (_l, [c]),
        "pycoop_controller_params_check": (_i, [cp, ctypes.c_char_p, ctypes.c_size_t]),
        "pycoop_plant_params_check": (_i, [pp, ctypes.c_char_p, ctypes.c_size_t]),
        "pycoop_controller_init": (_i, [ctrl, cp, _dp, _l]),
        "pycoop_controller_reset": (_i, [ctrl]),
        "pycoop_controller_step": (_i, [ctrl, _d, _dp, _dp, _dp, _dp]),
        "pycoop_controller_step_checked": (_i, [ctrl, _d, _dp, _i, _dp, _i, _dp, _i, _dp, _i]),
        "pycoop_controller_estimates": (_i, [ctrl, _dp]),
        "pycoop_controller_errors": (_i, [ctrl, _dp, _dp, _dp]),
        "pycoop_plant_eval": (_i, [pp, _d, _dp, _dp, _dp, _dp, _dp, _dp, _dp]),
        "pycoop_plant_advance": (_i, [pp, _d, _d, _dp, _dp, _dp]),
        "pycoop_closure_solve": (_i, [c, _dp, _dp, _dp, _dp, pointer(_i)]),
        "pycoop_closure_follow": (_i, [c, _dp, _dp, _dp, _dp, pointer(_i)]),
        "pycoop_simulate": (_i, [cp, pp, ctrl, _dp, _l, _dp, _dp, _l, pointer(m["pycoop_trace"]), pointer(_l)]),
        "pycoop_reference_at": (_i, [pointer(m["pycoop_reference"]), _i, _d, _dp, _dp, _dp, _dp]),
        "pycoop_wrap_angles": (_i, [_dp, _l]),
        "pycoop_kernel_eval_batch": (_i, [c, _i, _l, pointer(_dp), pointer(_l), pointer(_dp), pointer(_l)]),
        "pycoop_closure_solve_batch": (_i, [c, _dp, _l, _dp, _dp, _dp, _dp, pointer(_l)]),
    }


def _mirror_layout(struct, c_name):
    """{(C struct name, field): (offset, size)} of a ctypes mirror, with (name, "") its sizeof."""
    out = {(c_name, ""): (0, ctypes.sizeof(struct))}
    for name, _ in struct._fields_:
        descriptor = getattr(struct, name)
        out[(c_name, name)] = (descriptor.offset, descriptor.size)
    return out


def check_layout(lib, structs=None):
    """Compare ctypes mirrors (default: every one, ``_C_NAMES``) with the runtime's
    ``pycoop_layout``; raise LibraryMismatchError naming the first struct field whose offset or
    size differs, or that one side lacks."""
    names = _attribute("_C_NAMES")
    library = _layout_rows(lib)[1]
    for struct in (names if structs is None else structs):
        c_name = names[struct]
        mirror = _mirror_layout(struct, c_name)
        theirs = {key: v for key, v in library.items() if key[0] == c_name}
        keys = list(mirror) + [k for k in theirs if k not in mirror]
        for key in sorted(keys, key=lambda k: k[1] == ""):   # fields first, then sizeof
            where = f"{key[0]}.{key[1]}" if key[1] else f"sizeof {key[0]}"
            if key not in theirs:
                raise LibraryMismatchError(f"{where}: the Python mirror has this field, the library "
                                           f"{runtime_path()} does not; {REBUILD}")
            if key not in mirror:
                raise LibraryMismatchError(f"{where}: the library has this field, the Python mirror does not; "
                                           f"{REBUILD}")
            if mirror[key] != theirs[key]:
                raise LibraryMismatchError(
                    f"{where}: the library has offset {theirs[key][0]} and size {theirs[key][1]} bytes, the "
                    f"Python mirror offset {mirror[key][0]} and size {mirror[key][1]}; {REBUILD}")


def _load():
    """Load the runtime and build everything this module describes from its tables."""
    path = runtime_path()
    lib = ctypes.CDLL(str(path))
    for name, (restype, argtypes) in _TABLE_SYMBOLS.items():
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = restype, argtypes
    version = lib.pycoop_version().decode()
    if version != __version__:
        raise LibraryMismatchError(f"{path} is version {version}, the package {__version__}; {REBUILD}")
    fields = _layout_rows(lib)[0]
    built = _build_mirrors(fields, path)
    names = {**{cls: c for c, cls in built.items()}, **_TABLE_STRUCTS}
    for name, (restype, argtypes) in _symbols(built).items():
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = restype, argtypes
    rows = [(s.code, s.name.decode(), s.message.decode()) for s in _table(lib.pycoop_statuses)]
    status = enum.IntEnum("Status", [(name.replace("PYCOOP_", ""), code) for code, name, _ in rows])
    status.__doc__ = "Status codes of the pycoop runtime, read from its table (pycoop_statuses)."
    constants = {c.name.decode(): int(c.value) if c.integer else c.value for c in _table(lib.pycoop_constants)}
    attributes = {MIRRORS[c]: cls for c, cls in built.items() if c in MIRRORS}
    attributes.update(constants)
    attributes.update({"Status": status, "_C_NAMES": names, "_CONSTANTS": constants,
                       "KERNEL_SLOTS": tuple(s.decode() for s in _table(lib.pycoop_kernel_slot_names))})
    _state.update(lib=lib, messages={code: message for code, _, message in rows}, attributes=attributes)
    check_layout(lib)
    return lib


def runtime():
    """The runtime library with its symbols declared and this module's mirrors, constants and
    statuses built from its tables (once)."""
    if "lib" not in _state:
        with _lock:
            if "lib" not in _state:
                try:
                    lib = _load()
                except BaseException:
                    _state.clear()
                    raise
                globals().update(_state["attributes"])
    return _state["lib"]


def _attribute(name):
    runtime()
    return _state["attributes"][name]


def __getattr__(name):
    if name.startswith("__"):
        raise AttributeError(name)
    runtime()
    try:
        return _state["attributes"][name]
    except KeyError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None


def status_message(code):
    """The runtime's one-line message for a status code."""
    runtime()
    return _state["messages"].get(int(code), f"unknown status {int(code)}")


def check_model_table(library):
    """Refuse a model library whose table disagrees with its manifest or with this ABI version."""
    table = _attribute("ModelTable").from_address(library.table) if library.table else None
    where = f"model library {library.path}"
    if table is None:
        raise LibraryMismatchError(f"{where}: {library.prefix}model() returned NULL; {REBUILD}")
    abi_version = _attribute("MODEL_ABI_VERSION")
    if table.abi_version != abi_version:
        raise LibraryMismatchError(f"{where}: model ABI version {table.abi_version}, this runtime reads "
                                   f"{abi_version}; regenerate the model (pycoop generate)")
    m = library.manifest
    dims = ("n_coordinates", "n_carried", "n_joints", "n_arms", "n_force", "n_task")
    got = {"name": table.name.decode(), "prefix": table.prefix.decode(), "source_hash": table.hash.decode(),
           **{key: getattr(table, key) for key in dims}, "n_kin": table.n_kin, "n_theta": table.n_theta}
    want = {"name": m["name"], "prefix": m["prefix"], "source_hash": m["source_hash"], **{key: m[key] for key in dims},
            "n_kin": len(m["kin_names"]), "n_theta": len(m["theta_names"])}
    if table.n_arms == m["n_arms"] and table.n_joints == m["n_joints"]:   # the arrays the table points to
        got["arm_joints"] = list(table.arm_joints[:table.n_arms])
        got["coordinate_joint"] = list(table.coordinate_joint[:table.n_joints])
        want["arm_joints"], want["coordinate_joint"] = list(m["arm_joints"]), list(m["coordinate_joint"])
    for key in want:
        if got[key] != want[key]:
            raise LibraryMismatchError(f"{where}: {key} is {str(got[key])[:16]!r} in the library and "
                                       f"{str(want[key])[:16]!r} in its manifest; regenerate it (pycoop generate)")
    message = ctypes.create_string_buffer(256)
    if runtime().pycoop_model_check_message(library.table, message, len(message)):
        raise LibraryMismatchError(f"{where}: {message.value.decode(errors='replace')}; regenerate the model "
                                   "(pycoop generate)")


def wrap_angles(angles):
    """Angles wrapped to [−π, π] exactly as the C runtime does (IEEE remainder by 2π), a new array."""
    out = np.array(angles, dtype=np.float64, order="C", copy=True)
    runtime().pycoop_wrap_angles(as_pointer(out), out.size)
    return out


def reference_at(reference, n_force, t):
    """(pose, dpose, ddpose, f_d) of a ``Reference`` struct at time t (s), from the runtime: the
    planar ellipse (3 each) and the desired internal wrenches (n_force channels)."""
    pose, dpose, ddpose, fd = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(n_force)
    status = runtime().pycoop_reference_at(ctypes.byref(reference), n_force, float(t), as_pointer(pose),
                                           as_pointer(dpose), as_pointer(ddpose), as_pointer(fd))
    if status:
        raise ValueError(f"reference at t = {t!r}: {status_message(status)}")
    return pose, dpose, ddpose, fd


def params_message(kind, params):
    """(status, message) of ``pycoop_controller_params_check`` (kind "controller") or
    ``pycoop_plant_params_check`` ("plant"): the field and its allowed range, "" when OK."""
    buffer = ctypes.create_string_buffer(512)
    check = getattr(runtime(), f"pycoop_{kind}_params_check")
    status = check(ctypes.byref(params), buffer, len(buffer))
    return status, buffer.value.decode("utf-8", "replace")


def as_pointer(array):
    """Pointer to a float64 C-contiguous numpy array (the caller keeps it alive)."""
    return array.ctypes.data_as(_dp)
