"""Running a sweep's points: one point (:func:`run_point`, in a worker), and the executors
that run many: in this process, a local process pool, or a Dask distributed cluster.

Every executor keeps a bounded number of points in flight and hands each finished point to
``on_done(index, metrics)`` in this process, as it finishes.
"""
from __future__ import annotations

import itertools
import multiprocessing as mp
import os
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from .. import mechanisms, simulation
from .result import FLOAT_COLUMNS, channel_columns, inertia_columns, metric_columns

__all__ = ["run_point", "run_local", "run_dask", "cores", "mp_context"]

_MAX_IN_FLIGHT_PER_WORKER = 4
_PARENT_POLL = 0.25  # s between a worker's checks that its sweep still runs
_DASK_IN_FLIGHT_PER_WORKER = 16  # more latency to hide than a local pipe


def _nan_row(columns):
    """A row of the metric ``columns`` before a run: NaN for the reals, empty for the texts."""
    return {k: (float("nan") if k in FLOAT_COLUMNS else "") for k in columns}


def run_point(scenario, index, overrides):
    """Simulate one point; never raises: a failure is returned in ``error``.

    Parameters
    ----------
    scenario : Scenario
        The sweep's base scenario (fixed overrides applied).
    index : int
        The point's index in the table.
    overrides : dict
        {"section.key": value} of this point's swept values.

    Returns
    -------
    (int, dict)
        ``index`` and the point's metric columns (``result.metric_columns(scenario)``).
    """
    start = time.perf_counter()
    columns = metric_columns(scenario)
    row = _nan_row(columns)
    row["diverged"] = False
    try:
        result = simulation.simulate(scenario.with_overrides(overrides) if overrides else scenario, on_diverge="flag")
        s = result.summary()
        est = s["final_estimates"]
        kind = mechanisms.of(scenario)
        channels, inertia = channel_columns(kind), inertia_columns(kind)
        row.update(diverged=bool(result.diverged), cause=result.cause,
                   fail_time_s=float(result.fail_time) if result.diverged else float("nan"),
                   max_position_error_rad=s["max_position_error_rad"],
                   final_position_error_rad=s["final_position_error_rad"],
                   max_force_error_N=s["max_force_error"], final_force_error_N=s["final_force_error"],
                   **{k: s[k] for k in channels},
                   force_error_growth=s["force_error_growth"],
                   final_object_m_kg=est.get("object.m", float("nan")),
                   **{column: est.get(name, float("nan")) for column, name in inertia.items()},
                   max_closure_residual=s["max_closure_residual"], wall_time_s=float(result.wall_time))
    except Exception as exc:  # recorded, the sweep goes on
        row["error"] = f"{type(exc).__name__}: {exc}".replace("\n", " ")
    row["point_time_s"] = time.perf_counter() - start
    return index, row


def cores():
    """The CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover
        return os.cpu_count() or 1


def _exit_with_parent(parent):
    """Worker initializer: a thread ends the worker within ``_PARENT_POLL`` s of its sweep
    process ``parent`` (pid) dying, or of the worker's own parent changing (a killed sweep's
    workers would otherwise wait on their queue for ever)."""
    ppid = os.getppid()

    def watch():
        while True:
            time.sleep(_PARENT_POLL)
            try:
                os.kill(parent, 0)
            except ProcessLookupError:
                os._exit(1)
            except PermissionError:  # pragma: no cover - a pid reused by another user
                os._exit(1)
            if os.getppid() != ppid:
                os._exit(1)

    threading.Thread(target=watch, name="pycoop-sweep-parent", daemon=True).start()


def _drive(submit, todo, in_flight, on_done):
    """Keep ``in_flight`` futures of ``submit(index, overrides)`` running until ``todo`` is done."""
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


def run_local(scenario, todo, workers, on_done, executor=None):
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
    try:
        with ProcessPoolExecutor(max_workers=workers, mp_context=mp_context(), initializer=_exit_with_parent,
                                 initargs=(os.getpid(),)) as pool:
            _drive(lambda i, ov: pool.submit(run_point, scenario, i, ov), todo,
                   workers * _MAX_IN_FLIGHT_PER_WORKER, on_done)
    except BrokenProcessPool as exc:
        raise RuntimeError(f"a worker process died ({exc}); the finished points are kept, "
                           f"re-run the same sweep into the same directory to resume") from None


def mp_context():
    """fork while this process has one thread (fast, no re-import of __main__), else forkserver."""
    methods = mp.get_all_start_methods()
    if "fork" in methods and threading.active_count() == 1:
        return mp.get_context("fork")
    if "forkserver" in methods:
        # no preload: the server starts with the cwd first on sys.path (``python -c``), which in
        # a source checkout would import the unbuilt tree; children get this process's sys.path
        return mp.get_context("forkserver")
    return mp.get_context("spawn")


def _dask_client(scheduler, workers):
    """(client, cluster or None) for ``scheduler``: a Client as is, "local" (a LocalCluster) or an address."""
    try:
        from distributed import Client, LocalCluster
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise RuntimeError("the Dask path needs dask.distributed: pip install 'dask[distributed]'") from exc
    if hasattr(scheduler, "submit"):
        return scheduler, None
    if scheduler == "local":
        cluster = LocalCluster(n_workers=workers or cores(), threads_per_worker=1, processes=True,
                               dashboard_address=None)
        return Client(cluster), cluster
    return Client(scheduler), None


def run_dask(scenario, todo, scheduler, workers, on_done):
    """Run points ``todo`` = [(index, overrides)] on a Dask cluster (see :func:`_dask_client`)."""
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
