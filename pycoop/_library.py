"""Load the compiled libraries: the runtime (libpycoop) and the model libraries (ctypes).

The runtime is one library, generic in the dimensions. Each model (the built-in planar one,
or one generated at user time) is a library of its own whose symbols carry the model's prefix;
it exports ``<prefix>model()``, the table of pycoop_model.h, and sits in a folder beside its
``manifest.json`` (names, shapes, layouts, hash). Several model libraries load in one process.
The generated kernels all share CasADi's ABI ``int f(const double **arg, double **res,
int *iw, double *w, int mem)``; their names, inputs and shapes come from the manifest.

A kernel is called through the CPython binding ``pycoop._binding`` (built with the wheel from
cbuild/python) when it imports: it calls through the model table's function pointers, uses
inputs in place and checks health and finiteness in C (about 1 µs a call where ctypes takes
3–6 µs); without it, through ctypes, with the same results bit for bit. Many states go to C in
one call through the runtime's ``pycoop_kernel_eval_batch`` (``Kernel.batch``).
"""
import ctypes
import functools
import hashlib
import json
import os
import re
import threading
from pathlib import Path

import numpy as np

from . import _abi
from ._abi import REBUILD, package_folder, runtime_path, shared_library
from .errors import LibraryMismatchError

__all__ = ["runtime_path", "package_folder", "builtin_model_folder", "ModelLibrary", "model_library",
           "shared_library", "read_manifest", "check_prefix", "library_digest", "check_library_file", "Kernel", "REBUILD", "binding",
           "use_binding", "closure_solver", "VERDICT_OK", "VERDICT_UNHEALTHY", "VERDICT_NONFINITE", "VERDICT_INPUT"]

_DOUBLE_P = ctypes.POINTER(ctypes.c_double)
_INT_P = ctypes.POINTER(ctypes.c_int)
_lock = threading.Lock()
_cache = {}
#: verdicts of ``Kernel.checked``: healthy and finite; a health entry below the tolerance (or not
#: finite); healthy but another output not finite; an input not usable as is (its index follows)
VERDICT_OK, VERDICT_UNHEALTHY, VERDICT_NONFINITE, VERDICT_INPUT = 0, 1, 2, 3
_binding_state = {"enabled": True}


def binding():
    """The CPython binding module ``pycoop._binding``, or None where it is not built (or is
    switched off by ``use_binding(False)`` or $PYCOOP_NO_BINDING=1): kernels then go through ctypes."""
    if not _binding_state["enabled"] or os.environ.get("PYCOOP_NO_BINDING") == "1":
        return None
    if "module" not in _binding_state:
        module = _import_binding()
        if module is not None and module.MODEL_ABI_VERSION != _abi.MODEL_ABI_VERSION:
            raise LibraryMismatchError(f"{module.__file__}: built for model ABI {module.MODEL_ABI_VERSION}; "
                                       f"{REBUILD}")
        _binding_state["module"] = module
    return _binding_state["module"]


def _import_binding():
    """``pycoop._binding`` from the folder of the compiled libraries (``package_folder``: this
    package, or the installed copy when pycoop is imported from a source checkout), or None."""
    import importlib.machinery
    import importlib.util
    folder = package_folder()
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        path = folder / ("_binding" + suffix)
        if path.exists():
            spec = importlib.util.spec_from_file_location(__package__ + "._binding", path)
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
            return module
    return None


def closure_solver(name="pycoop_closure_solve"):
    """``f(table, kin, q, qc, residual) -> (status, iterations)``: the runtime's
    ``pycoop_closure_solve`` (or ``name``: ``pycoop_closure_follow``, of the same signature)
    called through the binding (its address taken from the loaded runtime), or None without the
    binding (callers then use ctypes)."""
    module = binding()
    if module is None:
        return None
    if name not in _binding_state:
        address = ctypes.cast(getattr(_abi.runtime(), name), ctypes.c_void_p).value
        _binding_state[name] = functools.partial(module.closure_solve, address)
    return _binding_state[name]


def use_binding(enabled):
    """Switch the CPython binding on or off for kernels made from now on (``Kernel``); returns
    the previous setting. Off, kernels are called through ctypes (the benchmark compares both)."""
    previous = _binding_state["enabled"]
    _binding_state["enabled"] = bool(enabled)
    return previous


def builtin_model_folder(name="planar"):
    """Folder of a built-in model library and its manifest (``pycoop/models/<name>``)."""
    return package_folder() / "models" / name


def _buffer_shape(shape):
    """Vectors (columns) as 1-D arrays, matrices as 2-D."""
    rows, cols = shape
    return (rows,) if cols == 1 else (rows, cols)


