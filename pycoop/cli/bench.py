"""``pycoop bench [--json] [--repeats N] [--no-spatial] [--plot DIR]``: the speed figures, as a table or
one JSON object; the spatial figures (two UR5s, beside MuJoCo) under ``"spatial"``; the work–precision
table under ``"work_precision"`` (``--plot DIR`` also writes DIR/work_precision.png)."""
import sys
import json

__all__ = ["register", "run"]


def register(sub):
    """Add the ``bench`` command to ``sub`` (from ``parser.add_subparsers()``)."""
    p = sub.add_parser("bench", help="benchmark kernels, controller step and closed loop against baselines",
                       description="Measure the generated kernels, the controller step and the closed loop, "
                                   "with the baselines, in one run (medians).")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--repeats", type=int, default=7, help="repeats per figure (median taken), default 7")
    p.add_argument("--no-spatial", action="store_true",
                   help="skip the spatial figures (two UR5s; their model is generated with CasADi on first use)")
    p.add_argument("--plot", metavar="DIR",
                   help="also write the work-precision plot (error against cost, log-log) to DIR/work_precision.png")
    p.set_defaults(run=run)


def run(args):
    """Measure (``pycoop.benchmarks.run_benchmarks``) and print the table or the JSON; returns 0."""
    if args.repeats < 1:
        raise ValueError(f"--repeats: expected a positive integer, got {args.repeats}")
    from ..benchmarks import report
    from ..benchmarks import run as benchmarks_run
    result = benchmarks_run.run_benchmarks(args.repeats, spatial=not args.no_spatial)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        report.print_table(result)
    if args.plot:
        _write_plot(result, args.plot)
    return 0


def _write_plot(result, folder):
    """The work–precision plot of ``result`` into ``folder`` (path said on stderr)."""
    from ..benchmarks.work_precision_plot import plot_work_precision
    if "work_precision" not in result:
        raise ValueError(f"--plot {folder}: the benchmark returned no work_precision figures to plot")
    path = plot_work_precision(result["work_precision"], folder)
    print(f"pycoop bench: wrote {path}", file=sys.stderr)
