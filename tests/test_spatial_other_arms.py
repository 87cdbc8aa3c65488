"""A second pair of arms: two UR10s (example-robot-data's ur10_robot.urdf) in the geometry of
tests/dual_ur5.py. The UR5 is the arm every other spatial test uses; the model's kernels fold each
arm's URDF joint and tip placements in as constants, so a chain with other link lengths gets its
own library (generated here once, about 30–60 s). Reference: the Pinocchio KKT solve of
tests/reference_spatial.py, which shares nothing with symbolic/ (Pinocchio's URDF parser, CRBA,
RNEA and frame Jacobians)."""
import numpy as np
import pytest

import pycoop
from conftest import rel_err, write_dual_ur5

pytest.importorskip("pinocchio")
from reference_spatial import random_states  # noqa: E402


FIXED_GAINS = {"control.gamma": 20.0, "control.lambda_p": 10.0, "control.boundary_layer": 0.05,
               "control.adaptation_gain": 100.0, "control.kp": 0.5, "control.ki": 20.0}


@pytest.fixture(scope="module")
def ur10(spatial_cache, tmp_path_factory):
    import dual_ur5
    urdf = dual_ur5.example_robot_data_ur5().parent / "ur10_robot.urdf"
    path, ref, q_a0, q_b0 = write_dual_ur5(tmp_path_factory.mktemp("ur10"), urdf=str(urdf))
    return pycoop.Model(str(path)), ref, random_states(ref, q_a0, q_b0, 30, seed=5), path


def test_ur10_pair_forward_dynamics_equal_the_kkt_reference(ur10):
    model, ref, states, _ = ur10
    worst = {"ddq": 0.0, "F": 0.0, "f": 0.0}
    for s in states:
        data = model.create_data()
        data.qc = s.q_b.copy()
        out = pycoop.model.forward_dynamics_full(model, data, s.q_a, s.dq_a, s.tau, s.d_t, s.d_o)
        want = ref.forward_dynamics(s.q_a, s.q_b, s.dq_a, s.tau, s.d_t, s.d_o)
        for key, got, value in (("ddq", out["ddq"], want.ddq_a), ("F", out["F"], want.F), ("f", out["f"], want.f)):
            worst[key] = max(worst[key], rel_err(got, value))
    assert max(worst.values()) <= 1e-9, worst   # measured 5.6e-14 on q̈


def test_ur10_pair_regressor_identity_and_closed_loop(ur10):
    model, _, states, path = ur10
    rng = np.random.default_rng(2)
    for s in states[:5]:
        data = model.create_data()
        data.qc = s.q_b.copy()
        dqr, ddqr = rng.normal(size=6), rng.normal(size=6)
        t = pycoop.model.terms(model, data, s.q_a, s.dq_a)
        w = pycoop.model.regressor(model, data, s.q_a, s.dq_a, dqr, ddqr)
        assert rel_err(w @ model.theta(), t["H"] @ ddqr + t["N"] @ dqr + t["G"]) <= 1e-9
    # the closed loop of this model under test, with the fixed gains spatial scenarios had before
    # they became "auto" (tests/test_spatial_tuning.py tests the derived ones)
    run = pycoop.simulate(str(path), duration=1.0, overrides=FIXED_GAINS)
    assert not run.diverged and np.max(run.closure) < 1e-10
    assert np.max(np.abs(run.e_p[-100:])) < 1e-3
