"""The speed tables of the manual (docs/speed.md), rendered from ONE ``pycoop bench --json`` run.

    pycoop bench --json --plot docs/figures > docs/bench.json
    python docs/speed_section.py docs/bench.json [--readme docs/speed.md]

prints markdown (the planar, spatial and work-precision tables); with ``--readme`` it writes them
into that page instead, each table replacing the one with the same header row (in the page's
"## Speed" section where it has one, as a README would, else anywhere in the page). The prose
around them quotes the same run. Every number comes from the JSON; nothing is typed in.
"""
import json
import sys
from pathlib import Path


def _us(ns):
    return f"{ns / 1e3:.2f} µs" if ns >= 1e3 else f"{ns:.0f} ns"


def _batched(row):
    return f"{_us(row['batch_ns_per_state'])} ({row['ratio']:.2f}×)" if row else "—"


def _planar(r):
    b, batch = r.get("binding", {}).get("per_call_ns", {}), r.get("batch", {}).get("kernels", {})
    yield "| kernel | CasADi ops | C loop | one call from Python (binding / ctypes) | batched, per state at 10⁴ (× C loop) | CasADi's Python call |"
    yield "|---|---|---|---|---|---|"
    for name, k in r["kernels"].items():
        call = b.get(name, {})
        row = batch.get(name)
        yield (f"| {name} | {k['instructions']} | {_us(k['c_loop_ns'])} | "
               f"{_us(call['binding']) if 'binding' in call else '—'} / {_us(call['ctypes']) if 'ctypes' in call else '—'} | "
               f"{_batched(row)} | {_us(k['casadi_python_ns'])} |")
    yield ""
    api = r.get("binding", {}).get("terms_plus_W_api_vs_pinocchio", {})
    instr = r.get("closed_loop_instructions_per_tick")
    yield "| figure | ours | baseline, same run | ratio |"
    yield "|---|---|---|---|"
    yield (f"| closed-loop step (controller + measurement + one RK4 step of the plant) | {_us(r['closed_loop_step_ns'])}"
           + (f", {instr / 1e3:.1f} k instructions (callgrind)" if instr else "")
           + f" | MuJoCo {r.get('mujoco_version', '')} `mj_step` on the equivalent welded model: Euler "
           f"{_us(r['mujoco_euler_step_ns'])}, RK4 {_us(r['mujoco_rk4_step_ns'])} | "
           f"{r['speedup_vs_mujoco_euler']:.2f}× Euler, {r['speedup_vs_mujoco_rk4']:.2f}× RK4 |")
    yield (f"| controller step (C) | p50 {_us(r['controller_step_ns_p50'])}, p99 {_us(r['controller_step_ns_p99'])}, "
           f"p99.9 {_us(r['controller_step_ns_p999'])} | | |")
    if api:
        yield (f"| H, N, G, B, T + W at one state through `Model` | {_us(api['ours_ns'])} (C: {_us(r['terms_plus_W_c_ns'])}) | "
               f"Pinocchio {r.get('pinocchio_version', '')}'s per-arm M, nle, J, J̇ for both arms from Python "
               f"{_us(api['pinocchio_ns'])} | {api['ratio']:.2f}× Pinocchio's time |")
    yield (f"| seed run, 12 s at 1 kHz, `pycoop.simulate` | {r['seed_run_ms']:.1f} ms | Python reference loop "
           f"{_us(r['python_reference_step_ns'])} per step | {r['speedup_c_loop_vs_python_loop']:.0f}× |")


