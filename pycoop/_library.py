"""Load the compiled library and declare its symbols once (ctypes).

The generated kernels all share CasADi's ABI ``int f(const double **arg, double **res,
int *iw, double *w, int mem)``; their names, inputs and shapes come from the manifest
installed beside the library. Hand-written runtime symbols are declared in ``RUNTIME``.
"""
import ctypes
import json
import os
import sys
from pathlib import Path

import numpy as np

from .errors import LibraryMismatchError

__all__ = ["library", "manifest", "Kernel", "library_path"]

_HERE = Path(__file__).resolve().parent
_DOUBLE_P = ctypes.POINTER(ctypes.c_double)
_INT_P = ctypes.POINTER(ctypes.c_int)
REBUILD = "rebuild it with `pip install .` from the source tree"

# name: (restype, argtypes) of the hand-written C runtime (cbuild/src)
RUNTIME = {
    "pycoop_version": (ctypes.c_char_p, []),
    "pycoop_model_hash": (ctypes.c_char_p, []),
    "pycoop_status_message": (ctypes.c_char_p, [ctypes.c_int]),
}
_extra_tables = []


_LIBRARY_NAMES = ("libpycoop.so", "libpycoop.dylib", "pycoop.dll")
_cache = {}


def _artifacts():
    """The folder holding the compiled library and its manifest: this package's own, or —
    when pycoop is imported from a source checkout (say, Python started in its root) — the
    installed copy further down sys.path, provided it was built from this checkout's
    generated/ (same source hash); otherwise a LibraryMismatchError says what to do."""
    if "artifacts" in _cache:
        return _cache["artifacts"]
    if (_HERE / "_manifest.json").exists():
        folder = _HERE
    else:
        source = _HERE.parent / "generated" / "manifest.json"
        found = [Path(entry or ".").resolve() / "pycoop" for entry in sys.path]
        found = [f for f in found if f != _HERE and (f / "_manifest.json").exists()]
        if not found:
            raise LibraryMismatchError(f"pycoop is imported from {_HERE}, which holds no compiled library, and "
                                       f"no installed copy was found; {REBUILD}")
        folder = found[0]
        if source.exists():
            want = json.loads(source.read_text())["source_hash"]
            got = json.loads((folder / "_manifest.json").read_text())["source_hash"]
            if want != got:
                raise LibraryMismatchError(
                    f"pycoop is imported from the source tree {_HERE.parent}, whose generated/ ({want[:12]}) "
                    f"differs from the installed library in {folder} ({got[:12]}); {REBUILD}")
    _cache["artifacts"] = folder
    return folder


def library_path():
    """Path of the shared library: $PYCOOP_LIBRARY, or the compiled copy (see ``_artifacts``)."""
    env = os.environ.get("PYCOOP_LIBRARY")
    if env:
        return Path(env)
    folder = _artifacts()
    for name in _LIBRARY_NAMES:
        if (folder / name).exists():
            return folder / name
    raise LibraryMismatchError(f"no compiled pycoop library in {folder}; {REBUILD}")


def manifest():
    """The manifest of the generated code the library was built with (dict)."""
    if "manifest" not in _cache:
        _cache["manifest"] = json.loads((_artifacts() / "_manifest.json").read_text())
    return _cache["manifest"]


def register_symbols(table):
    """Add a {name: (restype, argtypes)} table (used by runtime modules)."""
    _extra_tables.append(table)
    if "lib" in _cache:
        _declare(_cache["lib"], table)


def _declare(lib, table):
    for name, (restype, argtypes) in table.items():
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = restype, argtypes


def library():
    """The loaded ctypes library, checked against the manifest."""
    if "lib" not in _cache:
        from . import __version__
        path = library_path()
        lib = ctypes.CDLL(str(path))
        _declare(lib, RUNTIME)
        got = lib.pycoop_model_hash().decode()
        want = manifest()["source_hash"]
        if got != want:
            raise LibraryMismatchError(
                f"{path} was built from generated code {got[:12]}, but this package expects "
                f"{want[:12]}; {REBUILD}")
        version = lib.pycoop_version().decode()
        if version != __version__:
            raise LibraryMismatchError(f"{path} is version {version}, the package {__version__}; {REBUILD}")
        for fn in manifest()["functions"]:
            sym = getattr(lib, fn["name"])
            sym.restype = ctypes.c_int
            sym.argtypes = [ctypes.POINTER(_DOUBLE_P), ctypes.POINTER(_DOUBLE_P), _INT_P, _DOUBLE_P,
                            ctypes.c_int]
        for table in _extra_tables:
            _declare(lib, table)
        _cache["lib"] = lib
    return _cache["lib"]


def _buffer_shape(shape):
    """Vectors (columns) as 1-D arrays, matrices as 2-D."""
    rows, cols = shape
    return (rows,) if cols == 1 else (rows, cols)


class Kernel:
    """One generated function with its own input, output and work buffers.

    ``kernel(*inputs)`` copies the (already checked) inputs into the buffers, calls C and
    returns views of the outputs shaped as in the manifest (column-major, like CasADi).
    Not thread-safe: give each thread its own Model.
    """

    def __init__(self, name):
        spec = next((f for f in manifest()["functions"] if f["name"] == "pycoop_" + name), None)
        if spec is None:
            raise KeyError(f"no generated function pycoop_{name}")
        lib = library()
        self.name = name
        self.input_names = [p["name"] for p in spec["inputs"]]
        self.output_names = [p["name"] for p in spec["outputs"]]
        self._fn = getattr(lib, spec["name"])
        self._in = [np.zeros(_buffer_shape(p["shape"]), order="F") for p in spec["inputs"]]
        self._out = [np.zeros(_buffer_shape(p["shape"]), order="F") for p in spec["outputs"]]
        work = getattr(lib, spec["name"] + "_work")
        work.restype = ctypes.c_int
        work.argtypes = [_INT_P] * 4
        sizes = [ctypes.c_int() for _ in range(4)]
        work(*[ctypes.byref(s) for s in sizes])
        self._iw = np.zeros(max(sizes[2].value, 1), dtype=np.intc)
        self._w = np.zeros(max(sizes[3].value, 1))
        self._arg = (_DOUBLE_P * max(sizes[0].value, len(self._in)))(
            *[a.ctypes.data_as(_DOUBLE_P) for a in self._in])
        self._res = (_DOUBLE_P * max(sizes[1].value, len(self._out)))(
            *[a.ctypes.data_as(_DOUBLE_P) for a in self._out])
        self._iw_p = self._iw.ctypes.data_as(_INT_P)
        self._w_p = self._w.ctypes.data_as(_DOUBLE_P)

    def __call__(self, *inputs):
        for buf, value in zip(self._in, inputs):
            buf[...] = value
        status = self._fn(self._arg, self._res, self._iw_p, self._w_p, 0)
        if status != 0:
            raise RuntimeError(f"pycoop_{self.name} returned status {status}")
        return {name: out.copy(order="C") if out.ndim > 1 else out.copy()
                for name, out in zip(self.output_names, self._out)}
