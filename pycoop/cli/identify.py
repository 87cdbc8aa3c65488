"""``pycoop identify --base SCENARIO [--json]``: the base parameters of a scenario's closed chain
(:mod:`pycoop.identify`); ``pycoop identify LOG --scenario SCENARIO [--json]``: the carried object's
mass, COM and inertia from a run's ``trajectory.npz``, the arms' parameters from their URDFs
(:mod:`pycoop.log_fit`); ``pycoop identify --design SCENARIO [--out FILE]``: a ``[trajectory]`` that
makes the object's parameters identifiable (:mod:`pycoop.excitation`)."""
import json

import numpy as np

from .. import chain_fit, excitation, identify, identify_report, log_fit
from ..errors import ScenarioError
from ..log_fit import CUTOFF_HZ
from ..model import Model
from .args import output_file, scenario_from_args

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
    p.add_argument("--design", action="store_true",
                   help="search SCENARIO's [trajectory] for the feasible path whose log shows the object best")
    p.add_argument("--out", metavar="FILE", help="--design: write the [trajectory] TOML fragment to FILE")
    p.add_argument("--family", choices=excitation.FAMILIES, default="keys",
                   help="--design: the keys searched: radius, height, period, amplitude and harmonics (keys, "
                        "the default: the best identification measured, docs/identify.md), or the 36 Fourier "
                        "coefficients of [trajectory] fourier (fourier)")
    p.add_argument("--maxiter", type=int, default=4, metavar="N",
                   help="--design: differential evolution's generations (default 4)")
    p.add_argument("--popsize", type=int, default=4, metavar="N",
                   help="--design: its population per searched variable (default 4)")
    p.add_argument("--time-limit", type=float, default=120.0, metavar="S",
                   help="--design: stop the search after S seconds, keeping the best so far (default 120)")
    p.add_argument("--scenario", help="the scenario the LOG was recorded on (its arms and object frame)")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a scenario value (repeatable), e.g. --set object.com=0,0,0.1")
    p.add_argument("--states", type=int, default=None, metavar="K",
                   help="--base: random states to stack (default: enough for 4 × p rows of W)")
    p.add_argument("--seed", type=int, default=0, help="--base: seed of the random states; --design: of the search (default 0)")
    p.add_argument("--cutoff", type=float, default=CUTOFF_HZ,
                   help=f"LOG: the zero-phase low-pass cut-off, Hz (default {CUTOFF_HZ:g})")
    p.add_argument("--arms", action="store_true",
                   help="LOG: identify the arms too: the base parameters of the whole chain the log shows, "
                        "with their standard deviations (pycoop.chain_fit)")
    p.add_argument("--friction", action="store_true",
                   help="LOG, with --arms: viscous and Coulomb friction per joint beside the parameters")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--report", metavar="DIR", help="LOG: write plots of the fit and its residuals (PNG), a table of "
                                                   "the estimates ± σ (Markdown, CSV) and the JSON into DIR")
    p.add_argument("--toml", metavar="FILE", help="LOG: write a scenario fragment with the identified object "
                                                  "([object] and [estimates], the consistent estimate)")
    p.set_defaults(run=run)


def run(args):
    """``--base``: print the rank, the number of parameters and the base parameters; returns 0 (1
    if a second set of states disagrees with the first: ``pycoop.identify.check_rank``). LOG: print
    the object's parameters; returns 0. ``--design``: print (and with ``--out`` write) the designed
    ``[trajectory]``; returns 0."""
    if args.base and args.design:
        raise ScenarioError("--base, --design: give one of them")
    if args.base:
        if args.scenario is not None:
            raise ScenarioError("--scenario: with --base the scenario is the positional argument")
        args.scenario = args.source
        return _base(args, scenario_from_args(args))
    if args.design:
        if args.scenario is not None:
            raise ScenarioError("--scenario: with --design the scenario is the positional argument")
        args.scenario = args.source
        return _design(args)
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


def _design(args):
    out_file = output_file(args.out) if args.out else None
    for name in ("maxiter", "popsize"):
        if getattr(args, name) < 1:
            raise ScenarioError(f"--{name}: expected a positive integer, got {getattr(args, name)}")
    if not args.time_limit > 0:
        raise ScenarioError(f"--time-limit: expected a positive number of seconds, got {args.time_limit}")
    scenario = scenario_from_args(args)
    found = excitation.design(scenario, maxiter=args.maxiter, popsize=args.popsize, seed=args.seed,
                              time_limit=args.time_limit, family=args.family)
    if out_file is not None:
        out_file.write_text(found.toml())
    out = {"scenario": scenario.source, "trajectory": found.trajectory, "condition": found.condition,
           "default_condition": found.default_condition, "base_condition": found.base_condition,
           "default_base_condition": found.default_base_condition, "verdict": found.feasibility.verdict,
           "evaluations": found.evaluations, "seconds": found.seconds, "out": str(out_file) if out_file else None}
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"{scenario.source}: designed [trajectory] ({found.evaluations} candidates, {found.seconds:.0f} s; the "
          f"feasibility check: {found.feasibility.verdict})")
    print(found.toml().rstrip())
    print(f"condition number of the projected object regressor: {found.condition:.4g} (the scenario's own path: "
          f"{found.default_condition:.4g}); of the chain's base regressor: {found.base_condition:.4g} "
          f"({found.default_base_condition:.4g})")
    if out_file is not None:
        print(f"wrote {out_file}: a scenario takes it in place of its own [trajectory] table")
    return 0


