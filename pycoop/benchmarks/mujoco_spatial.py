"""MuJoCo baseline of ``pycoop bench`` for a spatial scenario: its step timed, and its free fall.

The model is :func:`pycoop.mjcf.mjcf_from_spatial`'s (the same URDF chains and object as ours,
two welds), compiled by :func:`pycoop.mjcf.mujoco_spatial_model`.
"""
import statistics

import numpy as np

from ..mjcf import reset_start, weld_violation
from .engines import mujoco_step_sample

__all__ = ["mujoco_spatial_step_ns", "mujoco_free_fall"]


def mujoco_spatial_step_ns(m, steps=1000, repeats=7):
    """Median ns per ``mj_step`` of ``m`` (from :func:`pycoop.mjcf.mujoco_spatial_model`), looped in C.

    Each repeat is a :func:`pycoop.benchmarks.engines.mujoco_step_sample`: from the keyframe
    ``start`` with zero control the chain falls under gravity, so the welds are loaded and the
    constraint solver works as in a moving run. Returns a dict: ``c_loop_ns`` (median ns per
    step), ``steps``, ``repeats``, ``solver_iterations`` (mean solver iterations per step over the
    first 200 steps), ``nefc`` (constraint rows at the start), ``nq``, ``nv``.
    """
    import mujoco
    steps, repeats = int(steps), int(repeats)
    if steps < 1 or repeats < 1:
        raise ValueError(f"steps and repeats must be positive, got steps={steps}, repeats={repeats}")
    d = mujoco.MjData(m)
    reset_start(m, d)
    mujoco.mj_forward(m, d)
    nefc = int(d.nefc)
    iterations = []
    for _ in range(min(steps, 200)):  # also the warm-up
        mujoco.mj_step(m, d)
        iterations.append(int(d.solver_niter[0]))
    samples = [mujoco_step_sample(m, d, steps) for _ in range(repeats)]
    return {"c_loop_ns": float(statistics.median(samples)), "steps": steps, "repeats": repeats,
            "solver_iterations": float(np.mean(iterations)), "nefc": nefc, "nq": int(m.nq), "nv": int(m.nv)}


def mujoco_free_fall(m, seconds=0.05):
    """MuJoCo's state after ``seconds`` of free fall (zero control) from the keyframe ``start``.

    Returns a dict: ``q`` (12: arm a then arm b joints), ``object_position`` (3, m),
    ``weld_violation_m`` and ``weld_violation_rad`` (max over both arms,
    :func:`pycoop.mjcf.weld_violation`),
    the same at the start (``weld_violation_m_t0``, ``weld_violation_rad_t0``), ``seconds``.
    """
    import mujoco
    d = mujoco.MjData(m)
    reset_start(m, d)
    v0 = weld_violation(m, d)
    mujoco.mj_step(m, d, nstep=int(round(seconds / m.opt.timestep)))
    v1 = weld_violation(m, d)
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object")
    return {"seconds": float(seconds), "q": d.qpos[:12].copy(), "object_position": d.xpos[body].copy(),
            "weld_violation_m": max(v[0] for v in v1.values()), "weld_violation_rad": max(v[1] for v in v1.values()),
            "weld_violation_m_t0": max(v[0] for v in v0.values()),
            "weld_violation_rad_t0": max(v[1] for v in v0.values())}
