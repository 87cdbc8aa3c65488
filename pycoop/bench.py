"""``pycoop bench``: where the time goes, measured in one run against named baselines.

Figures are medians over repeats (this machine is shared and noisy); ratios are taken
within the same run. CasADi's own Python call is measured when CasADi is installed.
The planar figures are the seed's; ``spatial=True`` adds, under ``"spatial"``, the two-UR5
figures of ``pycoop.bench_spatial`` (its model is generated into the cache on first use,
which needs CasADi and about a minute). ``"work_precision"``: the error of each integrator beside
its cost (``pycoop.work_precision.bench_section``).
"""
import ctypes
import platform
import time

import numpy as np

from . import _abi

__all__ = ["run_benchmarks"]

_dp = ctypes.POINTER(ctypes.c_double)


def _median_ns(fn, repeats=7, number=200):
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(number):
            fn()
        samples.append((time.perf_counter() - start) / number * 1e9)
    return float(np.median(samples))


def _seed_inputs(model):
    q = model.desired([0.0, 0.5, 0.0], np.zeros(3), np.zeros(3))[0]
    dq = np.array([0.1, -0.2, 0.3])
    rng = np.random.default_rng(0)
    values = {"q": q, "dq": dq, "dqr": dq + 0.01, "ddqr": rng.normal(size=3), "kin": model.kin,
              "theta": model.theta(), "tau": rng.normal(size=6), "d_t": np.zeros(6), "d_o": np.zeros(3),
              "xo": np.array([0.0, 0.5, 0.0]), "dxo": np.array([0.1, 0.0, 0.0]), "ddxo": np.zeros(3),
              "qc": np.zeros(3), "qguess": np.zeros(3)}
    return values


def _machine():
    """'x86_64, <CPU model>, N CPUs, Python X.Y.Z' (the CPU model from /proc/cpuinfo where there is one)."""
    import os
    cpu = platform.processor()
    try:
        with open("/proc/cpuinfo") as info:
            cpu = next((line.split(":", 1)[1].strip() for line in info if line.startswith("model name")), cpu)
    except OSError:
        pass
    parts = [platform.machine(), cpu, f"{os.cpu_count()} CPUs", f"Python {platform.python_version()}"]
    return ", ".join(p for p in parts if p)


def _casadi_importable():
    try:
        import casadi  # noqa: F401
        return True
    except ImportError:
        return False


