"""Why a run diverged: what came before the failure, and which keys to change.

:func:`explain` reads a (diverged) :class:`~pycoop.simulation.SimResult` and looks for three
precursors, each with the time it began:

- **torque chatter**: the torque changes by more than ``CHATTER`` N m from one tick to the next
  with alternating sign (a sampled loop past its limit flips every tick);
- **an estimate running away**: an adapted entry of Θ̂ moves further than ``RUNAWAY`` times
  its scale (the larger of its initial and true values) from where it began, or a mass or
  inertia estimate turns negative;
- **the force loop**: the internal-force error grows to ``GROWTH`` times what it was a
  second earlier on some channel (N, or N m for a moment);
- **the arms off their path**: arm a's position error passes ``TRACKING`` rad on a joint (the
  arms sag or lift: a poor initial estimate under a soft Λ_p), named with the initial
  estimates where they are off the true values by more than ``ESTIMATE_OFF`` times;
- **a measurement at its limit**, when the controller refused one (an implausible
  measurement): the joint speed, force, position or closure residual nearest its limit
  (``[limits]``) over the last ``_WINDOW`` ticks, named by arm, joint and key.

The keys to change come from the two-loop check (:func:`pycoop.loop_check.check`, passed in
or computed with few path points), with the values it recommends: when the motion loop is
past its limit, the gain that is past it, in the order the gains build on each other (γ and ε
first: past the velocity feedback's limit no Λ_p or Γ is stable, and an estimate that runs
away is a consequence, so Γ is not named); the motion gains when the torque chatters; Γ when
an estimate ran away in a loop the check finds stable; k_p / k_i when the force loop is
unstable. The result is plain data; ``text`` is one paragraph for people.
"""
from __future__ import annotations

import math

import numpy as np

from .controller import Controller
from .loop_check import check as run_check
from .mechanisms import force_channels
from .units import theta_kind, theta_unit

__all__ = ["CHATTER", "RUNAWAY", "GROWTH", "TRACKING", "ESTIMATE_OFF", "explain"]

#: Tick-to-tick torque change [N m] that counts as chatter when it alternates in sign.
CHATTER = 1.0
#: Deviation of an adapted estimate, in units of its scale, that counts as running away.
RUNAWAY = 5.0
#: Growth of the force error over one second that counts as the force loop growing.
GROWTH = 10.0

#: Arm a's position error [rad, m] that counts as the arms leaving their path.
TRACKING = 0.1
#: Ratio of an initial estimate to the true value (either way) that counts as far off.
ESTIMATE_OFF = 2.0

_WINDOW = 20          # ticks
_IMPLAUSIBLE = "implausible measurement"


def _with_unit(unit):
    """" unit" after a number, or nothing for an entry without one."""
    return f" {unit}" if unit else ""


def _chatter(r):
    if len(r.t) < 4:
        return None
    dtau = np.diff(r.tau, axis=0)
    flip = np.any((dtau[1:] * dtau[:-1] < 0) & (np.abs(dtau[1:]) > CHATTER), axis=1).astype(float)
    if flip.size < _WINDOW:
        return None
    # sustained: at least half the ticks of a window flip (one start-up jump is not chatter)
    busy = np.flatnonzero(np.convolve(flip, np.ones(_WINDOW), "valid") >= _WINDOW / 2)
    if busy.size == 0:
        return None
    k = int(busy[0]) + 2
    stop = max(k + _WINDOW, len(dtau) - _WINDOW)       # leave out the final blow-up itself
    amp = float(np.median(np.max(np.abs(dtau[k - 1:stop]), axis=1)))
    return {"kind": "torque chatter", "time_s": float(r.t[k]),
            "detail": (f"the torque alternated tick to tick by more than {CHATTER:g} N m from t = {r.t[k]:.3f} s "
                       f"(median change {amp:.3g} N m per tick)")}


