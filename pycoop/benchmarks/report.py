"""The figures of ``pycoop bench`` as text: the table ``pycoop bench`` prints without ``--json``."""
from .binding import binding_and_batch_lines

__all__ = ["print_table", "print_spatial", "print_work_precision"]


def print_table(r):
    """The figures of :func:`pycoop.benchmarks.run_benchmarks` as lines of text on stdout."""
    print(f"pycoop bench on {r['machine']}, {r['date']} (medians)")
    print(f"{'kernel':20s} {'instr':>7s} {'C loop ns':>10s} {'Python ns':>10s} {'CasADi ns':>10s}")
    for name, row in r["kernels"].items():
        cas = row.get("casadi_python_ns")
        print(f"{name:20s} {row['instructions']:7d} {row['c_loop_ns']:10.0f} {row['python_kernel_ns']:10.0f} "
              f"{'-' if cas is None else f'{cas:10.0f}':>10s}")
    print(f"H,N,G,B,T + W at one state: C {r['terms_plus_W_c_ns']:.0f} ns, Python API "
          f"{r['terms_plus_W_python_api_ns']:.0f} ns"
          + (f", CasADi {r['terms_plus_W_casadi_ns']:.0f} ns" if "terms_plus_W_casadi_ns" in r else ""))
    print(f"controller step (C): p50 {r['controller_step_ns_p50']:.0f} ns, p99 {r['controller_step_ns_p99']:.0f} ns, "
          f"p99.9 {r['controller_step_ns_p999']:.0f} ns")
    instructions = r.get("closed_loop_instructions_per_tick")
    per_tick = f" ({instructions:.0f} instructions, callgrind)" if instructions else ""
    print(f"closed-loop step (controller + RK4 plant, C): {r['closed_loop_step_ns']:.0f} ns{per_tick}; seed run (12 s at 1 kHz) "
          f"through pycoop.simulate: {r['seed_run_ms']:.1f} ms")
    print(f"Python reference loop: {r['python_reference_step_ns']:.0f} ns per step, "
          f"{r['speedup_c_loop_vs_python_loop']:.0f}x slower than the C loop")
    if r.get("mujoco_euler_step_ns"):
        print(f"MuJoCo {r['mujoco_version']} mj_step (C loop, equivalent welded model): Euler "
              f"{r['mujoco_euler_step_ns']:.0f} ns ({r['speedup_vs_mujoco_euler']:.1f}x our closed-loop step), "
              f"RK4 {r['mujoco_rk4_step_ns']:.0f} ns ({r['speedup_vs_mujoco_rk4']:.1f}x); moving under gravity: "
              f"Euler {r['mujoco_euler_step_ns_moving']:.0f}, RK4 {r['mujoco_rk4_step_ns_moving']:.0f} ns")
    if r.get("pinocchio_both_arms_terms_ns"):
        print(f"Pinocchio {r['pinocchio_version']} per-arm M, nle, J, J̇ for both arms from Python: "
              f"{r['pinocchio_both_arms_terms_ns']:.0f} ns (ours, H,N,G,B,T + W through Python: "
              f"{r['terms_plus_W_python_api_ns']:.0f} ns; in C {r['terms_plus_W_c_ns']:.0f} ns)")
    if "batch" in r:
        print("\n".join(binding_and_batch_lines(r)))
    if "spatial" in r:
        print_spatial(r["spatial"])
        if "batch" in r["spatial"]:
            print("spatial (two UR5s):\n" + "\n".join(binding_and_batch_lines(r["spatial"])))
    if "work_precision" in r:
        print_work_precision(r["work_precision"])
    for name, why in r.get("skipped", {}).items():
        print(f"skipped {name}: {why}")


