"""The figures and tables of docs/experiment-3d.md, from one run of this script.

    python docs/experiment_3d.py [--quick]

1. The seed-length dual-ur5 run (12 s) on our plant, on MuJoCo with its default soft welds and on
   MuJoCo with stiff welds (time constant 2 ms, impedance 0.9999, 10 Euler steps a period): joint,
   object-pose and internal-force errors over the last period, the estimates, closure/weld
   violation, wall time.
2. The zero-order-hold study: the same experiment for 36 s at 1, 2 and 4 kHz on our plant; the
   band the inertia estimates settle in over the last period shrinks like the period h.

``--quick`` skips the MuJoCo runs and the 36 s runs (a check that the script works). Needs
``pip install "pycoop[bench]"`` for MuJoCo.
"""
import argparse
import time

import numpy as np

import pycoop
from pycoop.scenario import load_scenario

STIFF = {"weld_solref": (0.002, 1.0), "weld_solimp": (0.9999, 0.9999, 0.001, 0.5, 2.0), "substeps": 10}


def _object_pose_errors(result):
    """Largest object position (mm) and orientation (deg) error over the last period
    (``pycoop.object_pose.pose_errors``: the pose at arm a's joints against the pose at q_d)."""
    from pycoop.object_pose import pose_errors
    model = pycoop.Model(result.scenario)
    last = np.flatnonzero(_last(result))[::20]
    position, angle = pose_errors(model, model.create_data(), result.q[last, :6], result.q_d[last])
    return 1e3 * float(np.max(position)), float(np.degrees(np.max(angle)))


def _last(result):
    period = result.scenario.sections["trajectory"]["period"]
    return result.t >= result.t[-1] - period


def _band(result, name):
    """(min, max) relative error (%) of an estimate over the last period."""
    i = list(result.theta_names).index(name)
    truth = result.theta_true[i]
    column = result.theta_hat[_last(result), i]
    return 100 * (column.min() - truth) / truth, 100 * (column.max() - truth) / truth


def _row(label, result):
    last = _last(result)
    force = np.abs(result.f_d[last] - result.f[last])
    position, angle = _object_pose_errors(result)
    bands = {k: _band(result, f"object.{k}") for k in ("m", "Ixx", "Iyy", "Izz")}
    return (f"| {label} | {np.max(np.abs(result.q_d[last] - result.q[last, :6])):.2e} | {position:.3f} | "
            f"{angle:.4f} | {np.max(force[:, :3]):.2e} | {np.max(force[:, 3:]):.2e} | "
            + " | ".join(f"{lo:+.1f}…{hi:+.1f}" for lo, hi in bands.values())
            + f" | {np.max(result.closure):.1e} | {result.wall_time:.1f} |")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="our plant only, 12 s")
    args = parser.parse_args(argv)
    scenario = load_scenario("dual-ur5")
    rate = scenario.sections["control"]["rate"]
    print(f"dual-ur5: {scenario.sections['sim']['duration']} s at {rate:g} Hz, path period "
          f"{scenario.sections['trajectory']['period']} s; errors over the last period")
    print("| plant | joints (rad) | box position (mm) | box orientation (deg) | force (N) | moment (N m) "
          "| m̂ (%) | Î_xx (%) | Î_yy (%) | Î_zz (%) | closure / weld (m, rad) | wall (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    print(_row("ours (RK4)", pycoop.simulate(scenario)), flush=True)
    if args.quick:
        return 0
    from pycoop.mujoco_plant import simulate_mujoco
    print(_row("MuJoCo, default welds", simulate_mujoco(scenario)), flush=True)
    print(_row("MuJoCo, stiff welds", simulate_mujoco(scenario, **STIFF)), flush=True)
    print("\nzero-order hold: 36 s, inertia estimates over the last period (%)")
    print("| rate | joints, last period (rad) | Î_xx | Î_yy | Î_zz | wall (s) |")
    print("|---|---|---|---|---|---|")
    for r in (1000.0, 2000.0, 4000.0):
        start = time.perf_counter()
        result = pycoop.simulate(scenario, overrides={"control.rate": r, "sim.duration": 36.0})
        last = _last(result)
        bands = [_band(result, f"object.{k}") for k in ("Ixx", "Iyy", "Izz")]
        print(f"| {r:g} Hz | {np.max(np.abs(result.q_d[last] - result.q[last, :6])):.1e} | "
              + " | ".join(f"{lo:+.1f}…{hi:+.1f}" for lo, hi in bands)
              + f" | {time.perf_counter() - start:.1f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
