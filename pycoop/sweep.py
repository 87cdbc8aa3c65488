"""Sweeps: many closed-loop runs over a grid and/or random perturbations of scenario values.

    from pycoop.sweep import sweep
    res = sweep("seed", grid={"control.kp": (0.1, 0.9, 9), "control.force_delay": (0, 0.04, 21)},
                overrides={"sim.duration": 3.0}, out="out/kp_delay")
    res = sweep("seed", perturb={"object.mass": "20%", "object.inertia": "±1.0"},
                samples=500, seed=1, out="out/robust")

Axes are scenario keys ``section.key`` (any scalar key that ``Scenario.with_overrides``
accepts: ``object.mass``, ``control.kp``, ``sim.duration`` ...).

* ``grid={key: (start, stop, count)}`` -- ``count`` values from ``start`` to ``stop``
  inclusive (``numpy.linspace``); a string ``"start:stop:count"`` or an explicit list of
  values is accepted too.  Several grid axes form the full product (the last axis varies
  fastest).
* ``perturb={key: "20%"}`` -- uniform in ``[v (1 - 0.2), v (1 + 0.2)]`` around the
  scenario's value ``v``; ``"±2.0"`` (or ``"+-2.0"``) -- uniform in ``[v - 2, v + 2]``.
  Drawn ``samples`` times; with a grid as well, every grid point gets ``samples`` draws
  (point index = grid index × samples + sample index).  The draws of point ``i`` come from
  ``numpy.random.default_rng([seed, i])``, so a point's values depend only on (seed, i):
  the table is the same whatever the number of workers or the order of completion.

Every axis is validated before any simulation runs: unknown key, a key that is not a scalar,
an empty or non-finite range, a relative perturbation of a zero value, and values the scenario
rejects (``with_overrides`` and the controller set-up are tried on each axis's extreme values)
raise :class:`SweepAxisError` (a ``ScenarioError``) naming the axis.

Each point runs ``pycoop.simulate(..., on_diverge="flag")`` in a worker process: a local
``ProcessPoolExecutor`` sized to the cores by default (``workers=1``: in this process), or a
Dask distributed cluster with ``scheduler="tcp://host:8786"`` / ``scheduler="local"`` (a
``LocalCluster`` on this machine) / a ``distributed.Client``.  A point whose simulation raises
(e.g. a singular start) is recorded with ``error`` set and does not stop the sweep.

With ``out=DIR``: ``DIR/results.csv`` (one row per point, appended as points finish and
rewritten sorted by ``index`` at the end) and ``DIR/summary.json``.  Re-running the same
sweep into the same DIR reads the finished rows and computes only the missing points; a
different sweep (other axes, seed, samples, overrides or scenario) into the same DIR is refused.
"""
from __future__ import annotations

import csv
import hashlib
import itertools
import json
import math
import os
import re
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import ScenarioError

__all__ = ["sweep", "SweepResult", "SweepAxisError", "Axis", "parse_axes", "COLUMNS_METRICS",
           "WALL_TIME_COLUMNS", "benchmark", "unstable"]

# per-point metric columns, in table order, after "index" and the axis columns
COLUMNS_METRICS = (
    "diverged", "cause", "fail_time_s",
    "max_position_error_rad", "final_position_error_rad",
    "max_force_error_N", "final_force_error_N",
    "final_object_m_kg", "final_object_I_kgm2",
    "max_closure_residual", "error",
    "wall_time_s", "point_time_s",
)
WALL_TIME_COLUMNS = ("wall_time_s", "point_time_s")
_FLOAT_COLUMNS = {"fail_time_s", "max_position_error_rad", "final_position_error_rad", "max_force_error_N",
                  "final_force_error_N", "final_object_m_kg", "final_object_I_kgm2", "max_closure_residual",
                  "wall_time_s", "point_time_s"}
_MAX_IN_FLIGHT_PER_WORKER = 4
_DASK_IN_FLIGHT_PER_WORKER = 16  # more latency to hide than a local pipe


class SweepAxisError(ScenarioError):
    """A sweep axis is malformed or gives values the scenario rejects; the message names it."""