def print_spatial(s):
    """The figures of :func:`pycoop.benchmarks.spatial.spatial_benchmarks` as lines of text on stdout."""
    print()
    generated = "" if s["model_generated_s"] is None else f", generated and compiled now in {s['model_generated_s']:.0f} s"
    print(f"spatial: two UR5s carrying a box (model {s['model']}, {s['n_theta']} parameters{generated})")
    print(f"{'kernel':20s} {'instr':>7s} {'C loop ns':>10s}")
    for name, row in s["kernels"].items():
        print(f"{name:20s} {row['instructions']:7d} {row['c_loop_ns']:10.0f}")
    print(f"terms + W: C {s['terms_plus_W_c_ns']:.0f} ns ({s['terms_plus_W_instructions']} instructions), "
          f"Python API {s['terms_plus_W_python_api_ns']:.0f} ns")
    print(f"forward dynamics: C {s['forward_dynamics_c_ns']:.0f} ns (q̈ only, RK4 stages: {s['plant_rhs_c_ns']:.0f} ns), "
          f"Python API {s['forward_dynamics_python_api_ns']:.0f} ns")
    print(f"controller step (C): p50 {s['controller_step_ns_p50']:.0f} ns, p99 {s['controller_step_ns_p99']:.0f} ns; "
          f"plant: measurement {s['plant_measure_ns']:.0f} ns, RK4 period {s['plant_advance_ns']:.0f} ns "
          f"(one ctypes call each, {s['ctypes_call_ns']:.0f} ns of it Python)")
    print(f"closed-loop step (controller + RK4 plant): {s['closed_loop_step_ns']:.0f} ns per tick through "
          f"pycoop.simulate, {s['closed_loop_step_c_loop_ns']:.0f} ns in the C loop alone; closure residual "
          f"<= {s['closure_residual_max']:.1e}")
    b = s["tick_budget"]
    calls = ", ".join(f"{k} {c:.1f}x {100 * b['instructions_by_kernel'][k] / b['instructions']:.0f}%"
                      for k, c in b["calls"].items())
    print(f"per tick: {b['instructions']:.0f} instructions ({calls} of them), {b['kernel_ns']:.0f} ns of kernels; "
          f"Newton iterations per closure solve {s['closure_newton_iterations']:.2f}, per inverse kinematics "
          f"{s['ik_newton_iterations']:.2f}")
    mj = s.get("mujoco")
    if mj:
        print(f"MuJoCo {mj['version']} mj_step (C loop, same arms and object, 2 welds, nv {mj['nv']}): Euler "
              f"{mj['euler_step_ns']:.0f} ns, RK4 {mj['rk4_step_ns']:.0f} ns; our closed-loop step is "
              f"{s['speedup_vs_mujoco_euler']:.2f}x Euler's speed and {s['speedup_vs_mujoco_rk4']:.2f}x RK4's "
              f"(target 1x and 3x: {'met' if s['target']['met'] else 'not met'})")
    ff = s["free_fall"]
    print(f"accuracy, {1e3 * ff['seconds']:.0f} ms free fall (box drops {1e3 * ff['reference_object_drop_m']:.1f} mm) "
          f"against {ff['reference']}:")
    for key, row in ff.items():
        if not isinstance(row, dict):
            continue
        closed = (f"closure residual {row['closure_residual']:.1e}" if "closure_residual" in row else
                  f"weld violation {1e3 * row['weld_violation_m']:.3f} mm, {1e3 * row['weld_violation_rad']:.2f} mrad")
        print(f"  {key:18s} joints {row['joint_difference_rad']:.1e} rad, box {1e3 * row['object_position_difference_m']:.4f} mm, "
              f"{closed}")
    e = s.get("experiment")
    if e:
        mujoco = "".join(f"; MuJoCo's rollout of the same arms and box without a controller, {key}: "
                         f"{e[f'mujoco_{key}_s_per_s']:.3f} s/s (ours {e[f'ours_vs_mujoco_{key}']:.2f}x its speed)"
                         for key in ("euler", "rk4") if f"mujoco_{key}_s_per_s" in e)
        print(f"the {e['scenario']} experiment ({e['simulated_s']:g} s at {e['rate_hz']:g} Hz) through pycoop.simulate: "
              f"{e['ours_wall_s']:.2f} s, {e['ours_s_per_s']:.3f} s per simulated second{mujoco}")


def print_work_precision(w):
    """The ``work_precision`` section as a markdown table on stdout, with its motions and reference."""
    print()
    print(f"work-precision (errors: max over the run against {w['planar']['reference']}; cost: wall time "
          "per simulated second, median)")
    for model in ("planar", "spatial"):
        for name, m in w.get(model, {}).get("motions", {}).items():
            print(f"  {model} {name}: {m['seconds']:g} s, joints travel {m['joint_travel_rad']:.2f} rad, "
                  f"health >= {m['min_health']:.3g} (start {m['start_health']:.3g}), reference halving "
                  f"changes arm a by {m['reference_halving_rad']:.1e} rad")
    print("| model | motion | method | dt (ms) | welds | arm a joints (rad) | closure (mm) | closure (mrad) "
          "| cost (ms/s) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for row in w["rows"]:
        print(f"| {row['model']} | {row['motion'].replace('_', ' ')} | {row['method']} | {row['dt_s'] * 1e3:g} | "
              f"{row['weld']} | {row['joint_error_rad']:.1e} | {row['closure_error_m'] * 1e3:.1e} | "
              f"{row['closure_error_rad'] * 1e3:.1e} | {row['cost_s_per_s'] * 1e3:.3g} |")
