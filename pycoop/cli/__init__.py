"""The pycoop command line: generate, info, check, place, simulate, view, margins, sweep, export-params, bench,
identify.

One module per command, each with ``register(subparsers)`` (adds its parser, whose defaults
carry ``run``) and ``run(args)`` (returns the exit code); ``args`` holds what the commands
driven by a scenario share (SCENARIO and ``--set``). The entry point is :func:`main`
(``pycoop = "pycoop.cli:main"``); ``python -m pycoop.cli`` runs it too.
"""
import argparse
import sys

from ..errors import LibraryMismatchError, ScenarioError, SimulationDiverged
from . import bench, check, export_params, generate, identify, info, margins, place, simulate, sweep, view

__all__ = ["main", "build_parser", "DESCRIPTION"]

DESCRIPTION = ("The pycoop command line: generate, info, check, place, simulate, view, margins, sweep, "
               "export-params, bench, identify.")


def build_parser():
    """The ``pycoop`` parser with every command (in the order ``--help`` lists them)."""
    parser = argparse.ArgumentParser(prog="pycoop", description=DESCRIPTION)
    sub = parser.add_subparsers(dest="command", required=True)
    for command in (generate, info, check, place, simulate, view, margins, sweep, bench, export_params, identify):
        command.register(sub)
    return parser


def main(argv=None):
    """Run ``pycoop`` with ``argv`` (default ``sys.argv[1:]``); returns the exit code.

    A bad scenario, override or argument exits 2, a run that fails (a diverged simulation,
    a library that does not match, a file that cannot be written) exits 1; the message starts
    ``pycoop COMMAND: error:``.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except (ScenarioError, LibraryMismatchError, SimulationDiverged, RuntimeError, ValueError, OSError) as exc:
        print(f"pycoop {args.command}: error: {exc}", file=sys.stderr)
        return 2 if isinstance(exc, (ScenarioError, ValueError)) else 1