def _spatial(s):
    b, batch = s.get("binding", {}).get("per_call_ns", {}), s.get("batch", {}).get("kernels", {})
    yield "| kernel | CasADi instructions | C loop | one call from Python (binding / ctypes) | batched per state at 10⁴ (× C loop) |"
    yield "|---|---|---|---|---|"
    for name, k in s["kernels"].items():
        call, row = b.get(name, {}), batch.get(name)
        yield (f"| {name} | {k['instructions']} | {_us(k['c_loop_ns'])} | "
               f"{_us(call['binding']) if 'binding' in call else '—'} / {_us(call['ctypes']) if 'ctypes' in call else '—'} | "
               f"{_batched(row)} |")
    yield ""
    mj, tick = s.get("mujoco", {}), s["tick_budget"]
    calls = ", ".join(f"{name} {n:g}×" for name, n in tick["calls"].items())
    yield "| figure | ours | MuJoCo, same run | ratio |"
    yield "|---|---|---|---|"
    yield (f"| closed-loop step (controller + RK4 plant) | {_us(s['closed_loop_step_c_loop_ns'])} in the C loop, "
           f"{_us(s['closed_loop_step_ns'])} through `simulate`; {tick['instructions'] / 1e3:.1f} k CasADi instructions "
           f"a tick ({calls}) | `mj_step` Euler {_us(mj['euler_step_ns'])}, RK4 {_us(mj['rk4_step_ns'])} | "
           f"{s['speedup_vs_mujoco_euler']:.2f}× Euler's speed, {s['speedup_vs_mujoco_rk4']:.2f}× RK4's |")
    yield (f"| controller step (C) | p50 {_us(s['controller_step_ns_p50'])}, p99 {_us(s['controller_step_ns_p99'])} | | |")
    yield (f"| terms + W | {_us(s['terms_plus_W_c_ns'])} in C; {_us(s['terms_plus_W_python_api_ns'])} through `Model` | | |")
    e = s.get("experiment")
    if e:
        yield (f"| the dual-ur5 experiment, {e['simulated_s']:g} s at {e['rate_hz']:g} Hz | {e['ours_wall_s']:.2f} s "
               f"({e['ours_s_per_s']:.3f} s per simulated second) | MuJoCo's rollout of the same arms and box, no "
               f"controller: Euler {e['mujoco_euler_s_per_s']:.3f}, RK4 {e['mujoco_rk4_s_per_s']:.3f} s/s | "
               f"{e['ours_vs_mujoco_euler']:.2f}× Euler's speed, {e['ours_vs_mujoco_rk4']:.2f}× RK4's |")
    f = s["free_fall"]
    ours = f["pycoop_rk4"]
    yield (f"| {f['seconds'] * 1e3:g} ms free fall against our plant at 20 RK4 substeps | joints "
           f"{ours['joint_difference_rad']:.1e} rad, box {ours['object_position_difference_m']:.1e} m, closure "
           f"{ours['closure_residual']:.1e} | default welds: joints {f['mujoco_euler']['joint_difference_rad']:.1e} rad "
           f"(Euler), welds open {f['mujoco_euler']['weld_violation_m'] * 1e3:.3f} mm; stiff welds: "
           f"{f['mujoco_euler_stiff']['joint_difference_rad']:.1e} rad | |")


def _work_precision(w):
    yield "| model | motion | method | dt (ms) | welds | arm a joints (rad) | closure (mm) | closure (mrad) | cost (ms/s) |"
    yield "|---|---|---|---|---|---|---|---|---|"
    for row in w["rows"]:
        yield (f"| {row['model']} | {row['motion'].replace('_', ' ')} | {row['method']} | {row['dt_s'] * 1e3:g} | "
               f"{row['weld']} | {row['joint_error_rad']:.1e} | {row['closure_error_m'] * 1e3:.1e} | "
               f"{row['closure_error_rad'] * 1e3:.1e} | {row['cost_s_per_s'] * 1e3:.3g} |")


def _tables(r):
    """The tables of one run, each a list of lines (header row first)."""
    out = [list(_planar(r))]
    if "spatial" in r:
        out.append(list(_spatial(r["spatial"])))
    if "work_precision" in r:
        out.append(list(_work_precision(r["work_precision"])))
    tables = []
    for lines in out:   # a generator may yield several tables separated by blank lines
        block = []
        for line in lines + [""]:
            if line.startswith("|"):
                block.append(line)
            elif block:
                tables.append(block)
                block = []
    return tables


def write_readme(r, path):
    """Replace, in the "## Speed" section of ``path`` (the whole page if it has none), every table
    whose header row matches one of the run's tables. Raises ValueError naming a table the section
    does not have."""
    text = Path(path).read_text(encoding="utf-8")
    if "\n## Speed" in text:
        start = text.index("\n## Speed")
        end = text.find("\n## ", start + 1)
        end = len(text) if end < 0 else end
    else:
        start, end = 0, len(text)
    section = text[start:end]
    for table in _tables(r):
        lines = section.split("\n")
        try:
            at = lines.index(table[0])
        except ValueError:
            raise ValueError(f"{path}: no table with the header {table[0]!r} in its Speed section") from None
        stop = at
        while stop < len(lines) and lines[stop].startswith("|"):
            stop += 1
        section = "\n".join(lines[:at] + table + lines[stop:])
    Path(path).write_text(text[:start] + section + text[end:], encoding="utf-8")


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) not in (1, 3) or (len(argv) == 3 and argv[1] != "--readme"):
        print(__doc__, file=sys.stderr)
        return 2
    r = json.loads(open(argv[0]).read())
    if len(argv) == 3:
        write_readme(r, argv[2])
        return 0
    print(f"{r['machine']}, {r['date']}\n")
    print("\n".join(_planar(r)))
    if "spatial" in r:
        print("\nspatial\n")
        print("\n".join(_spatial(r["spatial"])))
    if "work_precision" in r:
        print("\nwork-precision\n")
        print("\n".join(_work_precision(r["work_precision"])))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
