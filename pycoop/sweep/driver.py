"""The sweep itself: validate the axes, resume from the directory, run the missing points and
write the table and summary as they finish (see :mod:`pycoop.sweep` for the whole story)."""
from __future__ import annotations

import csv
import itertools
import time
from concurrent.futures import Executor
from pathlib import Path

import numpy as np

from ..scenario import load_scenario
from .axes import count_points, parse_axes, point_values
from .lock import acquire
from .progress import Progress
from .result import SweepResult, metric_columns, summarize
from .runner import cores, run_dask, run_local
from .store import fingerprint, format_cell, resume, write_rows, write_summary

__all__ = ["sweep"]


def sweep(scenario, grid=None, perturb=None, samples=0, seed=0, out=None, workers=None, scheduler=None,
          progress=True, overrides=None, max_points=None):
    """Run closed-loop simulations over ``grid`` × ``perturb`` samples (see :mod:`pycoop.sweep`).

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
    t0 = time.perf_counter()
    base = load_scenario(scenario)
    overrides = dict(overrides or {})
    axes = parse_axes(base, grid, perturb, samples, overrides)
    if overrides:
        base = base.with_overrides(overrides)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, (int, np.integer))
                                or workers < 1):
        raise ValueError(f"workers: expected a whole number >= 1, got {workers!r}")
    total = count_points(axes, samples)
    keys = [a.key for a in axes]
    columns = ("index", *keys, *metric_columns(base))
    integer_axes = {a.key for a in axes if a.integer}
    fp = fingerprint(base, axes, samples, seed, overrides)

    out_dir = Path(out) if out is not None else None
    csv_path = out_dir / "results.csv" if out_dir else None
    rows = {}
    lock = acquire(out_dir) if out_dir is not None else None
    if out_dir is not None:
        try:
            rows = resume(out_dir, columns, integer_axes, fp, total, lambda i: point_values(axes, samples, seed, i))
        except BaseException:
            lock.release()
            raise
        write_summary(out_dir, summarize(base, axes, samples, seed, overrides, fp, total, rows, 0, len(rows),
                                         time.perf_counter() - t0, workers, scheduler, status="running"))

    skipped = len(rows)
    # the points to run, made one at a time as the executors take them
    todo = ((i, point_values(axes, samples, seed, i)) for i in range(total) if i not in rows)
    n_todo = total - skipped
    if max_points is not None:
        todo, n_todo = itertools.islice(todo, max_points), min(n_todo, max_points)
    bar = Progress(total, skipped, progress)
    fh = open(csv_path, "a", newline="") if csv_path else None
    writer = csv.writer(fh) if fh else None
    computed = 0

    def on_done(index, metrics):
        nonlocal computed
        row = {"index": index, **point_values(axes, samples, seed, index), **metrics}
        rows[index] = row
        computed += 1
        if writer is not None:
            writer.writerow([format_cell(row[c]) for c in columns])
            fh.flush()
        bar.update()

    n_workers = workers if workers is not None else (None if scheduler else cores())
    try:
        if isinstance(scheduler, Executor):
            run_local(base, todo, None, on_done, executor=scheduler)
        elif scheduler is None:
            run_local(base, todo, min(n_workers, max(1, n_todo)), on_done)
        else:
            run_dask(base, todo, scheduler, n_workers, on_done)
    finally:
        if fh is not None:
            fh.close()
        elapsed = time.perf_counter() - t0
        summary = summarize(base, axes, samples, seed, overrides, fp, total, rows, computed, skipped, elapsed,
                            n_workers, scheduler, status="complete" if len(rows) == total else "incomplete")
        if out_dir is not None:
            write_rows(csv_path, columns, rows)
            write_summary(out_dir, summary)
            lock.release()
    bar.update(0, final=True)
    return SweepResult([rows[i] for i in sorted(rows)], columns, [a.as_dict() for a in axes], summary, out_dir,
                       computed=computed, skipped=skipped)
