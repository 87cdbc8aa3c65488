"""``pycoop generate [--check] [--root DIR]``: write or check generated/ from symbolic/."""
import sys

__all__ = ["register", "run"]


def register(sub):
    """Add the ``generate`` command to ``sub`` (from ``parser.add_subparsers()``)."""
    p = sub.add_parser("generate", help="regenerate generated/ from symbolic/ (needs CasADi)",
                       description="Regenerate the C kernels in generated/ from symbolic/.")
    p.add_argument("--check", action="store_true",
                   help="do not write; exit 1 and list the files that differ when generated/ is stale")
    p.add_argument("--root", default=None, help="source checkout (default: found from the cwd)")
    p.set_defaults(run=run)


def run(args):
    """Write generated/ (exit 0), or with ``--check`` exit 1 naming the stale files."""
    from .. import generate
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
