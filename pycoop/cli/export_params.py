"""``pycoop export-params SCENARIO --out FILE [--set section.key=value ...]``: the C parameter file."""
from ..params_file import write_params
from .args import add_scenario_arguments, output_file, scenario_from_args

__all__ = ["register", "run"]


def register(sub):
    """Add the ``export-params`` command to ``sub`` (from ``parser.add_subparsers()``)."""
    p = sub.add_parser("export-params", help="write a scenario's C parameter file (for pycoop_rt_loop)",
                       description="Write the controller and plant parameters and the initial state of a "
                                   "scenario as the plain-text file read by the C example loop "
                                   "(cbuild/examples/params_file.h documents the format).")
    add_scenario_arguments(p)
    p.add_argument("--out", required=True, help="parameter file to write")
    p.set_defaults(run=run)


def run(args):
    """Write the parameter file of the scenario (``pycoop.params_file``) to ``args.out``; returns 0."""
    out = output_file(args.out)
    path = write_params(scenario_from_args(args), out)
    print(f"wrote {path}")
    return 0
