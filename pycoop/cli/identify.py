"""``pycoop identify --base SCENARIO [--json]``: the base parameters of a scenario's closed chain
(:mod:`pycoop.identify`); ``pycoop identify LOG --scenario SCENARIO [--json]``: the carried object's
mass, COM and inertia from a run's ``trajectory.npz``, the arms' parameters from their URDFs
(:mod:`pycoop.log_fit`)."""
import json

from .. import chain_fit, identify, log_fit
from ..errors import ScenarioError
from ..log_fit import CUTOFF_HZ
from ..model import Model
from .args import scenario_from_args

__all__ = ["register", "run"]


def register(sub):
    """Add the ``identify`` command to ``sub`` (from ``parser.add_subparsers()``)."""
    p = sub.add_parser("identify", help="base parameters of a scenario; the object from a run's log",
                       description="With --base: stack the model's regressor W over random consistent states, "
                                   "factor it by QR with column pivoting and print its rank and the base "
                                   "parameters (the combinations of Θ, arms and object, the dynamics can show), "
                                   "each with the entries regrouped onto it and its value at the scenario's Θ. "
                                   "With a LOG (a trajectory.npz as pycoop simulate writes it) and --scenario: "
                                   "the carried object's mass, centre of mass and inertia by weighted least "
                                   "squares, with their standard deviations and a physically consistent "
                                   "estimate beside them.")
    p.add_argument("source", metavar="SCENARIO | LOG",
                   help="with --base: the scenario file or built-in name; otherwise the log (trajectory.npz)")
    p.add_argument("--base", action="store_true", help="the base parameters of SCENARIO")
    p.add_argument("--scenario", help="the scenario the LOG was recorded on (its arms and object frame)")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a scenario value (repeatable), e.g. --set object.com=0,0,0.1")
    p.add_argument("--states", type=int, default=None, metavar="K",
                   help="--base: random states to stack (default: enough for 4 × p rows of W)")
    p.add_argument("--seed", type=int, default=0, help="--base: seed of the random states (default 0)")
    p.add_argument("--cutoff", type=float, default=CUTOFF_HZ,
                   help=f"LOG: the zero-phase low-pass cut-off, Hz (default {CUTOFF_HZ:g})")
    p.add_argument("--arms", action="store_true",
                   help="LOG: identify the arms too: the base parameters of the whole chain the log shows, "
                        "with their standard deviations (pycoop.chain_fit)")
    p.add_argument("--friction", action="store_true",
                   help="LOG, with --arms: viscous and Coulomb friction per joint beside the parameters")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run)


def run(args):
    """``--base``: print the rank, the number of parameters and the base parameters; returns 0 (1
    if a second set of states disagrees with the first: ``pycoop.identify.check_rank``). LOG: print
    the object's parameters; returns 0."""
    if args.base:
        if args.scenario is not None:
            raise ScenarioError("--scenario: with --base the scenario is the positional argument")
        args.scenario = args.source
        return _base(args, scenario_from_args(args))
    if args.scenario is None:
        raise ScenarioError(f"{args.source}: a log needs --scenario SCENARIO (the run's scenario), or give "
                            "--base to list a scenario's base parameters")
    return _log(args, scenario_from_args(args))


def _base(args, scenario):
    if args.states is not None and args.states < 1:
        raise ScenarioError(f"--states: expected a positive number of states, got {args.states}")
    model = Model(scenario)
    base = identify.base_parameters(model, args.states, args.seed)
    second = identify.check_rank(model, base, seed=args.seed + 1)
    out = base.as_dict(model.theta())
    out["scenario"] = scenario.source
    out["check"] = {"states": second.states, "seed": args.seed + 1, "rank": second.rank}
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"{scenario.source}: rank {base.rank} of {base.n_parameters} parameters (W stacked over {base.states} "
          f"random states; |R_kk| > {identify.RANK_RTOL:g} |R_00|: smallest kept {out['smallest_kept']:.2g}, "
          f"largest dropped {out['largest_dropped']:.2g}; {second.states} other states give rank {second.rank})")
    if out["unidentifiable"]:
        print(f"no effect on the dynamics: {', '.join(out['unidentifiable'])}")
    print(f"{base.rank} base parameters (value at the scenario's Θ):")
    width = len(str(base.rank))
    for i, entry in enumerate(out["base_parameters"], start=1):
        print(f"  {i:>{width}}  {entry['name']} = {entry['value']:.6g}")
    return 0


