"""Load the compiled libraries: the runtime (libpycoop) and the model libraries (ctypes).

The runtime is one library, generic in the dimensions. Each model (the built-in planar one,
or one generated at user time) is a library of its own whose symbols carry the model's prefix;
it exports ``<prefix>model()``, the table of pycoop_model.h, and sits in a folder beside its
``manifest.json`` (names, shapes, layouts, hash). Several model libraries load in one process.
The generated kernels all share CasADi's ABI ``int f(const double **arg, double **res,
int *iw, double *w, int mem)``; their names, inputs and shapes come from the manifest.
"""
import ctypes
import json
import os
import sys
import threading
from pathlib import Path

import numpy as np

from .errors import LibraryMismatchError

__all__ = ["runtime_path", "package_folder", "builtin_model_folder", "ModelLibrary", "model_library",
           "Kernel", "REBUILD"]

_HERE = Path(__file__).resolve().parent
_DOUBLE_P = ctypes.POINTER(ctypes.c_double)
_INT_P = ctypes.POINTER(ctypes.c_int)
REBUILD = "rebuild it with `pip install .` from the source tree"
_SUFFIXES = (".so", ".dylib", ".dll")
_lock = threading.Lock()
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


def _shared_library(folder, stem):
    for suffix in _SUFFIXES:
        path = Path(folder) / (stem + suffix)
        if path.exists():
            return path
    raise LibraryMismatchError(f"no compiled library {stem} in {folder}; {REBUILD}")


def runtime_path():
    """Path of the runtime library: $PYCOOP_LIBRARY, or the compiled copy (``package_folder``)."""
    env = os.environ.get("PYCOOP_LIBRARY")
    return Path(env) if env else _shared_library(package_folder(), "libpycoop")


def builtin_model_folder(name="planar"):
    """Folder of a built-in model library and its manifest (``pycoop/models/<name>``)."""
    return package_folder() / "models" / name


def _buffer_shape(shape):
    """Vectors (columns) as 1-D arrays, matrices as 2-D."""
    rows, cols = shape
    return (rows,) if cols == 1 else (rows, cols)


class ModelLibrary:
    """One loaded model library: its manifest, its ctypes handle and the address of its table.

    Immutable once loaded; share it between threads. Make kernels (with their own buffers)
    with ``kernel(name)``.
    """

    def __init__(self, folder):
        self.folder = Path(folder).resolve()
        path = self.folder / "manifest.json"
        try:
            self.manifest = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise LibraryMismatchError(f"{path}: no readable model manifest ({exc}); {REBUILD}") from None
        m = self.manifest
        self.name, self.prefix, self.hash = m["name"], m["prefix"], m["source_hash"]
        self.path = _shared_library(self.folder, m["library"])
        self.cdll = ctypes.CDLL(str(self.path))
        table = getattr(self.cdll, self.prefix + "model")
        table.restype, table.argtypes = ctypes.c_void_p, []
        self.table = table()
        from . import _abi
        _abi.check_model_table(self)
        self.functions = {f["name"][len(self.prefix):]: f for f in m["functions"]}
        for spec in m["functions"]:
            sym = getattr(self.cdll, spec["name"])
            sym.restype = ctypes.c_int
            sym.argtypes = [ctypes.POINTER(_DOUBLE_P), ctypes.POINTER(_DOUBLE_P), _INT_P, _DOUBLE_P, ctypes.c_int]
            work = getattr(self.cdll, spec["name"] + "_work")
            work.restype, work.argtypes = ctypes.c_int, [_INT_P] * 4

    def kernel(self, name):
        """A ``Kernel`` (own buffers) for the generated function ``<prefix><name>``."""
        return Kernel(self, name)

    def __repr__(self):
        return f"ModelLibrary({self.name!r}, prefix={self.prefix!r}, {self.path})"


def model_library(folder=None):
    """The ModelLibrary of ``folder`` (default: the built-in planar model), loaded once."""
    folder = Path(folder).resolve() if folder is not None else builtin_model_folder("planar")
    with _lock:
        if folder not in _cache:
            _cache[folder] = ModelLibrary(folder)
        return _cache[folder]


class Kernel:
    """One generated function of a model library with its own input, output and work buffers.

    ``kernel(*inputs)`` copies the (already checked) inputs into the buffers, calls C and
    returns copies of the outputs shaped as in the manifest (column-major, like CasADi).
    Not thread-safe: a kernel belongs to one ``Data``.
    """

    def __init__(self, library, name):
        spec = library.functions.get(name)
        if spec is None:
            raise KeyError(f"model {library.name!r} has no generated function {library.prefix}{name}")
        self.name = name
        self.input_names = [p["name"] for p in spec["inputs"]]
        self.output_names = [p["name"] for p in spec["outputs"]]
        self._fn = getattr(library.cdll, spec["name"])
        self._in = [np.zeros(_buffer_shape(p["shape"]), order="F") for p in spec["inputs"]]
        self._out = [np.zeros(_buffer_shape(p["shape"]), order="F") for p in spec["outputs"]]
        sizes = [ctypes.c_int() for _ in range(4)]
        getattr(library.cdll, spec["name"] + "_work")(*[ctypes.byref(s) for s in sizes])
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
            raise RuntimeError(f"{self.name} returned status {status}")
        return {name: out.copy(order="C") if out.ndim > 1 else out.copy()
                for name, out in zip(self.output_names, self._out)}
