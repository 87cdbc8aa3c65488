"""Both loops of a scenario checked before a run: verdicts, margins and recommended settings.

:func:`check` returns a plain (JSON-ready) dict, for ``pycoop check`` and for ``pycoop
simulate``'s warning:

- ``motion_loop``: :func:`pycoop.motion_loop.analyse` (spectral radius along the path and at
  the start, the largest stable scales of γ + δd/ε, Λ_p and Γ, the γ limit) and a verdict;
- ``force_loop``: :func:`pycoop.delay.margins_per_channel` with the scenario's k_p, k_i,
  ``force_delay`` (rounded to periods, as the C loop does) and period, and a verdict;
- ``recommended``: :func:`pycoop.tuning.recommended_gains` for the motion loop and, when the
  force loop lacks margin, a k_i (and k_p) inside it; each with ``why``;
- ``ok``: every loop "stable" (with margin).

Verdicts: "stable" when the loop is stable and every margin is at least ``MARGIN`` (each
motion gain can be multiplied by 1.5, the force loop tolerates 1.5× its loop delay);
"marginal" when it is stable with less; "unstable" otherwise.
"""
from __future__ import annotations

import math

from . import defaults as _defaults
from . import delay as _delay
from . import motion_loop as _ml
from . import tuning as _tuning
from .model import Model
from .scenario import load_scenario

__all__ = ["MARGIN", "check", "motion_verdict", "force_verdict"]

#: Smallest factor on each gain (motion) or on the loop delay (force) a "stable" verdict needs.
MARGIN = 1.5

_MOTION_KEYS = {"velocity_scale": "control.gamma and control.boundary_layer (γ + δd/ε)",
                "lambda_p_scale": "control.lambda_p", "adaptation_scale": "control.adaptation_gain"}


def motion_verdict(analysis, margin=MARGIN):
    """("stable" | "marginal" | "unstable", reason) for a MotionLoopAnalysis."""
    if not analysis.stable:
        return "unstable", (f"spectral radius {analysis.worst_spectral_radius:.4g} >= 1 per tick: the sampled "
                            "motion loop grows (torque chatter or divergence)")
    short = [f"{_MOTION_KEYS[k]} can grow only {getattr(analysis, k):.3g}x"
             for k in _MOTION_KEYS if getattr(analysis, k) < margin]
    if short:
        return "marginal", "stable, but " + "; ".join(short) + f" (less than {margin:g}x)"
    return "stable", f"stable with every motion gain scalable by at least {margin:g}x"


def force_verdict(channels, delay_periods, margin=MARGIN):
    """("stable" | "marginal" | "unstable", reason) for a ChannelMargins with a period and delay."""
    worst = None
    for i, ch in enumerate(channels.channels):
        if not ch.sampled_stable:
            return "unstable", (f"force channel {i}: the sampled PI loop is unstable at {delay_periods} periods "
                                f"of force_delay (spectral radius {ch.sampled_spectral_radius:.4g})")
        ratio = (ch.sampled.delay_periods + 1) / (delay_periods + 1)
        worst = ratio if worst is None else min(worst, ratio)
    if worst < margin:
        return "marginal", (f"stable, but the loop delay can grow only {worst:.3g}x before the force loop turns "
                            f"unstable (less than {margin:g}x)")
    return "stable", f"stable; the loop delay can grow {worst:.3g}x"


def _force_recommendation(kp, ki, d, h, margin):
    """k_p, k_i with a loop-delay margin of 2·margin·(d+1)h in the continuous closed form, confirmed sampled."""
    kps = [min(k, 0.5) if k >= 1.0 else k for k in kp]
    out, notes = [], []
    for i, (p, k) in enumerate(zip(kps, ki)):
        target = 2.0 * margin * (d + 1) * h
        k_new = min(k, (0.5 * math.pi + math.asin(p)) * math.sqrt(1.0 - p * p) / target)
        while _delay.sampled_data_delay_margin(p, k_new, h) + 1 < margin * (d + 1):
            k_new *= 0.8
        out.append(k_new)
        notes.append(f"channel {i}: k_p = {p:g}, k_i = {k_new:.4g} /s")
    return kps, out, ("a continuous delay margin of 2 x {:g} x the loop delay ((force_delay + h) = {:g} s), "
                      "confirmed on the sampled loop: ".format(margin, (d + 1) * h) + "; ".join(notes))


