"""ctypes mirrors of the public C structs in pycoop.h, and their symbol table.

The layouts are checked against ``pycoop_struct_size`` when the library loads.
"""
import ctypes

from . import _library

N, N_KIN, N_THETA, MAX_DELAY = 3, 22, 20, 1024
_d = ctypes.c_double


class Reference(ctypes.Structure):
    _fields_ = [("center", _d * 2), ("radius", _d), ("period", _d), ("orientation", _d),
                ("orientation_amplitude", _d), ("force_offset", _d * N), ("force_amplitude", _d * N),
                ("force_period", _d)]


class Disturbance(ctypes.Structure):
    _fields_ = [("arm_offset", _d * N), ("arm_amplitude", _d * N), ("object_offset", _d * N),
                ("object_amplitude", _d * N), ("period", _d)]


class ControllerParams(ctypes.Structure):
    _fields_ = [("kin", _d * N_KIN), ("theta0", _d * N_THETA), ("adaptation_gain", _d * N_THETA),
                ("lambda_p", _d * N), ("gamma", _d), ("kp", _d * N), ("ki", _d * N),
                ("boundary_layer", _d), ("arm_disturbance_bound", _d * N),
                ("object_disturbance_bound", _d * N), ("period", _d), ("delay_periods", ctypes.c_int),
                ("adaptation_sign", ctypes.c_int), ("reference", Reference)]


class Controller(ctypes.Structure):
    _fields_ = [("p", ControllerParams), ("tick", ctypes.c_long), ("theta_hat", _d * N_THETA),
                ("force_integral", _d * N), ("f_ring", (_d * N) * (MAX_DELAY + 1)),
                ("fd_ring", (_d * N) * (MAX_DELAY + 1)), ("q_d", _d * N), ("dq_d", _d * N),
                ("e_p", _d * N), ("e_v", _d * N), ("f_d", _d * N), ("f_c", _d * N), ("e_f", _d * N),
                ("tau", _d * 2 * N)]


class PlantParams(ctypes.Structure):
    _fields_ = [("kin", _d * N_KIN), ("theta", _d * N_THETA), ("disturbance", Disturbance),
                ("substeps", ctypes.c_int), ("max_speed", _d), ("max_force", _d)]


_P = ctypes.POINTER(_d)


class Trace(ctypes.Structure):
    _fields_ = [(name, _P) for name in ("t", "q", "dq", "q_d", "dq_d", "f", "f_d", "tau", "theta_hat",
                                        "closure")]


STRUCTS = (ControllerParams, Controller, PlantParams, Trace)
_dp = ctypes.POINTER(ctypes.c_double)
SYMBOLS = {
    "pycoop_struct_size": (ctypes.c_long, [ctypes.c_int]),
    "pycoop_controller_init": (ctypes.c_int, [ctypes.POINTER(Controller), ctypes.POINTER(ControllerParams)]),
    "pycoop_controller_reset": (ctypes.c_int, [ctypes.POINTER(Controller)]),
    "pycoop_controller_step": (ctypes.c_int, [ctypes.POINTER(Controller), _d, _dp, _dp, _dp, _dp]),
    "pycoop_controller_step_checked": (ctypes.c_int, [ctypes.POINTER(Controller), _d, _dp, ctypes.c_int, _dp,
                                                      ctypes.c_int, _dp, ctypes.c_int, _dp, ctypes.c_int]),
    "pycoop_controller_estimates": (ctypes.c_int, [ctypes.POINTER(Controller), _dp]),
    "pycoop_controller_errors": (ctypes.c_int, [ctypes.POINTER(Controller), _dp, _dp, _dp]),
    "pycoop_status_message": (ctypes.c_char_p, [ctypes.c_int]),
    "pycoop_plant_eval": (ctypes.c_int, [ctypes.POINTER(PlantParams), _d, _dp, _dp, _dp, _dp, _dp, _dp]),
    "pycoop_plant_advance": (ctypes.c_int, [ctypes.POINTER(PlantParams), _d, _d, _dp, _dp]),
    "pycoop_simulate": (ctypes.c_int, [ctypes.POINTER(ControllerParams), ctypes.POINTER(PlantParams),
                                       ctypes.POINTER(Controller), _dp, ctypes.c_long,
                                       ctypes.POINTER(Trace), ctypes.POINTER(ctypes.c_long)]),
}


def runtime():
    """The library with the runtime symbols declared and the struct layouts checked."""
    lib = _library.library()
    if not getattr(lib, "_pycoop_structs_checked", False):
        _library.register_symbols(SYMBOLS)
        for i, struct in enumerate(STRUCTS):
            size = lib.pycoop_struct_size(i)
            if size != ctypes.sizeof(struct):
                raise _library.LibraryMismatchError(
                    f"struct {struct.__name__}: the library has {size} bytes, the bindings "
                    f"{ctypes.sizeof(struct)}; {_library.REBUILD}")
        lib._pycoop_structs_checked = True
    return lib


def as_pointer(array):
    """Pointer to a float64 C-contiguous numpy array (the caller keeps it alive)."""
    return array.ctypes.data_as(_dp)
