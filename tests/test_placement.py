"""pycoop.placement and ``pycoop place``: both arms' starts chosen from the object pose.

References: Pinocchio's forward kinematics and Jacobians of the same URDF (``reference_spatial``:
each chosen tip must sit at pose(object) · grasp, σ_min from its Jacobians); dual-ur5's own
hand-found starts (one of the branches: the chosen pair's smaller σ_min is at least theirs);
distances to the grasp points worked out by hand from the scenario's numbers."""
import tomllib
from pathlib import Path

import numpy as np
import pytest

import pycoop
from pycoop.cli import main
from pycoop.defaults import with_starts
from pycoop.errors import ScenarioError
from pycoop.placement import place, reach_bound

pytest.importorskip("pinocchio")
from dual_ur5 import PYCOOP_UR5, make_reference  # noqa: E402
from reference_spatial import pose_se3  # noqa: E402

#: dual-ur5's object pose (tests/dual_ur5.py OBJECT_POSE): where its shipped starts hold the box
POSE = [0.02, 0.05, 0.30, 0.10, -0.05, 0.15]


def load_placed(path):
    """The scenario at ``path`` with its "auto" starts chosen (pycoop.defaults.with_starts)."""
    return with_starts(pycoop.load_scenario(str(path)))


def _scenario_file(folder, object_start=POSE, drop_starts=True, extra=None):
    """dual-ur5.toml with absolute URDF paths, its arm starts removed and ``[object] start``."""
    text = (Path(pycoop.__file__).parent / "scenarios" / "dual-ur5.toml").read_text()
    text = text.replace('"../robots/ur5.urdf"', f'"{PYCOOP_UR5}"')
    if drop_starts:
        text = "\n".join(line for line in text.splitlines() if not line.startswith("start = "))
    if object_start is not None:
        text = text.replace("[object]\n", f"[object]\nstart = {list(object_start)}\n")
    for old, new in (extra or {}).items():
        text = text.replace(old, new)
    path = Path(folder) / "placed.toml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def placed(spatial_cache, tmp_path_factory):
    return load_placed(_scenario_file(tmp_path_factory.mktemp("placed")))


def test_chosen_tips_hold_the_object_and_beat_the_hand_found_starts(placed):
    ref = make_reference(PYCOOP_UR5)
    target = pose_se3(np.array(POSE))
    for i, arm in enumerate(placed.arms):
        want = target * ref.grasp[i]
        got = ref.arms[i].tip_pose(np.array(arm.start))
        np.testing.assert_allclose(got.translation, want.translation, rtol=0, atol=1e-10)
        np.testing.assert_allclose(got.rotation, want.rotation, rtol=0, atol=1e-10)
        limits = placed.chains[i].joint_limits()
        assert np.all(limits["lower"] <= arm.start) and np.all(np.array(arm.start) <= limits["upper"])
    chosen = ref.sigma_min(np.array(placed.arms[0].start), np.array(placed.arms[1].start))
    shipped = pycoop.load_scenario("dual-ur5")
    hand = ref.sigma_min(np.array(shipped.arms[0].start), pycoop.Model(shipped).dependent(shipped.arms[0].start))
    # the hand-found starts are rounded to 4 decimals (they hold the box about 1e-4 off POSE)
    assert min(chosen) >= min(hand) * (1 - 1e-4)
    assert placed.auto_starts == (0, 1) and placed.object_start == tuple(POSE)


def test_a_placed_scenario_runs_and_an_override_places_again(placed):
    run = pycoop.simulate(placed, duration=0.5)
    assert not run.diverged and np.max(run.closure) < 1e-10
    moved = placed.with_overrides({"object.start": [0.0, 0.0, 0.35, 0.0, 0.0, 0.0]})
    with pytest.raises(ScenarioError, match=r'arms\[0\].start, arms\[1\].start = "auto": choose it first'):
        pycoop.Model(moved)     # an override of the object's pose leaves the starts to choose again
    moved = with_starts(moved)
    (position, _), _ = pycoop.Model(moved).object_state(moved.arms[0].start, np.zeros(6))
    np.testing.assert_allclose(position, [0.0, 0.0, 0.35], rtol=0, atol=1e-10)


def test_an_experiment_override_keeps_the_chosen_starts(placed, tmp_path, capsys):
    # the starts depend on the mechanism's tables alone: overriding a gain keeps them, so the
    # check's gain derivation (which overrides gains) builds its model at the chosen starts
    kept = placed.with_overrides({"control.kp": 0.4})
    assert [a.start for a in kept.arms] == [a.start for a in placed.arms] and kept.auto_starts == (0, 1)
    pycoop.Model(kept)
    code = main(["check", str(_scenario_file(tmp_path)), "--points", "4"])
    assert code in (0, 1), capsys.readouterr().err     # a verdict, not the refusal of an "auto" start (2)