_PREFIX = re.compile(r"[a-z][a-z0-9_]{0,40}_")


def check_prefix(prefix):
    """Raise ValueError unless ``prefix`` is a C identifier prefix ending in '_' (lower case)."""
    if not isinstance(prefix, str) or not _PREFIX.fullmatch(prefix):
        raise ValueError(f"prefix: expected lower-case letters, digits and '_', starting with a letter and "
                         f"ending with '_' (at most 42 characters), got {prefix!r}")


#: keys of a model manifest this module reads, and their JSON types
_MANIFEST_KEYS = {"name": str, "prefix": str, "source_hash": str, "library": str, "n_coordinates": int, "n_carried": int,
                  "n_joints": int, "n_arms": int, "arm_joints": list, "coordinate_joint": list, "n_force": int,
                  "n_task": int,
                  "singular_tolerance": (int, float), "kin_names": list, "theta_names": list, "functions": list}


def read_manifest(path):
    """A model folder's ``manifest.json`` as a dict, refused (LibraryMismatchError naming the
    file and the key) unless it is a JSON object with the keys a library is loaded by: its
    ``library`` named ``lib<prefix>`` and each function with its inputs and outputs (name, [rows,
    cols])."""
    path = Path(path)

    def fail(what):
        raise LibraryMismatchError(f"{path}: {what}; regenerate the model (pycoop generate), or {REBUILD}")

    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        fail(f"no readable model manifest ({exc})")
    try:
        m = json.loads(text)
    except ValueError as exc:
        fail(f"not valid JSON ({exc})")
    if not isinstance(m, dict):
        fail(f"expected a JSON object (the model manifest), got a JSON {type(m).__name__}")
    for key, kind in _MANIFEST_KEYS.items():
        if key not in m:
            fail(f"no key {key!r}")
        if not isinstance(m[key], kind) or isinstance(m[key], bool):
            fail(f"key {key!r}: expected {getattr(kind, '__name__', 'a number')}, got {str(m[key])[:40]!r}")
    try:
        check_prefix(m["prefix"])
    except ValueError as exc:
        fail(str(exc))
    if m["library"] != "lib" + m["prefix"].rstrip("_"):
        fail(f"key 'library': expected 'lib' and the prefix without its last '_', got {m['library'][:60]!r}")
    for i, spec in enumerate(m["functions"]):
        where = f"functions[{i}]"
        if not (isinstance(spec, dict) and isinstance(spec.get("name"), str) and spec["name"].startswith(m["prefix"])):
            fail(f"{where}: expected an object whose 'name' starts with the prefix {m['prefix']!r}")
        for kind in ("inputs", "outputs"):
            ports = spec.get(kind)
            if not isinstance(ports, list) or not all(
                    isinstance(port, dict) and isinstance(port.get("name"), str) and isinstance(port.get("shape"), list)
                    and len(port["shape"]) == 2 and all(type(n) is int and n >= 0 for n in port["shape"])
                    for port in ports):
                fail(f"{where} ({spec['name']}) {kind}: expected a list of {{name, shape: [rows, cols]}}")
    return m


def library_digest(path):
    """(size in bytes, SHA-256 hex) of a file, read in blocks."""
    digest = hashlib.sha256()
    size = 0
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
            size += len(block)
    return size, digest.hexdigest()


def check_library_file(manifest, path):
    """Refuse (LibraryMismatchError naming the file) a library whose size or SHA-256 differs from
    what its manifest records (``library_size``, ``library_sha256``: written when it was compiled
    at user time; the built-in models, compiled by the package's build, record none). Checked
    before the library is loaded: a truncated library would crash the process when mapped."""
    want_size, want_sha = manifest.get("library_size"), manifest.get("library_sha256")
    if want_size is None and want_sha is None:
        return
    try:
        size, sha = library_digest(path)
    except OSError as exc:
        raise LibraryMismatchError(f"{path}: cannot be read ({exc.strerror or exc}); regenerate the model "
                                   f"(pycoop generate)") from None
    if size != want_size:
        raise LibraryMismatchError(f"{path}: {size} bytes, its manifest records {want_size} (truncated or "
                                   f"replaced); regenerate the model (pycoop generate)")
    if sha != want_sha:
        raise LibraryMismatchError(f"{path}: SHA-256 {sha[:16]}..., its manifest records {str(want_sha)[:16]}... "
                                   f"(the file was changed); regenerate the model (pycoop generate)")


