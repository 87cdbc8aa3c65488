"""The result of a sweep: its table (one row per point), the stability criterion, the summary."""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import mechanisms
from ..defaults import resolve_force
from ..mechanisms import planar, spatial
from .store import read_rows

__all__ = ["channel_columns", "inertia_columns", "CHANNEL_COLUMNS", "SPATIAL_CHANNEL_COLUMNS", "SPATIAL_INERTIA_COLUMNS", "COLUMNS_METRICS",
           "SPATIAL_COLUMNS_METRICS", "metric_columns", "WALL_TIME_COLUMNS", "FLOAT_COLUMNS", "unstable", "SweepResult",
           "summarize"]



def channel_columns(kind):
    """The force error columns of a kind's channels, with their units (e.g. ``max_force_error_fx_N``)."""
    return tuple(f"{w}_force_error_{ch.key}" for w in ("max", "final") for ch in kind.channels)


def inertia_columns(kind):
    """{column: Θ name} of the final estimates of a kind's object inertia (kg m²), one per entry."""
    return {f"final_object_{e}_kgm2": f"object.{e}" for e in kind.object_inertia_entries}


#: the force error per channel with its unit (N for forces, N m for the moment; planar model)
CHANNEL_COLUMNS = channel_columns(planar.KIND)
#: a spatial model's: six channels (fx, fy, fz in N; mx, my, mz in N m)
SPATIAL_CHANNEL_COLUMNS = channel_columns(spatial.KIND)
#: the final estimates of a spatial object's inertia tensor, one column per entry (kg m², COM, object axes)
SPATIAL_INERTIA_COLUMNS = inertia_columns(spatial.KIND)


def _metrics(channels, estimates):
    return ("diverged", "cause", "fail_time_s",
            "max_position_error_rad", "final_position_error_rad",
            "max_force_error_N", "final_force_error_N", *channels, "force_error_growth",
            "final_object_m_kg", *estimates,
            "max_closure_residual", "error",
            "wall_time_s", "point_time_s")


def _kind_metrics(kind):
    return _metrics(channel_columns(kind), tuple(inertia_columns(kind)))


# per-point metric columns, in table order, after "index" and the axis columns (planar)
COLUMNS_METRICS = _kind_metrics(planar.KIND)
#: a spatial sweep's
SPATIAL_COLUMNS_METRICS = _kind_metrics(spatial.KIND)
WALL_TIME_COLUMNS = ("wall_time_s", "point_time_s")
_TEXT_COLUMNS = {"diverged", "cause", "error"}
FLOAT_COLUMNS = {c for kind in mechanisms.KINDS.values() for c in _kind_metrics(kind) if c not in _TEXT_COLUMNS}


def metric_columns(scenario):
    """The metric columns of a sweep over ``scenario``: its kind's channels and object inertia
    entries (planar: ``COLUMNS_METRICS``; spatial: ``SPATIAL_COLUMNS_METRICS``)."""
    return _kind_metrics(mechanisms.of(scenario))


def unstable(rows):
    """The stability criterion used by the plots and tests, per row (numpy bool array).

    Judged from the force error's growth over the run, not from its last second: a point is
    *unstable* when its run diverged (a bound of ``sim.max_speed`` / ``sim.max_force`` was
    exceeded or a non-finite value appeared) or when, on some channel, the largest force error
    of the run's second half is at least that of its first half (``force_error_growth >= 1``,
    see ``SimResult.summary``): a stable loop's error shrinks from the start-up transient, an
    unstable one's grows. This holds for runs of any length (the last second of a 1 s run is
    the whole run). Rows without that column fall back to the last second
    (``final_force_error_N >= max_force_error_N``). Rows with an error are neither (False).
    """
    out = []
    for r in rows:
        if r.get("error"):
            out.append(False)
            continue
        growth = r.get("force_error_growth", float("nan"))
        if growth is None or (isinstance(growth, float) and math.isnan(growth)):
            grew = bool(r["final_force_error_N"] >= r["max_force_error_N"])
        else:
            grew = bool(growth >= 1.0)
        out.append(bool(r["diverged"]) or grew)
    return np.array(out, dtype=bool)


@dataclass
class SweepResult:
    """Rows (dicts, sorted by ``index``), the columns, the axes and the summary."""

    rows: list
    columns: tuple
    axes: list
    summary: dict
    out: Path | None = None
    computed: int = 0
    skipped: int = 0
    extra: dict = field(default_factory=dict)

    def column(self, name):
        """One column as a numpy array."""
        return np.array([r[name] for r in self.rows])

    def table(self, include_wall_time=False):
        """Rows as tuples in column order; without the wall-time columns unless asked."""
        cols = [c for c in self.columns if include_wall_time or c not in WALL_TIME_COLUMNS]
        return [tuple(r[c] for c in cols) for r in self.rows]

    def unstable(self):
        """See :func:`unstable`."""
        return unstable(self.rows)

    @property
    def grid_axes(self):
        return [a for a in self.axes if a["kind"] == "grid"]

    @property
    def perturb_axes(self):
        return [a for a in self.axes if a["kind"] == "perturb"]

    @classmethod
    def load(cls, path):
        """Read a sweep directory (or its results.csv)."""
        path = Path(path)
        directory = path.parent if path.suffix == ".csv" else path
        summary = json.loads((directory / "summary.json").read_text())
        axes = summary["axes"]
        integer_axes = {a["key"] for a in axes if a["kind"] == "grid" and all(isinstance(v, int) for v in a["values"])}
        rows, header = read_rows(directory / "results.csv", None, integer_axes)
        return cls([rows[i] for i in sorted(rows)], tuple(header or ()), axes, summary, directory)


def summarize(base, axes, samples, seed, overrides, fp, total, rows, computed, skipped, elapsed, workers,
              scheduler, status):
    """The summary.json dict of a sweep: its set-up, point counts, times and ``status``."""
    done = list(rows.values())
    errors = sum(1 for r in done if r["error"])
    ok = [r for r in done if not r["error"]]
    diverged = sum(1 for r in ok if r["diverged"])
    c = resolve_force(base).sections["control"]          # k_p, k_i as the runs use them
    return {
        "status": status,
        "scenario": base.name, "source": base.source,
        "overrides": {k: v for k, v in overrides.items()},
        "axes": [a.as_dict() for a in axes], "samples": int(samples), "seed": int(seed),
        "fingerprint": fp,
        "points": {"total": total, "finished": len(done), "computed_this_run": computed,
                   "skipped_finished": skipped, "errors": errors, "diverged": diverged,
                   "unstable": int(unstable(ok).sum()) if ok else 0},
        "diverged_fraction": diverged / len(ok) if ok else None,
        "control": {"kp": c["kp"], "ki": c["ki"], "rate": c["rate"], "force_delay": c["force_delay"]},
        "simulated_time_s": base.sections["sim"]["duration"],
        "total_wall_time_s": elapsed,
        "simulation_wall_time_s": float(sum(r["wall_time_s"] for r in ok if math.isfinite(r["wall_time_s"]))),
        "points_per_second": computed / elapsed if elapsed > 0 else None,
        "workers": workers,
        "scheduler": None if scheduler is None else (scheduler if isinstance(scheduler, str) else repr(scheduler)),
    }
