"""Sweep axes: grid axes and random perturbations of scenario keys, validated before any work.

A grid axis is ``count`` values from ``start`` to ``stop`` inclusive (or a list of values); a
perturbation is uniform within ``±P%`` of the scenario's value or ``±A`` absolute.  Point
``i``'s values depend only on (axes, samples, seed, i): see :func:`point_values`.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from .._pack import pack
from ..defaults import resolve
from ..errors import ScenarioError
from ..model import Model
from ..limits import MAX_SWEEP_POINTS
from ..schema import EXPERIMENT, MECHANISM_SECTIONS

__all__ = ["SweepAxisError", "Axis", "parse_axes", "point_values", "count_points"]


class SweepAxisError(ScenarioError):
    """A sweep axis is malformed or gives values the scenario rejects; the message names it."""


@dataclass(frozen=True)
class Axis:
    """One swept key.  ``kind`` "grid": ``values``; "perturb": uniform in [``low``, ``high``]."""

    key: str
    kind: str
    spec: str
    values: tuple = ()
    center: float = float("nan")
    low: float = float("nan")
    high: float = float("nan")
    integer: bool = False

    def as_dict(self):
        d = {"key": self.key, "kind": self.kind, "spec": self.spec}
        if self.kind == "grid":
            d["values"] = list(self.values)
        else:
            d.update(center=self.center, low=self.low, high=self.high)
        return d


def _scalar_spec(scenario, key, what):
    section, dot, name = key.partition(".")
    if not dot or not name:
        raise SweepAxisError(f"{what} {key!r}: expected a scenario key section.key, e.g. control.kp")
    sections = MECHANISM_SECTIONS + EXPERIMENT
    if section not in sections:
        raise SweepAxisError(f"{what} {key!r}: unknown section {section!r}; expected one of {', '.join(sections)}")
    schema = scenario.schema
    if name not in schema[section]:
        raise SweepAxisError(f"{what} {key!r}: unknown key {name!r} in [{section}]; "
                             f"known: {', '.join(schema[section])}")
    spec = schema[section][name]
    if spec["kind"] not in ("real", "int", "reals") and not spec["kind"].startswith("gain"):
        raise SweepAxisError(f"{what} {key!r}: a {spec['kind']} value cannot be swept (only scalar keys)")
    return spec


def _current(scenario, key):
    section, _, name = key.partition(".")
    if section == "object":
        return {"mass": scenario.object_mass, "inertia": scenario.object_inertia}[name]
    return scenario.sections[section][name]


def _finite(what, key, value):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise SweepAxisError(f"{what} {key!r}: expected numbers, got {value!r}") from None
    if isinstance(value, bool) or not math.isfinite(v):
        raise SweepAxisError(f"{what} {key!r}: expected finite numbers, got {value!r}")
    return v


def _grid_axis(scenario, key, spec_value):
    spec = _scalar_spec(scenario, key, "grid axis")
    integer = spec["kind"] == "int"
    if isinstance(spec_value, str):
        parts = spec_value.split(":")
        if len(parts) != 3:
            raise SweepAxisError(f"grid axis {key!r}: expected start:stop:count, got {spec_value!r}")
        spec_value, text = tuple(p.strip() for p in parts), spec_value.strip()
    else:
        text = None
    if isinstance(spec_value, tuple) and len(spec_value) == 3:  # (start, stop, count)
        start, stop = (_finite("grid axis", key, v) for v in spec_value[:2])
        raw = spec_value[2]
        try:
            count = float(raw)
        except (TypeError, ValueError):
            count = float("nan")
        if isinstance(raw, bool) or not math.isfinite(count) or not count.is_integer():
            raise SweepAxisError(f"grid axis {key!r}: count must be a whole number, got {raw!r}")
        count = int(count)
        if count > MAX_SWEEP_POINTS:
            raise SweepAxisError(f"grid axis {key!r}: {count} values, more than the {MAX_SWEEP_POINTS} points a "
                                 f"sweep may have")
        if count < 1:
            raise SweepAxisError(f"grid axis {key!r}: empty range (count = {count}); expected count >= 1")
        if count == 1 and start != stop:
            raise SweepAxisError(f"grid axis {key!r}: count = 1 but start {start!r} != stop {stop!r}")
        values = tuple(float(v) for v in np.linspace(start, stop, count))
        text = text or f"{start!r}:{stop!r}:{count}"
    elif isinstance(spec_value, (list, tuple, np.ndarray)):  # explicit values
        values = tuple(_finite("grid axis", key, v) for v in spec_value)
        if not values:
            raise SweepAxisError(f"grid axis {key!r}: empty list of values")
        text = "[" + ", ".join(repr(v) for v in values) + "]"
    else:
        raise SweepAxisError(f"grid axis {key!r}: expected (start, stop, count), 'start:stop:count' "
                             f"or a list of values, got {spec_value!r}")
    if integer:
        if not all(float(v).is_integer() for v in values):
            raise SweepAxisError(f"grid axis {key!r}: the key takes integers; the grid gives {list(values)}")
        values = tuple(int(v) for v in values)
    if len(set(values)) != len(values):
        raise SweepAxisError(f"grid axis {key!r}: repeated values {list(values)}")
    return Axis(key, "grid", text, values=values, integer=integer)


_PERTURB = re.compile(r"^\s*(?P<pm>±|\+-|\+/-)?\s*(?P<num>[0-9.eE+-]+)\s*(?P<pct>%)?\s*$")


def _perturb_axis(scenario, key, spec_value):
    spec = _scalar_spec(scenario, key, "perturbation")
    if spec["kind"] == "int":
        raise SweepAxisError(f"perturbation {key!r}: an integer key cannot be perturbed uniformly; use a grid")
    m = _PERTURB.match(str(spec_value)) if isinstance(spec_value, str) else None
    if m is None or bool(m["pm"]) == bool(m["pct"]):
        raise SweepAxisError(f"perturbation {key!r}: expected 'P%' (relative) or '±A' (absolute), "
                             f"got {spec_value!r}")
    amount = _finite("perturbation", key, m["num"])
    if amount < 0:
        raise SweepAxisError(f"perturbation {key!r}: negative amount {spec_value!r}")
    center = _current(scenario, key)
    if isinstance(center, tuple):
        if len(set(center)) != 1:
            raise SweepAxisError(f"perturbation {key!r}: the scenario has one value per channel {center}; "
                                 f"perturb a scalar key")
        center = center[0]
    center = float(center)
    half = abs(center) * amount / 100.0 if m["pct"] else amount
    if half == 0.0:
        raise SweepAxisError(f"perturbation {key!r}: empty range ({spec_value!r} of {center!r})")
    return Axis(key, "perturb", str(spec_value).strip(), center=center, low=center - half, high=center + half)


def parse_axes(scenario, grid=None, perturb=None, samples=0, overrides=None):
    """Validated axes (grid axes first, then perturbations), before any work.

    Each axis's extreme values are tried: ``with_overrides``, the controller set-up
    (``pack``) and the model's start check (``Model``). Raises SweepAxisError naming
    the axis, or ScenarioError when the scenario (with ``overrides``) cannot start.
    """
    grid, perturb = dict(grid or {}), dict(perturb or {})
    both = sorted(set(grid) & set(perturb))
    if both:
        raise SweepAxisError(f"axis {both[0]!r}: given both as a grid and as a perturbation")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 0:
        raise SweepAxisError(f"samples: expected a whole number >= 0, got {samples!r}")
    if perturb and samples == 0:
        raise SweepAxisError(f"perturbation {next(iter(perturb))!r}: needs samples >= 1")
    base = dict(overrides or {})
    if base:
        scenario = scenario.with_overrides(base)
    Model(scenario)  # its start must be reachable and not singular: ScenarioError otherwise
    axes = [_grid_axis(scenario, k, v) for k, v in grid.items()]
    axes += [_perturb_axis(scenario, k, v) for k, v in perturb.items()]
    for k in base:
        if k in grid or k in perturb:
            raise SweepAxisError(f"axis {k!r}: also given as a fixed override")
    total = count_points(axes, samples)
    if total > MAX_SWEEP_POINTS:
        sizes = " × ".join([str(len(a.values)) for a in axes if a.kind == "grid"] +
                           ([f"{samples} samples"] if perturb else []))
        raise SweepAxisError(f"sweep: {sizes} = {total} points, more than the {MAX_SWEEP_POINTS} a sweep may "
                             f"have; split it into several sweeps")
    for axis in axes:
        extremes = ([axis.values[0], axis.values[-1]] if not axis.integer else list(axis.values)) \
            if axis.kind == "grid" else [axis.low, axis.high]
        if axis.kind == "grid":
            extremes = sorted(set(extremes + [min(axis.values), max(axis.values)]))
        for value in extremes:
            try:
                trial = resolve(scenario.with_overrides({axis.key: value}))
                pack(trial)
                Model(trial)
            except (ScenarioError, ValueError) as exc:
                raise SweepAxisError(f"{'grid axis' if axis.kind == 'grid' else 'perturbation'} "
                                     f"{axis.key!r}: the scenario rejects {value!r}: {exc}") from None
    return axes


def point_values(axes, samples, seed, index):
    """The swept values of point ``index``: grid coordinates, then this point's draws."""
    grid_axes = [a for a in axes if a.kind == "grid"]
    pert_axes = [a for a in axes if a.kind == "perturb"]
    per = samples if pert_axes else 1
    g = index // per
    values = {}
    sizes = [len(a.values) for a in grid_axes]
    for a, n, stride in zip(grid_axes, sizes, [int(np.prod(sizes[i + 1:])) for i in range(len(sizes))]):
        values[a.key] = a.values[(g // stride) % n]
    if pert_axes:
        rng = np.random.default_rng([int(seed), int(index)])
        u = rng.random(len(pert_axes))
        for a, x in zip(pert_axes, u):
            values[a.key] = float(a.low + (a.high - a.low) * x)
    return values


def count_points(axes, samples):
    """Number of points: the product of the grid sizes, times ``samples`` with perturbations."""
    n = 1
    for a in axes:
        if a.kind == "grid":
            n *= len(a.values)
    return n * (samples if any(a.kind == "perturb" for a in axes) else 1)