def check(scenario, overrides=None, *, margin=MARGIN, points=24):
    """Check a scenario's motion and force loops; recommend settings.

    Parameters
    ----------
    scenario : Scenario, str or path
    overrides : dict, optional
        ``{"section.key": value}`` applied with ``Scenario.with_overrides`` first.
    margin : float
        The factor a "stable" verdict needs on every gain (see the module docstring), > 1.
    points : int
        Path points of the motion-loop analysis.

    Returns
    -------
    dict
        ``scenario``, ``period_s``, ``settings`` (the motion and force gains as used),
        ``derived_gains`` (``{key: {"value", "why"}}`` for the keys left "auto"),
        ``motion_loop`` (analysis, ``verdict``, ``reason``), ``force_loop`` (``delay_periods``,
        ``channels`` (one dict per channel from :meth:`DelayMargins.as_dict`),
        ``binding_channel``, ``verdict``, ``reason``), ``recommended`` ({key: value} with
        ``why``: the motion gains always, k_p/k_i only when the force loop lacks margin) and
        ``ok`` (both verdicts "stable").
    """
    if not (margin > 1.0 and math.isfinite(margin)):
        raise ValueError(f"margin: expected a number > 1, got {margin!r}")
    sc = load_scenario(scenario)
    if overrides:
        sc = sc.with_overrides(dict(overrides))
    derived = _defaults.derive(sc)
    sc = _defaults.resolve(sc)
    c = sc.sections["control"]
    h = 1.0 / c["rate"]
    d = int(round(c["force_delay"] / h))

    motion = _ml.analyse(sc, points=points)
    m_verdict, m_reason = motion_verdict(motion, margin)
    m_report = motion.as_dict()
    m_report.update(verdict=m_verdict, reason=m_reason)

    n_channels = Model(sc).n_force
    kp = list(c["kp"]) if isinstance(c["kp"], tuple) else [c["kp"]] * n_channels
    ki = list(c["ki"]) if isinstance(c["ki"], tuple) else [c["ki"]] * n_channels
    channels = _delay.margins_per_channel(kp, ki, delay=d * h, period=h)
    f_verdict, f_reason = force_verdict(channels, d, margin)
    f_report = {"delay_periods": d, "delay_s": d * h, "channels": [ch.as_dict() for ch in channels.channels],
                "binding_channel": channels.binding_channel, "verdict": f_verdict, "reason": f_reason}

    rec = _tuning.recommended_gains(sc)
    why = dict(rec.pop("why"))
    if m_verdict != "unstable":
        # keys left "auto": what the run will use (built on the gains the scenario sets); past
        # the limit, those are no advice, and the gains derived from scratch stay
        for key, value in derived.values.items():
            rec[key], why[key] = value, derived.why[key]
    if f_verdict != "stable":
        kp_new, ki_new, note = _force_recommendation(kp, ki, d, h, margin)
        rec["control.kp"], rec["control.ki"] = kp_new, ki_new
        why["control.kp"] = why["control.ki"] = note
    rec["why"] = why

    settings = {"control.gamma": c["gamma"], "control.boundary_layer": c["boundary_layer"],
                "control.robust": c["robust"],
                "control.lambda_p": list(c["lambda_p"]) if isinstance(c["lambda_p"], tuple) else c["lambda_p"],
                "control.adapt": list(c["adapt"]),
                "control.adaptation_gain": (list(c["adaptation_gain"]) if isinstance(c["adaptation_gain"], tuple)
                                            else c["adaptation_gain"]),
                "control.kp": kp, "control.ki": ki, "control.force_delay": c["force_delay"],
                "control.rate": c["rate"]}
    return {"scenario": sc.name, "source": sc.source, "period_s": h, "settings": settings,
            "derived_gains": derived.as_dict(),
            "motion_loop": m_report, "force_loop": f_report, "recommended": rec,
            "ok": m_verdict == "stable" and f_verdict == "stable"}
