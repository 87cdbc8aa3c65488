"""``pycoop place SCENARIO [--set section.key=value ...]``: every arm's start chosen for you.

At the object's pose (``[object] start``, or the pose arm a's own ``start`` holds), each arm's
joints by inverse kinematics from many seeds, within the URDF limits, the pair farthest from a
singularity (:func:`pycoop.placement.place`); printed as TOML lines to paste into the scenario.
"""
from dataclasses import replace

from .. import mechanisms
from ..placement import placement_of
from ..scenario import AUTO, load_scenario
from .args import add_scenario_arguments, parse_set

__all__ = ["register", "run"]


def register(sub):
    """Add the ``place`` command to ``sub`` (from ``parser.add_subparsers()``)."""
    p = sub.add_parser("place", help="choose every arm's start posture (spatial scenarios) and print them as TOML",
                       description="Choose arm a's start and the other arms' seeds by inverse kinematics at the object's "
                                   "pose ([object] start = [x, y, z, roll, pitch, yaw], or the pose arms[0].start "
                                   "holds) and print them as TOML lines to paste into the [[arms]] tables.")
    add_scenario_arguments(p)
    p.set_defaults(run=run)


def run(args):
    """Print the chosen starts (exit 0); a scenario whose object pose cannot be held exits 2."""
    scenario = load_scenario(args.scenario)
    overrides = parse_set(args.set)
    scenario = scenario.with_overrides(overrides) if overrides else scenario
    mechanisms.require(scenario, "placement", "pycoop place")
    if scenario.object_start == AUTO:   # at the object pose arm a's start holds
        held = placement_of(scenario, q_a=scenario.arms[0].start)
        scenario = replace(scenario, object_start=held.object_pose)
    chosen = placement_of(scenario)
    print("\n".join(chosen.toml_lines()))
    return 0
