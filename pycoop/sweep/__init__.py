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
rejects (``with_overrides``, the controller set-up and the start check of ``Model`` are tried
on each axis's extreme values) raise :class:`SweepAxisError` (a ``ScenarioError``) naming the axis,
and so does a sweep of more than ``pycoop.limits.MAX_SWEEP_POINTS`` points; the points are made
one at a time as the executors take them.

Each point runs ``pycoop.simulate(..., on_diverge="flag")`` in a worker process: a local
``ProcessPoolExecutor`` sized to the cores by default (``workers=1``: in this process), or a
Dask distributed cluster with ``scheduler="tcp://host:8786"`` / ``scheduler="local"`` (a
``LocalCluster`` on this machine) / a ``distributed.Client``.  A point whose simulation raises
(e.g. a singular start) is recorded with ``error`` set and does not stop the sweep.  A local
worker exits within a quarter of a second of its sweep process dying (a killed sweep leaves no
worker running).

With ``out=DIR``: ``DIR/results.csv`` (one row per point, appended as points finish and
rewritten sorted by ``index`` at the end) and ``DIR/summary.json``.  Re-running the same
sweep into the same DIR reads the finished rows and computes only the missing points; a
different sweep (other axes, seed, samples, overrides or scenario) into the same DIR is refused.

The modules: ``axes`` (validation, point values), ``runner`` (one point; in-process, process-pool
and Dask executors), ``store`` (results.csv, summary.json, resume), ``result`` (``SweepResult``,
the stability criterion, the summary), ``progress``, ``driver`` (``sweep``), ``plots`` (the
figures). The executors' throughput is measured by :mod:`pycoop.benchmarks.sweep_throughput`.
"""
from .axes import Axis, SweepAxisError, parse_axes
from .driver import sweep
from .result import COLUMNS_METRICS, WALL_TIME_COLUMNS, SweepResult, unstable

__all__ = ["sweep", "SweepResult", "SweepAxisError", "Axis", "parse_axes", "COLUMNS_METRICS",
           "WALL_TIME_COLUMNS", "unstable"]
