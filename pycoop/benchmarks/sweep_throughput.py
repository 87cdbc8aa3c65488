"""Throughput of the sweep's executors against workers, and the Dask path's overhead.

Run as ``python -c "from pycoop.benchmarks.sweep_throughput import benchmark; print(benchmark())"``
(needs ``pip install ".[dask]"``).
"""
import statistics
import sys
import time

from ..sweep import sweep
from ..sweep.runner import cores, mp_context

__all__ = ["benchmark"]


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
    from concurrent.futures import ProcessPoolExecutor

    from distributed import Client, LocalCluster
    stream = stream or sys.stderr
    grid = {"control.kp": (0.3, 0.6, points)}
    ov = {"sim.duration": float(duration)}
    res = {"points": points, "duration_s": duration, "repeats": repeats, "cores": cores()}

    def timed(overrides=ov, **kw):
        t = time.perf_counter()
        sweep("seed", grid=grid, overrides=overrides, progress=False, **kw)
        return time.perf_counter() - t

    ctx = mp_context()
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
