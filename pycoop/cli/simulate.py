"""``pycoop simulate SCENARIO --out DIR [--set section.key=value ...] [--no-figures] [--no-animation]
[--no-check] [--allow-infeasible] [--plant {model,mujoco}] [--substeps N] [--replay FILE]
[--view [--port P] [--no-browser]]``.

The run folder gets ``scenario.toml`` too, the scenario as run (overrides applied), which
``pycoop view`` reads. ``--replay FILE`` writes the self-contained 3-D replay (``.html`` or
``.viser``; a relative FILE is inside ``--out``); ``--view`` serves the viewer after the run
until interrupted (both need ``pip install "pycoop[view]"``).

``--plant mujoco`` (spatial scenarios) closes the same C controller on MuJoCo's physics of the same
arms and object instead of our own plant (:mod:`pycoop.mujoco_plant`); ``--substeps`` sets its MuJoCo
steps per control period.

Before a spatial run, the feasibility check (:func:`pycoop.feasibility.feasibility`) refuses a
path the arms cannot follow (out of reach, or nearer a singularity than its margin) unless
``--allow-infeasible``, and warns of URDF limits the path exceeds.

Before the run, the two-loop check (:func:`pycoop.loop_check.check`, fast: 6 path points)
runs and, when it expects the run to fail, warns naming the keys and the values it
recommends. ``summary.json`` records the gains used, those derived for keys left "auto",
the check's verdicts and, for a diverged run, what came before the divergence.
"""
import json
import math
import sys

import numpy as np

from .. import mechanisms, simulation
from ..animation import animate
from ..diagnose import explain
from ..errors import ScenarioError, SimulationDiverged
from ..feasibility import feasibility
from ..figures import save_all
from ..loop_check import check
from ..mechanisms import force_channels
from ..mujoco_plant import DEFAULT_SUBSTEPS, require_mujoco, simulate_mujoco
from ..scenario_file import write_scenario
from .args import add_scenario_arguments, output_folder, scenario_from_args
from .check import warning_lines
from .view import add_view_arguments, require_viewer, serve_until_interrupted

__all__ = ["register", "run", "CHECK_POINTS"]

#: Path points of the check before a run (``pycoop check`` uses 24; 6 give the same verdicts
#: on the tests' mechanisms in about a fifth of the time).
CHECK_POINTS = 6


def _fmt(value):
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(f"{v:.4g}" for v in value) + "]"
    return f"{value:.4g}"


