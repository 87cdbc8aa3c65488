"""``pycoop sweep SCENARIO --out DIR [--grid key=start:stop:count ...] [--perturb key=20% ...]``."""
import signal
import sys
import threading

from ..sweep import SweepAxisError, plots as sweep_plots, sweep
from .args import parse_set

__all__ = ["register", "run", "parse_axis_args"]


def parse_axis_args(items, flag):
    """``["control.kp=0.1:0.9:9"]`` → {"control.kp": "0.1:0.9:9"} (checked later by the sweep)."""
    out = {}
    for item in items or []:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key or not text.strip():
            example = "control.kp=0.1:0.9:9" if flag == "--grid" else "object.mass=20%"
            raise SweepAxisError(f"{flag} {item!r}: expected key=value, e.g. {flag} {example}")
        if key in out:
            raise SweepAxisError(f"{flag} {key!r}: given twice")
        out[key] = text.strip()
    return out


def register(sub):
    """Add the ``sweep`` command to ``sub`` (from ``parser.add_subparsers()``)."""
    p = sub.add_parser(
        "sweep", help="run many closed-loop simulations over a grid or random perturbations",
        description="Run the closed loop over a grid of scenario values and/or random perturbations of "
                    "them, on this machine's cores (default) or a Dask cluster; write DIR/results.csv "
                    "(one row per point) and DIR/summary.json. Re-running into the same DIR resumes.")
    p.add_argument("scenario", help="scenario file or built-in name")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created; resumable)")
    p.add_argument("--grid", action="append", default=[], metavar="KEY=START:STOP:COUNT",
                   help="grid axis, COUNT values from START to STOP inclusive (repeatable; full product), "
                        "e.g. --grid control.kp=0.1:0.9:9")
    p.add_argument("--perturb", action="append", default=[], metavar="KEY=P%|KEY=±A",
                   help="random perturbation, uniform within ±P%% of the scenario's value or ±A absolute "
                        "(also +-A), e.g. --perturb object.mass=20%%")
    p.add_argument("--samples", type=int, default=0, metavar="N", help="draws per grid point (with --perturb)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes (default: the cores; 1 runs in this process)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="run on the Dask distributed scheduler at ADDRESS (e.g. tcp://host:8786)")
    where.add_argument("--dask", action="store_true",
                       help="run on a Dask LocalCluster on this machine (--workers processes)")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="fixed override for every point (repeatable), e.g. --set sim.duration=3")
    p.add_argument("--plot", action="store_true",
                   help="also write DIR/stability_map.png (2 grid axes) and/or DIR/error_distribution.png "
                        "(perturbations)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.set_defaults(run=run)


def run(args):
    """Run the sweep of ``args`` (SIGTERM unwinds like Ctrl-C, so the table is finalised); exit code."""

    def terminate(signum, frame):  # SIGTERM: unwind like Ctrl-C, so the pool is shut down and
        raise SystemExit(128 + signum)  # summary.json / results.csv are finalised
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, terminate)
    else:  # pragma: no cover
        previous = None
    try:
        return _run(args)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _run(args):
    try:
        grid = parse_axis_args(args.grid, "--grid")
        perturb = parse_axis_args(args.perturb, "--perturb")
        overrides = parse_set(args.set)
        scheduler = "local" if args.dask else args.scheduler
        result = sweep(args.scenario, grid=grid, perturb=perturb, samples=args.samples, seed=args.seed,
                       out=args.out, workers=args.workers, scheduler=scheduler,
                       progress=not args.no_progress, overrides=overrides)
    except OSError as exc:  # an unreachable scheduler (a bad axis or a dead worker: main() reports it)
        print(f"pycoop sweep: error: {exc}", file=sys.stderr)
        return 1
    s = result.summary
    pts = s["points"]
    rate = s["points_per_second"]
    print(f"{pts['finished']}/{pts['total']} points ({pts['computed_this_run']} computed now, "
          f"{pts['skipped_finished']} already done); {pts['diverged']} diverged, {pts['unstable']} unstable, "
          f"{pts['errors']} failed; {s['total_wall_time_s']:.1f} s"
          + (f", {rate:.1f} points/s" if rate else ""))
    print(f"wrote {result.out / 'results.csv'} and {result.out / 'summary.json'}")
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        if len(result.grid_axes) == 2:
            path = result.out / "stability_map.png"
            sweep_plots.stability_map(result, path)
            print(f"wrote {path}")
        if result.perturb_axes:
            path = result.out / "error_distribution.png"
            sweep_plots.error_distribution(result, path)
            print(f"wrote {path}")
        if len(result.grid_axes) != 2 and not result.perturb_axes:
            print("--plot: nothing to draw (needs 2 grid axes or perturbations)", file=sys.stderr)
    return 0
