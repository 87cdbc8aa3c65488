"""The values a scenario leaves ``"auto"``: its arms' starts, then its gains, derived from its
own mechanism and control rate (the one step between loading a scenario and packing it).

A spatial scenario's ``"auto"`` arm starts are chosen by :func:`pycoop.placement.with_chosen_starts`
(:func:`with_starts`); the model needs them, and the gains are derived along the path from them.

The schema's default of ``control.gamma`` (γ), ``control.boundary_layer`` (ε),
``control.lambda_p`` (Λ_p) and ``control.adaptation_gain`` (Γ) is ``"auto"`` (and, in a spatial
scenario, that of the force PI's ``control.kp`` and ``control.ki``, :func:`pycoop.tuning.force_gains`): not a number
that suits one mechanism (the seed's γ = 50 N m s/rad is past the sampled-data limit of light
arms), but the value :func:`pycoop.tuning.recommended_gains` derives from the scenario's
reduced inertia E along its path, its rate, its disturbance bounds and its initial estimates
(each gain at a third of its sampled-data limit; see that module). Gains the scenario sets are
kept, and the derived ones build on them.

:func:`resolve` returns the scenario with numbers in place of ``"auto"`` (starts and gains); the
derivation is cached per scenario content, so ``simulate``, ``Controller`` and the analysis resolve
the same scenario once. ``pycoop._pack.pack`` refuses a scenario left unresolved. ``pycoop check`` prints what was chosen and ``summary.json`` records it.
"""
from __future__ import annotations

import copy
import json
from dataclasses import dataclass, replace

from . import tuning
from .placement import with_chosen_starts
from .scenario import AUTO, load_scenario

__all__ = ["AUTO_KEYS", "MOTION_KEYS", "FORCE_KEYS", "DerivedGains", "auto_keys", "derive", "resolve",
           "resolve_force", "with_starts"]

#: The motion gains whose default is "auto" (pycoop.tuning.recommended_gains).
MOTION_KEYS = ("control.gamma", "control.boundary_layer", "control.lambda_p", "control.adaptation_gain")
#: The force PI's gains, "auto" by default in a spatial scenario (pycoop.tuning.force_gains).
FORCE_KEYS = ("control.kp", "control.ki")
#: Every key that may be "auto".
AUTO_KEYS = MOTION_KEYS + FORCE_KEYS


@dataclass(frozen=True)
class DerivedGains:
    """The gains :func:`derive` chose for a scenario's "auto" keys.

    Attributes
    ----------
    values : dict
        ``{"control.gamma": N m s/rad, "control.boundary_layer": rad/s, "control.lambda_p": 1/s,
        "control.adaptation_gain": [one per entry of control.adapt]}``, only the keys left "auto".
    why : dict
        ``{key: sentence}``: how each came about.
    """

    values: dict
    why: dict

    def as_dict(self):
        """``{key: {"value": …, "why": …}}`` (JSON-ready)."""
        return {k: {"value": v, "why": self.why[k]} for k, v in self.values.items()}


def auto_keys(scenario):
    """The keys of ``AUTO_KEYS`` that ``scenario`` leaves "auto" (a tuple, possibly empty)."""
    c = load_scenario(scenario).sections["control"]
    return tuple(k for k in AUTO_KEYS if c[k.split(".")[1]] == AUTO)


def _fingerprint(sc):
    return json.dumps(sc._raw(), sort_keys=True, default=list)


_CACHE = {}
_CACHE_SIZE = 128


def with_starts(scenario):
    """``scenario`` with its "auto" arm starts chosen (:func:`pycoop.placement.with_chosen_starts`);
    the same object if it leaves none (a planar scenario's start follows from its path)."""
    sc = load_scenario(scenario)
    return with_chosen_starts(sc) if sc.mechanism.unresolved(sc) else sc


def _derive(sc):
    auto = auto_keys(sc)
    values, why = {}, {}
    if any(k in MOTION_KEYS for k in auto):
        rec = tuning.recommended_gains(sc, keep=[k for k in MOTION_KEYS if k not in auto])
        why.update(rec.pop("why"))
        values.update({k: rec[k] for k in auto if k in rec and k in MOTION_KEYS})
        if "control.adaptation_gain" in auto and "control.adaptation_gain" not in values:
            values["control.adaptation_gain"] = 1.0        # nothing is adapted: Γ is unused
            why["control.adaptation_gain"] = "unused: nothing is adapted (control.adapt)"
    if any(k in FORCE_KEYS for k in auto):
        rec = tuning.force_gains(sc, keep=[k for k in FORCE_KEYS if k not in auto])
        why.update(rec.pop("why"))
        values.update({k: rec[k] for k in auto if k in FORCE_KEYS})
    return DerivedGains(values, {k: why[k] for k in values})


def derive(scenario):
    """The gains for the "auto" keys of ``scenario``.

    Parameters
    ----------
    scenario : Scenario, str or path

    Returns
    -------
    DerivedGains
        Empty when the scenario sets every gain.
    """
    sc = with_starts(scenario)
    if not auto_keys(sc):
        return DerivedGains({}, {})
    key = _fingerprint(sc)
    if key not in _CACHE:
        if len(_CACHE) >= _CACHE_SIZE:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = _derive(sc)
    return _CACHE[key]


def resolve_force(scenario):
    """``scenario`` with numbers for its "auto" force PI gains only (no model is loaded: they
    depend on the rate and the force delay alone); the same object if it has none."""
    sc = load_scenario(scenario)
    auto = [k for k in auto_keys(sc) if k in FORCE_KEYS]
    if not auto:
        return sc
    rec = tuning.force_gains(sc, keep=[k for k in FORCE_KEYS if k not in auto])
    return sc.with_overrides({k: rec[k] for k in auto})


def resolve(scenario):
    """``scenario`` with its "auto" starts chosen and numbers for its "auto" gains (the same
    object if it has none).

    Parameters
    ----------
    scenario : Scenario, str or path

    Returns
    -------
    Scenario
        Same name and source; ``sections["control"]`` holds the derived values.
    """
    sc = with_starts(scenario)
    derived = derive(sc)
    if not derived.values:
        return sc
    sections = copy.deepcopy(sc.sections)
    control = sections["control"]
    for key, value in derived.values.items():
        name = key.split(".")[1]
        control[name] = tuple(float(v) for v in value) if isinstance(value, (list, tuple)) else float(value)
    return replace(sc, sections=sections)
