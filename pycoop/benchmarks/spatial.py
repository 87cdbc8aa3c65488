"""The spatial part of ``pycoop bench``: two UR5s carrying a box, in C, beside MuJoCo, in one run.

The mechanism is the built-in dual-ur5's (:func:`pycoop.benchmarks.scenarios.spatial_scenario`):
two UR5s (``pycoop/robots/ur5.urdf``, equal to example-robot-data's) facing each other 1.2 m
apart, a 4 kg box (0.3 × 0.2 × 0.15 m, principal axes turned so that every entry of its inertia
tensor is non-zero) gripped at its end faces, arm a at the joints that put the box at
[0.02, 0.05, 0.30] m, rpy [0.10, −0.05, 0.15], under the bench's own loop. Its model is generated
into the cache on first use (``pycoop.mechanisms.spatial.model_library_for``; CasADi needed then, about a
minute).

Figures (ns unless the key says otherwise; medians over repeats, ratios within the run):

- kernels: each generated function timed in C (``pycoop_bench_kernel`` of libpycoop_bench
  through the model table, slot by slot) with its CasADi instruction count (manifest);
- terms + W (``terms`` + ``regressor`` kernels) and forward dynamics (``forward_dynamics``, and
  ``plant_rhs``, the q̈-only kernel of the RK4 stages), in C and through the Python API;
- the controller step (``pycoop_bench_controller``, per-step samples), the plant's measurement
  (``pycoop_plant_eval``: forward dynamics at the carried arm-b joints, a closure solve only
  where they are off by more than the Newton tolerance) and one RK4 advance
  (``pycoop_plant_advance``: three ``plant_rhs``, arm b's joints integrated with the state), the
  latter two timed from Python around one ctypes call each (ctypes' overhead, ~0.3 µs, is in them);
- the closed-loop step (controller + RK4 plant): ``pycoop.simulate``'s wall time per tick, and
  ``pycoop_simulate`` called once with no trace (the C loop alone);
- where the time goes: kernel calls per tick (Newton iterations of the measurement's closure
  from the carried arm-b joints and of arm a's inverse kinematics from its prediction, counted
  along the run) × instructions and × measured ns;
- MuJoCo's ``mj_step`` on the same arms and object (``pycoop.mjcf``'s MJCF,
  :mod:`pycoop.benchmarks.mujoco_spatial`), Euler and RK4, same time step, looped in C;
- accuracy beside speed: 50 ms of free fall (zero torque) from the start in our plant (RK4, one
  step per period) and in MuJoCo, against our plant with 20 RK4 substeps: joint and box-position
  differences, our closure residual and MuJoCo's weld violation (our run:
  :func:`pycoop.benchmarks.work_precision.free_fall`, shared with the work–precision table).
"""
import ctypes
import sys
import time

import numpy as np

from .. import _abi
from ..defaults import resolve
from .._pack import closure_start, initial_state, pack
from ..mjcf import mjcf_from_spatial, mujoco_spatial_model
from ..model import Model
from ..scenario import load_scenario
from ..simulation import simulate
from ..mechanisms.spatial import model_library_for
from ._native import controller, controller_samples, kernel_c_loop_ns
from .engines import available, install_hint, mujoco_step_sample
from .mujoco_spatial import mujoco_free_fall, mujoco_spatial_step_ns
from .scenarios import spatial_inputs, spatial_scenario
from .timing import median, median_ns
from .work_precision import free_fall

__all__ = ["spatial_benchmarks", "TARGET"]

#: the target of the spatial closed loop: no slower than MuJoCo's Euler step, >= 3x faster than its RK4 step
TARGET = {"vs_mujoco_euler": 1.0, "vs_mujoco_rk4": 3.0}


def _bench_kernels(library, values, repeats, iterations):
    """{kernel: {"instructions", "c_loop_ns"}}: each kernel at ``values`` looped in C."""
    rows = {}
    for name in library.manifest["kernels"]:
        kernel = library.kernel(name)
        for buf, nm in zip(kernel._in, kernel.input_names):
            buf[...] = values[nm]
        samples = [kernel_c_loop_ns(kernel, iterations, name) for _ in range(repeats)]
        rows[name] = {"instructions": int(library.functions[name]["instructions"]), "c_loop_ns": median(samples)}
    return rows


