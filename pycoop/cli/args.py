"""Arguments the scenario-driven commands share: SCENARIO and --set section.key=value; and the
checks of an ``--out`` folder or file, made before any work."""
import tempfile
import tomllib
from pathlib import Path

from ..defaults import with_starts
from ..errors import ScenarioError
from ..limits import short_repr
from ..model import Model
from ..scenario import load_scenario

__all__ = ["add_scenario_arguments", "parse_set", "scenario_from_args", "output_folder", "output_file"]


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
    """The validated Scenario named by ``args.scenario`` with ``args.set`` applied and its "auto"
    starts chosen (:func:`pycoop.defaults.with_starts`).

    Its start is checked too (by building its ``Model``), so a command refuses an unreachable
    or singular start with a ScenarioError before it prints or writes anything.
    """
    scenario = load_scenario(args.scenario)
    overrides = parse_set(args.set)
    scenario = with_starts(scenario.with_overrides(overrides) if overrides else scenario)
    Model(scenario)
    return scenario


def _probe(folder, option, path):
    """Raise ValueError unless a file can be created in ``folder`` (a real write: permissions,
    read-only mounts and /proc all refuse it there)."""
    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".pycoop-probe-"):
            pass
    except OSError as exc:
        raise ValueError(f"{option} {path}: cannot write in {folder} ({exc.strerror or exc})") from None


def output_folder(path, option="--out"):
    """The folder ``path`` for a command's output, checked now, before any work: a folder, or a
    path under the nearest existing folder, where a file can be written (the command creates it
    with its parents when it writes); ValueError naming ``option`` otherwise."""
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"{option} {path}: is a file; expected a folder (created if missing)")
    existing = folder
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise ValueError(f"{option} {path}: {existing} is a file, so the folder cannot be created under it")
    _probe(existing, option, path)
    return folder


def output_file(path, option="--out"):
    """The file ``path`` for a command's output, checked now, before any work: not a folder, in
    an existing folder that can be written; ValueError naming ``option`` otherwise."""
    file = Path(path)
    if file.is_dir():
        raise ValueError(f"{option} {path}: is a folder; expected a file name")
    if not file.parent.is_dir():
        what = "is not a folder" if file.parent.exists() else "does not exist"
        raise ValueError(f"{option} {path}: its folder {file.parent} {what}")
    _probe(file.parent, option, path)
    return file
