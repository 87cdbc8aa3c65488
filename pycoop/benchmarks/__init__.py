"""The benchmarks of ``pycoop bench``: our figures beside MuJoCo's and Pinocchio's, measured in one run.

Outside the runtime: nothing in ``pycoop`` imports this package except the ``pycoop bench``
command (``pycoop.cli.bench``). Its C timing loops are a library of their own, libpycoop_bench
(``cbuild/bench``, :mod:`._native`), installed beside the runtime and linked to it.

Modules, each one part of the run:

- :mod:`.run` — :func:`run_benchmarks`, the whole ``pycoop bench`` run as one dict;
- :mod:`.scenarios` — what is measured (the seed, the built-in dual-ur5 under the bench's loop)
  and the kernels' inputs; :mod:`.timing` — medians of repeated timings;
- :mod:`.planar`, :mod:`.spatial`, :mod:`.experiment`, :mod:`.binding` — the figures;
- :mod:`.engines`, :mod:`.mujoco_planar`, :mod:`.mujoco_spatial`, :mod:`.pinocchio_planar` — the
  baselines (optional extras: ``pip install ".[bench]"``);
- :mod:`.work_precision`, :mod:`.work_precision_plot` — error against cost;
- :mod:`.instructions` — machine instructions per tick (callgrind);
- :mod:`.independent_dynamics` — the planar two-arm dynamics from first principles in numpy, the
  independent reference the Pinocchio baseline (and the tests) are checked against;
- :mod:`.sweep_throughput` — the sweep executors' throughput.
"""
from .run import run_benchmarks

__all__ = ["run_benchmarks"]
