"""Redundant and many arms end to end: the built-in ``dual-panda`` (two 7-joint Pandas, one held
joint each) and ``three-ur5`` (three 6-joint arms, 12 internal-wrench channels), and the
full-coordinate API ``Model.constrained_dynamics`` on them and on ``dual-ur5``.

Reference: tests/reference_n_arms.py, a KKT solve of every arm and the object in full coordinates
from Pinocchio's own parse of the same URDF files (shares no derivation with symbolic/), built
here from the scenario's bases, grasps, gravity and Θ alone.
"""
import numpy as np
import pytest

import pycoop

pin = pytest.importorskip("pinocchio")

from reference_n_arms import FullCoordinates, PinArm, rel_err  # noqa: E402
from pycoop.urdf import pose_matrix  # noqa: E402

BUILT_IN = ("dual-panda", "three-ur5", "dual-ur5")


@pytest.fixture(scope="session")
def models(spatial_cache):
    """Each built-in model, generated once per session."""
    return {name: pycoop.Model(name) for name in BUILT_IN}


def _reference(model):
    sc = model.scenario
    arms = [PinArm(chain.urdf, arm.base_link, arm.tip_link, pin.SE3(pose_matrix(arm.base)), sc.gravity,
                   [j.name for j in chain.joints]) for arm, chain in zip(sc.arms, sc.chains)]
    grasps = [pin.SE3(pose_matrix(arm.grasp)) for arm in sc.arms]
    return FullCoordinates(arms, grasps, model.theta()[-10:], sc.gravity)


def _state(model, rng):
    """A random consistent state in full coordinates: the independent coordinates within 0.05
    rad of the start, the carried ones closing the chain (Newton), rates q̇_t = T q̇."""
    q = model.mechanism.start_q(model.scenario, model) + rng.uniform(-0.05, 0.05, model.n_coordinates)
    qc = model.dependent(q)
    dq = rng.normal(0.0, 0.5, model.n_coordinates)
    return q, qc, dq, model.arm_order(q, qc), model.terms(q, dq)["T"] @ dq


@pytest.mark.parametrize("name", BUILT_IN)
def test_dimensions(models, name):
    m = models[name]
    arms = {"dual-panda": (7, 7), "three-ur5": (6, 6, 6), "dual-ur5": (6, 6)}[name]
    assert m.n_joints_per_arm == arms and m.n_arms == len(arms) and m.n_joints == sum(arms)
    # n_q: arm a's joints and the other arms' held joints (one per Panda); 6 per arm after arm a
    assert m.n_coordinates == arms[0] + sum(n - 6 for n in arms[1:])
    assert m.n_carried == m.n_force == 6 * (len(arms) - 1)


@pytest.mark.parametrize("name", BUILT_IN)
def test_constrained_dynamics_equals_the_full_coordinate_reference(models, name):
    # Expected: the Pinocchio KKT reference at the same state and torques; 1e-9 relative (the bound)
    model, rng = models[name], np.random.default_rng(22)
    ref = _reference(model)
    worst = {"ddq": 0.0, "F": 0.0}
    for _ in range(5):
        _, _, _, qt, vt = _state(model, rng)
        tau = rng.normal(0.0, 5.0, model.n_joints)
        ddq, wrenches = model.constrained_dynamics(qt, vt, tau)
        want_ddq, want_f = ref.dynamics(qt, vt, tau)
        assert ddq.shape == (model.n_joints,) and wrenches.shape == (model.n_arms, 6)
        worst["ddq"] = max(worst["ddq"], rel_err(ddq, want_ddq))
        worst["F"] = max(worst["F"], rel_err(wrenches, want_f))
    assert max(worst.values()) < 1e-9, worst


@pytest.mark.parametrize("name", BUILT_IN)
def test_regressor_is_linear_in_theta(models, name):
    # Expected: H q̈_r + N q̇_r + G from the terms kernel at the same state; 1e-12 relative
    model, rng = models[name], np.random.default_rng(23)
    q, _, dq, _, _ = _state(model, rng)
    dqr, ddqr = rng.normal(0, 0.5, model.n_coordinates), rng.normal(0, 1.0, model.n_coordinates)
    t = model.terms(q, dq)
    want = t["H"] @ ddqr + t["N"] @ dqr + t["G"]
    assert rel_err(model.regressor(q, dq, dqr, ddqr) @ model.theta(), want) < 1e-12


def test_constrained_dynamics_refuses_states_off_the_closure(models):
    model, rng = models["dual-panda"], np.random.default_rng(24)
    _, _, _, qt, vt = _state(model, rng)
    tau = np.zeros(model.n_joints)
    off = qt.copy()
    off[9] += 1e-6                          # arm b's third joint, held: its tip leaves the grasp
    with pytest.raises(ValueError, match=r"q does not close the chain: the closure residual is .* arms\[1\]"):
        model.constrained_dynamics(off, vt, tau)
    fast = vt.copy()
    fast[7] += 1e-3
    with pytest.raises(ValueError, match=r"dq does not satisfy the closure's derivative: joint 7"):
        model.constrained_dynamics(qt, fast, tau)
    with pytest.raises(ValueError, match=r"q: expected .*14"):
        model.constrained_dynamics(qt[:7], vt, tau)
    with pytest.raises(ValueError, match=r"tau"):
        model.constrained_dynamics(qt, vt, np.full(model.n_joints, np.nan))


@pytest.fixture(scope="session")
def runs(models):
    return {name: pycoop.simulate(name) for name in ("dual-panda", "three-ur5")}


@pytest.mark.parametrize("name", ["dual-panda", "three-ur5"])
def test_default_closed_loop(runs, name):
    # Expected (the bounds): closure ≤ 1e-10; the joint error in the last second a tenth or
    # less of the first second's; every internal-wrench channel tracked to 1 mN (N m) in the last
    # second (the desired wrench is 10 N, this is a thousandth of a percent)
    r = runs[name]
    assert not r.diverged, r.cause
    assert r.closure.max() <= 1e-10
    first, last = r.t < 1.0, r.t > r.t[-1] - 1.0
    assert np.abs(r.e_p[last]).max() <= 0.1 * np.abs(r.e_p[first]).max()
    assert r.e_f.shape[1] == 6 * (len(r.scenario.arms) - 1)
    assert np.abs(r.e_f[last]).max() < 1e-3


def test_held_joints_stay_and_the_desired_object_path_ignores_them(runs, models):
    # The secondary task holds each Panda's third joint at its start: in the run both stay within
    # 1e-3 rad of it (their PD error), and the desired motion's object pose at every tick, from
    # q_d through the model's own forward kinematics, is the path kernel's to 1e-9 (m, rad): the
    # held coordinates do not move the desired object.
    r, model = runs["dual-panda"], models["dual-panda"]
    start = np.concatenate([arm.start for arm in r.scenario.arms])
    for joint in (2, 9):                    # panda_joint3 of arm a and of arm b, arm order
        assert np.abs(r.q[:, joint] - start[joint]).max() < 1e-3
    from pycoop.desired_path import sample_path
    times = r.t[::400]
    path = sample_path(model, times)
    poses = [model.object_state(q, np.zeros(model.n_coordinates))[0] for q in r.q_d[::400]]
    worst = max(max(np.abs(p - path.position[k]).max(), np.abs(R - path.rotation[k]).max())
                for k, (p, R) in enumerate(poses))
    assert worst < 1e-9
