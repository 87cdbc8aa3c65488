"""The engines ``pycoop bench`` compares with: which are importable, and MuJoCo's timed run.

MuJoCo and Pinocchio are optional extras (``pip install ".[bench]"``), imported inside the
functions that use them; :func:`available` says why one is missing.
"""
import time

from ..mjcf import reset_start

__all__ = ["available", "mujoco_step_sample", "install_hint"]


def available():
    """{"mujoco": None or reason, "pinocchio": None or reason}: None when importable."""
    out = {}
    for key, module in (("mujoco", "mujoco"), ("pinocchio", "pinocchio")):
        try:
            __import__(module)
            out[key] = None
        except Exception as exc:  # ImportError, or a broken binary wheel
            out[key] = f"{type(exc).__name__}: {exc}"
    return out


def install_hint(why):
    """The ``skipped`` entry of a missing engine: its reason and the extra that installs it."""
    return f"not installed ({why}); pip install .[bench]"


def mujoco_step_sample(m, d, steps):
    """ns per step of one timed run: reset ``d`` to the keyframe ``start``, then
    ``mj_step(m, d, nstep=steps)`` with zero control (looped in C)."""
    import mujoco
    reset_start(m, d)
    t0 = time.perf_counter_ns()
    mujoco.mj_step(m, d, nstep=steps)
    return (time.perf_counter_ns() - t0) / steps