def _check_ports(library, spec):
    """Refuse a manifest function whose inputs or outputs (count, names, shapes) differ from the
    compiled kernel's own (CasADi's ``<f>_n_in``, ``<f>_name_in``, ``<f>_sparsity_in`` and the
    same for outputs): the shapes size the buffers the kernel writes into. Every pycoop kernel
    port is dense (CasADi's compact sparsity [rows, cols, 1])."""
    sym = spec["name"]
    for kind in ("in", "out"):
        ports = spec[kind + "puts"]
        count = getattr(library.cdll, f"{sym}_n_{kind}")
        count.restype, count.argtypes = ctypes.c_int, []
        name_of = getattr(library.cdll, f"{sym}_name_{kind}")
        name_of.restype, name_of.argtypes = ctypes.c_char_p, [ctypes.c_int]
        sparsity = getattr(library.cdll, f"{sym}_sparsity_{kind}")
        sparsity.restype, sparsity.argtypes = _INT_P, [ctypes.c_int]
        where = f"{library.folder / 'manifest.json'}: {sym}"
        if count() != len(ports):
            raise LibraryMismatchError(f"{where}: {len(ports)} {kind}puts in the manifest, {count()} in "
                                       f"{library.path}; regenerate the model (pycoop generate)")
        for i, port in enumerate(ports):
            sp = sparsity(i)
            name = (name_of(i) or b"").decode("utf-8", "replace")
            got, dense = ([sp[0], sp[1]], sp[2] == 1) if sp else (None, False)
            if name != port["name"] or got != port["shape"] or not dense:
                raise LibraryMismatchError(
                    f"{where} {kind}put {i}: {port['name']!r} of shape {port['shape']} in the manifest, "
                    f"{name!r} of shape {got}{'' if dense else ' (not dense)'} in {library.path}; "
                    f"regenerate the model (pycoop generate)")