def _held_out(model, log, args):
    """(t, predicted, measured) of the log's last ``identify_report.HELD_OUT`` predicted by the
    chain's base parameters fitted on the rest (the projected equation)."""
    k = int(np.searchsorted(log.t, log.t[0] + (1.0 - identify_report.HELD_OUT) * (log.t[-1] - log.t[0])))
    try:
        first = chain_fit.fit_chain(model, log.t[:k], log.q[:k], log.tau[:k], friction=args.friction,
                                    cutoff=args.cutoff, consistent=False)
        t, predicted, measured, _, _ = chain_fit.validate_chain(model, first, log.t[k:], log.q[k:], log.tau[k:],
                                                                cutoff=args.cutoff)
    except ValueError as exc:
        raise ValueError(f"--report: {args.source} is too short to hold out its last "
                         f"{identify_report.HELD_OUT:.3g} for the arms' validation plot ({exc})") from None
    return t, predicted, measured


def _log(args, scenario):
    if args.friction and not args.arms:
        raise ScenarioError("--friction: identifies friction beside the arms' parameters; give --arms too")
    model = Model(scenario)
    if model.n_arms != 2 or model.n_coordinates != model.n_joints_per_arm[0]:
        raise ScenarioError(f"{scenario.source}: identification from a log is written for two arms without held "
                            f"joints; this model has {model.n_arms} arms of {list(model.n_joints_per_arm)} joints "
                            "(docs/redundancy.md)")
    log = chain_fit.load_log(args.source)
    t, q, tau = log.t, log.q[:, :model.n], log.tau
    if log.q.shape[1] != 2 * model.n or tau.shape[1] != 2 * model.n:
        raise ValueError(f"{args.source}: q has {log.q.shape[1]} and tau {tau.shape[1]} columns; {scenario.source} "
                         f"has {model.n} joints per arm")
    fit = log_fit.fit_object(model, t, q, tau, cutoff=args.cutoff)
    arms = None
    if args.arms:
        arms = chain_fit.fit_chain(model, t, log.q, tau, friction=args.friction, cutoff=args.cutoff,
                                    wrench=log.wrench).as_dict()
        arms["equation"] = "projected (T^T tau)" if log.wrench is None else "full (tau - B^T f, logged wrenches)"
    out = identify_report.result(model, fit, args.source, args.cutoff)
    if arms is not None:
        out["arms"] = arms
    written = []
    if args.report is not None:
        series = log_fit.projected_torques(model, fit.theta, t, q, tau, cutoff=args.cutoff)
        written += identify_report.write_report(args.report, out, series)
        if arms is not None:
            written += identify_report.write_arms_report(args.report, arms, _held_out(model, log, args))
    if args.toml is not None:
        written.append(identify_report.write_toml(args.toml, out))
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    obj, sigma, cons = out["object"], out["object"]["sigma"], out["object"]["consistent"]
    vec = lambda v: f"{v:.6g}" if isinstance(v, float) else "[" + ", ".join(f"{x:.6g}" for x in v) + "]"
    print(f"{args.source}: the object from {fit.samples} samples (cut-off {args.cutoff:g} Hz), the arms' "
          "parameters from their URDFs")
    print(f"  mass     {obj['mass']:.6g} ± {sigma['mass']:.2g} kg")
    if "com" in obj:
        print(f"  com      {vec(obj['com'])} ± {vec(sigma['com'])} m, object frame")
        print(f"  inertia  {vec(obj['inertia'])} ± {vec(sigma['inertia'])} kg m², [ixx, iyy, izz, ixy, ixz, iyz] "
              "about the COM")
    else:
        print(f"  inertia  {vec(obj['inertia'])} ± {vec(sigma['inertia'])} kg m², about the COM")
    consistent_com = f", com {vec(cons['com'])} m" if "com" in cons else ""
    print(f"  physically consistent: mass {cons['mass']:.6g} kg{consistent_com}, inertia "
          f"{vec(cons['inertia'])} kg m²")
    print(f"  residual RMS of the projected torques per joint: {vec(out['residual_rms'])} N m")
    print(f"  {out['base_rank']['rank']} base parameters of the closed chain at the identified object (--json)")
    if arms is not None:
        print(f"the whole chain: {arms['rank']} base parameters of {arms['parameters']} shown by the log, "
              f"{arms['equation']} equation (value ± σ):")
        for entry in arms["base_parameters"]:
            print(f"  {entry['name']} = {entry['value']:.6g} ± {entry['sigma']:.2g}")
        for joint, f in arms["friction"].items():
            print(f"  {joint}: viscous {f['Fv']:.4g} ± {f['sigma_Fv']:.2g} N m s/rad, Coulomb {f['Fc']:.4g} ± "
                  f"{f['sigma_Fc']:.2g} N m")
        bodies = arms.get("consistent", {}).get("bodies", {})
        if bodies:
            print("  physically consistent, per body (mass, COM in its frame; entries the log identifies on their "
                  "own; the rest is the prior's split, --json):")
        for body, entry in bodies.items():
            alone = ", ".join(entry["identified"]) or "none"
            print(f"    {body}: mass {entry['mass']:.4g} kg, com {vec(entry['com'])} m; identified: {alone}")
    for path in written:
        print(f"  wrote {path}")
    return 0
