"""pycoop.desired_path: the desired motion sampled offline as the C controller forms it.

References: the C controller's own q_d, q̇_d along a simulated dual-ur5 run (controller.c's
Newton, warm-started from its Taylor prediction); arm a's forward kinematics (the object_state
kernel) at the sampled q_d against the path kernel's pose; arm b's closure residual."""
import numpy as np
import pytest

import pycoop
from pycoop.desired_path import PathFailure, sample_path


@pytest.fixture(scope="module")
def dual(spatial_cache):
    return pycoop.Model("dual-ur5")


def test_samples_equal_the_c_controllers_desired_joints(dual):
    run = pycoop.simulate("dual-ur5", duration=1.0)
    idx = np.arange(0, len(run.t), 100)
    s = sample_path(dual, run.t[idx])
    # both converge Newton to 1e-12 from warm starts O(h³) away: they agree at round-off
    assert np.max(np.abs(s.q_a - run.q_d[idx])) <= 1e-10
    assert np.max(np.abs(s.dq_a - run.dq_d[idx])) <= 1e-9


def test_samples_put_the_object_on_its_path_and_close_the_chain(dual):
    t = np.linspace(0.0, 4.0, 17)
    s = sample_path(dual, t)
    for k in range(len(t)):
        (position, rotation), twist = dual.object_state(s.q_a[k], s.dq_a[k])
        assert np.max(np.abs(position - s.position[k])) <= 1e-10
        assert np.max(np.abs(rotation - s.rotation[k])) <= 1e-10
        assert np.max(np.abs(twist - s.twist[k])) <= 1e-9
        data = dual.create_data()
        data.qc = s.q_b[k].copy()
        assert np.max(np.abs(pycoop.model.closure_residual(dual, data, s.q_a[k]))) <= 1e-10


def test_a_path_through_a_singularity_names_time_and_arm(spatial_cache):
    """dual-ur5 at radius 0.15 m, period 2.5 s runs into arm a's elbow singularity near t = 1.01 s
    (a user's measurement: the run fails there with "Newton ... did not converge")."""
    sc = pycoop.load_scenario("dual-ur5").with_overrides({"trajectory.radius": 0.15, "trajectory.period": 2.5})
    with pytest.raises(PathFailure, match=r"t = 1\.0\d* s: arm a") as info:
        sample_path(pycoop.Model(sc), np.linspace(0.0, 2.5, 251))
    assert info.value.arm == "a" and 0.95 <= info.value.t <= 1.05


def test_bad_times_are_refused(dual):
    for bad in ([], [0.5, 0.1], [-1.0], [np.nan]):
        with pytest.raises(ValueError, match="times: expected"):
            sample_path(dual, bad)