class ModelLibrary:
    """One loaded model library: its manifest, its ctypes handle and the address of its table.

    Immutable once loaded; share it between threads. Make kernels (with their own buffers)
    with ``kernel(name)``.
    """

    def __init__(self, folder):
        self.folder = Path(folder).resolve()
        self.manifest = m = read_manifest(self.folder / "manifest.json")
        self.name, self.prefix, self.hash = m["name"], m["prefix"], m["source_hash"]
        self.path = shared_library(self.folder, m["library"])
        check_library_file(m, self.path)
        try:
            self.cdll = ctypes.CDLL(str(self.path))
            table = getattr(self.cdll, self.prefix + "model")
        except (OSError, AttributeError) as exc:
            raise LibraryMismatchError(f"{self.path}: not a loadable model library ({exc}); regenerate the model "
                                       f"(pycoop generate), or {REBUILD}") from None
        table.restype, table.argtypes = ctypes.c_void_p, []
        self.table = table()
        _abi.check_model_table(self)
        self.functions = {f["name"][len(self.prefix):]: f for f in m["functions"]}
        for spec in m["functions"]:
            try:
                sym = getattr(self.cdll, spec["name"])
                work = getattr(self.cdll, spec["name"] + "_work")
            except AttributeError:
                raise LibraryMismatchError(f"{self.folder / 'manifest.json'}: function {spec['name']!r} is not in "
                                           f"{self.path}; regenerate the model (pycoop generate)") from None
            sym.restype = ctypes.c_int
            sym.argtypes = [ctypes.POINTER(_DOUBLE_P), ctypes.POINTER(_DOUBLE_P), _INT_P, _DOUBLE_P, ctypes.c_int]
            work.restype, work.argtypes = ctypes.c_int, [_INT_P] * 4
            _check_ports(self, spec)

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

    ``kernel(*inputs)`` calls C on the (already checked) inputs and returns new arrays of the
    outputs shaped as in the manifest (vectors 1-D, matrices C-ordered). ``checked(inputs)``
    also judges the result (health, finiteness; see the ``VERDICT_`` constants) and refuses an
    input it cannot use as is; ``batch(inputs, k)`` evaluates k states in one C call.
    Not thread-safe: a kernel belongs to one ``Data``.
    """

    def __init__(self, library, name):
        spec = library.functions.get(name)
        if spec is None:
            raise KeyError(f"model {library.name!r} has no generated function {library.prefix}{name}")
        self.name = name
        self.slot = _abi.KERNEL_SLOTS.index(name)
        self.table = library.table
        self.input_names = [p["name"] for p in spec["inputs"]]
        self.output_names = [p["name"] for p in spec["outputs"]]
        self.input_shapes = [tuple(p["shape"]) for p in spec["inputs"]]
        self.output_shapes = [tuple(p["shape"]) for p in spec["outputs"]]
        self._health = self.output_names.index("health") if "health" in self.output_names else -1
        self._tolerance = float(library.manifest["singular_tolerance"])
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
        module = binding()
        self._fast = None if module is None else module.Kernel(
            self.table, self.slot, tuple(self.input_shapes), tuple(self.output_shapes), tuple(self.output_names),
            self._health, self._tolerance)
        self.via = "ctypes" if self._fast is None else "binding"
        if self._fast is not None:
            self.checked = self._fast.checked   # the same contract, one Python frame fewer

    def __call__(self, *inputs):
        if self._fast is not None:
            out = self._fast.call(inputs)
            if type(out) is dict:
                return out
        return self._ctypes_call(inputs)

    def _ctypes_call(self, inputs):
        for buf, value in zip(self._in, inputs):
            buf[...] = value
        status = self._fn(self._arg, self._res, self._iw_p, self._w_p, 0)
        if status != 0:
            raise RuntimeError(f"{self.name} returned status {status}")
        return {name: out.copy(order="C") if out.ndim > 1 else out.copy()
                for name, out in zip(self.output_names, self._out)}

    def checked(self, inputs, outputs=True):
        """(verdict, outputs) at ``inputs`` (a tuple in the manifest's order).

        ``VERDICT_OK`` with the outputs (dict) but the health output (None where ``outputs`` is
        false: the caller only asks whether the state is healthy), ``VERDICT_UNHEALTHY`` or
        ``VERDICT_NONFINITE`` with every output, or ``(VERDICT_INPUT, i)`` where input i is not a
        finite float64 array of its size (the caller converts it, or raises naming it)."""
        if self._fast is not None:
            return self._fast.checked(inputs, outputs)
        for i, (value, shape) in enumerate(zip(inputs, self.input_shapes)):
            if not (type(value) is np.ndarray and value.dtype == np.float64 and value.shape == _buffer_shape(shape)
                    and (shape[1] == 1 or value.flags.f_contiguous) and np.isfinite(value).all()):
                return VERDICT_INPUT, i
        out = self._ctypes_call(inputs)
        verdict = self._verdict(out)
        if verdict == VERDICT_OK:
            if not outputs:
                return verdict, None
            out.pop("health", None)
        return verdict, out

    def _verdict(self, out):
        if self._health >= 0:
            health = out[self.output_names[self._health]]
            if not (np.all(health >= self._tolerance) and np.all(np.isfinite(health))):
                return VERDICT_UNHEALTHY
        others = (v for name, v in out.items() if name != "health")
        return VERDICT_OK if all(np.isfinite(v).all() for v in others) else VERDICT_NONFINITE

    def batch(self, inputs, k):
        """The outputs (dict) at k states in one C call (``pycoop_kernel_eval_batch``).

        Parameters
        ----------
        inputs : sequence of ndarray
            In the manifest's order, each C-contiguous float64 (already checked): of shape
            (k, size) for one value per state, or (size,) for one value shared by every state
            (kin, Θ).
        k : int
            States, >= 0.

        Returns
        -------
        dict
            Each output with a leading dimension k: (k, rows) for vectors, (k, rows, cols) for
            matrices — a transposed view of each state's column-major block as the kernel wrote
            it (no copy); equal bit for bit to k single calls.
        """
        k = int(k)
        pointers, strides = [], []
        for name, value, (rows, cols) in zip(self.input_names, inputs, self.input_shapes):
            size = rows * cols
            if not (value.flags.c_contiguous and value.dtype == np.float64 and
                    (value.shape == (size,) or value.shape == (k, size))):
                raise ValueError(f"{self.name} input {name}: expected a C-contiguous float64 array of shape "
                                 f"({size},) or ({k}, {size}), got {value.dtype} {value.shape}")
            pointers.append(value.ctypes.data_as(_DOUBLE_P))
            strides.append(size if value.ndim == 2 else 0)
        outputs = [np.empty((k, cols, rows)) for rows, cols in self.output_shapes]
        status = _abi.runtime().pycoop_kernel_eval_batch(
            self.table, self.slot, k, (_DOUBLE_P * len(pointers))(*pointers), (ctypes.c_long * len(strides))(*strides),
            (_DOUBLE_P * len(outputs))(*[o.ctypes.data_as(_DOUBLE_P) for o in outputs]),
            (ctypes.c_long * len(outputs))(*[o[0].size if k else 0 for o in outputs]))
        if status:
            raise RuntimeError(f"{self.name} at {k} states: {_abi.status_message(status)} (status {status})")
        return {name: o[:, 0, :] if o.shape[1] == 1 else o.transpose(0, 2, 1)
                for name, o in zip(self.output_names, outputs)}
