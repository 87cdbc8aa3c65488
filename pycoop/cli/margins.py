"""``pycoop margins``: delay margin of the internal-force PI loop from the command line.

Examples
--------
::

    pycoop margins --kp 0.5 --ki 10
    pycoop margins --kp 0.5 --ki 10 --delay 0.1 --period 0.001 --json
    pycoop margins --kp 0.5,0.5,0.2 --ki 10,20,10 --plot margins.png   # one value per channel
    pycoop margins --scenario dual-ur5          # a scenario's gains, delay and rate, every channel

Standalone: ``python -m pycoop.cli.margins margins --kp 0.5 --ki 10 --json``.
"""
from __future__ import annotations

import argparse
import json
import math
import sys

from .. import delay as _delay
from ..defaults import resolve_force
from ..delay_plots import bode_nyquist_figure
from ..errors import ScenarioError
from ..scenario import load_scenario
from .args import parse_set

__all__ = ["register", "run", "main"]

_DESCRIPTION = ("Delay margin of the internal-force PI loop G(s) = (kp s + ki)/s e^{-s dt} "
                "(paper section 4, condition 33), continuous and sampled-data.")


def _float_list(text):
    try:
        values = [float(v) for v in str(text).split(",") if v.strip() != ""]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number or comma-separated numbers, got {text!r}") from None
    if not values:
        raise argparse.ArgumentTypeError(f"expected a number or comma-separated numbers, got {text!r}")
    return values


def _float(text):
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


def _add_arguments(parser):
    parser.add_argument("--scenario", default=None,
                        help="take kp, ki (per force channel), the delay and the period from this scenario "
                             "(a file or built-in name); --kp/--ki/--delay/--period override them")
    parser.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                        help="with --scenario: override a scenario value (repeatable)")
    parser.add_argument("--kp", type=_float_list, default=None,
                        help="proportional gain(s) [-], >= 0; comma-separated for one per channel")
    parser.add_argument("--ki", type=_float_list, default=None,
                        help="integral gain(s) [1/s], > 0; comma-separated for one per channel")
    parser.add_argument("--delay", type=_float, default=None,
                        help="force-feedback delay to assess [s]: adds stable and growth_rate")
    parser.add_argument("--period", type=_float, default=None,
                        help="controller period h [s]: adds the sampled-data margin")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--plot", metavar="FILE", default=None,
                        help="write the Bode + Nyquist figure (of the binding channel) to FILE")


def register(subparsers):
    """Add the ``margins`` subcommand to an argparse ``subparsers`` object.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``parser.add_subparsers()``.

    Returns
    -------
    argparse.ArgumentParser
        The new subparser; its defaults carry ``run`` (and ``func``) = :func:`run`.
    """
    parser = subparsers.add_parser("margins", help="delay margin of the internal-force PI loop",
                                   description=_DESCRIPTION)
    _add_arguments(parser)
    parser.set_defaults(run=run, func=run)
    return parser