def _newton_counts(model, run, packed, scenario):
    """Mean Newton iterations per tick of the measurement's closure and of arm a's inverse
    kinematics along a run, as the runtime meets them (plant.c, controller.c).

    Closure: from each tick's state, torque and arm-b joints one RK4 period
    (``pycoop_plant_advance``, arm b's joints integrated with the state), then Newton from the
    carried joints to the tolerance (0 where they are within it: the measurement then calls no
    closure kernel). Inverse kinematics: from the last tick's q_d + h q̇_d + h²/2 q̈_d (q̈_d from the
    desired kernel at that q_d) on the path at t_k, Newton steps until one is at most 1e-8 (the
    kernel gives q̇_d, q̈_d after its step, controller.c); iterations = kernel calls − 1, so 0 where
    the prediction needs one call."""
    lib, library = _abi.runtime(), model.library
    n = model.n
    h = 1.0 / scenario.sections["control"]["rate"]
    closure, it = [], ctypes.c_int()
    for k in range(len(run.t) - 1):
        x = np.ascontiguousarray(np.concatenate([run.q[k, :n], run.dq[k]]))
        qc = np.ascontiguousarray(run.q[k, n:])
        tau = np.ascontiguousarray(run.tau[k])
        status = lib.pycoop_plant_advance(ctypes.byref(packed.plant), run.t[k], h, _abi.as_pointer(tau),
                                          _abi.as_pointer(x), _abi.as_pointer(qc))
        if status:
            raise RuntimeError(f"pycoop_plant_advance (bench, tick {k}): {_abi.status_message(status)}")
        status = lib.pycoop_closure_solve(library.table, _abi.as_pointer(model.kin), _abi.as_pointer(x),
                                          _abi.as_pointer(qc), None, ctypes.byref(it))
        if status:
            raise RuntimeError(f"pycoop_closure_solve (bench, tick {k}): {_abi.status_message(status)}")
        closure.append(it.value)
    path, desired = library.kernel("path"), library.kernel("desired")
    params = np.array(packed.controller.reference.path[:library.manifest["n_path"]])
    ik = []
    for k in range(1, len(run.t)):
        last = path(np.array([run.t[k - 1]]), params)
        ddq_d = desired(*last.values(), run.q_d[k - 1], model.kin)["ddqd"]
        position, rotation, twist, dtwist = path(np.array([run.t[k]]), params).values()
        guess = run.q_d[k - 1] + h * run.dq_d[k - 1] + 0.5 * h * h * ddq_d
        for count in range(26):
            step = desired(position, rotation, twist, dtwist, guess, model.kin)["step"]
            guess -= step
            if np.max(np.abs(step)) <= 1e-8:
                break
        ik.append(count)
    return float(np.mean(closure)), float(np.mean(np.asarray(closure) > 0)), float(np.mean(ik))


def _tick_budget(kernels, closure_iterations, closure_share, ik_iterations):
    """Kernel calls of one closed-loop tick (simulate.c, plant.c, controller.c): the measurement
    (forward_dynamics at the carried arm-b joints; where they are off the closure, a Newton solve
    from them and forward_dynamics again: ``closure_share`` of the ticks), the controller (path,
    inverse kinematics, control_terms, which also gives the measured health), RK4's stages 2–4
    (plant_rhs each; stage 1 reuses the measurement)."""
    calls = {"closure": closure_iterations, "forward_dynamics": 1 + closure_share, "path": 1,
             "desired": ik_iterations + 1, "control_terms": 1, "plant_rhs": 3}
    by_kernel = {k: c * kernels[k]["instructions"] for k, c in calls.items()}
    return {"calls": calls, "instructions_by_kernel": by_kernel,
            "instructions": float(sum(by_kernel.values())),
            "kernel_ns": float(sum(c * kernels[k]["c_loop_ns"] for k, c in calls.items())),
            "share": {k: c * kernels[k]["c_loop_ns"] for k, c in calls.items()}}


