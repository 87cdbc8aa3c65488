"""A run folder read back for the viewer (pycoop.replay) and the scenario written into it (scenario_file).

References: the scenario file round trip is checked against the loaded scenario itself (every value
of ``Scenario._raw()`` equal after writing and reading back); the planar arms' drawn tips against
the model's object pose and the grasp offsets (the tip of arm i is p_o + R_o g_i by the definition
of the rigid grasp; the drawing computes it from link lengths and angles instead); the plotted
errors against the run's recorded e_p and f_d − f. Nothing here needs the viewer's extra.
"""
import json

import numpy as np
import pytest

from pycoop.cli import main
from pycoop.replay import PLOT_SAMPLES, load_run, scene_frames
from pycoop.scenario import load_scenario
from pycoop.scenario_file import scenario_toml, write_scenario


@pytest.fixture(scope="module")
def seed_run(tmp_path_factory):
    """A 0.4 s run of the planar seed scenario, written by the CLI."""
    out = tmp_path_factory.mktemp("seed_run")
    assert main(["simulate", "seed", "--out", str(out), "--set", "sim.duration=0.4", "--no-figures",
                 "--no-check"]) == 0
    return out


@pytest.mark.parametrize("name", ["seed", "dual-ur5"])
def test_scenario_file_reads_back_to_the_same_scenario(name, tmp_path):
    scenario = load_scenario(name).with_overrides({"sim.duration": 0.25, "control.kp": 0.3})
    back = load_scenario(write_scenario(scenario, tmp_path / "scenario.toml"))
    assert back.kind == scenario.kind
    assert back._raw() == scenario._raw()


def test_scenario_file_refuses_what_toml_cannot_hold():
    class Odd:
        name, source = "odd", "<test>"

        def _raw(self):
            return {"world": {"gravity": object()}, "arms": []}

    with pytest.raises(TypeError, match="world.gravity"):
        scenario_toml(Odd())


def test_simulate_saves_the_scenario_as_run(seed_run):
    back = load_scenario(seed_run / "scenario.toml")
    assert back.sections["sim"]["duration"] == 0.4
    assert back._raw() == load_scenario("seed").with_overrides({"sim.duration": 0.4})._raw()


def test_planar_frames_tips_are_the_grasp_points(seed_run):
    """The planar drawing (lengths and relative angles) ends where the grasps are, to 1e-12 m."""
    frames = scene_frames(load_run(seed_run), frames=40)
    assert frames.kind == "planar" and frames.points.shape == (2, 40, 4, 3)
    np.testing.assert_allclose(frames.points[:, :, -1], frames.grasps, rtol=0, atol=1e-12)
    assert np.all(frames.points[..., 2] == 0.0) and np.all(frames.gravity == 0.0)
    # each arm's drawing starts at its base
    for arm, points in zip(load_scenario("seed").arms, frames.points):
        np.testing.assert_array_equal(points[:, 0, :2], np.broadcast_to(arm.base[:2], (40, 2)))


def test_plotted_errors_are_the_recorded_ones(seed_run):
    run = load_run(seed_run)
    frames = scene_frames(run)
    rows = np.searchsorted(run.data["t"], frames.path_t)
    assert len(frames.path_t) == min(PLOT_SAMPLES, len(run.data["t"]))
    np.testing.assert_array_equal(frames.joint_errors[0], run.data["e_p"][rows])
    np.testing.assert_array_equal(frames.force_errors, run.data["f_d"][rows] - run.data["f"][rows])
    assert frames.force_labels == ("fx (N)", "fy (N)", "mz (N m)")
    # arm b's error comes from the closure at arm a's q_d: at the start both arms sit where asked
    assert np.max(np.abs(frames.joint_errors[1][0])) < 1e-6


def test_load_run_says_what_is_missing(seed_run, tmp_path):
    with pytest.raises(ValueError, match="not a folder"):
        load_run(tmp_path / "nowhere")
    for name in ("trajectory.npz", "summary.json"):
        (tmp_path / name).write_bytes((seed_run / name).read_bytes())
    with pytest.raises(ValueError, match=r"no scenario.toml .*--scenario"):
        load_run(tmp_path)
    assert load_run(tmp_path, scenario="seed").scenario.name == "seed"
    with pytest.raises(ValueError, match=r"trajectory.npz: q has shape \(\d+, 6\); expected \(\d+, 12\)"):
        load_run(tmp_path, scenario="dual-ur5")
    (tmp_path / "summary.json").write_text("{not json")
    with pytest.raises(ValueError, match="summary.json: not readable JSON"):
        load_run(tmp_path, scenario="seed")


def test_summary_name_titles_the_replay(seed_run):
    assert json.loads((seed_run / "summary.json").read_text())["scenario"] == "seed"
    assert load_run(seed_run).name == "seed"