def _runaway(r):
    names = list(r.theta_names)
    out = None
    moved = np.abs(r.theta_hat - r.theta_hat[0])
    own = np.maximum(np.abs(r.theta_hat[0]), np.abs(r.theta_true))
    # an entry whose own values are zero (a product of inertia, an offset m c) is measured
    # against the largest of its group: the same body, the same kind (I.., mc.., m)
    group = [theta_kind(name) for name in names]
    signed = ("mc", "mcx", "mcy", "mcz", "Ixy", "Ixz", "Iyz")   # entries that may be negative
    for i, name in enumerate(names):
        if not np.any(moved[:, i] > 0):
            continue
        peers = max(own[j] for j in range(len(names)) if group[j] == group[i])
        scale = max(float(own[i]), float(peers), 1e-12)
        bad = (moved[:, i] > RUNAWAY * scale)
        if name.rsplit(".", 1)[1] not in signed:
            bad |= r.theta_hat[:, i] < 0
        hits = np.flatnonzero(bad)
        if hits.size and (out is None or r.t[hits[0]] < out["time_s"]):
            unit = _with_unit(theta_unit(name))
            out = {"kind": "estimate running away", "time_s": float(r.t[hits[0]]), "name": name,
                   "detail": (f"the estimate of {name} ran from {r.theta_hat[0, i]:.4g} to {r.theta_hat[-1, i]:.4g}"
                              f"{unit} (true {r.theta_true[i]:.4g}{unit}), past {RUNAWAY:g}x its scale at "
                              f"t = {r.t[hits[0]]:.3f} s")}
    return out


def _force_growth(r):
    h = float(r.t[1] - r.t[0]) if len(r.t) > 1 else 0.0
    if h <= 0 or r.t[-1] < 1.5:
        return None
    lag = int(round(1.0 / h))
    ef = np.abs(r.e_f)
    # running max over the second before each tick, from 0.5 s on (after the start transient)
    out = None
    for j, ch in enumerate(force_channels(ef.shape[1])):
        past = np.maximum.accumulate(ef[:, j])
        ratio = ef[lag:, j] / np.maximum(past[:-lag] if lag else past, 1e-9)
        sel = np.flatnonzero((ratio > GROWTH) & (r.t[lag:] >= 1.5))
        if sel.size:
            k = int(sel[0]) + lag
            if out is None or r.t[k] < out["time_s"]:
                out = {"kind": "force loop", "time_s": float(r.t[k]), "channel": ch.title,
                       "detail": (f"the internal-force error on {ch.title} grew past {GROWTH:g}x its earlier "
                                  f"largest value at t = {r.t[k]:.3f} s (to {ef[-1, j]:.3g} {ch.unit} at the end)")}
    return out


def _joint_name(scenario, arm, k):
    chains = getattr(scenario, "chains", None)
    return f"joint {k + 1} ({chains[arm].joints[k].name!r})" if chains else f"joint {k + 1}"


def _off_path(r):
    e = np.abs(r.e_p)
    hits = np.flatnonzero(np.max(e, axis=1) > TRACKING)
    if hits.size == 0:
        return None
    k = int(hits[0])
    j = int(np.argmax(e.max(axis=0)))
    where = _joint_name(r.scenario, 0, j) if r.scenario is not None else f"joint {j + 1}"
    detail = (f"arm a's position error passed {TRACKING:g} rad at t = {r.t[k]:.3f} s (at most {e[:, j].max():.3g} rad, "
              f"on its {where})")
    off = []
    if r.scenario is not None:
        est = r.scenario.sections["estimates"]
        true_m = r.scenario.object_mass
        if not 1 / ESTIMATE_OFF <= est["object_mass"] / true_m <= ESTIMATE_OFF:
            off.append(f"estimates.object_mass = {est['object_mass']:.4g} kg against [object] mass {true_m:.4g} kg")
    if off:
        detail += "; the initial estimate is far off: " + ", ".join(off)
    return {"kind": "off the path", "time_s": float(r.t[k]), "estimates_off": bool(off), "detail": detail}


