"""The benchmarks' C library, libpycoop_bench (cbuild/bench/bench.c), through ctypes.

It holds the timing loops of ``pycoop bench`` and is installed beside the runtime library
(``pycoop._library.runtime_path``), to which it is linked; the runtime is loaded (and checked)
first, so that both share one copy of it. :func:`kernel_c_loop_ns` and :func:`controller_samples`
wrap its two functions and turn a non-zero status into a RuntimeError; :func:`controller` makes
the controller the second one steps.
"""
import ctypes

import numpy as np

from .. import _abi
from .._library import runtime_path, shared_library

__all__ = ["library", "kernel_c_loop_ns", "controller", "controller_samples", "SYMBOLS"]

_dp = ctypes.POINTER(ctypes.c_double)
_i, _l = ctypes.c_int, ctypes.c_long

#: the library's functions: name -> (restype, argtypes)
SYMBOLS = {
    "pycoop_bench_kernel": (_i, [ctypes.c_void_p, _i, ctypes.POINTER(_dp), _i, ctypes.POINTER(_dp), _i, _l, _dp]),
    "pycoop_bench_controller": (_i, [ctypes.POINTER(_abi.Controller), _dp, _dp, _dp, _l, _dp]),
}
_state = {}


def library():
    """libpycoop_bench with its symbols declared (loaded once, after the runtime)."""
    if "lib" not in _state:
        _abi.runtime()
        lib = ctypes.CDLL(str(shared_library(runtime_path().parent, "libpycoop_bench")))
        for name, (restype, argtypes) in SYMBOLS.items():
            fn = getattr(lib, name)
            fn.restype, fn.argtypes = restype, argtypes
        _state["lib"] = lib
    return _state["lib"]


def kernel_c_loop_ns(kernel, iterations, what=None):
    """Mean ns per call of ``kernel`` (a ``pycoop._library.Kernel``, its inputs already in its
    buffers) over ``iterations`` calls looped in C (``pycoop_bench_kernel``)."""
    ns = ctypes.c_double()
    status = library().pycoop_bench_kernel(kernel.table, kernel.slot, kernel._arg, len(kernel._in), kernel._res,
                                           len(kernel._out), int(iterations), ctypes.byref(ns))
    if status:
        raise RuntimeError(f"pycoop_bench_kernel({what or kernel.slot}): {_abi.status_message(status)}")
    return ns.value


def controller(packed):
    """(``pycoop._abi.Controller``, its memory): a controller initialised by the runtime from
    ``packed`` (``pycoop._pack.pack``'s structs); keep the memory alive while it is used."""
    lib = _abi.runtime()
    ctrl = _abi.Controller()
    memory = np.zeros(lib.pycoop_controller_memory_size(packed.library.table))
    status = lib.pycoop_controller_init(ctypes.byref(ctrl), ctypes.byref(packed.controller), _abi.as_pointer(memory),
                                        memory.size)
    if status:
        raise RuntimeError(f"pycoop_controller_init: {_abi.status_message(status)}")
    return ctrl, memory


def controller_samples(ctrl, q, dq, f, count):
    """ns of each of ``count`` controller steps (``pycoop_bench_controller``) of ``ctrl`` (a
    controller from :func:`controller`) at the fixed measurement q, q̇ (2n), f (n_task)."""
    q, dq, f = (np.ascontiguousarray(v, dtype=float) for v in (q, dq, f))
    samples = np.zeros(int(count))
    status = library().pycoop_bench_controller(ctypes.byref(ctrl), _abi.as_pointer(q), _abi.as_pointer(dq),
                                               _abi.as_pointer(f), samples.size, _abi.as_pointer(samples))
    if status:
        raise RuntimeError(f"pycoop_bench_controller: {_abi.status_message(status)}")
    return samples
