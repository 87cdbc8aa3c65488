"""The planar figures of ``pycoop bench``: the seed's kernels, controller step and closed loop.

Figures (ns unless the key says ms; medians over repeats, ratios within the run):

- ``kernels``: each generated function timed in C (``pycoop_bench_kernel`` of libpycoop_bench,
  through the model table), from Python (``Kernel``) and, where CasADi is installed, by CasADi's
  own Python call; with its CasADi instruction count (manifest);
- terms + W (``terms`` + ``regressor``) in C, through the Python API and by CasADi;
- the controller step in C, sampled per step (p50, p99, p99.9);
- the closed loop: ``simulate("seed")``'s wall time per tick beside MuJoCo's step of the
  equivalent welded model, timed interleaved (:func:`closed_loop_against_mujoco`), and beside the
  Python loop of ``pycoop.python_loop`` (the same controller and plant in numpy);
- machine instructions per tick (callgrind, :mod:`pycoop.benchmarks.instructions`);
- Pinocchio's per-arm terms of both arms from Python.
"""
import os
import platform
import time

import numpy as np

from ..defaults import resolve
from .._pack import initial_state, pack
from ..model import Model
from ..python_loop import simulate_reference
from ..scenario import load_scenario
from ..simulation import simulate
from . import instructions
from ._native import controller, controller_samples, kernel_c_loop_ns
from .engines import available, install_hint, mujoco_step_sample
from .mujoco_planar import mujoco_model, mujoco_step_ns
from .pinocchio_planar import pinocchio_terms_ns
from .scenarios import PLANAR, planar_inputs
from .timing import median, median_ns

__all__ = ["planar_benchmarks", "closed_loop_against_mujoco", "machine"]


def machine():
    """'x86_64, <CPU model>, N CPUs, Python X.Y.Z' (the CPU model from /proc/cpuinfo where there is one)."""
    cpu = platform.processor()
    try:
        with open("/proc/cpuinfo") as info:
            cpu = next((line.split(":", 1)[1].strip() for line in info if line.startswith("model name")), cpu)
    except OSError:
        pass
    parts = [platform.machine(), cpu, f"{os.cpu_count()} CPUs", f"Python {platform.python_version()}"]
    return ", ".join(p for p in parts if p)


def _casadi_functions(library, out):
    """{name: casadi.Function} of the model's kernels rebuilt symbolically, or {} (the reason in
    ``out["casadi_skipped"]``) where CasADi is not installed."""
    try:
        from ..generate import symbolic_package
        return {f.name(): f for f in symbolic_package().kernels.build(library.prefix)}
    except ImportError as exc:
        out["casadi_skipped"] = f"CasADi not installed ({exc})"
        return {}


