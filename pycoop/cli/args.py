"""Arguments the scenario-driven commands share: SCENARIO and --set section.key=value."""
import tomllib

__all__ = ["add_scenario_arguments", "parse_set", "scenario_from_args"]


def add_scenario_arguments(parser):
    """Add the positional SCENARIO and the repeatable --set to an argparse parser."""
    parser.add_argument("scenario", help="scenario file or built-in name")
    parser.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                        help="override a scenario value (repeatable), e.g. --set control.kp=0.8")


def parse_set(items):
    """``["control.kp=0.8", "sim.duration=3"]`` → {"control.kp": 0.8, ...} (values as TOML).

    A list may be written as TOML (``world.gravity=[0,-9.81]``) or bare, comma-separated
    (``world.gravity=0,-9.81``), as ``pycoop margins`` takes its lists.
    """
    from ..errors import ScenarioError
    out = {}
    for item in items or []:
        key, sep, text = item.partition("=")
        if not sep or "." not in key:
            raise ScenarioError(f"--set {item!r}: expected section.key=value, e.g. control.kp=0.8")
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text
            if "," in text:
                try:
                    value = tomllib.loads(f"v = [{text}]")["v"]
                except tomllib.TOMLDecodeError:
                    raise ScenarioError(f"--set {item!r}: {text!r} is not a value; write a list as "
                                        f"{key.strip()}=[{text}] or {key.strip()}={text}") from None
        out[key.strip()] = value
    return out


def scenario_from_args(args):
    """The validated Scenario named by ``args.scenario`` with ``args.set`` applied.

    Its start is checked too (by building its ``Model``), so a command refuses an unreachable
    or singular start with a ScenarioError before it prints or writes anything.
    """
    from ..model import Model
    from ..scenario import load_scenario
    scenario = load_scenario(args.scenario)
    overrides = parse_set(args.set)
    scenario = scenario.with_overrides(overrides) if overrides else scenario
    Model(scenario)
    return scenario