def run_benchmarks(repeats=7, spatial=True):
    """Dict of figures (ns unless the key says ms), with what each is compared with.

    Parameters
    ----------
    repeats : int
        Repeats per figure (the median is taken).
    spatial : bool
        Also measure the spatial model (two UR5s, ``pycoop.bench_spatial.spatial_benchmarks``)
        into ``"spatial"``; where its model is not in the cache and CasADi is missing, the reason
        goes to ``skipped["spatial"]`` instead.
    """
    import pycoop
    from ._pack import initial_state, pack
    from .simulation import simulate
    lib = _abi.runtime()
    model = pycoop.Model("seed")
    library = model.library
    values = _seed_inputs(model)
    out = {"machine": _machine(),
           "date": time.strftime("%Y-%m-%d"), "kernels": {}}
    try:
        from .generate import symbolic_package
        symbolic_kernels = symbolic_package().kernels
        casadi_functions = {f.name(): f for f in symbolic_kernels.build(library.prefix)}
    except ImportError as exc:
        casadi_functions, out["casadi_skipped"] = {}, f"CasADi not installed ({exc})"
    for slot, name in enumerate(library.manifest["kernels"]):
        spec = library.functions[name]
        kernel = library.kernel(name)
        inputs = [values[n] for n in kernel.input_names]
        for buf, v in zip(kernel._in, inputs):
            buf[...] = v
        c_samples = []
        for _ in range(repeats):
            ns = ctypes.c_double()
            lib.pycoop_bench_kernel(library.table, slot, kernel._arg, len(kernel._in), kernel._res, len(kernel._out),
                                    2000, ctypes.byref(ns))
            c_samples.append(ns.value)
        row = {"instructions": spec["instructions"], "c_loop_ns": float(np.median(c_samples)),
               "python_kernel_ns": _median_ns(lambda: kernel(*inputs), repeats)}
        if spec["name"] in casadi_functions:
            f = casadi_functions[spec["name"]]
            row["casadi_python_ns"] = _median_ns(lambda: f(*inputs), repeats, 50)
        out["kernels"][name] = row
    k = out["kernels"]
    out["terms_plus_W_c_ns"] = k["terms"]["c_loop_ns"] + k["regressor"]["c_loop_ns"]
    out["terms_plus_W_instructions"] = k["terms"]["instructions"] + k["regressor"]["instructions"]
    q, dq = values["q"], values["dq"]
    out["terms_plus_W_python_api_ns"] = _median_ns(
        lambda: (model.terms(q, dq), model.regressor(q, dq, values["dqr"], values["ddqr"])), repeats)
    if "casadi_python_ns" in k["terms"]:
        out["terms_plus_W_casadi_ns"] = k["terms"]["casadi_python_ns"] + k["regressor"]["casadi_python_ns"]

    # controller step in C (per-step samples), closed-loop step, seed run, Python loop
    scenario = pycoop.load_scenario("seed")
    packed = pack(scenario, library)
    ctrl = _abi.Controller()
    memory = np.zeros(lib.pycoop_controller_memory_size(library.table))
    lib.pycoop_controller_init(ctypes.byref(ctrl), ctypes.byref(packed.controller), _abi.as_pointer(memory),
                               memory.size)
    x0 = initial_state(scenario, library)
    qfull = np.concatenate([x0[:3], model.dependent(x0[:3])])
    dqfull, f = np.zeros(6), np.array([10.0, 10.0, 0.0])
    samples = np.zeros(20000)
    lib.pycoop_bench_controller(ctypes.byref(ctrl), _abi.as_pointer(qfull), _abi.as_pointer(dqfull),
                                _abi.as_pointer(f), len(samples), _abi.as_pointer(samples))
    samples = samples[1000:]
    out["controller_step_ns_p50"] = float(np.percentile(samples, 50))
    out["controller_step_ns_p99"] = float(np.percentile(samples, 99))
    out["controller_step_ns_p999"] = float(np.percentile(samples, 99.9))
    runs = [simulate("seed") for _ in range(max(3, repeats // 2))]
    steps = len(runs[0].t) - 1
    seed_ms = float(np.median([r.wall_time for r in runs]) * 1e3)
    out["seed_run_ms"] = seed_ms
    out["closed_loop_step_ns"] = seed_ms * 1e6 / steps
    from .reference_loop import simulate_reference
    ref = simulate_reference("seed", duration=0.5)
    out["python_reference_step_ns"] = ref.wall_time * 1e9 / (len(ref.t) - 1)
    out["speedup_c_loop_vs_python_loop"] = out["python_reference_step_ns"] / out["closed_loop_step_ns"]
    # baselines (optional extras): MuJoCo's step of the equivalent welded model, Pinocchio's
    # per-arm terms from Python
    from . import baselines
    missing = baselines.available()
    out["skipped"] = {k: f"not installed ({v}); pip install .[bench]" for k, v in missing.items() if v}
    out["mujoco_euler_step_ns"] = out["mujoco_rk4_step_ns"] = None
    if not missing["mujoco"]:
        for integrator in ("Euler", "RK4"):
            mj = baselines.mujoco_step_ns(scenario, integrator=integrator, repeats=repeats)
            key = integrator.lower()
            out[f"mujoco_{key}_step_ns"] = mj["c_loop_ns"]
            out[f"mujoco_{key}_step_ns_moving"] = mj["c_loop_ns_gravity"]
            out[f"mujoco_{key}_python_loop_ns"] = mj["python_loop_ns"]
            out[f"speedup_vs_mujoco_{key}"] = mj["c_loop_ns"] / out["closed_loop_step_ns"]
        out["mujoco_version"] = mj["mujoco_version"]
    if not missing["pinocchio"]:
        pin = baselines.pinocchio_terms_ns(scenario, repeats=repeats)
        out["pinocchio_both_arms_terms_ns"] = pin["both_arms_ns"]
        out["pinocchio_version"] = pin["pinocchio_version"]
    if spatial:
        from .bench_spatial import spatial_benchmarks
        from .errors import ScenarioError
        try:
            out["spatial"] = spatial_benchmarks(repeats=repeats)
            from .bench_experiment import experiment_benchmarks
            out["spatial"]["experiment"] = experiment_benchmarks(repeats=min(repeats, 3))
        except ScenarioError as exc:
            if _casadi_importable():
                raise
            out["skipped"]["spatial"] = str(exc)  # its model is not cached and cannot be generated
    # work–precision (issue 13, item 2): error beside cost per simulated second, pycoop.work_precision
    from .work_precision import bench_section
    out["work_precision"] = bench_section(repeats, spatial="spatial" in out, mujoco=not missing["mujoco"])
    return out
