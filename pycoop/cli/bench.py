"""``pycoop bench [--json] [--repeats N]``: the speed figures, as a table or one JSON object."""
import json

__all__ = ["register", "run"]


def register(sub):
    """Add the ``bench`` command to ``sub`` (from ``parser.add_subparsers()``)."""
    p = sub.add_parser("bench", help="benchmark kernels, controller step and closed loop against baselines",
                       description="Measure the generated kernels, the controller step and the closed loop, "
                                   "with the baselines, in one run (medians).")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--repeats", type=int, default=7, help="repeats per figure (median taken), default 7")
    p.set_defaults(run=run)


def run(args):
    """Measure (``pycoop.bench.run_benchmarks``) and print the table or the JSON; returns 0."""
    if args.repeats < 1:
        raise ValueError(f"--repeats: expected a positive integer, got {args.repeats}")
    from ..bench import run_benchmarks
    result = run_benchmarks(args.repeats)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        _print_table(result)
    return 0


def _print_table(r):
    """The figures of ``run_benchmarks`` as lines of text on stdout."""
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
    print(f"closed-loop step (controller + RK4 plant, C): {r['closed_loop_step_ns']:.0f} ns; seed run (12 s at 1 kHz) "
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
    for name, why in r.get("skipped", {}).items():
        print(f"skipped {name}: {why}")
