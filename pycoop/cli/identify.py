"""``pycoop identify --base SCENARIO [--json] [--set section.key=value ...]``: the base parameters
of a scenario's closed chain (:mod:`pycoop.identify`)."""
import json

from .args import add_scenario_arguments, scenario_from_args

__all__ = ["register", "run"]


def register(sub):
    """Add the ``identify`` command to ``sub`` (from ``parser.add_subparsers()``)."""
    p = sub.add_parser("identify", help="the identifiable combinations of Θ (base parameters) of a scenario",
                       description="Stack the model's regressor W over random consistent states, factor it by "
                                   "QR with column pivoting and print its rank and the base parameters: the "
                                   "combinations of Θ (arms and object) the dynamics can show, each with the "
                                   "entries regrouped onto it and its value at the scenario's Θ.")
    add_scenario_arguments(p)
    p.add_argument("--base", action="store_true", required=True,
                   help="the base parameters (the only mode so far; identification from a log is to come)")
    p.add_argument("--states", type=int, default=None, metavar="K",
                   help="random states to stack (default: enough for 4 × p rows of W)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random states (default 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run)


def run(args):
    """Print the rank, the number of parameters and the base parameters; returns 0 (1 if a
    second set of states disagrees with the first: ``pycoop.identify.check_rank``)."""
    from .. import identify
    from ..errors import ScenarioError
    from ..model import Model
    if args.states is not None and args.states < 1:
        raise ScenarioError(f"--states: expected a positive number of states, got {args.states}")
    scenario = scenario_from_args(args)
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
