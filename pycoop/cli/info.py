"""``pycoop info [--json]``: the installed library, its include directory and manifest."""
import json

from .. import __version__, _abi
from .._library import model_library, package_folder, runtime_path

__all__ = ["register", "run"]


def register(sub):
    """Add the ``info`` command to ``sub`` (from ``parser.add_subparsers()``)."""
    p = sub.add_parser("info", help="library path, version and manifest summary",
                       description="Show the installed library, include directory and manifest.")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run)


def run(args):
    """Print version, runtime library, include directory, the built-in model and its kernels' sizes."""
    _abi.runtime()
    model = model_library()
    info = {
        "version": __version__,
        "library": str(runtime_path()),
        "include_dir": str(package_folder() / "include"),
        "example_loop": str(package_folder() / "bin" / "pycoop_rt_loop"),
        "model": model.name,
        "model_library": str(model.path),
        "model_prefix": model.prefix,
        "model_hash": model.hash,
        "casadi_version": model.manifest["casadi_version"],
        "functions": {f["name"]: f["instructions"] for f in model.manifest["functions"]},
    }
    if args.json:
        print(json.dumps(info, indent=2))
    else:
        for key, value in info.items():
            if key == "functions":
                print("functions (CasADi instructions):")
                for name, count in value.items():
                    print(f"  {name:32s} {count}")
            else:
                print(f"{key:15s} {value}")
    return 0
