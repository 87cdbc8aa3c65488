"""The C ABI of pycoop.h, described by the runtime itself: struct mirrors, status codes, symbols.

The ctypes mirrors below are checked field by field against the offsets and sizes the
runtime exports (``pycoop_layout``) when it loads: a mismatch is refused naming the struct
and the field. Status codes, names and messages come from the runtime's table
(``pycoop_statuses``) as the IntEnum ``Status``; nothing here hard-codes a status number.
"""
import ctypes
import enum

import numpy as np

from ._library import REBUILD, runtime_path
from .errors import LibraryMismatchError

__all__ = ["MAX_DOF", "MAX_DELAY", "MAX_SUBSTEPS", "MIN_PERIOD", "MAX_PERIOD", "MAX_TICK_GAP", "START_TOLERANCE",
           "MIN_PSEUDO_INERTIA", "MIN_ALIGNMENT", "INT_MIN",
           "INT_MAX", "MODEL_ABI_VERSION", "Reference", "Disturbance", "ControllerParams",
           "Controller", "PlantParams", "Trace", "KernelEntry", "ModelTable", "runtime", "Status",
           "status_message", "check_layout", "check_model_table", "params_message", "as_pointer", "wrap_angles", "reference_at"]

#: pycoop_model.h: PYCOOP_MAX_DOF, PYCOOP_MODEL_ABI_VERSION; pycoop.h: PYCOOP_MAX_DELAY
MAX_DOF, MODEL_ABI_VERSION, MAX_DELAY, MAX_PATH = 6, 4, 1024, 16
#: pycoop.h: PYCOOP_MAX_SUBSTEPS, PYCOOP_MIN_PERIOD, PYCOOP_MAX_PERIOD (tests compare with the runtime's checks)
MAX_SUBSTEPS, MIN_PERIOD, MAX_PERIOD = 1000, 1e-7, 10.0
#: pycoop.h: PYCOOP_MAX_TICK_GAP (periods), PYCOOP_START_TOLERANCE (rad), PYCOOP_MIN_PSEUDO_INERTIA (SI)
MAX_TICK_GAP, START_TOLERANCE, MIN_PSEUDO_INERTIA = 10, 0.5, 1e-9
#: pycoop.h: PYCOOP_MIN_ALIGNMENT, the least cos θ of a solved tip's turn from its target
MIN_ALIGNMENT = 0.0
#: range of a C int (every int field is checked against it before packing)
INT_MIN, INT_MAX = -2 ** 31, 2 ** 31 - 1
_d, _i, _l = ctypes.c_double, ctypes.c_int, ctypes.c_long
_dp = ctypes.POINTER(ctypes.c_double)
_names = ctypes.POINTER(ctypes.c_char_p)


class Reference(ctypes.Structure):
    _fields_ = [("center", _d * 2), ("radius", _d), ("period", _d), ("orientation", _d),
                ("orientation_amplitude", _d), ("force_offset", _d * MAX_DOF), ("force_amplitude", _d * MAX_DOF),
                ("force_period", _d), ("path", _d * MAX_PATH)]


class Disturbance(ctypes.Structure):
    _fields_ = [("arm_offset", _d * MAX_DOF), ("arm_amplitude", _d * MAX_DOF), ("object_offset", _d * MAX_DOF),
                ("object_amplitude", _d * MAX_DOF), ("period", _d)]


class ControllerParams(ctypes.Structure):
    _fields_ = [("model", ctypes.c_void_p), ("kin", _dp), ("theta0", _dp), ("adaptation_gain", _dp),
                ("lambda_p", _d * MAX_DOF), ("gamma", _d), ("kp", _d * MAX_DOF), ("ki", _d * MAX_DOF),
                ("boundary_layer", _d), ("arm_disturbance_bound", _d * MAX_DOF),
                ("object_disturbance_bound", _d * MAX_DOF), ("period", _d), ("delay_periods", _i),
                ("adaptation_sign", _i), ("reference", Reference), ("max_speed", _d), ("max_force", _d),
                ("max_torque", _d * (2 * MAX_DOF)), ("max_position", _d * (2 * MAX_DOF)), ("max_closure", _d),
                ("q_start", _d * MAX_DOF)]


