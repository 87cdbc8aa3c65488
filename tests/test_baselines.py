"""The MuJoCo and Pinocchio baselines of `pycoop bench` model the same mechanism as we do."""
import math
import sys

import numpy as np
import pytest

import pycoop
from pycoop import mjcf
from pycoop.benchmarks import engines, mujoco_planar, pinocchio_planar
from pycoop.benchmarks.independent_dynamics import arm_terms
from pycoop.benchmarks.scenarios import planar_start

GRAVITY = [0.7, -9.81]  # nonzero in both axes, so that the gravity terms are compared too


@pytest.fixture(scope="module")
def seed():
    return pycoop.load_scenario("seed")


@pytest.fixture(scope="module")
def seed_g(seed):
    return seed.with_overrides({"world.gravity": GRAVITY})


def links(arm):
    return np.array([[l.length, l.mass, l.com, l.inertia] for l in arm.links])


def states(seed, count=4, seed_=3):
    """The start, then (q_a, q_b) around it with random rates (M and the bias terms of one arm
    do not need the closure)."""
    rng = np.random.default_rng(seed_)
    q_a, q_b, _ = planar_start(seed)
    out = [(q_a, q_b, rng.normal(0, 1.5, 3), rng.normal(0, 1.5, 3))]
    for _ in range(count - 1):
        out.append((q_a + rng.uniform(-1, 1, 3), q_b + rng.uniform(-1, 1, 3),
                    rng.normal(0, 1.5, 3), rng.normal(0, 1.5, 3)))
    return out


def full_m(mujoco, m, d, dst):
    """mj_fullM across API versions: (m, d, dst) in MuJoCo 4, (m, dst, d.qM) before."""
    try:
        mujoco.mj_fullM(m, d, dst)
    except TypeError:
        mujoco.mj_fullM(m, dst, d.qM)


def test_available_names_the_reason(monkeypatch):
    got = engines.available()
    assert set(got) == {"mujoco", "pinocchio"}
    monkeypatch.setitem(sys.modules, "mujoco", None)
    reason = engines.available()["mujoco"]
    assert isinstance(reason, str) and "Error" in reason and "mujoco" in reason


def test_mjcf_loads_with_the_mechanism(seed):
    mujoco = pytest.importorskip("mujoco")
    m = mujoco.MjModel.from_xml_string(mujoco_planar.mjcf_from_scenario(seed))
    assert m.nbody == 1 + 6 + 1 and m.njnt == 9 and m.nq == 9 and m.nv == 9
    assert m.neq == 2 and all(t == mujoco.mjtEq.mjEQ_WELD for t in m.eq_type)
    assert m.body_mass.sum() == pytest.approx(2 * (1.5 + 1.5 + 1.0) + 20.0, abs=1e-12)
    assert np.all(m.dof_armature == 0) and np.all(m.dof_damping == 0) and np.all(m.dof_frictionloss == 0)
    assert np.all(m.jnt_stiffness == 0)
    assert m.opt.timestep == 1e-3
    np.testing.assert_array_equal(m.opt.gravity, [0.0, 0.0, 0.0])
    # qpos0 (the joints' ref) is the start keyframe
    q_a, q_b, pose = planar_start(seed)
    np.testing.assert_allclose(m.qpos0, np.concatenate([q_a, q_b, pose]), atol=1e-15)
    np.testing.assert_allclose(m.key_qpos[0], m.qpos0, atol=1e-15)


def test_start_satisfies_the_welds(seed_g):
    mujoco = pytest.importorskip("mujoco")
    m = mujoco.MjModel.from_xml_string(mujoco_planar.mjcf_from_scenario(seed_g))
    np.testing.assert_allclose(m.opt.gravity, GRAVITY + [0.0])
    for reset in (lambda d: mujoco.mj_resetData(m, d), lambda d: mujoco.mj_resetDataKeyframe(m, d, 0)):
        d = mujoco.MjData(m)
        reset(d)
        for dist, angle in mjcf.weld_violation(m, d).values():
            assert dist < 1e-9 and angle < 1e-9
        # and the object sits where our model puts it
        ob = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object")
        _, _, pose = planar_start(seed_g)
        np.testing.assert_allclose(d.xpos[ob][:2], pose[:2], atol=1e-12)
        R = d.xmat[ob].reshape(3, 3)
        assert math.atan2(R[1, 0], R[0, 0]) == pytest.approx(pose[2], abs=1e-12)


