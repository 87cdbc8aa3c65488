"""``pycoop generate``: write a model's generated C from symbolic/ (imports CasADi lazily).

Two uses:
- the built-in planar model in a source checkout: ``generate()`` rewrites ``generated/planar``
  from the checkout's own ``symbolic/`` (``check()`` compares without writing);
- a model at user time: ``generate_model(out=None, prefix=...)`` writes a model folder into the
  cache (``pycoop.build.cache_folder``) or ``out`` and compiles its library there.
"""
import importlib
import importlib.util
import sys
from pathlib import Path

from . import build, model_cache

__all__ = ["source_tree", "symbolic_package", "symbolic_module", "description_hash", "generate", "check",
           "generate_model", "write_model", "CASADI_HINT"]

CASADI_HINT = 'pip install "pycoop[generate]"'
_SOURCE_PACKAGE = "_pycoop_symbolic_source"


def source_tree(start=None):
    """The pycoop source checkout containing ``start`` (default: cwd), or None."""
    here = Path(start or Path.cwd()).resolve()
    for folder in (here, *here.parents):
        if (folder / "symbolic" / "codegen.py").exists() and (folder / "CMakeLists.txt").exists():
            return folder
    return None


def symbolic_package(root=None):
    """The symbolic package (CasADi): a checkout's ``root/symbolic`` loaded from its files (not
    through sys.path), or the copy installed with pycoop (``pycoop.symbolic``). Its modules
    ``codegen`` and ``kernels`` are attributes of the returned namespace."""
    try:
        import casadi  # noqa: F401
    except ImportError as exc:
        raise ImportError(f"pycoop generate needs CasADi: {CASADI_HINT} ({exc})") from exc
    package = _package(root)
    package.codegen = importlib.import_module(package.__name__ + ".codegen")
    package.kernels = importlib.import_module(package.__name__ + ".kernels")
    return package


def symbolic_module(name, root=None):
    """One module of the symbolic package that needs no CasADi (e.g. ``hashing``)."""
    return importlib.import_module(_package(root).__name__ + "." + name)


def description_hash(description):
    """The content hash of a model description (symbolic/hashing.py, which needs no CasADi)."""
    return symbolic_module("hashing").source_hash(description)


def _package(root):
    if root is None and importlib.util.find_spec("pycoop.symbolic") is None:
        # pycoop imported from a source checkout: its symbolic/ sits beside pycoop/
        checkout = Path(__file__).resolve().parents[1]
        if (checkout / "symbolic" / "codegen.py").exists():
            root = checkout
    if root is None:
        name = "pycoop.symbolic"
    else:
        init = Path(root) / "symbolic" / "__init__.py"
        name = _SOURCE_PACKAGE
        loaded = sys.modules.get(name)
        if loaded is None or Path(loaded.__file__).resolve() != init.resolve():
            for key in [k for k in sys.modules if k == name or k.startswith(name + ".")]:
                del sys.modules[key]
            spec = importlib.util.spec_from_file_location(name, init, submodule_search_locations=[str(init.parent)])
            module = importlib.util.module_from_spec(spec)
            sys.modules[name] = module
            spec.loader.exec_module(module)
    return importlib.import_module(name)


def _root(root):
    root = source_tree() if root is None else Path(root).resolve()
    if root is None:
        raise RuntimeError("run pycoop generate inside a pycoop source checkout (with symbolic/ and "
                           "CMakeLists.txt), or pass --root")
    return root


def generate(root=None):
    """Regenerate the built-in model in ``root/generated/planar``; return the file names written."""
    root = _root(root)
    return symbolic_package(root).codegen.write(root / "generated" / "planar")


def check(root=None):
    """Names of stale files in ``root/generated/planar`` (empty when current)."""
    root = _root(root)
    return symbolic_package(root).codegen.check(root / "generated" / "planar")


PLANAR_DESCRIPTION = {"kind": "planar", "n_joints": 3, "task_dim": 3}


def _names(description, name, prefix):
    """(description, digest, name, prefix) of a user-time model, defaults filled in, the prefix checked."""
    description = PLANAR_DESCRIPTION if description is None else description
    digest = description_hash(description)
    name = name or f"{description['kind']}_{digest[:10]}"
    prefix = prefix or f"pycoop_{name}_"
    build.check_prefix(prefix)
    return description, digest, name, prefix


def generate_model(out=None, name=None, prefix=None, description=None, compile=True, progress=None):
    """Generate a model under its own prefix into ``out`` (default: the cache folder of its
    content hash) and compile its library there; return the folder (absolute).

    ``description`` is a spatial model's (``pycoop.mechanisms.spatial.description``) or None for the planar
    model; ``name`` defaults to ``"<kind>_" + hash[:10]``, ``prefix`` to ``"pycoop_<name>_"``.
    The folder is written whole or not at all, one process at a time (``pycoop.model_cache``).
    """
    description, digest, name, prefix = _names(description, name, prefix)
    folder = Path(out) if out is not None else build.cache_folder(digest, prefix)
    return model_cache.build(folder, lambda tmp: write_model(tmp, name, prefix, description, compile, progress,
                                                              shown=folder), say=progress)


def write_model(folder, name, prefix, description, compile=True, progress=None, shown=None):
    """Write a model's files into ``folder`` as it is and compile its library there (no lock:
    ``pycoop.model_cache.build`` calls this on its temporary folder; ``shown``: the folder named
    in progress messages)."""
    shown = shown or folder
    codegen = symbolic_package().codegen
    if progress:
        progress(f"generating model {name!r} (prefix {prefix}) into {shown}")
    codegen.write(folder, name=name, prefix=prefix, description=description)
    if compile:
        if progress:
            progress(f"compiling {Path(shown) / ('lib' + prefix.rstrip('_'))}")
        build.compile_model(folder)
    return folder