class Controller(ctypes.Structure):
    _fields_ = [("p", ControllerParams), ("tick", _l), ("theta_hat", _dp), ("memory", _dp), ("memory_size", _l),
                ("force_integral", _d * MAX_DOF), ("f_ring", (_d * MAX_DOF) * (MAX_DELAY + 1)),
                ("fd_ring", (_d * MAX_DOF) * (MAX_DELAY + 1)), ("q_d", _d * MAX_DOF), ("dq_d", _d * MAX_DOF),
                ("e_p", _d * MAX_DOF), ("e_v", _d * MAX_DOF), ("f_d", _d * MAX_DOF), ("f_c", _d * MAX_DOF),
                ("e_f", _d * MAX_DOF), ("tau", _d * (2 * MAX_DOF)), ("saturated", _i), ("t", _d),
                ("projected", _i)]


class PlantParams(ctypes.Structure):
    _fields_ = [("model", ctypes.c_void_p), ("kin", _dp), ("theta", _dp), ("disturbance", Disturbance),
                ("substeps", _i), ("max_speed", _d), ("max_force", _d)]


class Trace(ctypes.Structure):
    _fields_ = [(name, _dp) for name in ("t", "q", "dq", "q_d", "dq_d", "f", "f_d", "tau", "theta_hat",
                                         "closure")]


class KernelEntry(ctypes.Structure):
    _fields_ = [("name", ctypes.c_char_p), ("eval", ctypes.c_void_p), ("n_in", _i), ("n_out", _i),
                ("sz_arg", _i), ("sz_res", _i), ("sz_iw", _i), ("sz_w", _i)]


#: kernel slots of pycoop_model.kernels, in order: the mirror's size; checked against the runtime's
#: pycoop_kernel_slot_names() when it loads (and symbolic/codegen.py's SLOTS by the tests)
KERNEL_SLOTS = ("closure", "terms", "regressor", "forward_dynamics", "control_terms", "object_state",
                "energy", "desired", "plant_rhs", "path", "frames")


class ModelTable(ctypes.Structure):
    _fields_ = [("abi_version", _i), ("name", ctypes.c_char_p), ("prefix", ctypes.c_char_p),
                ("hash", ctypes.c_char_p), ("casadi_version", ctypes.c_char_p), ("n_joints", _i), ("n_task", _i),
                ("n_pose", _i), ("n_kin", _i), ("n_theta", _i), ("n_health", _i), ("n_desired_health", _i),
                ("singular_tolerance", _d), ("closure_iterative", _i), ("revolute_mask", _i), ("n_path", _i),
                ("kin_names", _names), ("theta_names", _names),
                ("kernels", KernelEntry * len(KERNEL_SLOTS)), ("kin_fixed", ctypes.POINTER(_d))]


_C_NAMES = {Reference: "pycoop_reference", Disturbance: "pycoop_disturbance",
            ControllerParams: "pycoop_controller_params", Controller: "pycoop_controller",
            PlantParams: "pycoop_plant_params", Trace: "pycoop_trace", KernelEntry: "pycoop_kernel",
            ModelTable: "pycoop_model"}


class _FieldLayout(ctypes.Structure):
    _fields_ = [("structure", ctypes.c_char_p), ("field", ctypes.c_char_p), ("offset", _l), ("size", _l)]


class _StatusInfo(ctypes.Structure):
    _fields_ = [("code", _i), ("name", ctypes.c_char_p), ("message", ctypes.c_char_p)]