def test_arm_b_alone_is_chosen_at_the_pose_arm_a_holds(spatial_cache):
    shipped = pycoop.load_scenario("dual-ur5")
    chosen = place(shipped, q_a=shipped.arms[0].start)
    np.testing.assert_array_equal(chosen.q_a, shipped.arms[0].start)
    np.testing.assert_allclose(chosen.object_pose, POSE, rtol=0, atol=1e-3)   # the starts hold the box there
    model = pycoop.Model(shipped)
    data = model.create_data()
    data.qc = chosen.q_b.copy()
    np.testing.assert_allclose(pycoop.model.dependent(model, data, shipped.arms[0].start), chosen.q_b, atol=1e-10)


def test_pycoop_place_prints_starts_that_paste_back(spatial_cache, tmp_path, capsys):
    path = _scenario_file(tmp_path)
    assert main(["place", str(path)]) == 0
    out = capsys.readouterr().out
    starts = [tomllib.loads(line)["start"] for line in out.splitlines() if line.startswith("start = ")]
    assert len(starts) == 2
    text = path.read_text().replace(f"start = {POSE}\n", "")
    for k, start in enumerate(starts):
        marker = "[[arms]]\n"
        at = [i for i in range(len(text)) if text.startswith(marker, i)][k]
        text = text[:at + len(marker)] + f"start = {start}\n" + text[at + len(marker):]
    (tmp_path / "pasted.toml").write_text(text)
    pasted = pycoop.load_scenario(str(tmp_path / "pasted.toml"))
    placed = load_placed(path)
    np.testing.assert_allclose(pasted.arms[0].start, placed.arms[0].start, rtol=0, atol=1e-6)


def test_impossible_placements_are_refused_naming_the_key(spatial_cache, tmp_path):
    # arm a's base at (-0.6, 0, 0), grasp 0.15 m behind the COM along the box's x: at z = 1.6 m
    # the grasp point is sqrt(0.45² + 1.6²) = 1.662 m from the base
    far = _scenario_file(tmp_path, object_start=[0.0, 0.0, 1.6, 0.0, 0.0, 0.0])
    with pytest.raises(ScenarioError, match=r"arms\[0\] \(arm a\) cannot reach.* 1\.662 m from its base") as info:
        load_placed(far)
    bound = reach_bound(pycoop.load_scenario("dual-ur5").chains[0])
    assert f"{1.662 - bound:.2f}"[:4] in str(info.value)
    same = _scenario_file(tmp_path, extra={"grasp = [0.15, 0.0, 0.0": "grasp = [-0.15, 0.0, 0.0"})
    with pytest.raises(ScenarioError, match=r"arms\[0\].grasp and arms\[1\].grasp coincide"):
        load_placed(same)
    stacked = _scenario_file(tmp_path, extra={"base = [0.6, 0.0, 0.0": "base = [-0.55, 0.0, 0.0"})
    with pytest.raises(ScenarioError, match=r"arms\[0\].base and arms\[1\].base overlap \(0\.05 m apart"):
        load_placed(stacked)
    no_pose = _scenario_file(tmp_path, object_start=None)   # refused at load: nothing to place from
    with pytest.raises(ScenarioError, match=r'arms\[0\].start = "auto" needs .*\[object\] start'):
        pycoop.load_scenario(str(no_pose))
    both = _scenario_file(tmp_path, drop_starts=False)
    with pytest.raises(ScenarioError, match=r"object.start chooses every arm's start; remove arms\[0\].start"):
        pycoop.load_scenario(str(both))


def test_a_ur10_pair_is_placed_with_its_tips_on_the_grasps(spatial_cache, tmp_path):
    """Arms the placement was not tuned on (example-robot-data's UR10, the library of
    test_spatial_other_arms): the chosen tips hold the object at POSE (Pinocchio)."""
    import dual_ur5
    from conftest import write_dual_ur5
    urdf = dual_ur5.example_robot_data_ur5().parent / "ur10_robot.urdf"
    path, ref, _, _ = write_dual_ur5(tmp_path, urdf=str(urdf))
    text = "\n".join(line for line in path.read_text().splitlines() if not line.startswith("start = "))
    path.write_text(text.replace("[object]\n", f"[object]\nstart = {POSE}\n"))
    placed = load_placed(path)
    target = pose_se3(np.array(POSE))
    for i, arm in enumerate(placed.arms):
        got, want = ref.arms[i].tip_pose(np.array(arm.start)), target * ref.grasp[i]
        np.testing.assert_allclose(got.translation, want.translation, rtol=0, atol=1e-10)
        np.testing.assert_allclose(got.rotation, want.rotation, rtol=0, atol=1e-10)
    # far from singular (the UR5s of this geometry keep σ_min 0.22; a UR10 is larger)
    assert min(ref.sigma_min(np.array(placed.arms[0].start), np.array(placed.arms[1].start))) > 0.1