def planar_benchmarks(repeats=7):
    """The seed's figures (a JSON-ready dict; see the module doc), with ``skipped``: the engines
    and tools that are missing, and why."""
    model = Model(PLANAR)
    library = model.library
    values = planar_inputs(model)
    out = {"machine": machine(), "date": time.strftime("%Y-%m-%d"), "kernels": {}}
    casadi_functions = _casadi_functions(library, out)
    for name in library.manifest["kernels"]:
        spec = library.functions[name]
        kernel = library.kernel(name)
        inputs = [values[n] for n in kernel.input_names]
        for buf, v in zip(kernel._in, inputs):
            buf[...] = v
        row = {"instructions": spec["instructions"],
               "c_loop_ns": median([kernel_c_loop_ns(kernel, 2000, name) for _ in range(repeats)]),
               "python_kernel_ns": median_ns(lambda: kernel(*inputs), repeats)}
        if spec["name"] in casadi_functions:
            f = casadi_functions[spec["name"]]
            row["casadi_python_ns"] = median_ns(lambda: f(*inputs), repeats, 50)
        out["kernels"][name] = row
    k = out["kernels"]
    out["terms_plus_W_c_ns"] = k["terms"]["c_loop_ns"] + k["regressor"]["c_loop_ns"]
    out["terms_plus_W_instructions"] = k["terms"]["instructions"] + k["regressor"]["instructions"]
    q, dq = values["q"], values["dq"]
    out["terms_plus_W_python_api_ns"] = median_ns(
        lambda: (model.terms(q, dq), model.regressor(q, dq, values["dqr"], values["ddqr"])), repeats)
    if "casadi_python_ns" in k["terms"]:
        out["terms_plus_W_casadi_ns"] = k["terms"]["casadi_python_ns"] + k["regressor"]["casadi_python_ns"]

    # the controller step in C (per-step samples) at the start, arm b closed, a 10 N squeeze
    scenario = load_scenario(PLANAR)
    packed = pack(resolve(scenario), library)
    ctrl, _memory = controller(packed)
    x0 = initial_state(scenario, library)
    qfull = np.concatenate([x0[:3], model.dependent(x0[:3])])
    samples = controller_samples(ctrl, qfull, np.zeros(6), np.array([10.0, 10.0, 0.0]), 20000)[1000:]
    out["controller_step_ns_p50"] = float(np.percentile(samples, 50))
    out["controller_step_ns_p99"] = float(np.percentile(samples, 99))
    out["controller_step_ns_p999"] = float(np.percentile(samples, 99.9))
    simulate(PLANAR)  # warm up
    ref = simulate_reference(PLANAR, duration=0.5)
    out["python_reference_step_ns"] = ref.wall_time * 1e9 / (len(ref.t) - 1)

    missing = available()
    out["skipped"] = {key: install_hint(why) for key, why in missing.items() if why}
    if instructions.available() is None:   # machine instructions per tick (callgrind), beside the ns
        out["closed_loop_instructions_per_tick"] = instructions.instructions_per_tick(PLANAR, 0.5)[
            "instructions_per_tick"]
    else:
        out["skipped"]["instructions"] = instructions.available()
    out["mujoco_euler_step_ns"] = out["mujoco_rk4_step_ns"] = None
    if not missing["mujoco"]:
        for integrator in ("Euler", "RK4"):
            mj = mujoco_step_ns(scenario, integrator=integrator, repeats=repeats)
            key = integrator.lower()
            out[f"mujoco_{key}_step_ns_moving"] = mj["c_loop_ns_gravity"]
            out[f"mujoco_{key}_python_loop_ns"] = mj["python_loop_ns"]
        out["mujoco_version"] = mj["mujoco_version"]
    out.update(closed_loop_against_mujoco(scenario, repeats, mujoco=not missing["mujoco"]))
    out["speedup_c_loop_vs_python_loop"] = out["python_reference_step_ns"] / out["closed_loop_step_ns"]
    if not missing["pinocchio"]:
        pin = pinocchio_terms_ns(scenario, repeats=repeats)
        out["pinocchio_both_arms_terms_ns"] = pin["both_arms_ns"]
        out["pinocchio_version"] = pin["pinocchio_version"]
    return out


def closed_loop_against_mujoco(scenario, repeats=7, mujoco=True):
    """The seed's closed-loop tick beside MuJoCo's ``mj_step``, timed interleaved (paired samples).

    Each repeat times one ``simulate(scenario)`` run (wall time per tick) and then, on the same
    machine load, ``steps`` MuJoCo steps of the equivalent welded model with Euler and with RK4
    (:func:`pycoop.benchmarks.engines.mujoco_step_sample`: from the start keyframe, zero control,
    looped in C). A shared machine's load drifts between figures measured one after another; a
    paired ratio does not see it. Returns ``seed_run_ms``, ``closed_loop_step_ns`` (medians), and
    with ``mujoco``: ``mujoco_{euler,rk4}_step_ns`` (medians) and ``speedup_vs_mujoco_{euler,rk4}``
    (medians of the per-repeat ratios).
    """
    samples = {"wall": [], "euler": [], "rk4": []}
    models = {}
    if mujoco:
        import mujoco as mj
        for key in ("euler", "rk4"):
            m = mujoco_model(scenario, "RK4" if key == "rk4" else "Euler")
            models[key] = (m, mj.MjData(m))
            mujoco_step_sample(*models[key], 100)  # warm up
    steps = None
    for _ in range(max(3, repeats)):
        run = simulate(scenario)
        steps = len(run.t) - 1
        samples["wall"].append(run.wall_time * 1e9 / steps)
        for key, (m, d) in models.items():
            samples[key].append(mujoco_step_sample(m, d, 2000))
    ours = median(samples["wall"])
    out = {"seed_run_ms": ours * steps * 1e-6, "closed_loop_step_ns": ours}
    for key in models:
        out[f"mujoco_{key}_step_ns"] = median(samples[key])
        out[f"speedup_vs_mujoco_{key}"] = median([theirs / mine for theirs, mine in zip(samples[key], samples["wall"])])
    return out