_c = ctypes.c_void_p
SYMBOLS = {
    "pycoop_version": (ctypes.c_char_p, []),
    "pycoop_status_message": (ctypes.c_char_p, [_i]),
    "pycoop_statuses": (ctypes.POINTER(_StatusInfo), [ctypes.POINTER(_i)]),
    "pycoop_layout": (ctypes.POINTER(_FieldLayout), [ctypes.POINTER(_i)]),
    "pycoop_model_check": (_i, [_c]),
    "pycoop_kernel_slot_names": (_names, [ctypes.POINTER(_i)]),
    "pycoop_controller_memory_size": (_l, [_c]),
    "pycoop_controller_params_check": (_i, [ctypes.POINTER(ControllerParams), ctypes.c_char_p, ctypes.c_size_t]),
    "pycoop_plant_params_check": (_i, [ctypes.POINTER(PlantParams), ctypes.c_char_p, ctypes.c_size_t]),
    "pycoop_controller_init": (_i, [ctypes.POINTER(Controller), ctypes.POINTER(ControllerParams), _dp, _l]),
    "pycoop_controller_reset": (_i, [ctypes.POINTER(Controller)]),
    "pycoop_controller_step": (_i, [ctypes.POINTER(Controller), _d, _dp, _dp, _dp, _dp]),
    "pycoop_controller_step_checked": (_i, [ctypes.POINTER(Controller), _d, _dp, _i, _dp, _i, _dp, _i, _dp, _i]),
    "pycoop_controller_estimates": (_i, [ctypes.POINTER(Controller), _dp]),
    "pycoop_controller_errors": (_i, [ctypes.POINTER(Controller), _dp, _dp, _dp]),
    "pycoop_plant_eval": (_i, [ctypes.POINTER(PlantParams), _d, _dp, _dp, _dp, _dp, _dp, _dp, _dp]),
    "pycoop_plant_advance": (_i, [ctypes.POINTER(PlantParams), _d, _d, _dp, _dp, _dp]),
    "pycoop_closure_solve": (_i, [_c, _dp, _dp, _dp, _dp, ctypes.POINTER(_i)]),
    "pycoop_closure_follow": (_i, [_c, _dp, _dp, _dp, _dp, ctypes.POINTER(_i)]),
    "pycoop_simulate": (_i, [ctypes.POINTER(ControllerParams), ctypes.POINTER(PlantParams),
                             ctypes.POINTER(Controller), _dp, _l, _dp, _dp, _l, ctypes.POINTER(Trace),
                             ctypes.POINTER(_l)]),
    "pycoop_reference_at": (_i, [ctypes.POINTER(Reference), _i, _d, _dp, _dp, _dp, _dp]),
    "pycoop_wrap_angles": (_i, [_dp, _l]),
    "pycoop_kernel_eval_batch": (_i, [_c, _i, _l, ctypes.POINTER(_dp), ctypes.POINTER(_l), ctypes.POINTER(_dp),
                                      ctypes.POINTER(_l)]),
    "pycoop_closure_solve_batch": (_i, [_c, _dp, _l, _dp, _dp, _dp, _dp, ctypes.POINTER(_l)]),
}
_state = {}


def _mirror_layout(struct, prefix=""):
    """{(C struct name, field): (offset, size)} of a ctypes mirror, with (name, "") its sizeof."""
    out = {(_C_NAMES[struct], ""): (0, ctypes.sizeof(struct))}
    for name, _ in struct._fields_:
        descriptor = getattr(struct, name)
        out[(_C_NAMES[struct], name)] = (descriptor.offset, descriptor.size)
    return out


def check_layout(lib, structs=tuple(_C_NAMES)):
    """Compare the ctypes mirrors with the runtime's ``pycoop_layout``; raise LibraryMismatchError
    naming the first struct field whose offset or size differs, or that one side lacks."""
    count = _i()
    table = lib.pycoop_layout(ctypes.byref(count))
    library = {(table[k].structure.decode(), table[k].field.decode()): (table[k].offset, table[k].size)
               for k in range(count.value)}
    for struct in structs:
        mirror = _mirror_layout(struct)
        theirs = {key: v for key, v in library.items() if key[0] == _C_NAMES[struct]}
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