# ---------------------------------------------------------------------------
# axes
# ---------------------------------------------------------------------------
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
    from .scenario import EXPERIMENT, SCHEMA
    section, dot, name = key.partition(".")
    if not dot or not name:
        raise SweepAxisError(f"{what} {key!r}: expected a scenario key section.key, e.g. control.kp")
    sections = ("world", "object") + EXPERIMENT
    if section not in sections:
        raise SweepAxisError(f"{what} {key!r}: unknown section {section!r}; expected one of {', '.join(sections)}")
    if name not in SCHEMA[section]:
        raise SweepAxisError(f"{what} {key!r}: unknown key {name!r} in [{section}]; "
                             f"known: {', '.join(SCHEMA[section])}")
    spec = SCHEMA[section][name]
    if spec["kind"] not in ("real", "gain", "int", "reals"):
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

    Raises SweepAxisError naming the axis.
    """
    from .simulation import build_params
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
    axes = [_grid_axis(scenario, k, v) for k, v in grid.items()]
    axes += [_perturb_axis(scenario, k, v) for k, v in perturb.items()]
    for k in base:
        if k in grid or k in perturb:
            raise SweepAxisError(f"axis {k!r}: also given as a fixed override")
    for axis in axes:
        extremes = ([axis.values[0], axis.values[-1]] if not axis.integer else list(axis.values)) \
            if axis.kind == "grid" else [axis.low, axis.high]
        if axis.kind == "grid":
            extremes = sorted(set(extremes + [min(axis.values), max(axis.values)]))
        for value in extremes:
            try:
                build_params(scenario.with_overrides({axis.key: value}))
            except (ScenarioError, ValueError) as exc:
                raise SweepAxisError(f"{'grid axis' if axis.kind == 'grid' else 'perturbation'} "
                                     f"{axis.key!r}: the scenario rejects {value!r}: {exc}") from None
    return axes


def _point_values(axes, samples, seed, index):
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


def _count(axes, samples):
    n = 1
    for a in axes:
        if a.kind == "grid":
            n *= len(a.values)
    return n * (samples if any(a.kind == "perturb" for a in axes) else 1)


# ---------------------------------------------------------------------------
# one point (runs in a worker)
# ---------------------------------------------------------------------------
def _nan_row():
    return {k: (float("nan") if k in _FLOAT_COLUMNS else "") for k in COLUMNS_METRICS}


def run_point(scenario, index, overrides):
    """Simulate one point; never raises: a failure is returned in ``error``."""
    from .simulation import simulate
    start = time.perf_counter()
    row = _nan_row()
    row["diverged"] = False
    try:
        result = simulate(scenario.with_overrides(overrides) if overrides else scenario, on_diverge="flag")
        s = result.summary()
        est = s["final_estimates"]
        row.update(diverged=bool(result.diverged), cause=result.cause,
                   fail_time_s=float(result.fail_time) if result.diverged else float("nan"),
                   max_position_error_rad=s["max_position_error_rad"],
                   final_position_error_rad=s["final_position_error_rad"],
                   max_force_error_N=s["max_force_error"], final_force_error_N=s["final_force_error"],
                   final_object_m_kg=est.get("object.m", float("nan")),
                   final_object_I_kgm2=est.get("object.I", float("nan")),
                   max_closure_residual=s["max_closure_residual"], wall_time_s=float(result.wall_time))
    except Exception as exc:  # recorded, the sweep goes on
        row["error"] = f"{type(exc).__name__}: {exc}".replace("\n", " ")
    row["point_time_s"] = time.perf_counter() - start
    return index, row


# ---------------------------------------------------------------------------
# table I/O
# ---------------------------------------------------------------------------
def _fmt(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (float, np.floating)):
        v = float(v)
        return "" if math.isnan(v) else repr(v)
    return str(v)


def _parse(column, text, integer_axes):
    if column == "index" or column in integer_axes:
        return int(text)
    if column == "diverged":
        if text not in ("true", "false"):
            raise ValueError(text)
        return text == "true"
    if column in ("cause", "error"):
        return text
    return float("nan") if text == "" else float(text)


def _read_rows(path, columns, integer_axes=()):
    """Complete, well-formed rows of a results.csv (a truncated last line is dropped)."""
    rows = {}
    if not path.exists():
        return rows, None
    with open(path, newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if header is None:
            return rows, None
        for rec in reader:
            if len(rec) != len(header):
                continue
            try:
                row = {c: _parse(c, t, integer_axes) for c, t in zip(header, rec)}
            except (ValueError, KeyError):
                continue
            rows[row["index"]] = row
    return rows, header


def _write_rows(path, columns, rows):
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for i in sorted(rows):
            w.writerow([_fmt(rows[i][c]) for c in columns])
    os.replace(tmp, path)


# ---------------------------------------------------------------------------
# result
# ---------------------------------------------------------------------------
def unstable(rows):
    """The stability criterion used by the plots and tests, per row (numpy bool array).

    A point is *unstable* when its run diverged (a bound of ``sim.max_speed`` /
    ``sim.max_force`` was exceeded or a non-finite value appeared) or when its largest force
    error occurs in the last simulated second (``final_force_error_N >= max_force_error_N``):
    a stable loop's largest error is the start-up transient, an unstable one's keeps growing.
    Rows with an error are neither (False; see ``error``).
    """
    out = []
    for r in rows:
        if r.get("error"):
            out.append(False)
        else:
            out.append(bool(r["diverged"]) or bool(r["final_force_error_N"] >= r["max_force_error_N"]))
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
        rows, header = _read_rows(directory / "results.csv", None, integer_axes)
        return cls([rows[i] for i in sorted(rows)], tuple(header or ()), axes, summary, directory)


# ---------------------------------------------------------------------------
# progress
# ---------------------------------------------------------------------------
class _Progress:
    def __init__(self, total, done, enabled, stream=None):
        self.total, self.done0, self.done = total, done, done
        self.enabled = enabled
        self.stream = stream or sys.stderr
        self.tty = getattr(self.stream, "isatty", lambda: False)()
        self.start = time.perf_counter()
        self.last = -1.0
        self.last_pct = -1
        self.last_done = None

    def update(self, n=1, final=False):
        self.done += n
        if not self.enabled:
            return
        now = time.perf_counter()
        pct = int(100 * self.done / max(self.total, 1))
        if final and self.last_done == self.done:
            return
        if not final and (now - self.last < (0.2 if self.tty else 10.0)) and (self.tty or pct < self.last_pct + 10):
            return
        self.last, self.last_pct, self.last_done = now, pct, self.done
        elapsed = now - self.start
        new = self.done - self.done0
        rate = new / elapsed if elapsed > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else float("nan")
        width = 24
        fill = int(width * self.done / max(self.total, 1))
        bar = "#" * fill + "-" * (width - fill)
        eta = "--:--" if not math.isfinite(left) else f"{int(left // 60):d}:{int(left % 60):02d}"
        text = (f"sweep [{bar}] {self.done}/{self.total} points ({pct:3d} %), {rate:.1f} points/s, "
                f"{elapsed:.1f} s elapsed, about {eta} left")
        if self.tty:
            print("\r" + text, end="\n" if final else "", file=self.stream, flush=True)
        else:
            print(text, file=self.stream, flush=True)


# ---------------------------------------------------------------------------
# executors
# ---------------------------------------------------------------------------
def _cores():
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover
        return os.cpu_count() or 1


def _drive(submit, todo, in_flight, on_done):
    """Keep ``in_flight`` futures of ``submit(index, overrides)`` running until ``todo`` is done."""
    from concurrent.futures import FIRST_COMPLETED, wait
    it = iter(todo)
    pending = {submit(*nxt) for nxt in itertools.islice(it, in_flight)}
    try:
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in sorted(finished, key=id):
                on_done(*fut.result())
                nxt = next(it, None)
                if nxt is not None:
                    pending.add(submit(*nxt))
    except BaseException:
        for fut in pending:
            fut.cancel()
        raise


def _run_local(scenario, todo, workers, on_done, executor=None):
    """Run points ``todo`` = [(index, overrides)] on a process pool (or in-process)."""
    if executor is not None:
        n = getattr(executor, "_max_workers", workers or 1)
        _drive(lambda i, ov: executor.submit(run_point, scenario, i, ov), todo,
               n * _MAX_IN_FLIGHT_PER_WORKER, on_done)
        return
    if workers == 1:
        for index, ov in todo:
            on_done(*run_point(scenario, index, ov))
        return
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool
    try:
        with ProcessPoolExecutor(max_workers=workers, mp_context=_mp_context()) as pool:
            _drive(lambda i, ov: pool.submit(run_point, scenario, i, ov), todo,
                   workers * _MAX_IN_FLIGHT_PER_WORKER, on_done)
    except BrokenProcessPool as exc:
        raise RuntimeError(f"a worker process died ({exc}); the finished points are kept, "
                           f"re-run the same sweep into the same directory to resume") from None


def _mp_context():
    """fork while this process has one thread (fast, no re-import of __main__), else forkserver."""
    import multiprocessing as mp
    import threading
    methods = mp.get_all_start_methods()
    if "fork" in methods and threading.active_count() == 1:
        return mp.get_context("fork")
    if "forkserver" in methods:
        # no preload: the server starts with the cwd first on sys.path (``python -c``), which in
        # a source checkout would import the unbuilt tree; children get this process's sys.path
        return mp.get_context("forkserver")
    return mp.get_context("spawn")


def _dask_client(scheduler, workers):
    try:
        from distributed import Client, LocalCluster
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise RuntimeError("the Dask path needs dask.distributed: pip install 'dask[distributed]'") from exc
    if hasattr(scheduler, "submit"):
        return scheduler, None
    if scheduler == "local":
        cluster = LocalCluster(n_workers=workers or _cores(), threads_per_worker=1, processes=True,
                               dashboard_address=None)
        return Client(cluster), cluster
    return Client(scheduler), None


def _run_dask(scenario, todo, scheduler, workers, on_done):
    from distributed import as_completed
    client, cluster = _dask_client(scheduler, workers)
    try:
        n = max(1, sum(client.nthreads().values()))
        sc = client.scatter(scenario, broadcast=True, hash=False)  # a fresh key per sweep
        it = iter(todo)
        first = [client.submit(run_point, sc, i, ov, pure=False) for i, ov in
                 itertools.islice(it, n * _DASK_IN_FLIGHT_PER_WORKER)]
        ac = as_completed(first, with_results=True)  # results come with the completion message
        for fut, result in ac:
            if isinstance(result, BaseException):  # lost worker, cancelled, ...
                raise RuntimeError(f"the Dask cluster failed a point ({type(result).__name__}: {result}); "
                                   f"the finished points are kept, re-run to resume") from result
            on_done(*result)
            fut.release()
            nxt = next(it, None)
            if nxt is not None:
                ac.add(client.submit(run_point, sc, *nxt, pure=False))
    finally:
        if cluster is not None:
            client.close()
            cluster.close()


# ---------------------------------------------------------------------------
# the sweep
# ---------------------------------------------------------------------------
def _fingerprint(scenario, axes, samples, seed, overrides):
    spec = {"scenario": scenario.name, "scenario_values": repr(scenario._raw()),
            "overrides": {k: repr(v) for k, v in sorted((overrides or {}).items())},
            "axes": [a.as_dict() for a in axes], "samples": int(samples), "seed": int(seed)}
    return hashlib.sha256(json.dumps(spec, sort_keys=True, default=repr).encode()).hexdigest()[:16]


def sweep(scenario, grid=None, perturb=None, samples=0, seed=0, out=None, workers=None, scheduler=None,
          progress=True, overrides=None, max_points=None):
    """Run closed-loop simulations over ``grid`` × ``perturb`` samples (see the module doc).

    Parameters
    ----------
    scenario : Scenario, path or built-in name
    grid : {key: (start, stop, count) | "start:stop:count" | [values]}
    perturb : {key: "P%" | "±A"}
    samples : draws per grid point (required >= 1 with ``perturb``)
    seed : int, seeds ``default_rng([seed, point index])``
    out : directory for results.csv and summary.json (resumable); None: nothing written
    workers : processes (default: the cores); 1 runs in this process; with
        ``scheduler="local"`` the number of Dask workers
    scheduler : None (a local process pool), "local" (a Dask LocalCluster), a Dask scheduler
        address, a ``distributed.Client``, or a ``concurrent.futures.Executor`` (used as is)
    progress : progress bar on stderr
    overrides : {key: value} fixed for every point (``--set``)
    max_points : compute at most this many new points in this call (the rest stay to a re-run)

    Returns
    -------
    SweepResult
    """
    from .scenario import load_scenario
    t0 = time.perf_counter()
    base = load_scenario(scenario)
    overrides = dict(overrides or {})
    axes = parse_axes(base, grid, perturb, samples, overrides)
    if overrides:
        base = base.with_overrides(overrides)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, (int, np.integer))
                                or workers < 1):
        raise ValueError(f"workers: expected a whole number >= 1, got {workers!r}")
    total = _count(axes, samples)
    keys = [a.key for a in axes]
    columns = ("index", *keys, *COLUMNS_METRICS)
    integer_axes = {a.key for a in axes if a.integer}
    fp = _fingerprint(base, axes, samples, seed, overrides)

    rows = {}
    out_dir = Path(out) if out is not None else None
    csv_path = out_dir / "results.csv" if out_dir else None
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        old_summary = out_dir / "summary.json"
        if old_summary.exists():
            try:
                old_fp = json.loads(old_summary.read_text()).get("fingerprint")
            except (json.JSONDecodeError, OSError):
                old_fp = None
            if csv_path.exists() and old_fp not in (None, fp):
                raise ValueError(f"out {str(out_dir)!r}: holds a different sweep (fingerprint {old_fp}, this one "
                                 f"{fp}); use another directory or delete it")
        rows, header = _read_rows(csv_path, columns, integer_axes)
        if header is not None and tuple(header) != columns:
            raise ValueError(f"out {str(out_dir)!r}: results.csv has columns {header}, this sweep {list(columns)}")
        for i, row in list(rows.items()):
            if not 0 <= i < total:
                raise ValueError(f"out {str(out_dir)!r}: results.csv has point {i}, this sweep has {total}")
            want = _point_values(axes, samples, seed, i)
            if any(row[k] != v for k, v in want.items()):
                raise ValueError(f"out {str(out_dir)!r}: results.csv point {i} has other values than this sweep")
        _write_rows(csv_path, columns, rows)  # drop a truncated last line before appending
        _write_summary(out_dir, base, axes, samples, seed, overrides, fp, total, rows, 0, len(rows),
                       time.perf_counter() - t0, workers, scheduler, status="running")

    skipped = len(rows)
    todo = [(i, _point_values(axes, samples, seed, i)) for i in range(total) if i not in rows]
    if max_points is not None:
        todo = todo[:max_points]
    bar = _Progress(total, skipped, progress)
    fh = open(csv_path, "a", newline="") if csv_path else None
    writer = csv.writer(fh) if fh else None
    computed = 0
    values_of = dict(todo)

    def on_done(index, metrics):
        nonlocal computed
        row = {"index": index, **values_of[index], **metrics}
        rows[index] = row
        computed += 1
        if writer is not None:
            writer.writerow([_fmt(row[c]) for c in columns])
            fh.flush()
        bar.update()

    n_workers = workers if workers is not None else (None if scheduler else _cores())
    from concurrent.futures import Executor
    try:
        if isinstance(scheduler, Executor):
            _run_local(base, todo, None, on_done, executor=scheduler)
        elif scheduler is None:
            _run_local(base, todo, min(n_workers, max(1, len(todo))), on_done)
        else:
            _run_dask(base, todo, scheduler, n_workers, on_done)
    finally:
        if fh is not None:
            fh.close()
        elapsed = time.perf_counter() - t0
        if out_dir is not None:
            _write_rows(csv_path, columns, rows)
            summary = _write_summary(out_dir, base, axes, samples, seed, overrides, fp, total, rows, computed,
                                     skipped, elapsed, n_workers, scheduler,
                                     status="complete" if len(rows) == total else "incomplete")
    bar.update(0, final=True)
    if out_dir is None:
        summary = _summary(base, axes, samples, seed, overrides, fp, total, rows, computed, skipped, elapsed,
                           n_workers, scheduler, "complete" if len(rows) == total else "incomplete")
    return SweepResult([rows[i] for i in sorted(rows)], columns, [a.as_dict() for a in axes], summary, out_dir,
                       computed=computed, skipped=skipped)


def _summary(base, axes, samples, seed, overrides, fp, total, rows, computed, skipped, elapsed, workers,
             scheduler, status):
    done = list(rows.values())
    errors = sum(1 for r in done if r["error"])
    ok = [r for r in done if not r["error"]]
    diverged = sum(1 for r in ok if r["diverged"])
    c = base.sections["control"]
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


def _write_summary(out_dir, *args, status):
    summary = _summary(*args, status=status)
    tmp = out_dir / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2, default=repr) + "\n")
    os.replace(tmp, out_dir / "summary.json")
    return summary


# ---------------------------------------------------------------------------
# benchmark (issue 6): throughput against workers, and the Dask path's overhead
# ---------------------------------------------------------------------------
def benchmark(points=24, duration=12.0, repeats=3, stream=None):
    """Simulations per second with 1 and 2 local workers and with a 2-worker Dask LocalCluster.

    Every configuration runs the same sweep: ``points`` seed-scenario runs of ``duration``
    simulated seconds (a k_p grid 0.3..0.6, so the runs differ), ``repeats`` times, the
    configurations interleaved within each repeat; the best repeat is kept (the machine is
    shared).  Start-up is excluded and timed separately: the process pools
    (``ProcessPoolExecutor``, forkserver) and the Dask ``LocalCluster`` (2 worker processes,
    1 thread each) are created and warmed once, then passed in as ``scheduler``.

    The Dask overhead is measured twice: on the seed-length points, and on the same number of
    one-tick points (``sim.duration`` = 1 ms), where the per-point cost is nearly all
    scheduling and transport.

    Returns a dict; ``parallel_efficiency`` = (rate with 2) / (2 × rate with 1), against the
    in-process run and against a 1-process pool; ``dask_overhead_per_point_ms`` = (Dask time −
    2-process pool time) / points.
    """
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    from distributed import Client, LocalCluster
    stream = stream or sys.stderr
    grid = {"control.kp": (0.3, 0.6, points)}
    ov = {"sim.duration": float(duration)}
    res = {"points": points, "duration_s": duration, "repeats": repeats, "cores": _cores()}

    def timed(overrides=ov, **kw):
        t = time.perf_counter()
        sweep("seed", grid=grid, overrides=overrides, progress=False, **kw)
        return time.perf_counter() - t

    ctx = _mp_context()
    starts = {}
    t = time.perf_counter()
    pool1 = ProcessPoolExecutor(1, mp_context=ctx)
    pool2 = ProcessPoolExecutor(2, mp_context=ctx)
    warm = {"control.kp": (0.3, 0.6, 4)}
    for pool in (pool1, pool2):
        sweep("seed", grid=warm, overrides={"sim.duration": 0.01}, scheduler=pool, progress=False)
    starts["local_pools_s"] = time.perf_counter() - t
    t = time.perf_counter()
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(cluster)
    sweep("seed", grid=warm, overrides={"sim.duration": 0.01}, scheduler=client, progress=False)
    starts["dask_cluster_s"] = time.perf_counter() - t
    configs = {"in_process": {"workers": 1}, "pool_1": {"scheduler": pool1}, "pool_2": {"scheduler": pool2},
               "dask_2": {"scheduler": client}}
    times = {k: [] for k in configs}
    empty = {"sim.duration": 0.001}  # one control tick: the per-point cost without the simulation
    empty_times = {"pool_2": [], "dask_2": []}
    try:
        for _ in range(repeats):
            for name, kw in configs.items():
                times[name].append(timed(**kw))
            for name in empty_times:
                empty_times[name].append(timed(overrides=empty, **configs[name]))
    finally:
        client.close()
        cluster.close()
        pool1.shutdown()
        pool2.shutdown()
    import statistics
    best = {k: min(v) for k, v in times.items()}
    median = {k: statistics.median(v) for k, v in times.items()}
    empty_best = {k: min(v) for k, v in empty_times.items()}
    for k, v in times.items():
        print(f"{k:10s} best {v and min(v):.3f} s  all {[round(x, 3) for x in v]}", file=stream)
    rate = {k: points / v for k, v in best.items()}
    res.update({
        "times_s": times, "best_s": best,
        "sims_per_s": rate,
        "parallel_efficiency_vs_in_process": rate["pool_2"] / (2 * rate["in_process"]),
        "parallel_efficiency_vs_pool_1": rate["pool_2"] / (2 * rate["pool_1"]),
        "dask_overhead_per_point_ms": 1e3 * (best["dask_2"] - best["pool_2"]) / points,
        "median_s": median,
        "parallel_efficiency_vs_in_process_medians": median["in_process"] / (2 * median["pool_2"]),
        "dask_overhead_per_point_ms_medians": 1e3 * (median["dask_2"] - median["pool_2"]) / points,
        "empty_point_ms": {k: 1e3 * v / points for k, v in empty_best.items()},
        "dask_overhead_per_empty_point_ms": 1e3 * (empty_best["dask_2"] - empty_best["pool_2"]) / points,
        "empty_times_s": empty_times,
        "start_up_s": starts,
    })
    return res
