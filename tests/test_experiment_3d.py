"""The acceptance run of the built-in dual-ur5 experiment, as docs/experiment-3d.md's command runs it.

``pycoop simulate dual-ur5`` (12 s, no disturbance) must converge: joint error below 1e-3 rad and
internal-force error below 1 N / 0.1 N m over the last period of the path, m̂ within 2 % and each
diagonal inertia estimate within 10 % of the truth over that whole period, closure below 1e-10
throughout. The truth is the scenario file's [object] (pycoop/scenarios/dual-ur5.toml); the
estimates start 25 % (mass) and 13–29 % (inertia) off. The run shares the test session's spatial
model (the shipped ur5.urdf has example-robot-data's joint structure, so its library is the one
``spatial_cache`` generated).
"""
import tomllib
from pathlib import Path

import numpy as np
import pytest

import pycoop
from pycoop.scenario import load_scenario


@pytest.fixture(scope="module")
def run(spatial_cache):
    return pycoop.simulate("dual-ur5")


def _last_period(result):
    period = load_scenario("dual-ur5").sections["trajectory"]["period"]
    return result.t >= result.t[-1] - period


def test_dual_ur5_tracks_and_squeezes_over_the_last_period(run):
    last = _last_period(run)
    assert not run.diverged
    assert run.t[-1] == pytest.approx(12.0)
    assert np.max(np.abs(run.q_d[last] - run.q[last, :6])) < 1e-3
    force_error = np.abs(run.f_d[last] - run.f[last])
    assert np.max(force_error[:, :3]) < 1.0, "N"
    assert np.max(force_error[:, 3:]) < 0.1, "N m"
    assert np.max(run.closure) < 1e-10


def test_dual_ur5_estimates_converge_to_the_box(run):
    last = _last_period(run)
    names = list(run.theta_names)
    box = tomllib.loads((Path(pycoop.__file__).parent / "scenarios" / "dual-ur5.toml").read_text())["object"]
    mass, (ixx, iyy, izz) = box["mass"], box["inertia"][:3]
    for name, truth, tolerance in (("object.m", mass, 0.02), ("object.Ixx", ixx, 0.10),
                                   ("object.Iyy", iyy, 0.10), ("object.Izz", izz, 0.10)):
        column = run.theta_hat[:, names.index(name)]
        assert abs(column[0] - truth) > tolerance * truth, f"{name} must start outside the band it is tested on"
        error = np.max(np.abs(column[last] - truth)) / truth
        assert error < tolerance, (name, error)


def test_bench_reports_the_experiment_beside_mujocos_rollout(spatial_cache):
    """``pycoop bench``'s "experiment" figures: the same 12 s run, and MuJoCo's rollout of the same
    arms and box over the same 24000 steps when MuJoCo is installed (no timing asserted)."""
    from pycoop.benchmarks.engines import available
    from pycoop.benchmarks.experiment import experiment_benchmarks
    out = experiment_benchmarks(repeats=1)
    assert out["scenario"] == "dual-ur5" and out["simulated_s"] == 12.0 and out["rate_hz"] == 2000.0
    assert out["ours_s_per_s"] == pytest.approx(out["ours_wall_s"] / 12.0, rel=1e-12)
    if not available()["mujoco"]:
        for key in ("euler", "rk4"):
            assert out[f"mujoco_{key}_s_per_s"] > 0
            assert out[f"ours_vs_mujoco_{key}"] == pytest.approx(
                out[f"mujoco_{key}_s_per_s"] / out["ours_s_per_s"], rel=1e-12)


def test_fig6_and_the_object_pose_errors(run, tmp_path):
    """save_all writes Fig. 6 for a spatial run; pose_errors: turning arm a's last joint by δ turns
    the object rigidly about that joint's axis, so its orientation error is exactly |δ| (down to
    δ = 1e-9 rad, where an acos of the trace would give 0 or 2e-8); dual-ur5's grasp puts that
    axis (tool0's z) through the box's COM along its x axis, so the COM does not move."""
    from pycoop.figures import save_all
    from pycoop.object_pose import pose_errors
    names = [p.name for p in save_all(run, tmp_path)]
    assert names[-1] == "fig6_object_pose.png" and (tmp_path / names[-1]).stat().st_size > 10_000
    model = pycoop.Model("dual-ur5")
    data = model.create_data()
    q = run.q[len(run.t) // 2, :6]
    for delta in (1e-9, 1e-4, 0.3):
        turned = q + np.array([0, 0, 0, 0, 0, delta])
        position, angle = pose_errors(model, data, np.array([q, turned]), np.array([q, q]))
        assert position[0] == 0.0 and angle[0] == 0.0
        assert angle[1] == pytest.approx(delta, rel=1e-6)
        assert position[1] < 1e-15