def _limit_ratios(r, limits):
    """(ratio to its limit, what, key) of each measured channel over the last ticks."""
    tail = slice(max(len(r.t) - _WINDOW, 0), len(r.t))
    n = r.dq.shape[1]
    rates = [np.abs(r.dq[tail])]
    if len(r.t) > 2:
        rates.append(np.abs(np.gradient(r.q[:, n:], r.t, axis=0)[tail]))
    out = []
    for arm, rate in enumerate(rates):
        j = int(np.argmax(rate.max(axis=0)))
        value = float(rate[:, j].max())
        out.append((value / limits["max_speed"], f"arm {'ab'[arm]}'s {_joint_name(r.scenario, arm, j)} at "
                    f"{value:.4g} rad/s against limits.speed {limits['max_speed']:.4g} rad/s", "limits.speed"))
    position = np.abs(r.q[tail]) / np.asarray(limits["max_position"])[None, :]
    i = int(np.argmax(position.max(axis=0)))
    out.append((float(position[:, i].max()), f"arm {'ab'[i // n]}'s {_joint_name(r.scenario, i // n, i % n)} at "
                f"{np.abs(r.q[tail, i]).max():.4g} against limits.position {limits['max_position'][i]:.4g}",
                "limits.position"))
    force = float(np.abs(r.f[tail]).max())
    out.append((force / limits["max_force"], f"the measured internal force at {force:.4g} against limits.force "
                f"{limits['max_force']:.4g}", "limits.force"))
    if "max_closure" in limits and r.closure.size:
        value = float(np.max(r.closure[tail]))
        out.append((value / limits["max_closure"], f"arm b's closure residual at {value:.3g} against limits.closure "
                    f"{limits['max_closure']:.3g}", "limits.closure"))
    return out


def _at_limit(r):
    if not r.diverged or not r.cause.startswith(_IMPLAUSIBLE) or r.scenario is None or len(r.t) < 2:
        return None
    try:
        limits = Controller(r.scenario).limits
    except Exception:            # the explanation must not hide the divergence itself
        return None
    ratio, what, key = max(_limit_ratios(r, limits), key=lambda item: item[0])
    return {"kind": "measurement at its limit", "time_s": float(r.t[-1]), "key": key,
            "detail": f"the measurement nearest its limit before the refusal was {what} ({100 * ratio:.3g} %)"}


_VELOCITY = ("control.gamma", "control.boundary_layer")
_MOTION = _VELOCITY + ("control.lambda_p", "control.adaptation_gain")


def _binding(report):
    """The motion keys that are past their sampled-data limit in a check report, by the order
    the gains build on each other (γ + δd/ε first: past it, no Λ_p or Γ is stable)."""
    m = report["motion_loop"]
    if m["verdict"] != "unstable":
        return ()
    scale = {k: math.inf if m[k] is None else m[k] for k in ("velocity_scale", "lambda_p_scale", "adaptation_scale")}
    if scale["velocity_scale"] < 1.0:
        return _VELOCITY
    if scale["lambda_p_scale"] < 1.0:
        return ("control.lambda_p",)
    if scale["adaptation_scale"] < 1.0:
        return ("control.adaptation_gain",)
    return _MOTION


def _keys(report, kinds):
    """{key: recommended value} from a check report, chosen by the verdicts and the precursors."""
    rec = {k: v for k, v in report["recommended"].items() if k != "why"}
    binding = _binding(report)
    keys = {k: rec[k] for k in binding if k in rec}
    if not binding and "torque chatter" in kinds:
        keys.update({k: rec[k] for k in _MOTION if k in rec})
    if "estimate running away" in kinds and "control.adaptation_gain" in rec and binding in ((), _MOTION):
        keys["control.adaptation_gain"] = rec["control.adaptation_gain"]
    if report["force_loop"]["verdict"] != "stable" or "force loop" in kinds:
        keys.update({k: rec[k] for k in ("control.kp", "control.ki") if k in rec})
    if not keys:
        keys = {k: rec[k] for k in _MOTION if k in rec}
    settings = report.get("settings", {})
    return {k: v for k, v in keys.items() if settings.get(k) != v}     # only what changes


