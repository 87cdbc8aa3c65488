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
    from ..limits import short_repr
    out = {}
    for item in items or []:
        key, sep, text = item.partition("=")
        if not sep or "." not in key:
            raise ScenarioError(f"--set {short_repr(item)}: expected section.key=value, e.g. control.kp=0.8")
        key = key.strip()
        try:
            try:
                value = tomllib.loads(f"v = {text}")["v"]
            except tomllib.TOMLDecodeError:
                value = text
                if "," in text:
                    try:
                        value = tomllib.loads(f"v = [{text}]")["v"]
                    except tomllib.TOMLDecodeError:
                        raise ScenarioError(f"--set {short_repr(item)}: {short_repr(text)} is not a value; write a "
                                            f"list as {key}=[{text}] or {key}={text}") from None
        except ValueError as exc:
            if isinstance(exc, ScenarioError):
                raise
            # the TOML reader's own limits (e.g. an integer of more than 4300 digits)
            raise ScenarioError(f"--set {key}: the value {short_repr(text)} cannot be read ({exc})") from None
        out[key] = value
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
