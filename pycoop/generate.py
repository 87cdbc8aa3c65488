"""``pycoop generate``: write generated/ from symbolic/ (imports CasADi lazily)."""
import sys
from pathlib import Path

__all__ = ["source_tree", "generate", "check"]


def source_tree(start=None):
    """The pycoop source checkout containing ``start`` (default: cwd), or None."""
    here = Path(start or Path.cwd()).resolve()
    for folder in (here, *here.parents):
        if (folder / "symbolic" / "codegen.py").exists() and (folder / "CMakeLists.txt").exists():
            return folder
    return None


def _codegen(root):
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))
    try:
        from symbolic import codegen
    except ImportError as exc:
        raise RuntimeError(f"pycoop generate needs CasADi: pip install casadi==3.8.2 ({exc})") from exc
    if Path(codegen.__file__).resolve().parent != root / "symbolic":
        raise RuntimeError(f"symbolic/ imported from {codegen.__file__}, not from {root}")
    return codegen


def _root(root):
    root = source_tree() if root is None else Path(root).resolve()
    if root is None:
        raise RuntimeError("run pycoop generate inside a pycoop source checkout (with symbolic/ and "
                           "CMakeLists.txt), or pass --root")
    return root


def generate(root=None):
    """Regenerate ``root/generated``; return the file names written."""
    root = _root(root)
    return _codegen(root).write(root / "generated")


def check(root=None):
    """Names of stale files in ``root/generated`` (empty when current)."""
    root = _root(root)
    return _codegen(root).check(root / "generated")