def test_object_joints_are_world_x_y_phi(seed):
    """With the object turned at the start, qpos[6:9] still is its world (x, y, φ)."""
    mujoco = pytest.importorskip("mujoco")
    turned = seed.with_overrides({"trajectory.orientation": 0.3})
    m = mujoco.MjModel.from_xml_string(mujoco_planar.mjcf_from_scenario(turned))
    d = mujoco.MjData(m)
    mujoco.mj_resetData(m, d)
    assert max(v[0] for v in mjcf.weld_violation(m, d).values()) < 1e-9
    d.qpos[6:9] = [0.11, 0.43, -0.7]
    mujoco.mj_kinematics(m, d)
    ob = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object")
    np.testing.assert_allclose(d.xpos[ob], [0.11, 0.43, 0.0], atol=1e-12)
    R = d.xmat[ob].reshape(3, 3)
    assert math.atan2(R[1, 0], R[0, 0]) == pytest.approx(-0.7, abs=1e-12)


def test_mujoco_mass_matrix_and_bias_match_the_reference(seed_g):
    mujoco = pytest.importorskip("mujoco")
    m = mujoco.MjModel.from_xml_string(mujoco_planar.mjcf_from_scenario(seed_g))
    d = mujoco.MjData(m)
    M = np.zeros((m.nv, m.nv))
    for q_a, q_b, dq_a, dq_b in states(seed_g):
        d.qpos[:] = np.concatenate([q_a, q_b, m.qpos0[6:]])
        d.qvel[:] = np.concatenate([dq_a, dq_b, np.zeros(3)])
        mujoco.mj_forward(m, d)
        full_m(mujoco, m, d, M)
        for sl, q, dq, arm in ((slice(0, 3), q_a, dq_a, seed_g.arms[0]), (slice(3, 6), q_b, dq_b, seed_g.arms[1])):
            ref = arm_terms(q, dq, arm.base, links(arm), seed_g.gravity)
            np.testing.assert_allclose(M[sl, sl], ref.M, rtol=0, atol=1e-9)
            np.testing.assert_allclose(d.qfrc_bias[sl], ref.c + ref.G, rtol=0, atol=1e-9)
        np.testing.assert_allclose(M[6:, 6:], np.diag([20.0, 20.0, 5.0]), atol=1e-12)
        np.testing.assert_allclose(M[:6, 6:], 0.0, atol=0)
        np.testing.assert_allclose(M[:3, 3:6], 0.0, atol=0)


def test_pinocchio_terms_match_the_reference(seed_g):
    pin = pytest.importorskip("pinocchio")
    rows = [0, 1, 5]  # vx, vy, ωz of the 6-vector (linear; angular)
    arms = pinocchio_planar.pinocchio_arm_models(seed_g)
    for q_a, q_b, dq_a, dq_b in states(seed_g):
        for (model, fid), arm, q, dq in zip(arms, seed_g.arms, (q_a, q_b), (dq_a, dq_b)):
            data = model.createData()
            M, b, J, dJ = pinocchio_planar.pinocchio_terms(pin, model, data, fid, q, dq)
            M = np.triu(M) + np.triu(M, 1).T
            ref = arm_terms(q, dq, arm.base, links(arm), seed_g.gravity)
            np.testing.assert_allclose(M, ref.M, rtol=0, atol=1e-10)
            np.testing.assert_allclose(b, ref.c + ref.G, rtol=0, atol=1e-10)
            np.testing.assert_allclose(J[rows], ref.J, rtol=0, atol=1e-10)
            np.testing.assert_allclose((dJ @ dq)[rows], ref.Jdot_dq, rtol=0, atol=1e-10)
    check = pinocchio_planar.pinocchio_check(seed_g)
    assert set(check) == {"a", "b"}
    assert max(max(c.values()) for c in check.values()) < 1e-10


