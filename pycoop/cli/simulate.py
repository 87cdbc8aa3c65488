"""``pycoop simulate SCENARIO --out DIR [--set section.key=value ...] [--no-figures]``."""
import json
from pathlib import Path

import numpy as np

from .args import add_scenario_arguments, scenario_from_args

__all__ = ["register", "run"]


def register(sub):
    """Add the ``simulate`` command to ``sub`` (from ``parser.add_subparsers()``)."""
    p = sub.add_parser("simulate", help="run a closed-loop simulation and save data and figures",
                       description="Run the adaptive motion + PI internal-force controller on a scenario "
                                   "(a TOML path or a built-in name such as 'seed').")
    add_scenario_arguments(p)
    p.add_argument("--out", required=True, help="output directory (created)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.set_defaults(run=run)


def run(args):
    """Run the closed loop; write trajectory.npz, summary.json and the figures into ``args.out``.

    Returns 0; raises SimulationDiverged (exit 1 from ``main``) after saving a diverged run.
    """
    from .. import simulation
    from ..errors import SimulationDiverged
    scenario = scenario_from_args(args)
    sim = scenario.sections["sim"]
    print(f"simulating {scenario.name!r}: {sim['duration']:g} s at {scenario.sections['control']['rate']:g} Hz")
    result = simulation.simulate(scenario, on_diverge="flag", progress=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(out / "trajectory.npz", t=result.t, q=result.q, dq=result.dq, q_d=result.q_d,
                        dq_d=result.dq_d, e_p=result.e_p, f=result.f, f_d=result.f_d, tau=result.tau,
                        theta_hat=result.theta_hat, theta_names=np.array(result.theta_names),
                        closure=result.closure)
    summary = result.summary()
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if not args.no_figures and len(result.t) > 1:
        import matplotlib
        matplotlib.use("Agg")
        from ..figures import save_all
        for path in save_all(result, out):
            print(f"wrote {path}")
    print(f"wrote {out / 'trajectory.npz'} and {out / 'summary.json'}")
    print(f"position error: max {summary['max_position_error_rad']:.3g} rad, last second "
          f"{summary['final_position_error_rad']:.3g} rad; force error: max {summary['max_force_error']:.3g}, "
          f"last second {summary['final_force_error']:.3g}; wall time {1e3 * result.wall_time:.1f} ms")
    if result.diverged:
        raise SimulationDiverged(f"diverged at t = {result.fail_time:.4f} s: {result.cause} "
                                 f"(data up to then saved in {out})", result.fail_time, result.cause, result)
    return 0
