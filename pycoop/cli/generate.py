"""``pycoop generate``: write (or check) the built-in model's generated/ from symbolic/, or
generate and compile a model library at user time: a scenario's (``pycoop generate SCENARIO
[--out DIR]``), or the planar model under another prefix (``--out``, ``--name``, ``--prefix``)."""
import sys
import time

from .. import generate, mechanisms
from ..errors import ScenarioError
from ..scenario import load_scenario
from .args import output_folder

__all__ = ["register", "run"]


def register(sub):
    """Add the ``generate`` command to ``sub`` (from ``parser.add_subparsers()``)."""
    p = sub.add_parser("generate", help="generate model C from symbolic/ and compile it (needs CasADi)",
                       description="With SCENARIO (a spatial scenario file): generate its model (two URDF "
                                   "arms and the object) and compile its library into the cache "
                                   "($PYCOOP_CACHE or ~/.cache/pycoop, keyed by the content hash of its joint "
                                   "structure) or --out DIR. Without SCENARIO and --out: regenerate the built-in "
                                   "model's C in a source checkout's generated/planar from its symbolic/. With "
                                   "--out (or --name/--prefix) and no SCENARIO: the planar model under its own "
                                   "symbol prefix, compiled there.")
    p.add_argument("scenario", nargs="?", default=None, help="a spatial scenario file (URDF arms)")
    p.add_argument("--check", action="store_true",
                   help="do not write; exit 1 and list the files that differ when generated/ is stale")
    p.add_argument("--root", default=None, help="source checkout (default: found from the cwd)")
    p.add_argument("--out", default=None, help="folder for a user-time model (default: the cache)")
    p.add_argument("--name", default=None, help="model name of a user-time model (default: planar_<hash>)")
    p.add_argument("--prefix", default=None, help="symbol prefix of a user-time model (default: pycoop_<name>_)")
    p.set_defaults(run=run)


def _user_model(args):
    try:
        if args.out is not None:
            output_folder(args.out)
        folder = generate.generate_model(out=args.out, name=args.name, prefix=args.prefix,
                                         progress=lambda text: print(text, file=sys.stderr))
    except ValueError as exc:
        print(f"pycoop generate: {exc}", file=sys.stderr)
        return 2
    except (ImportError, RuntimeError) as exc:
        print(f"pycoop generate: {exc}", file=sys.stderr)
        return 1
    print(f"wrote and compiled {folder}")
    return 0


def _scenario_model(args):
    try:
        scenario = load_scenario(args.scenario)
        mechanisms.require(scenario, "generated_model", "SCENARIO")   # a built-in model: pycoop info shows it
        if args.out is not None:
            output_folder(args.out)
        start = time.perf_counter()
        library = scenario.mechanism.library_for(scenario, out=args.out, name=args.name, prefix=args.prefix)
    except (ScenarioError, ValueError) as exc:
        print(f"pycoop generate: {exc}", file=sys.stderr)
        return 2
    except (ImportError, RuntimeError) as exc:
        print(f"pycoop generate: {exc}", file=sys.stderr)
        return 1
    print(f"model {library.name} ({library.prefix}) in {library.folder}: {library.path.name}, "
          f"{sum(f['instructions'] for f in library.manifest['functions'])} CasADi instructions, "
          f"{time.perf_counter() - start:.1f} s")
    return 0


def run(args):
    """Write generated/ (exit 0), or with ``--check`` exit 1 naming the stale files; with
    ``--out``/``--name``/``--prefix`` generate and compile a user-time model (exit 0)."""
    if args.scenario is not None:
        return _scenario_model(args)
    if args.out is not None or args.name is not None or args.prefix is not None:
        if args.check:
            print("pycoop generate: --check compares the built-in generated/; it takes no --out/--name/--prefix",
                  file=sys.stderr)
            return 2
        return _user_model(args)
    if args.check:
        stale = generate.check(args.root)
        if stale:
            print("generated/planar is stale; these files differ from what symbolic/ gives: "
                  + ", ".join(stale) + "\nrun `pycoop generate` and rebuild with `pip install .`",
                  file=sys.stderr)
            return 1
        print("generated/planar is current")
        return 0
    for name in generate.generate(args.root):
        print("wrote generated/planar/" + name)
    print("now rebuild the library: pip install .")
    return 0
