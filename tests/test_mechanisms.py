"""pycoop.mechanisms: the registry of kinds, their capabilities, and no kind branch outside them.

The numbers here are the scenarios' own (their TOML files); nothing is computed but what the
kinds say about themselves.
"""
import ast
import pickle
from pathlib import Path

import pytest

import pycoop
from pycoop import mechanisms
from pycoop.errors import ScenarioError
from pycoop.mechanisms import planar, spatial
from pycoop.scenario import resolve_overrides

#: the package's source tree (an installed copy also holds the generator's symbolic/ sources)
PACKAGE = Path(__file__).resolve().parents[1] / "pycoop"


def test_the_registry_names_each_kind_once_and_detects_the_built_ins():
    assert set(mechanisms.KINDS) == {"planar", "spatial"}
    assert list(mechanisms.KINDS)[-1] == "planar"       # it claims every scenario the others leave
    assert mechanisms.detect({"world": {"gravity": [0.0, -9.81]}}) is planar.KIND
    urdf_arms = {"world": {"gravity": [0.0, 0.0, -9.81]}, "arms": [{"urdf": "a.urdf"}, {"urdf": "b.urdf"}]}
    assert mechanisms.detect(urdf_arms) is spatial.KIND
    seed, dual = pycoop.load_scenario("seed"), pycoop.load_scenario("dual-ur5")
    assert (seed.kind, dual.kind) == ("planar", "spatial")
    assert mechanisms.of(seed) is planar.KIND and mechanisms.of(pycoop.Model(seed)) is planar.KIND
    with pytest.raises(TypeError, match="expected a Scenario or a Model, got int"):
        mechanisms.of(3)


def test_a_scenario_pickles_with_its_kind():
    # sweeps send scenarios to worker processes: the kind comes back as the same object
    for name in ("seed", "dual-ur5"):
        sc = pycoop.load_scenario(name)
        back = pickle.loads(pickle.dumps(sc))
        assert back._raw() == sc._raw() and back.mechanism is sc.mechanism


def test_capabilities_are_known_and_refused_naming_the_kinds_that_can():
    for kind in mechanisms.KINDS.values():
        assert kind.capabilities <= set(mechanisms.CAPABILITIES)
        assert len(kind.channels) == len(kind.schema["desired_force"]["offset"]["default"])
    with pytest.raises(ValueError, match="capability 'flying': unknown"):
        planar.KIND.has("flying")
    seed = pycoop.load_scenario("seed")
    with pytest.raises(ValueError, match=r"place: needs a spatial scenario, with starts chosen by inverse "
                                         r"kinematics at an object pose \(pycoop.placement\); <builtin seed> is planar"):
        pycoop.placement.place(seed)
    with pytest.raises(ValueError, match=r"desired\(pose, \.\.\.\): needs a planar scenario"):
        pycoop.Model("dual-ur5").desired([0.0] * 3, [0.0] * 3, [0.0] * 3)


def test_force_channels_by_count():
    assert [c.key for c in mechanisms.force_channels(3)] == ["fx_N", "fy_N", "mz_Nm"]
    assert [c.name for c in mechanisms.force_channels(6)] == ["fx", "fy", "fz", "mx", "my", "mz"]
    with pytest.raises(ValueError, match=r"n_force: expected 6 \(spatial\) or 3 \(planar\) force channels \(spatial: or 6 per arm after arm a\), got 4"):
        mechanisms.force_channels(4)


def test_bare_keys_resolve_against_the_scenarios_own_kind():
    dual = pycoop.load_scenario("dual-ur5")
    # trajectory.height is spatial only (dual-ur5.toml leaves it at its default, 0.02 m)
    assert resolve_overrides({"height": 0.03}, dual.schema) == {"trajectory.height": 0.03}
    with pytest.raises(ScenarioError, match="override 'height': unknown key"):
        resolve_overrides({"height": 0.03})                 # the planar schema has no such key
    run = pycoop.simulate("dual-ur5", height=0.03, duration=0.01)
    assert run.scenario.sections["trajectory"]["height"] == 0.03
    assert not run.diverged


def test_sweep_axes_read_the_scenarios_own_schema():
    from pycoop.sweep import parse_axes
    (axis,) = parse_axes(pycoop.load_scenario("dual-ur5"), grid={"trajectory.height": (0.01, 0.03, 2)},
                         overrides={"sim.duration": 0.01})
    assert axis.key == "trajectory.height" and list(axis.values) == [0.01, 0.03]


def test_a_start_left_auto_is_chosen_before_a_model_is_built(tmp_path):
    text = (PACKAGE / "scenarios" / "dual-ur5.toml").read_text()
    robots = PACKAGE / "robots"
    text = text.replace('"../robots/', f'"{robots}/')
    lines = text.splitlines()
    second = [i for i, line in enumerate(lines) if line.startswith("start = ")][1]
    lines[second] = 'start = "auto"'                       # arm b: chosen at the pose arm a holds
    path = tmp_path / "auto_b.toml"
    path.write_text("\n".join(lines) + "\n")
    sc = pycoop.load_scenario(path)                         # parsing chooses nothing
    assert sc.arms[1].start == "auto" and sc.mechanism.unresolved(sc) == ("arms[1].start",)
    with pytest.raises(ScenarioError, match=r'arms\[1\].start = "auto": choose it first'):
        pycoop.Model(sc)
    placed = pycoop.defaults.with_starts(sc)
    assert placed.auto_starts == (1,) and placed.arms[0].start == sc.arms[0].start
    pycoop.Model(placed)                                    # its closure holds at the start


def _kind_branches(path):
    """Lines of ``path`` that compare something with a kind's name or read ``.iterative``."""
    tree = ast.parse(path.read_text())
    names = set(mechanisms.KINDS)
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            values = [node.left, *node.comparators]
            if any(isinstance(v, ast.Constant) and v.value in names for v in values):
                out.append(node.lineno)
        if isinstance(node, ast.Attribute) and node.attr == "iterative" and isinstance(node.ctx, ast.Load):
            out.append(node.lineno)
    return out


def test_no_kind_branch_outside_the_kind_modules():
    # every module but the kinds' own and the benchmarks (whose JSON has sections named "planar"
    # and "spatial": a key, which this scan cannot tell from a kind's name)
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE)
        if rel.parts[0] in ("mechanisms", "benchmarks"):
            continue
        found += [f"pycoop/{rel}:{line}" for line in _kind_branches(path)]
    assert found == []


def test_the_branch_finder_finds_a_branch(tmp_path):
    path = tmp_path / "x.py"
    path.write_text('if scenario.kind == "spatial":\n    pass\nif model.iterative:\n    pass\n')
    assert _kind_branches(path) == [1, 3]
