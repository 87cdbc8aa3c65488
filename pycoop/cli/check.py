"""``pycoop check SCENARIO [--set section.key=value ...] [--json] [--points N]``.

Both loops' sampled-data margins (:func:`pycoop.loop_check.check`): the motion loop's spectral
radius and largest stable γ + δd/ε, Λ_p and Γ at the scenario's rate, the force loop's delay
margins, a verdict per loop, the gains derived for keys left "auto" and the settings it
recommends. Planar and spatial scenarios alike (a spatial one has 6 force channels; its model is
generated on first use, after the file has been read and validated, so bad input is refused
first). Exit 0 when every loop is stable with margin, 1 when one is not, 2 on bad input.
"""
from __future__ import annotations

import json
import math

from ..loop_check import check
from .args import add_scenario_arguments, scenario_from_args

__all__ = ["register", "run", "format_report", "warning_lines"]


def register(sub):
    """Add the ``check`` command to ``sub`` (from ``parser.add_subparsers()``)."""
    p = sub.add_parser("check", help="check both loops' sampled-data stability and recommend gains",
                       description="Sampled-data stability of the motion loop (spectral radius, largest stable "
                                   "gains at this rate) and the force loop (delay margins) of a scenario, a "
                                   "verdict per loop, the gains derived for keys left 'auto', and recommended "
                                   "settings. Exit status 0: every loop stable with margin; 1: one is not; "
                                   "2: bad input.")
    add_scenario_arguments(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--points", type=int, default=24,
                   help="path points of the motion-loop analysis (default 24; pycoop simulate uses 6)")
    p.set_defaults(run=run)


def _fmt(value):
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def _num(value, unit=""):
    return "no limit found" if value is None else f"{value:.4g}{unit}"


def format_report(report):
    """The check report as lines of text (what ``pycoop check`` prints)."""
    m, f = report["motion_loop"], report["force_loop"]
    lines = [f"scenario {report['scenario']!r} ({report['source']}), h = {report['period_s']:g} s"]
    if report["derived_gains"]:
        lines.append("gains derived from the mechanism (keys left 'auto'):")
        for key, item in report["derived_gains"].items():
            lines.append(f"  {key} = {_fmt(item['value'])}: {item['why']}")
    lines.append(f"motion loop: {m['verdict'].upper()}: {m['reason']}")
    lines.append(f"  spectral radius per tick: worst {m['worst_spectral_radius']:.6g} (path t = {m['worst_time_s']:.3g} s"
                 + (f"; start {m['start_spectral_radius']:.6g}" if m["start_spectral_radius"] is not None else "") + ")")
    lines.append(f"  largest stable scale: gamma + delta_d/eps x{_num(m['velocity_scale'])} "
                 f"(linear-region gain {m['velocity_gain']:.4g} -> {_num(m['velocity_gain_limit'], ' N m s/rad')}), "
                 f"lambda_p x{_num(m['lambda_p_scale'])}, adaptation_gain x{_num(m['adaptation_scale'])}")
    lines.append(f"  largest stable gamma with the robust term as set: {_num(m['gamma_limit'], ' N m s/rad')}; "
                 f"smallest eigenvalue of E {m['lambda_min_E']:.4g} kg m^2")
    lines.append(f"force loop: {f['verdict'].upper()}: {f['reason']}")
    for i, ch in enumerate(f["channels"]):
        lines.append(f"  channel {i}: kp = {ch['kp']:g}, ki = {ch['ki']:g} 1/s, delay margin "
                     f"{_num(ch['delay_margin'], ' s')} (continuous), "
                     f"{ch.get('sampled_delay_margin_periods')} periods sampled, at {f['delay_periods']} periods: "
                     f"spectral radius {ch.get('sampled_spectral_radius', float('nan')):.6g}")
    rec = report["recommended"]
    lines.append("recommended settings:")
    for key, value in rec.items():
        if key != "why":
            lines.append(f"  --set {key}={_fmt(value).replace(' ', '')}   # {rec['why'].get(key, '')}")
    lines.append("verdict: " + ("OK (every loop stable with margin)" if report["ok"] else "NOT OK"))
    return lines


def warning_lines(report):
    """Lines warning that a run is expected to fail, naming keys and values; [] when ``ok``."""
    if report["ok"]:
        return []
    rec = {k: v for k, v in report["recommended"].items() if k != "why"}
    out = []
    for loop in ("motion_loop", "force_loop"):
        part = report[loop]
        if part["verdict"] != "stable":
            out.append(f"warning: the {loop.replace('_', ' ')} is {part['verdict']}: {part['reason']}")
    keys = [k for k in rec if k.startswith("control.")]
    if report["motion_loop"]["verdict"] == "stable":
        keys = [k for k in keys if k in ("control.kp", "control.ki")]
    if report["force_loop"]["verdict"] == "stable":
        keys = [k for k in keys if k not in ("control.kp", "control.ki")]
    keys = [k for k in keys if report["settings"].get(k) != rec[k]]      # only what changes
    if keys:
        out.append("warning: pycoop check recommends " + " ".join(f"--set {k}={_fmt(rec[k]).replace(' ', '')}"
                                                                for k in keys))
    return out


def run(args):
    """Print the check of ``args.scenario``; return 0 (ok) or 1 (a loop lacks margin)."""
    if args.points < 1:
        raise ValueError(f"--points: expected a positive integer, got {args.points}")
    scenario = scenario_from_args(args)         # refuses bad input before any model is generated
    report = check(scenario, points=args.points)
    if args.json:
        print(json.dumps(report, default=_json_default))
    else:
        print("\n".join(format_report(report)))
    return 0 if report["ok"] else 1


def _json_default(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    raise TypeError(f"not JSON serialisable: {value!r}")