def _none(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    raise TypeError(f"not JSON serialisable: {value!r}")


def register(sub):
    """Add the ``simulate`` command to ``sub`` (from ``parser.add_subparsers()``)."""
    p = sub.add_parser("simulate", help="run a closed-loop simulation and save data and figures",
                       description="Run the adaptive motion + PI internal-force controller on a scenario "
                                   "(a TOML path or a built-in name such as 'seed').")
    add_scenario_arguments(p)
    p.add_argument("--out", required=True, help="output directory (created)")
    p.add_argument("--no-figures", action="store_true",
                   help="skip the PNG figures (and a spatial run's animation.gif)")
    p.add_argument("--no-animation", action="store_true", help="skip a spatial run's animation.gif alone")
    p.add_argument("--no-check", action="store_true",
                   help="skip the stability check (and its warning) before the run")
    p.add_argument("--allow-infeasible", action="store_true",
                   help="run a spatial path the feasibility check refuses (out of reach or near a singularity), "
                        "with a warning")
    p.add_argument("--plant", choices=("model", "mujoco"), default="model",
                   help="the plant the controller closes the loop on: our own closed-chain model (default) or "
                        "MuJoCo's physics of the same arms and object, two weld constraints (spatial scenarios; "
                        'needs pip install "pycoop[bench]")')
    p.add_argument("--substeps", type=int, default=None,
                   help="with --plant mujoco: MuJoCo steps per control period (default 4)")
    p.add_argument("--replay", metavar="FILE", default=None,
                   help="also write the self-contained 3-D replay (FILE.html or FILE.viser; relative to --out)")
    p.add_argument("--view", action="store_true", help="serve the 3-D viewer of the run when it is done")
    add_view_arguments(p)
    p.set_defaults(run=run)


def _check_plant(args, scenario):
    """Refuse ``--plant``/``--substeps`` combinations that cannot run, before any work."""
    plant = getattr(args, "plant", "model")
    if plant == "model":
        if getattr(args, "substeps", None) is not None:
            raise ValueError("--substeps: only with --plant mujoco (our plant's substeps are sim.substeps)")
        return
    mechanisms.require(scenario, "mujoco_plant", "--plant mujoco")
    try:
        require_mujoco()
    except ImportError as exc:
        raise RuntimeError(f"--plant mujoco: {exc}") from None


def _feasibility_first(args, scenario):
    """A spatial scenario's feasibility report (:func:`pycoop.feasibility.feasibility`), its
    problems printed as warnings; a ScenarioError when the arms cannot follow the path, unless
    ``--allow-infeasible``. None for a kind whose path is not sampled (planar: checked by its model)."""
    if not scenario.mechanism.has("sampled_path"):
        return None
    report = feasibility(scenario)
    if not report.followable and not args.allow_infeasible:
        raise ScenarioError("\n".join(report.lines()) + "\n(--allow-infeasible runs it anyway)")
    for line in report.lines()[1:]:
        print(f"warning: {line}", file=sys.stderr)
    return report


def _simulate(args, scenario):
    """The run on the chosen plant (``args.plant``; checked by :func:`_check_plant`)."""
    if getattr(args, "plant", "model") == "model":
        return simulation.simulate(scenario, on_diverge="flag", progress=True)
    substeps = args.substeps
    return simulate_mujoco(scenario, substeps=DEFAULT_SUBSTEPS if substeps is None else substeps, progress=True)


def run(args):
    """Run the closed loop; write trajectory.npz, summary.json and the figures into ``args.out``
    (a spatial run also animation.gif, :func:`pycoop.animation.animate`).

    Returns 0; raises SimulationDiverged (exit 1 from ``main``) after saving a diverged run.
    """
    out = output_folder(args.out)
    scenario = scenario_from_args(args)
    _check_plant(args, scenario)
    replay, view = getattr(args, "replay", None), getattr(args, "view", False)
    if replay is not None or view:
        viewer = require_viewer()   # before the run: say at once which extra is missing
        if replay is not None:
            viewer.check_save_path(replay, "--replay")
    feasible = _feasibility_first(args, scenario)
    sim = scenario.sections["sim"]
    report = None
    if not args.no_check:
        report = check(scenario, points=CHECK_POINTS)
        for key, item in report["derived_gains"].items():
            print(f"derived {key} = {_fmt(item['value'])} ({item['why']})")
        for line in warning_lines(report):
            print(line, file=sys.stderr)
    on = " on MuJoCo" if getattr(args, "plant", "model") == "mujoco" else ""
    print(f"simulating {scenario.name!r}{on}: {sim['duration']:g} s at {scenario.sections['control']['rate']:g} Hz")
    result = _simulate(args, scenario)
    out.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(out / "trajectory.npz", t=result.t, q=result.q, dq=result.dq, q_d=result.q_d,
                        dq_d=result.dq_d, e_p=result.e_p, f=result.f, f_d=result.f_d, tau=result.tau,
                        theta_hat=result.theta_hat, theta_names=np.array(result.theta_names),
                        closure=result.closure)
    summary = result.summary()
    if "plant" in result.extra:
        summary["plant"] = result.extra["plant"]
        summary["max_weld_distance_m"] = float(np.max(result.extra["weld_distance_m"]))
        summary["max_weld_angle_rad"] = float(np.max(result.extra["weld_angle_rad"]))
    if report is not None:
        summary["check"] = {"ok": report["ok"], "motion_loop": report["motion_loop"]["verdict"],
                            "force_loop": report["force_loop"]["verdict"],
                            "recommended": {k: v for k, v in report["recommended"].items() if k != "why"}}
    if feasible is not None:
        summary["feasibility"] = feasible.as_dict()
    if result.diverged:
        summary["divergence"] = explain(result, report, check=report is None)
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=_none) + "\n")
    write_scenario(scenario, out / "scenario.toml")
    if not args.no_figures and len(result.t) > 1:
        import matplotlib
        matplotlib.use("Agg")
        for path in save_all(result, out):
            print(f"wrote {path}")
        if scenario.mechanism.has("frames_3d") and not args.no_animation:
            print(f"wrote {animate(result, out / 'animation.gif')}")
    print(f"wrote {out / 'trajectory.npz'} and {out / 'summary.json'}")
    print(f"position error: max {summary['max_position_error_rad']:.3g} rad, last second "
          f"{summary['final_position_error_rad']:.3g} rad; wall time {1e3 * result.wall_time:.1f} ms")
    channels = force_channels(result.f.shape[1])
    print("force error f_d - f: max " + ", ".join(
        f"{ch.title} {summary['max_force_error_' + ch.key]:.3g} {ch.unit}" for ch in channels)
        + "; last second " + ", ".join(
        f"{ch.title} {summary['final_force_error_' + ch.key]:.3g} {ch.unit}" for ch in channels))
    if "plant" in summary:
        print(f"MuJoCo's welds open at most {1e3 * summary['max_weld_distance_m']:.3g} mm and "
              f"{1e3 * summary['max_weld_angle_rad']:.3g} mrad ({summary['plant']['integrator']}, "
              f"{summary['plant']['substeps']} steps of {1e3 * summary['plant']['timestep_s']:g} ms a period)")
    if replay is not None:
        print(f"wrote {viewer.save(out, out / replay)}")
    if result.diverged:
        raise SimulationDiverged(f"diverged at t = {result.fail_time:.4f} s: {result.cause} "
                                 f"(data up to then saved in {out}). {summary['divergence']['advice']}",
                                 result.fail_time, result.cause, result)
    if view:
        return serve_until_interrupted(out, args.port, not args.no_browser)
    return 0