def _statuses(lib):
    count = _i()
    table = lib.pycoop_statuses(ctypes.byref(count))
    rows = [(table[k].code, table[k].name.decode(), table[k].message.decode()) for k in range(count.value)]
    status = enum.IntEnum("Status", [(name.replace("PYCOOP_", ""), code) for code, name, _ in rows])
    status.__doc__ = "Status codes of the pycoop runtime, read from its table (pycoop_statuses)."
    messages = {code: message for code, _, message in rows}
    return status, messages


def runtime():
    """The runtime library with its symbols declared, its layouts checked and its statuses read."""
    if "lib" not in _state:
        from . import __version__
        path = runtime_path()
        lib = ctypes.CDLL(str(path))
        for name, (restype, argtypes) in SYMBOLS.items():
            fn = getattr(lib, name)
            fn.restype, fn.argtypes = restype, argtypes
        version = lib.pycoop_version().decode()
        if version != __version__:
            raise LibraryMismatchError(f"{path} is version {version}, the package {__version__}; {REBUILD}")
        check_layout(lib)
        count = _i()
        slots = lib.pycoop_kernel_slot_names(ctypes.byref(count))
        if tuple(slots[k].decode() for k in range(count.value)) != KERNEL_SLOTS:
            raise LibraryMismatchError(f"{path}: kernel slots {[slots[k].decode() for k in range(count.value)]}, "
                                       f"the Python mirror {list(KERNEL_SLOTS)}; {REBUILD}")
        _state["status"], _state["messages"] = _statuses(lib)
        _state["lib"] = lib
    return _state["lib"]


def __getattr__(name):
    if name == "Status":
        runtime()
        return _state["status"]
    raise AttributeError(name)


def status_message(code):
    """The runtime's one-line message for a status code."""
    runtime()
    return _state["messages"].get(int(code), f"unknown status {int(code)}")


def check_model_table(library):
    """Refuse a model library whose table disagrees with its manifest or with this ABI version."""
    table = ModelTable.from_address(library.table) if library.table else None
    where = f"model library {library.path}"
    if table is None:
        raise LibraryMismatchError(f"{where}: {library.prefix}model() returned NULL; {REBUILD}")
    if table.abi_version != MODEL_ABI_VERSION:
        raise LibraryMismatchError(f"{where}: model ABI version {table.abi_version}, this package reads "
                                   f"{MODEL_ABI_VERSION}; regenerate the model (pycoop generate)")
    m = library.manifest
    got = {"name": table.name.decode(), "prefix": table.prefix.decode(), "source_hash": table.hash.decode(),
           "n_joints": table.n_joints, "n_task": table.n_task, "n_kin": table.n_kin, "n_theta": table.n_theta}
    want = {"name": m["name"], "prefix": m["prefix"], "source_hash": m["source_hash"], "n_joints": m["n_joints"],
            "n_task": m["n_task"], "n_kin": len(m["kin_names"]), "n_theta": len(m["theta_names"])}
    for key in want:
        if got[key] != want[key]:
            raise LibraryMismatchError(f"{where}: {key} is {str(got[key])[:16]!r} in the library and "
                                       f"{str(want[key])[:16]!r} in its manifest; regenerate it (pycoop generate)")
    if runtime().pycoop_model_check(library.table):
        raise LibraryMismatchError(f"{where}: {status_message(_state['status'].ERR_MODEL)}")


def wrap_angles(angles):
    """Angles wrapped to [−π, π] exactly as the C runtime does (IEEE remainder by 2π), a new array."""
    out = np.array(angles, dtype=np.float64, order="C", copy=True)
    runtime().pycoop_wrap_angles(as_pointer(out), out.size)
    return out


def reference_at(reference, n_task, t):
    """(pose, dpose, ddpose, f_d) of a ``Reference`` struct at time t (s), from the runtime."""
    pose, dpose, ddpose, fd = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(n_task)
    status = runtime().pycoop_reference_at(ctypes.byref(reference), n_task, float(t), as_pointer(pose),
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
