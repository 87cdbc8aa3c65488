"""The frames kernel (the arms' joint origins for drawing) and the spatial run's animation.gif.

References: the model's own object pose (``object_state``) and grasp offsets for the tips
(arm a's tip is p_o + R_o g_a by the definition of the object pose; arm b's by the closure, which
Newton solves to 1e-12), and Pinocchio's forward kinematics (tests/reference_spatial.py, an
independent implementation) for every joint origin.
"""
import numpy as np
import pytest

import pycoop
from pycoop import animation

pytest.importorskip("matplotlib")


def _state(model, q_a0, shift):
    q = np.asarray(q_a0, dtype=float) + shift
    return q, model.dependent(q)


@pytest.fixture(scope="module")
def model(dual_ur5_scenario):
    return pycoop.Model(str(dual_ur5_scenario[0]))


@pytest.mark.parametrize("shift", [0.0, 0.05, -0.08])
def test_frames_tips_are_the_grasp_points(model, dual_ur5_scenario, shift):
    """Columns 7 and 15 (arm a's and arm b's tips) equal p_o + R_o g_i to 1e-12 m."""
    q, qc = _state(model, dual_ur5_scenario[2], shift)
    points = model.frames(q, qc)
    assert points.shape == (3, 16)
    (position, rotation), _ = model.object_state(q, np.zeros(6))
    for arm, column in zip(model.scenario.arms, (7, 15)):
        want = position + rotation @ np.asarray(arm.grasp[:3])
        np.testing.assert_allclose(points[:, column], want, rtol=0, atol=1e-12)


def test_frames_match_pinocchio(model, dual_ur5_scenario):
    """Every base, joint and tip origin equals Pinocchio's forward kinematics to 1e-12 m."""
    pin = pytest.importorskip("pinocchio")
    _, ref, q_a0, _ = dual_ur5_scenario
    q, qc = _state(model, q_a0, 0.03)
    points = model.frames(q, qc)
    for block, arm, qi in zip((points[:, :8], points[:, 8:]), ref.arms, (q, qc)):
        pin.framesForwardKinematics(arm.model, arm.data, qi)
        want = [arm.base_pose.translation] + [arm.data.oMi[j].translation for j in range(1, 7)] \
            + [arm.data.oMf[arm.tip_frame].translation]
        np.testing.assert_allclose(block, np.array(want).T, rtol=0, atol=1e-12)


def test_planar_model_has_no_frames():
    with pytest.raises(ValueError, match="no frames kernel"):
        pycoop.Model("seed").frames([0.0, 0.0, 0.0])


def test_box_geometry_of_dual_ur5():
    """The built-in box: 0.3 × 0.2 × 0.15 m (pycoop/scenarios/dual-ur5.toml), centred on the COM,
    long along the object's x (the grasps are at x = ±0.15 m)."""
    from pycoop.scenario import load_scenario
    centre, axes, half = animation.box_geometry(load_scenario("dual-ur5"))
    np.testing.assert_allclose(centre, 0.0, atol=1e-15)
    np.testing.assert_allclose(np.abs(axes[:, 0]), [1.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(2 * half, [0.3, 0.2, 0.15], rtol=1e-12)


def test_sample_indices():
    t = np.arange(0, 12001) * 1e-3
    rows = animation.sample_indices(t, 150)
    assert rows[0] == 0 and rows[-1] == 12000 and len(rows) == 150
    assert len(animation.sample_indices(t[:5], 150)) == 5
    with pytest.raises(ValueError, match="frames"):
        animation.sample_indices(t, 0)


def test_cli_writes_the_gif(dual_ur5_scenario, tmp_path):
    """pycoop simulate on a spatial scenario writes animation.gif: several frames, < 5 MB."""
    from PIL import Image
    from pycoop.cli import main
    out = tmp_path / "run"
    assert main(["simulate", str(dual_ur5_scenario[0]), "--out", str(out), "--set", "sim.duration=0.05"]) == 0
    gif = out / "animation.gif"
    assert gif.stat().st_size < 5e6
    with Image.open(gif) as image:
        assert image.format == "GIF" and image.n_frames > 1
        assert image.size == (720, 360)
    skipped = tmp_path / "bare"
    assert main(["simulate", str(dual_ur5_scenario[0]), "--out", str(skipped), "--set", "sim.duration=0.05",
                 "--no-figures"]) == 0
    assert not (skipped / "animation.gif").exists()
    alone = tmp_path / "no_gif"
    assert main(["simulate", str(dual_ur5_scenario[0]), "--out", str(alone), "--set", "sim.duration=0.05",
                 "--no-animation"]) == 0
    assert (alone / "fig5_estimates.png").exists() and not (alone / "animation.gif").exists()


def test_bases_and_gravity_are_drawn():
    """Three axis lines per base and one gravity arrow along [world] gravity (dual-ur5: −z), 1.5 ×
    0.1 m long, from the level of the points' highest point (z = 0.4 m here) at their lowest x, y."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from types import SimpleNamespace
    from pycoop.scenario import load_scenario
    scenario = load_scenario("dual-ur5")
    points = np.array([[-0.6, -0.2, 0.0], [0.6, 0.2, 0.4]])
    ax = plt.figure().add_subplot(projection="3d")
    start, vector = animation.draw_bases_and_gravity(ax, scenario, points, length=0.1)
    np.testing.assert_allclose(start, [-0.6, -0.2, 0.4], rtol=0, atol=1e-12)
    np.testing.assert_allclose(vector, [0.0, 0.0, -0.15], rtol=0, atol=1e-15)
    assert len(ax.collections) == 3 * 2 + 1              # three axis lines per base, one arrow
    ax = plt.figure().add_subplot(projection="3d")
    assert animation.draw_bases_and_gravity(ax, SimpleNamespace(arms=scenario.arms, gravity=(0.0, 0.0, 0.0)),
                                            points) is None
    assert len(ax.collections) == 3 * 2
    plt.close("all")