def _log(args, scenario):
    if args.friction and not args.arms:
        raise ScenarioError("--friction: identifies friction beside the arms' parameters; give --arms too")
    model = Model(scenario)
    log = chain_fit.load_log(args.source)
    t, q, tau = log.t, log.q[:, :model.n], log.tau
    if log.q.shape[1] != 2 * model.n or tau.shape[1] != 2 * model.n:
        raise ValueError(f"{args.source}: q has {log.q.shape[1]} and tau {tau.shape[1]} columns; {scenario.source} "
                         f"has {model.n} joints per arm")
    fit = log_fit.fit_object(model, t, q, tau, cutoff=args.cutoff)
    arms = None
    if args.arms:
        arms = chain_fit.fit_chain(model, t, log.q, tau, friction=args.friction, cutoff=args.cutoff,
                                    consistent=False, wrench=log.wrench).as_dict()
        arms["equation"] = "projected (T^T tau)" if log.wrench is None else "full (tau - B^T f, logged wrenches)"
    mass, com, inertia = fit.physical()
    s_mass, s_com, s_inertia = fit.physical_sigma()
    c_mass, c_com, c_inertia = fit.physical("consistent")
    out = {"log": str(args.source), "scenario": scenario.source, "samples": fit.samples, "cutoff_hz": args.cutoff,
           "object": {"mass": mass, "com": com.tolist(), "inertia": inertia.tolist(),
                      "sigma": {"mass": s_mass, "com": s_com.tolist(), "inertia": s_inertia.tolist()},
                      "consistent": {"mass": c_mass, "com": c_com.tolist(), "inertia": c_inertia.tolist()},
                      "theta": dict(zip((f"object.{k}" for k in log_fit.OBJECT_NAMES), fit.theta.tolist()))},
           "arms": arms if arms is not None else "from their URDFs (not identified)",
           "residual_rms": fit.residual_rms.tolist()}
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    vec = lambda v: "[" + ", ".join(f"{x:.6g}" for x in v) + "]"
    print(f"{args.source}: the object from {fit.samples} samples (cut-off {args.cutoff:g} Hz), the arms' "
          "parameters from their URDFs")
    print(f"  mass     {mass:.6g} ± {s_mass:.2g} kg")
    print(f"  com      {vec(com)} ± {vec(s_com)} m, object frame")
    print(f"  inertia  {vec(inertia)} ± {vec(s_inertia)} kg m², [ixx, iyy, izz, ixy, ixz, iyz] about the COM")
    print(f"  physically consistent: mass {c_mass:.6g} kg, com {vec(c_com)} m, inertia {vec(c_inertia)} kg m²")
    print(f"  residual RMS of the projected torques per joint: {vec(fit.residual_rms)} N m")
    if arms is not None:
        print(f"the whole chain: {arms['rank']} base parameters of {arms['parameters']} shown by the log, "
              f"{arms['equation']} equation (value ± σ):")
        for entry in arms["base_parameters"]:
            print(f"  {entry['name']} = {entry['value']:.6g} ± {entry['sigma']:.2g}")
        for joint, f in arms["friction"].items():
            print(f"  {joint}: viscous {f['Fv']:.4g} ± {f['sigma_Fv']:.2g} N m s/rad, Coulomb {f['Fc']:.4g} ± "
                  f"{f['sigma_Fc']:.2g} N m")
    return 0