def _limit_sentence(report):
    """Which gain is past its sampled-data limit, with the values of the check; "" if none."""
    m, binding = report["motion_loop"], _binding(report)
    if binding == _VELOCITY:
        return (f"The velocity feedback γ + δd/ε = {m['velocity_gain']:.4g} N m s/rad is past its sampled-data "
                f"limit of {m['velocity_gain_limit']:.4g} N m s/rad at this rate (x{m['velocity_scale']:.3g}); "
                "an estimate or a force that runs away after it is its consequence, not its cause.")
    if binding == ("control.lambda_p",):
        return (f"control.lambda_p is past its sampled-data limit (it may be at most x{m['lambda_p_scale']:.3g} "
                "what it is).")
    if binding == ("control.adaptation_gain",):
        return (f"control.adaptation_gain is past its sampled-data limit (it may be at most "
                f"x{m['adaptation_scale']:.3g} what it is).")
    return ""


def _fmt(value):
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(f"{v:.4g}" for v in value) + "]"
    return f"{value:.4g}"


def explain(result, report=None, *, check=True):
    """What came before a run's divergence and which keys to change.

    Parameters
    ----------
    result : SimResult
        Usually diverged; for a run that did not, the precursors are still looked for.
    report : dict, optional
        A :func:`pycoop.loop_check.check` report of the same scenario (``pycoop simulate``
        passes the one it ran before the run).
    check : bool
        Without ``report``, run the check (fast mode, 6 path points, about 0.3 s) to name
        the keys; False leaves ``keys`` empty.

    Returns
    -------
    dict
        ``cause``, ``fail_time_s``, ``before`` (the precursors found, earliest first: dicts
        with ``kind``, ``time_s``, ``detail``), ``motion_loop`` / ``force_loop`` (the
        check's verdicts, or None), ``keys`` ({key: recommended value}), ``text`` and
        ``advice`` (``text`` without its first sentence, the failure itself).
    """
    before = [p for p in (_chatter(result), _runaway(result), _force_growth(result), _off_path(result),
                          _at_limit(result)) if p is not None]
    before.sort(key=lambda p: p["time_s"])
    kinds = {p["kind"] for p in before}
    if report is None and check and result.scenario is not None:
        try:
            report = run_check(result.scenario, points=6)
        except Exception as exc:         # the explanation must not hide the divergence itself
            report = {"error": f"{type(exc).__name__}: {exc}"}
    keys, verdicts = {}, (None, None)
    if report is not None and "motion_loop" in report:
        keys = _keys(report, kinds)
        verdicts = (report["motion_loop"]["verdict"], report["force_loop"]["verdict"])
    when = (f"at t = {result.fail_time:.4f} s" if result.diverged else "")
    parts = [f"The run diverged {when} ({result.cause})." if result.diverged else "The run did not diverge."]
    if before:
        parts.append(("Before that: " if result.diverged else "It finished, but: ")
                     + "; then ".join(p["detail"] for p in before) + ".")
    else:
        parts.append("No torque chatter, runaway estimate, growing force error or large position error came "
                     "before it.")
    if verdicts[0] is not None:
        parts.append(f"The check finds the motion loop {verdicts[0]} and the force loop {verdicts[1]}.")
        limit = _limit_sentence(report)
        if limit:
            parts.append(limit)
    if keys:
        parts.append("Change " + ", ".join(f"{k} = {_fmt(v)}" for k, v in keys.items())
                     + " (the values pycoop check recommends).")
    off = next((p for p in before if p["kind"] == "off the path"), None)
    if off is not None and off["estimates_off"]:
        parts.append("Set [estimates] object_mass and object_inertia near the object's own values (the arms "
                     "left their path under a poor initial estimate before the adaptation caught up).")
    return {"cause": result.cause, "fail_time_s": result.fail_time if result.diverged else None,
            "before": before, "motion_loop": verdicts[0], "force_loop": verdicts[1], "keys": keys,
            "text": " ".join(parts), "advice": " ".join(parts[1:])}