def _plant_calls(lib, packed, model, run, scenario, repeats):
    """Median ns of ``pycoop_plant_eval`` (the measurement) and ``pycoop_plant_advance`` (one RK4
    period) at the run's states and torques, each timed around one ctypes call with its pointers
    made beforehand; ``ctypes_call_ns``: the same call refused at once (NULL params), the Python
    overhead inside each figure."""
    n, nc, steps = model.n_coordinates, model.n_carried, len(run.t) - 1
    h = 1.0 / scenario.sections["control"]["rate"]
    x, qc, tau = np.zeros(2 * n), np.zeros(nc), np.zeros(model.n_joints)
    bufs = [np.zeros(n), np.zeros(model.n_force), np.zeros(model.n_arms * model.n_task), np.zeros(nc)]
    p = _abi.as_pointer
    plant = ctypes.byref(packed.plant)
    px, pqc, ptau, (pddq, pf, pF, pdqc) = p(x), p(qc), p(tau), [p(b) for b in bufs]
    evaluate, advance, clock = lib.pycoop_plant_eval, lib.pycoop_plant_advance, time.perf_counter_ns
    samples = {"measure": [], "advance": [], "call": []}
    for _ in range(max(1, repeats // 2)):
        for i in range(steps):
            x[:n], x[n:], qc[...], tau[...] = run.q[i, :n], run.dq[i], run.q[i, n:], run.tau[i]
            t = i * h
            t1 = clock()
            evaluate(plant, t, px, ptau, pddq, pf, pF, pqc, pdqc)
            t2 = clock()
            advance(plant, t, h, ptau, px, pqc)
            t3 = clock()
            evaluate(None, t, px, ptau, pddq, pf, pF, pqc, pdqc)
            t4 = clock()
            samples["measure"].append(t2 - t1)
            samples["advance"].append(t3 - t2)
            samples["call"].append(t4 - t3)
    return {"plant_measure_ns": median(samples["measure"]), "plant_advance_ns": median(samples["advance"]),
            "ctypes_call_ns": median(samples["call"])}


def _run_c_loop(lib, packed, x0, qc0, steps):
    ctrl, memory = controller(packed)
    trace, done = _abi.Trace(), ctypes.c_long()
    x, qc = np.ascontiguousarray(x0, dtype=float), np.ascontiguousarray(qc0, dtype=float)
    start = time.perf_counter_ns()
    status = lib.pycoop_simulate(ctypes.byref(packed.controller), ctypes.byref(packed.plant), ctypes.byref(ctrl),
                                 _abi.as_pointer(memory), memory.size, _abi.as_pointer(x), _abi.as_pointer(qc), steps,
                                 ctypes.byref(trace), ctypes.byref(done))
    elapsed = time.perf_counter_ns() - start
    if status:
        raise RuntimeError(f"pycoop_simulate (bench loop): {_abi.status_message(status)} at tick {done.value}")
    return elapsed / steps


def _accuracy(scenario, mujoco_models, seconds):
    """Free-fall differences from our plant with 20 RK4 substeps (see the module doc); MuJoCo
    with its default welds and with stiff ones (``_stiff``: solref time constant two steps)."""
    ref = free_fall(scenario, seconds, substeps=20)
    ours = free_fall(scenario, seconds)

    def against(run):
        return {"joint_difference_rad": float(np.max(np.abs(run["q"] - ref["q"]))),
                "object_position_difference_m": float(np.linalg.norm(run["object_position"] - ref["object_position"]))}

    out = {"seconds": float(seconds), "reference": "our plant, RK4 with 20 substeps per period",
           "reference_object_drop_m": float(np.linalg.norm(ref["object_position"]
                                                           - free_fall(scenario, 0.0)["object_position"])),
           "pycoop_rk4": dict(against(ours), closure_residual=ours["closure_residual"],
                              carried_closure_residual=ours["carried_closure_residual"])}
    for key, m in mujoco_models.items():
        mj = mujoco_free_fall(m, seconds)
        out[f"mujoco_{key}"] = dict(against(mj), weld_violation_m=mj["weld_violation_m"],
                                    weld_violation_rad=mj["weld_violation_rad"],
                                    weld_violation_m_t0=mj["weld_violation_m_t0"])
    return out


def spatial_benchmarks(scenario=None, repeats=7, duration=1.0, mujoco_steps=1000, kernel_iterations=2000,
                       fall_seconds=0.05):
    """The spatial figures of ``pycoop bench`` (a JSON-ready dict; see the module doc).

    Parameters
    ----------
    scenario : Scenario or str, optional
        A spatial scenario (default: :func:`pycoop.benchmarks.scenarios.spatial_scenario`).
    repeats : int
        Repeats per figure (the median is taken).
    duration : float
        Seconds of closed loop per timed ``simulate`` run.
    mujoco_steps : int
        ``mj_step`` calls per timed MuJoCo run.
    kernel_iterations : int
        Calls per C timing sample of a kernel.
    fall_seconds : float
        Length of the free fall of the accuracy figures, s.
    """
    repeats, mujoco_steps = int(repeats), int(mujoco_steps)
    if repeats < 1 or mujoco_steps < 1 or not duration > 0:
        raise ValueError(f"repeats, mujoco_steps and duration must be positive, got {repeats}, {mujoco_steps}, "
                         f"{duration}")
    scenario = spatial_scenario() if scenario is None else load_scenario(scenario)
    scenario = scenario.with_overrides({"sim.duration": float(duration)})
    said = []

    def progress(text):  # called only while the model is generated (not in the cache yet)
        said.append(text)
        print(f"pycoop bench: {text}", file=sys.stderr, flush=True)

    t0 = time.perf_counter()
    library = model_library_for(scenario, progress=progress)
    generated_s = time.perf_counter() - t0 if said else None
    model, lib = Model(scenario, library=library), _abi.runtime()
    packed = pack(resolve(scenario), library)
    out = {"scenario": scenario.name, "urdf": [arm.urdf for arm in scenario.arms], "model": library.name,
           "model_folder": str(library.folder), "model_generated_s": generated_s,
           "n_joints": model.n, "n_theta": len(model.theta_names)}

    values = spatial_inputs(model, packed)
    k = out["kernels"] = _bench_kernels(library, values, repeats, kernel_iterations)
    out["terms_plus_W_c_ns"] = k["terms"]["c_loop_ns"] + k["regressor"]["c_loop_ns"]
    out["terms_plus_W_instructions"] = k["terms"]["instructions"] + k["regressor"]["instructions"]
    out["forward_dynamics_c_ns"] = k["forward_dynamics"]["c_loop_ns"]
    out["forward_dynamics_instructions"] = k["forward_dynamics"]["instructions"]
    out["plant_rhs_c_ns"] = k["plant_rhs"]["c_loop_ns"]
    q, dq = values["q"], values["dq"]
    number = max(20, kernel_iterations // 20)
    out["terms_plus_W_python_api_ns"] = median_ns(
        lambda: (model.terms(q, dq), model.regressor(q, dq, values["dqr"], values["ddqr"])), repeats, number)
    out["forward_dynamics_python_api_ns"] = median_ns(lambda: model.forward_dynamics(q, dq, values["tau"]),
                                                       repeats, number)

    # the controller step, sampled per step in C, at the start's measurement (time advancing)
    ctrl, _memory = controller(packed)
    x0 = np.ascontiguousarray(initial_state(scenario, library))
    qc0 = np.ascontiguousarray(closure_start(scenario, library))
    q_full = np.ascontiguousarray(model.arm_order(x0[:model.n_coordinates], qc0))   # every joint, arm order
    dq_full, f = np.zeros(model.n_joints), np.zeros(model.n_force)
    samples = controller_samples(ctrl, q_full, dq_full, f, max(2000, 200 * repeats))
    samples = samples[len(samples) // 10:]
    out["controller_step_ns_p50"] = float(np.percentile(samples, 50))
    out["controller_step_ns_p99"] = float(np.percentile(samples, 99))

    missing = available()
    out["skipped"] = {key: install_hint(why) for key, why in missing.items() if why and key == "mujoco"}
    mujoco_models, mj = {}, None
    if not missing["mujoco"]:
        import mujoco
        xml = mjcf_from_spatial(scenario, model)
        h = 1.0 / scenario.sections["control"]["rate"]
        stiff = mjcf_from_spatial(scenario, model, weld_solref=(2 * h, 1.0))
        mj = {"version": mujoco.__version__, "weld_solref_stiff": [2 * h, 1.0]}
        for key in ("euler", "rk4"):
            m = mujoco_models[key] = mujoco_spatial_model(scenario, key, xml=xml)
            mujoco_models[f"{key}_stiff"] = mujoco_spatial_model(scenario, key, xml=stiff)
            row = mujoco_spatial_step_ns(m, mujoco_steps, 1)  # warm up, iterations, sizes
            mj[f"{key}_solver_iterations"] = row["solver_iterations"]
            mj.update(nq=row["nq"], nv=row["nv"], nefc=row["nefc"], steps=row["steps"])

    # the closed loop: simulate's wall time per tick and the C loop alone (no trace), and MuJoCo's
    # steps, interleaved repeat by repeat so that all see the same load of a shared machine
    run = simulate(scenario)  # warm up; its trace feeds the figures below
    steps = len(run.t) - 1
    _run_c_loop(lib, packed, x0, qc0, min(steps, 100))
    data = {} if mj is None else {key: mujoco.MjData(mujoco_models[key]) for key in ("euler", "rk4")}
    samples = {"wall": [], "c_loop": [], "euler": [], "rk4": []}
    for _ in range(max(3, repeats)):
        samples["wall"].append(simulate(scenario).wall_time)
        samples["c_loop"].append(_run_c_loop(lib, packed, x0, qc0, steps))
        for key, d in data.items():
            samples[key].append(mujoco_step_sample(mujoco_models[key], d, mujoco_steps))
    out["simulate_steps"] = steps
    out["simulate_run_ms"] = median(samples["wall"]) * 1e3
    out["closed_loop_step_ns"] = out["simulate_run_ms"] * 1e6 / steps
    out["closed_loop_step_c_loop_ns"] = median(samples["c_loop"])
    out["closure_residual_max"] = float(np.max(run.closure))
    if mj is not None:
        for key in ("euler", "rk4"):
            mj[f"{key}_step_ns"] = median(samples[key])
            # median of the per-repeat ratios (paired samples)
            out[f"speedup_vs_mujoco_{key}"] = median([theirs / (wall * 1e9 / steps) for theirs, wall
                                                       in zip(samples[key], samples["wall"])])
            # the same against the C loop alone (pycoop_simulate with no trace: no Python in it)
            out[f"speedup_vs_mujoco_{key}_c_loop"] = median([theirs / ours for theirs, ours
                                                              in zip(samples[key], samples["c_loop"])])
        out["mujoco"] = mj
        out["target"] = dict(TARGET, met=bool(out["speedup_vs_mujoco_euler"] >= TARGET["vs_mujoco_euler"]
                                                and out["speedup_vs_mujoco_rk4"] >= TARGET["vs_mujoco_rk4"]))

    out.update(_plant_calls(lib, packed, model, run, scenario, repeats))
    closure_it, closure_share, ik_it = _newton_counts(model, run, packed, scenario)
    out["closure_newton_iterations"], out["ik_newton_iterations"] = closure_it, ik_it
    out["closure_solve_share"] = closure_share
    out["tick_budget"] = _tick_budget(k, closure_it, closure_share, ik_it)
    out["free_fall"] = _accuracy(scenario, mujoco_models, fall_seconds)
    return out
