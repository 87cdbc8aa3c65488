"""The built-in 3-D experiment's run time (``pycoop bench``, under ``"experiment"``).

``pycoop.simulate("dual-ur5")``: its 12 s (the seed's length) at its 2 kHz, wall time per simulated
second, beside MuJoCo's own rollout of the same arms and box (``pycoop.mjcf``'s MJCF:
two welds) over the same simulated time at the same time step with no controller (zero applied
force from the start, ``mj_step`` looped in C), Euler and RK4. Medians over repeats, interleaved
so that all see the same load; ratios per repeat.
"""
import statistics

from .. import defaults
from ..mjcf import mjcf_from_spatial, mujoco_spatial_model
from ..scenario import load_scenario
from ..simulation import simulate
from .engines import available, mujoco_step_sample
from .scenarios import SPATIAL

__all__ = ["experiment_benchmarks", "SCENARIO"]

#: The built-in scenario measured (as it is, its own loop).
SCENARIO = SPATIAL


def experiment_benchmarks(repeats=3):
    """Wall seconds per simulated second of the dual-ur5 run and of MuJoCo's rollout.

    Returns
    -------
    dict
        ``scenario``, ``simulated_s``, ``rate_hz``, ``ours_wall_s`` (one run, median),
        ``ours_s_per_s``; with MuJoCo installed, ``mujoco_{euler,rk4}_s_per_s`` and
        ``ours_vs_mujoco_{euler,rk4}`` (MuJoCo's cost over ours: > 1 means ours is faster).
    """
    scenario = defaults.resolve(load_scenario(SCENARIO))
    rate = scenario.sections["control"]["rate"]
    duration = scenario.sections["sim"]["duration"]
    steps = int(round(duration * rate))
    models, data = {}, {}
    if not available()["mujoco"]:
        import mujoco
        xml = mjcf_from_spatial(scenario)
        for key in ("euler", "rk4"):
            models[key] = mujoco_spatial_model(scenario, key, xml=xml, timestep=1.0 / rate)
            data[key] = mujoco.MjData(models[key])
    simulate(scenario)  # warm up (and the model's first load)
    samples = {"ours": [], **{key: [] for key in models}}
    for _ in range(max(1, repeats)):
        samples["ours"].append(simulate(scenario).wall_time)
        for key in models:
            samples[key].append(mujoco_step_sample(models[key], data[key], steps) * steps * 1e-9)
    ours = statistics.median(samples["ours"])
    out = {"scenario": SCENARIO, "simulated_s": duration, "rate_hz": rate, "ours_wall_s": ours,
           "ours_s_per_s": ours / duration}
    for key in models:
        out[f"mujoco_{key}_s_per_s"] = statistics.median(samples[key]) / duration
        out[f"ours_vs_mujoco_{key}"] = statistics.median(
            [theirs / mine for theirs, mine in zip(samples[key], samples["ours"])])
    return out
