"""The ``pycoop`` command line: generate, info, simulate, margins, sweep, export-params, bench."""
import argparse
import json
import sys

__all__ = ["main"]


def _generate(args):
    from . import generate
    if args.check:
        stale = generate.check(args.root)
        if stale:
            print("generated/ is stale; these files differ from what symbolic/ gives: "
                  + ", ".join(stale) + "\nrun `pycoop generate` and rebuild with `pip install .`",
                  file=sys.stderr)
            return 1
        print("generated/ is current")
        return 0
    for name in generate.generate(args.root):
        print("wrote generated/" + name)
    print("now rebuild the library: pip install .")
    return 0


def _info(args):
    from . import __version__
    from . import _abi
    from ._library import model_library, package_folder, runtime_path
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


def build_parser():
    parser = argparse.ArgumentParser(prog="pycoop", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    gen = sub.add_parser("generate", help="regenerate generated/ from symbolic/ (needs CasADi)",
                         description="Regenerate the C kernels in generated/ from symbolic/.")
    gen.add_argument("--check", action="store_true",
                     help="do not write; exit 1 and list the files that differ when generated/ is stale")
    gen.add_argument("--root", default=None, help="source checkout (default: found from the cwd)")
    gen.set_defaults(run=_generate)
    info = sub.add_parser("info", help="library path, version and manifest summary",
                          description="Show the installed library, include directory and manifest.")
    info.add_argument("--json", action="store_true", help="print one JSON object")
    info.set_defaults(run=_info)
    for module in ("simulate_cli", "margins_cli", "sweep_cli", "bench", "params_file"):
        try:
            mod = __import__(f"pycoop.{module}", fromlist=["register"])
        except ImportError:
            continue
        mod.register(sub)
        if module == "margins_cli":  # its register() may leave the handler to run()
            sub.choices["margins"].set_defaults(run=getattr(mod, "run"))
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    from .errors import LibraryMismatchError, ScenarioError, SimulationDiverged
    try:
        return int(args.run(args) or 0)
    except (ScenarioError, LibraryMismatchError, SimulationDiverged, RuntimeError, ValueError) as exc:
        print(f"pycoop {args.command}: error: {exc}", file=sys.stderr)
        return 2 if isinstance(exc, (ScenarioError, ValueError)) else 1


if __name__ == "__main__":
    sys.exit(main())
