"""``pycoop bench``: where the time goes, measured in one run against named baselines.

Figures are medians over repeats (this machine is shared and noisy); ratios are taken
within the same run, and the closed loop's against MuJoCo's step are medians of paired samples
(:func:`closed_loop_against_mujoco`). CasADi's own Python call is measured when CasADi is installed.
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

__all__ = ["run_benchmarks", "closed_loop_against_mujoco", "binding_and_batch", "spatial_binding_and_batch",
           "binding_and_batch_lines", "BATCH_STATES"]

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
              "qc": np.zeros(3), "qguess": np.zeros(3), "e_v": np.array([0.01, -0.02, 0.005])}  # e_v: rad/s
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
    simulate("seed")  # warm up
    from .reference_loop import simulate_reference
    ref = simulate_reference("seed", duration=0.5)
    out["python_reference_step_ns"] = ref.wall_time * 1e9 / (len(ref.t) - 1)
    # baselines (optional extras): MuJoCo's step of the equivalent welded model, Pinocchio's
    # per-arm terms from Python
    from . import baselines
    missing = baselines.available()
    out["skipped"] = {k: f"not installed ({v}); pip install .[bench]" for k, v in missing.items() if v}
    from . import bench_instructions
    if bench_instructions.available() is None:   # machine instructions per tick (callgrind), beside the ns
        out["closed_loop_instructions_per_tick"] = bench_instructions.instructions_per_tick("seed", 0.5)[
            "instructions_per_tick"]
    else:
        out["skipped"]["instructions"] = bench_instructions.available()
    out["mujoco_euler_step_ns"] = out["mujoco_rk4_step_ns"] = None
    if not missing["mujoco"]:
        for integrator in ("Euler", "RK4"):
            mj = baselines.mujoco_step_ns(scenario, integrator=integrator, repeats=repeats)
            key = integrator.lower()
            out[f"mujoco_{key}_step_ns_moving"] = mj["c_loop_ns_gravity"]
            out[f"mujoco_{key}_python_loop_ns"] = mj["python_loop_ns"]
        out["mujoco_version"] = mj["mujoco_version"]
    out.update(closed_loop_against_mujoco(scenario, repeats, mujoco=not missing["mujoco"]))
    out["speedup_c_loop_vs_python_loop"] = out["python_reference_step_ns"] / out["closed_loop_step_ns"]
    if not missing["pinocchio"]:
        pin = baselines.pinocchio_terms_ns(scenario, repeats=repeats)
        out["pinocchio_both_arms_terms_ns"] = pin["both_arms_ns"]
        out["pinocchio_version"] = pin["pinocchio_version"]
    out.update(binding_and_batch(model, values, out, repeats))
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
    if "spatial" in out:
        out["spatial"].update(spatial_binding_and_batch(repeats))
    # work–precision (issue 13, item 2): error beside cost per simulated second, pycoop.work_precision
    from .work_precision import bench_section
    out["work_precision"] = bench_section(repeats, spatial="spatial" in out, mujoco=not missing["mujoco"])
    return out


# ---- one call from Python and many states in one call (issue 13, items 3 and 4) ----

#: states of the batched figures (issue 13: measured at k = 10^4)
BATCH_STATES = 10_000


def closed_loop_against_mujoco(scenario, repeats=7, mujoco=True):
    """The seed's closed-loop tick beside MuJoCo's ``mj_step``, timed interleaved (paired samples).

    Each repeat times one ``simulate(scenario)`` run (wall time per tick) and then, on the same
    machine load, ``steps`` MuJoCo steps of the equivalent welded model with Euler and with RK4
    (:func:`pycoop.baselines.mujoco_step_sample`: from the start keyframe, zero control, looped
    in C). A shared machine's load drifts between figures measured one after another; a paired
    ratio does not see it. Returns ``seed_run_ms``, ``closed_loop_step_ns`` (medians), and with
    ``mujoco``: ``mujoco_{euler,rk4}_step_ns`` (medians) and ``speedup_vs_mujoco_{euler,rk4}``
    (medians of the per-repeat ratios).
    """
    from . import baselines
    from .simulation import simulate
    samples = {"wall": [], "euler": [], "rk4": []}
    models = {}
    if mujoco:
        import mujoco as mj
        for key in ("euler", "rk4"):
            m = baselines._mujoco_model(scenario, "RK4" if key == "rk4" else "Euler")
            models[key] = (m, mj.MjData(m))
            baselines.mujoco_step_sample(*models[key], 100)  # warm up
    steps = None
    for _ in range(max(3, repeats)):
        run = simulate(scenario)
        steps = len(run.t) - 1
        samples["wall"].append(run.wall_time * 1e9 / steps)
        for key, (m, d) in models.items():
            samples[key].append(baselines.mujoco_step_sample(m, d, 2000))
    ours = float(np.median(samples["wall"]))
    out = {"seed_run_ms": ours * steps * 1e-6, "closed_loop_step_ns": ours}
    for key in models:
        out[f"mujoco_{key}_step_ns"] = float(np.median(samples[key]))
        out[f"speedup_vs_mujoco_{key}"] = float(np.median([theirs / mine for theirs, mine
                                                           in zip(samples[key], samples["wall"])]))
    return out


def _kernels_via(library, binding):
    """{name: Kernel} of every kernel of ``library``, made with the CPython binding on or off."""
    from ._library import use_binding
    previous = use_binding(binding)
    try:
        return {name: library.kernel(name) for name in library.manifest["kernels"]}
    finally:
        use_binding(previous)


def binding_and_batch(model, values, out, repeats=7, k=BATCH_STATES, kernels=None):
    """The figures of issue 13 items 3 and 4 for ``model`` at the inputs ``values`` (by input
    name), measured in the same run as ``out`` (whose Pinocchio figure they are compared with).

    Returns a dict with
      ``binding``: ``module`` (the extension's file, or None where it is not built), and
      ``per_call_ns`` {kernel: {"binding", "ctypes"}}: one ``Kernel`` call from Python through
      the CPython binding and through ctypes (what every call took before the binding);
      ``terms_plus_W_api_ns`` {"binding", "ctypes"}: ``terms`` + ``regressor`` of
      ``pycoop.model`` at one state (every check included) with the kernels called either way;
      and, where Pinocchio ran, ``terms_plus_W_api_vs_pinocchio``: ours with the binding and
      Pinocchio's per-arm terms of both arms timed alternately, ``ours_ns``, ``pinocchio_ns`` and
      ``ratio`` (the median of the paired ratios, below 1: ours faster);
      ``batch``: ``states`` (k), and per kernel ``c_loop_ns`` (the C loop's ns per call, k calls
      timed beside each batched sample), ``batch_ns_per_state`` (``Kernel.batch``: one
      ``pycoop_kernel_eval_batch`` call, output arrays included, divided by k) and ``ratio`` (the
      median of the paired batch / C loop ratios, target <= 1.5); for terms and regressor also
      ``api_ns_per_state`` (the public batched call with every check, divided by k),
      ``api_single_ns`` (the same public call at one state), ``api_c_loop_ns`` (the C loops of
      the kernels the call evaluates: the planar regressor checks the closure's health first;
      a spatial model's Newton closure is not in it) and ``api_ratio`` (median paired ratio).

    ``kernels``: the kernels to batch (default: all of the model's).
    """
    from ._library import binding
    from .model import regressor, terms
    library = model.library
    module = binding()
    names = list(kernels or library.manifest["kernels"])
    fast, slow = _kernels_via(library, True), _kernels_via(library, False)
    per_call = {}
    for name in library.manifest["kernels"]:
        inputs = [values[n] for n in fast[name].input_names]
        per_call[name] = {"binding": _median_ns(lambda: fast[name](*inputs), repeats) if module else None,
                          "ctypes": _median_ns(lambda: slow[name](*inputs), repeats)}
    q, dq, dqr, ddqr = values["q"], values["dq"], values["dqr"], values["ddqr"]
    api, calls = {}, {}
    for via, on in (("binding", True), ("ctypes", False)):
        data = model.create_data()
        data._kernels.update(_kernels_via(library, on))
        calls[via] = (lambda d: lambda: (terms(model, d, q, dq), regressor(model, d, q, dq, dqr, ddqr)))(data)
        api[via] = _median_ns(calls[via], repeats) if on is False or module else None
    result = {"binding": {"module": getattr(module, "__file__", None), "per_call_ns": per_call,
                          "terms_plus_W_api_ns": api}}
    if out.get("pinocchio_both_arms_terms_ns") and api["binding"]:
        result["binding"]["terms_plus_W_api_vs_pinocchio"] = _paired_with_pinocchio(model, calls["binding"], repeats)

    batch = {"states": k, "kernels": {}}
    # each state's inputs as the kernels read them: column-major (a rotation matrix input)
    tiled = {name: np.ascontiguousarray(np.broadcast_to(np.ravel(v, order="F"), (k, np.size(v))))
             for name, v in values.items() if name not in ("kin", "theta")}
    for name in names:
        kernel = fast[name]
        inputs = [values[n] if n in ("kin", "theta") else tiled[n] for n in kernel.input_names]
        batch["kernels"][name] = _paired(lambda: kernel.batch(inputs, k), [slow[name]], values, k, repeats)
    Q, DQ, DQR, DDQR = (tiled[n] for n in ("q", "dq", "dqr", "ddqr"))
    data = model.create_data()
    evaluated = {"terms": ("terms",), "regressor": ("regressor",) if model.iterative else ("closure", "regressor")}
    for name, call, single in (
            ("terms", lambda: terms(model, data, Q, DQ), lambda: terms(model, data, q, dq)),
            ("regressor", lambda: regressor(model, data, Q, DQ, DQR, DDQR),
             lambda: regressor(model, data, q, dq, dqr, ddqr))):
        api = _paired(call, [slow[e] for e in evaluated[name]], values, k, repeats)
        batch["kernels"].setdefault(name, {}).update({
            "api_ns_per_state": api["batch_ns_per_state"], "api_single_ns": _median_ns(single, repeats, 20),
            "api_c_loop_ns": api["c_loop_ns"], "api_ratio": api["ratio"]})
    result["batch"] = batch
    return result


def _paired_with_pinocchio(model, ours, repeats):
    """{"ours_ns", "pinocchio_ns", "ratio"}: ``ours()`` and Pinocchio's both-arm terms
    (``baselines.pinocchio_terms_ns``) timed alternately, one sample each per round; medians and
    the median of the paired ratios (below 1: ours faster)."""
    from . import baselines
    pairs = []
    for _ in range(repeats):
        mine = _median_ns(ours, 1, 1000)
        theirs = baselines.pinocchio_terms_ns(model.scenario, repeats=1, number=1000, check_gravity=None)
        pairs.append((mine, theirs["both_arms_ns"]))
    return {"ours_ns": float(np.median([a for a, _ in pairs])), "pinocchio_ns": float(np.median([b for _, b in pairs])),
            "ratio": float(np.median([a / b for a, b in pairs]))}


def spatial_binding_and_batch(repeats=7, k=BATCH_STATES):
    """``binding_and_batch`` for the two UR5s of ``pycoop.bench_spatial`` (its model from the
    cache), batching terms, regressor, forward dynamics and the q̈-only kernel (no Pinocchio
    ratio: the Pinocchio figure of the run is the planar arms')."""
    import pycoop
    from ._pack import pack
    from .bench_spatial import kernel_inputs, load_dual_ur5
    scenario = load_dual_ur5()
    model = pycoop.Model(scenario)
    values = kernel_inputs(model, pack(scenario, model.library))
    return binding_and_batch(model, values, {}, repeats, k,
                             kernels=("terms", "regressor", "forward_dynamics", "plant_rhs"))


def _paired(batched, loops, values, k, repeats):
    """{"c_loop_ns", "batch_ns_per_state", "ratio"}: ``batched()`` (k states) timed per state,
    interleaved with the C loops of the kernels ``loops`` (k calls each, summed), so that both
    sides of each ratio see the same load; medians, and the median of the paired ratios."""
    lib, pairs = _abi.runtime(), []
    for kernel in loops:
        for buf, name in zip(kernel._in, kernel.input_names):
            buf[...] = values[name]
    batched()   # warm-up: the first large allocations of a size fault their pages in
    for _ in range(repeats):
        c_loop = 0.0
        for kernel in loops:
            ns = ctypes.c_double()
            lib.pycoop_bench_kernel(kernel.table, kernel.slot, kernel._arg, len(kernel._in), kernel._res,
                                    len(kernel._out), k, ctypes.byref(ns))
            c_loop += ns.value
        start = time.perf_counter()
        batched()
        pairs.append((c_loop, (time.perf_counter() - start) / k * 1e9))
    c_loop, per_state = (float(np.median([p[i] for p in pairs])) for i in (0, 1))
    return {"c_loop_ns": c_loop, "batch_ns_per_state": per_state,
            "ratio": float(np.median([b / c for c, b in pairs]))}


def binding_and_batch_lines(r):
    """Lines of text for ``pycoop bench``'s table from the figures of ``binding_and_batch``."""
    b, lines = r["binding"], []
    lines.append(f"one kernel call from Python, binding ({'built' if b['module'] else 'not built'}) / ctypes, ns:")
    lines.append("  " + ", ".join(f"{name} {_ns(row['binding'])} / {row['ctypes']:.0f}"
                                  for name, row in b["per_call_ns"].items()))
    api = b["terms_plus_W_api_ns"]
    vs = b.get("terms_plus_W_api_vs_pinocchio")
    lines.append(f"H,N,G,B,T + W through Model: {_ns(api['binding'])} ns with the binding, {api['ctypes']:.0f} ns "
                 f"through ctypes" + ("" if vs is None else
                                      f"; timed alternately with Pinocchio's both-arm terms: {vs['ours_ns']:.0f} vs "
                                      f"{vs['pinocchio_ns']:.0f} ns, {vs['ratio']:.2f}x"))
    batch = r["batch"]
    lines.append(f"batched, {batch['states']} states in one call, ns per state (C loop per call; ratio):")
    for name, row in batch["kernels"].items():
        api_part = (f"; public API {row['api_ns_per_state']:.0f} (C loops {row['api_c_loop_ns']:.0f}; "
                    f"{row['api_ratio']:.2f}x; one state through the API {row['api_single_ns']:.0f})") \
            if "api_ns_per_state" in row else ""
        kernel_part = f"{row['batch_ns_per_state']:7.0f} (C loop {row['c_loop_ns']:.0f}; {row['ratio']:.2f}x)" \
            if "batch_ns_per_state" in row else "   (kernel not batched alone)"
        lines.append(f"  {name:18s} {kernel_part}{api_part}")
    return lines


def _ns(value):
    return "-" if value is None else f"{value:.0f}"