def _clean(value):
    """JSON-safe: non-finite floats become None, numpy scalars become Python ones."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, (str, int)):
        return value
    try:
        f = float(value)
    except (TypeError, ValueError):
        return value
    return f if math.isfinite(f) else None


def _fmt(x, unit=""):
    if x is None:
        return "none"
    return f"{x:.6g}{(' ' + unit) if unit else ''}"


def _table(res, multi):
    lines = []
    chans = res.channels if multi else (res,)
    for i, m in enumerate(chans):
        head = f"channel {i}: " if multi else ""
        lines.append(f"{head}kp = {m.kp:g}, ki = {m.ki:g} 1/s")
        lines.append(f"  gain crossover       {_fmt(m.crossover_frequency, 'rad/s')}")
        lines.append(f"  phase margin         {_fmt(m.phase_margin_deg, 'deg')}")
        note = "  (kp >= 1: every positive delay destabilises)" if m.kp >= 1 else ""
        lines.append(f"  delay margin         {_fmt(m.delay_margin, 's')}{note}")
        if m.delay is not None:
            verdict = "stable" if m.stable else "UNSTABLE"
            lines.append(f"  with delay {m.delay:g} s    {verdict}, growth rate {_fmt(m.growth_rate, '1/s')}")
        if m.sampled is not None:
            s = m.sampled
            lines.append(f"  sampled, h = {s.period:g} s: margin {s.delay_periods} periods "
                         f"= {_fmt(s.delay_seconds, 's')} of measurement delay "
                         f"(total loop delay {_fmt(s.loop_delay_seconds, 's')})")
            if m.sampled_stable is not None:
                verdict = "stable" if m.sampled_stable else "UNSTABLE"
                lines.append(f"  sampled, d = {round(m.delay / m.period)}: {verdict}, "
                             f"spectral radius {m.sampled_spectral_radius:.6g}")
    if multi:
        lines.append(f"binding channel {res.binding_channel}: delay margin {_fmt(res.delay_margin, 's')}")
    return "\n".join(lines)


def _as_dict(res, multi):
    if not multi:
        return res.as_dict()
    b = res.channels[res.binding_channel]
    out = {
        "delay_margin": res.delay_margin,
        "crossover_frequency": b.crossover_frequency,
        "phase_margin_deg": b.phase_margin_deg,
        "binding_channel": res.binding_channel,
    }
    if res.stable is not None:
        out["stable"] = res.stable
        out["growth_rate"] = max(c.growth_rate for c in res.channels)
    if b.sampled is not None:
        worst = min(res.channels, key=lambda c: c.sampled.delay_periods)
        out["sampled_delay_margin_periods"] = worst.sampled.delay_periods
        out["sampled_delay_margin_seconds"] = worst.sampled.delay_seconds
        out["sampled_loop_delay_margin_seconds"] = worst.sampled.loop_delay_seconds
    out["channels"] = [c.as_dict() for c in res.channels]
    return out


def _from_scenario(args):
    """Fill kp, ki (one per force channel), delay and period from ``args.scenario`` where the
    command line leaves them unset (parsing only: no model library is loaded)."""
    scenario = load_scenario(args.scenario)
    overrides = parse_set(getattr(args, "set", []))
    scenario = scenario.with_overrides(overrides) if overrides else scenario
    c = resolve_force(scenario).sections["control"]     # a spatial k_p, k_i left "auto": derived
    channels = len(scenario.mechanism.channels)
    per_channel = lambda v: list(v) if isinstance(v, tuple) else [v] * channels
    args.kp = args.kp if args.kp is not None else per_channel(c["kp"])
    args.ki = args.ki if args.ki is not None else per_channel(c["ki"])
    args.period = args.period if args.period is not None else 1.0 / c["rate"]
    args.delay = args.delay if args.delay is not None else c["force_delay"]


def run(args):
    """Run ``pycoop margins`` for parsed ``args``.

    Parameters
    ----------
    args : argparse.Namespace
        With ``kp``, ``ki`` (lists of float), ``delay``, ``period``, ``json``, ``plot``.

    Returns
    -------
    int
        0 on success, 2 on a bad argument (message naming it on stderr).
    """

    if getattr(args, "scenario", None) is not None:
        try:
            _from_scenario(args)
        except ScenarioError as exc:
            print(f"pycoop margins: error: --scenario: {exc}", file=sys.stderr)
            return 2
    if args.kp is None or args.ki is None:
        print("pycoop margins: error: --kp and --ki are required (or give --scenario)", file=sys.stderr)
        return 2
    kp, ki = list(args.kp), list(args.ki)
    multi = len(kp) > 1 or len(ki) > 1
    try:
        if multi:
            res = _delay.margins_per_channel(kp, ki, delay=args.delay, period=args.period)
        else:
            res = _delay.margins(kp[0], ki[0], delay=args.delay, period=args.period)
    except ValueError as exc:
        name, sep, rest = str(exc).partition(":")
        msg = f"--{name}:{rest}" if sep and name.split("[")[0] in ("kp", "ki", "delay", "period") else str(exc)
        print(f"pycoop margins: error: {msg}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(_clean(_as_dict(res, multi)), allow_nan=False))
    else:
        print(_table(res, multi))
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt


        b = res.channels[res.binding_channel] if multi else res
        try:
            fig = bode_nyquist_figure(b.kp, b.ki, args.delay, args.plot)
        except OSError as exc:
            print(f"pycoop margins: error: --plot: cannot write {args.plot!r}: {exc}", file=sys.stderr)
            return 2
        plt.close(fig)
        if not args.json:
            print(f"wrote {args.plot}")
    return 0


def main(argv=None):
    """Standalone entry point with only the ``margins`` subcommand.

    Parameters
    ----------
    argv : list of str, optional
        Default ``sys.argv[1:]``, e.g. ``["margins", "--kp", "0.5", "--ki", "10", "--json"]``.

    Returns
    -------
    int
        Exit code (2 for bad arguments).
    """
    parser = argparse.ArgumentParser(prog="pycoop", description=_DESCRIPTION)
    sub = parser.add_subparsers(dest="command", required=True)
    register(sub)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: 2 for bad arguments, 0 for --help
        return int(exc.code or 0)
    return int(args.run(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