@pytest.mark.parametrize("integrator", ["Euler", "RK4"])
def test_mujoco_step_ns_reports(seed, integrator):
    pytest.importorskip("mujoco")
    r = mujoco_planar.mujoco_step_ns(seed, integrator, steps=200, repeats=3)
    assert r["integrator"] == integrator
    for key in ("python_loop_ns", "c_loop_ns"):
        assert math.isfinite(r[key]) and r[key] > 0
    assert r["weld_violation_m_t0"] < 1e-9
    assert math.isfinite(r["weld_violation_m"]) and r["weld_violation_m"] < 1e-6
    assert math.isfinite(r["weld_violation_m_gravity"]) and r["weld_violation_m_gravity"] >= 0
    assert math.isfinite(r["c_loop_ns_gravity"]) and r["c_loop_ns_gravity"] > 0
    assert r["nq"] == r["nv"] == 9 and r["neq"] == 2
    with pytest.raises(ValueError, match="integrator"):
        mujoco_planar.mujoco_step_ns(seed, "implicit", steps=1, repeats=1)


def test_pinocchio_terms_ns_reports(seed):
    pytest.importorskip("pinocchio")
    r = pinocchio_planar.pinocchio_terms_ns(seed, repeats=3, number=100)
    for v in (r["both_arms_ns"], r["per_arm_ns"], *r["per_call_ns"].values()):
        assert math.isfinite(v) and v > 0
    assert set(r["per_call_ns"]) == {"crba", "nle", "jacobians"}
    assert r["check_max_abs"] is not None and r["check_max_abs"] < 1e-10


def test_closed_loop_speedups_are_medians_of_paired_ratios(monkeypatch):
    # pycoop.benchmarks.planar.closed_loop_against_mujoco: each repeat times our run, then MuJoCo's steps, and
    # the speedup is the median of the per-repeat ratios, not the ratio of the medians. Scripted
    # ns per tick where the two differ: ours 1, 2, 4 and MuJoCo's Euler 3, 8, 4 give the ratios
    # 3, 4, 1 (median 3), while median(theirs) / median(ours) = 4 / 2 = 2.
    pytest.importorskip("mujoco")
    from pycoop.benchmarks import planar

    class Run:
        def __init__(self, ns):
            self.t = np.zeros(1001)                 # 1000 ticks
            self.wall_time = ns * 1000 * 1e-9

    ours = iter([1.0, 2.0, 4.0])
    theirs = {"euler": iter([3.0, 8.0, 4.0]), "rk4": iter([10.0, 30.0, 20.0])}
    monkeypatch.setattr(planar, "simulate", lambda scenario: Run(next(ours, 1.0)))

    def sample(m, d, steps):
        if steps == 100:                            # the warm-up
            return 0.0
        key = "rk4" if m.opt.integrator == __import__("mujoco").mjtIntegrator.mjINT_RK4 else "euler"
        return next(theirs[key])

    monkeypatch.setattr(planar, "mujoco_step_sample", sample)
    out = planar.closed_loop_against_mujoco(pycoop.load_scenario("seed"), repeats=3)
    assert out["closed_loop_step_ns"] == pytest.approx(2.0)
    assert out["mujoco_euler_step_ns"] == pytest.approx(4.0)
    assert out["speedup_vs_mujoco_euler"] == pytest.approx(3.0)           # median of 3, 4, 1
    assert out["speedup_vs_mujoco_rk4"] == pytest.approx(10.0)            # median of 10, 15, 5
    assert out["seed_run_ms"] == pytest.approx(2.0 * 1000 * 1e-6)
