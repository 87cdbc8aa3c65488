"""The spatial MuJoCo baseline of `pycoop bench` models the same two UR5s and box as we do, and the
bench's spatial figures have their keys.

References: Pinocchio's model of each arm from the URDF (tests/reference_spatial.py: its parser,
CRBA and frame placements, independent of pycoop.urdf, from which the MJCF is written) for masses,
mass matrices and end-effector poses; our rigid closed-chain plant (itself held to Pinocchio's KKT
solve in tests/test_spatial_model.py) for the motion of the welded chain.
"""
import json
import math

import numpy as np
import pytest

import pycoop

mujoco = pytest.importorskip("mujoco")
pytest.importorskip("pinocchio")

from pycoop import mjcf  # noqa: E402
from pycoop.benchmarks import mujoco_spatial, scenarios, spatial  # noqa: E402
from pycoop.benchmarks.work_precision import free_fall  # noqa: E402


@pytest.fixture(scope="module")
def mj(dual_ur5_scenario):
    """(scenario, pycoop.Model, MjModel (Euler), SpatialReference, q_a0, q_b0)."""
    path, ref, q_a0, q_b0 = dual_ur5_scenario
    scenario = pycoop.load_scenario(str(path))
    model = pycoop.Model(scenario)
    return scenario, model, mjcf.mujoco_spatial_model(scenario, "Euler", model), ref, q_a0, q_b0


def _joint_address(m, name):
    return int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)])


def _full_mass_matrix(m, d, dst):
    """mj_fullM across API versions: (m, d, dst) in MuJoCo 4, (m, dst, d.qM) before."""
    try:
        mujoco.mj_fullM(m, d, dst)
    except TypeError:
        mujoco.mj_fullM(m, dst, d.qM)


def test_layout_of_the_mjcf(mj):
    _, _, m, _, _, _ = mj
    assert (m.nq, m.nv, m.neq, m.nbody) == (19, 18, 2, 1 + 2 * 7 + 1)
    assert [_joint_address(m, f"{t}_q{k}") for t in "ab" for k in range(1, 7)] == list(range(12))
    assert _joint_address(m, "object") == 12
    assert m.opt.timestep == 1e-3 and list(m.opt.gravity) == [0.0, 0.0, -9.81]


def test_body_masses_equal_pinocchio(mj):
    # Pinocchio's inertias[j] of joint j merge the links fixed to its child, as pycoop.urdf does;
    # the MJCF is written from pycoop.urdf: masses equal to round-off (1e-12 relative)
    scenario, _, m, ref, _, _ = mj
    for tag, arm in zip("ab", ref.arms):
        for j in range(1, 7):
            body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{tag}_link{j}")
            assert m.body_mass[body] == pytest.approx(arm.model.inertias[j].mass, rel=1e-12)
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object")
    assert m.body_mass[body] == pytest.approx(scenario.object_mass, rel=1e-12)


def test_joint_space_mass_matrices_equal_pinocchio(mj):
    # at the start and at 3 random configurations of both arms: MuJoCo's mj_fullM arm blocks
    # against Pinocchio's CRBA (tolerance 1e-10 relative to max |M|: both are round-off exact);
    # the arms are coupled only through the welds, so the off-diagonal blocks are 0; the object's
    # block is diag(m I, I about the COM in object axes) (free joint: linear world, angular body)
    _, _, m, ref, q_a0, q_b0 = mj
    d = mujoco.MjData(m)
    rng = np.random.default_rng(3)
    configs = [(q_a0, q_b0)] + [(q_a0 + rng.uniform(-1, 1, 6), q_b0 + rng.uniform(-1, 1, 6)) for _ in range(3)]
    for q_a, q_b in configs:
        mjcf.reset_start(m, d)
        d.qpos[:12] = np.concatenate([q_a, q_b])
        mujoco.mj_forward(m, d)
        full = np.zeros((m.nv, m.nv))
        _full_mass_matrix(m, d, full)
        for i, (arm, q) in enumerate(zip(ref.arms, (q_a, q_b))):
            M = arm.terms(q, np.zeros(6))["M"]
            block = full[6 * i:6 * i + 6, 6 * i:6 * i + 6]
            assert np.max(np.abs(block - M)) <= 1e-10 * np.max(np.abs(M)), (i, q)
        np.testing.assert_array_equal(full[:6, 6:12], 0.0)
        np.testing.assert_allclose(full[12:15, 12:15], ref.mass * np.eye(3), rtol=0, atol=1e-12)
        np.testing.assert_allclose(full[15:18, 15:18], ref.inertia, rtol=0, atol=1e-12)


def test_welds_hold_the_box_where_our_model_puts_it(mj):
    # at the keyframe: MuJoCo's own forward kinematics of each arm puts its ee site on its grasp
    # site (1e-12 m, 1e-12 in the rotation matrices), at Pinocchio's tip pose; the box is at our
    # model's object pose, which is Pinocchio's tip_a · grasp_a⁻¹ (1e-12)
    _, model, m, ref, q_a0, q_b0 = mj
    d = mujoco.MjData(m)
    mjcf.reset_start(m, d)
    mujoco.mj_kinematics(m, d)
    site = lambda name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, name)
    for i, (tag, q) in enumerate(zip("ab", (q_a0, q_b0))):
        ee, grasp = site(f"{tag}_ee"), site(f"{tag}_grasp")
        tip = ref.arms[i].tip_pose(q)
        np.testing.assert_allclose(d.site_xpos[ee], tip.translation, rtol=0, atol=1e-12)
        np.testing.assert_allclose(d.site_xmat[ee].reshape(3, 3), tip.rotation, rtol=0, atol=1e-12)
        np.testing.assert_allclose(d.site_xpos[grasp], d.site_xpos[ee], rtol=0, atol=1e-12)
        np.testing.assert_allclose(d.site_xmat[grasp], d.site_xmat[ee], rtol=0, atol=1e-12)
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object")
    (position, rotation), _ = model.object_state(q_a0, np.zeros(6))
    pose = ref.object_pose(q_a0)
    np.testing.assert_allclose(d.xpos[body], position, rtol=0, atol=1e-12)
    np.testing.assert_allclose(d.xpos[body], pose.translation, rtol=0, atol=1e-12)
    np.testing.assert_allclose(d.xmat[body].reshape(3, 3), pose.rotation, rtol=0, atol=1e-12)
    assert mujoco_spatial.mujoco_free_fall(m, 0.0)["weld_violation_m_t0"] <= 1e-12


def test_stiff_welds_converge_to_our_rigid_chain(mj):
    # 50 ms of free fall from the start: MuJoCo's soft welds let the chain open; with the weld time
    # constant 2e-4 s and time step 1e-5 s MuJoCo's joints come within 1e-5 rad (measured 2e-6)
    # and its box within 1e-6 m (measured 2.3e-7) of our plant's (RK4, 20 substeps; the box falls
    # 9 mm), and the difference shrinks at least 10x from time constant 2e-3 s, step 1e-4 s
    # (measured 90x): the two models are the same mechanism, apart from MuJoCo's compliance
    scenario, model, _, _, _, _ = mj
    ours = free_fall(scenario, 0.05, substeps=20)
    differences = []
    for step, tc in ((1e-4, 2e-3), (1e-5, 2e-4)):
        m = mjcf.mujoco_spatial_model(scenario, "RK4", xml=mjcf.mjcf_from_spatial(scenario, model, (tc, 1.0)),
                                    timestep=step)
        theirs = mujoco_spatial.mujoco_free_fall(m, 0.05)
        differences.append((np.max(np.abs(theirs["q"] - ours["q"])),
                            np.linalg.norm(theirs["object_position"] - ours["object_position"])))
    (coarse_q, _), (fine_q, fine_box) = differences
    assert fine_q <= 1e-5 and fine_box <= 1e-6, differences
    assert coarse_q >= 10 * fine_q, differences
    assert ours["closure_residual"] <= 1e-12


def test_quaternion_of_rotation_matrices():
    # _quat against the rotation built back from it (Rodrigues), all four branches of Shepperd's
    # method (largest of trace, R00, R11, R22), to 1e-14
    from pycoop.urdf import pose_matrix
    rng = np.random.default_rng(1)
    rotations = [pose_matrix([0, 0, 0, *rpy])[:3, :3] for rpy in rng.uniform(-math.pi, math.pi, (20, 3))]
    rotations += [np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0]), np.eye(3)]
    for r in rotations:
        w, x, y, z = mjcf._quat(r)
        back = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        np.testing.assert_allclose(back, r, rtol=0, atol=1e-14)


def test_baselines_mjcf_from_scenario_dispatches_spatial(mj):
    from pycoop.benchmarks.mujoco_planar import mjcf_from_scenario
    scenario, model, _, _, _, _ = mj
    assert mjcf_from_scenario(scenario) == mjcf.mjcf_from_spatial(scenario, model)


def test_planar_scenario_is_refused_by_name():
    with pytest.raises(ValueError, match=r"needs a spatial scenario, with .*; <builtin seed> is planar"):
        mjcf.mjcf_from_spatial("seed")


def test_bench_runs_the_builtin_geometry_under_its_own_loop():
    # the spatial bench's scenario is pycoop/scenarios/dual-ur5.toml's arms and box (the one source
    # of that geometry, which tests/dual_ur5.py reads too) under the loop of scenarios.SPATIAL_LOOP,
    # every other experiment key at its schema default; and the file's arm starts are the joints
    # of tests/dual_ur5.py's nominal pose (Pinocchio's inverse kinematics on pycoop's UR5, to its
    # 1e-13 tolerance) to the 4 decimals they are written with
    import dual_ur5
    bench, builtin = scenarios.spatial_scenario(), pycoop.load_scenario("dual-ur5")
    assert bench.arms == builtin.arms    # the same URDF files, bases, grasps and starts
    assert (bench.gravity, bench.object_mass) == (builtin.gravity, builtin.object_mass)
    np.testing.assert_array_equal(bench.object_inertia, builtin.object_inertia)
    for section in ("control", "trajectory", "desired_force", "sim"):
        for key, spec in bench.schema[section].items():
            want = scenarios.SPATIAL_LOOP.get(f"{section}.{key}", spec["default"])
            if want != "auto":
                np.testing.assert_array_equal(bench.sections[section][key], want, err_msg=f"{section}.{key}")
    assert bench.sections["control"]["rate"] == 1000.0 != builtin.sections["control"]["rate"]
    assert bench.sections["estimates"]["object_mass"] == 5.0
    q_a0, q_b0 = dual_ur5.nominal(dual_ur5.make_reference(dual_ur5.PYCOOP_UR5))
    np.testing.assert_allclose(builtin.arms[0].start, q_a0, rtol=0, atol=5.1e-5)
    np.testing.assert_allclose(builtin.arms[1].start, q_b0, rtol=0, atol=5.1e-5)


def test_spatial_bench_json_has_its_keys(spatial_cache):
    # tiny counts: the keys and their consistency, no timing asserts
    r = spatial.spatial_benchmarks(repeats=1, duration=0.02, mujoco_steps=5, kernel_iterations=5,
                                   fall_seconds=0.005)
    json.dumps(r)  # JSON-ready
    library = pycoop.Model(scenarios.spatial_scenario()).library
    assert list(r["kernels"]) == library.manifest["kernels"]
    for name, row in r["kernels"].items():
        assert row["instructions"] == library.functions[name]["instructions"]
        assert row["c_loop_ns"] > 0
    for key in ("terms_plus_W_c_ns", "terms_plus_W_python_api_ns", "forward_dynamics_c_ns",
                "forward_dynamics_python_api_ns", "plant_rhs_c_ns", "controller_step_ns_p50", "controller_step_ns_p99",
                "closed_loop_step_ns", "closed_loop_step_c_loop_ns", "simulate_run_ms", "plant_measure_ns",
                "plant_advance_ns", "ctypes_call_ns", "speedup_vs_mujoco_euler", "speedup_vs_mujoco_rk4"):
        assert math.isfinite(r[key]) and r[key] > 0, key
    assert r["terms_plus_W_instructions"] == (library.functions["terms"]["instructions"]
                                              + library.functions["regressor"]["instructions"])
    assert r["simulate_steps"] == 20 and r["closure_residual_max"] <= 1e-10
    budget = r["tick_budget"]
    # RK4 carries arm b's joints (no closure solve at its stages); the measurement solves only where
    # they are off by more than the Newton tolerance, so well under one closure call per tick
    assert budget["calls"]["plant_rhs"] == 3 and budget["calls"]["closure"] < 0.5
    assert r["free_fall"]["pycoop_rk4"]["carried_closure_residual"] <= 1e-10
    assert budget["instructions"] == pytest.approx(
        sum(c * library.functions[k]["instructions"] for k, c in budget["calls"].items()), rel=1e-12)
    assert set(r["mujoco"]) >= {"version", "euler_step_ns", "rk4_step_ns", "nv", "nefc"}
    assert r["mujoco"]["nv"] == 18 and r["mujoco"]["nefc"] == 12
    assert isinstance(r["target"]["met"], bool) and r["target"]["vs_mujoco_rk4"] == 3.0
    ff = r["free_fall"]
    assert set(ff) >= {"seconds", "reference", "pycoop_rk4", "mujoco_euler", "mujoco_rk4", "mujoco_euler_stiff",
                       "mujoco_rk4_stiff"}
    assert ff["pycoop_rk4"]["closure_residual"] <= 1e-12
    for key in ("mujoco_euler", "mujoco_rk4", "mujoco_euler_stiff", "mujoco_rk4_stiff"):
        assert set(ff[key]) >= {"joint_difference_rad", "object_position_difference_m", "weld_violation_m",
                                "weld_violation_rad"}


def test_cli_no_spatial_skips_the_spatial_part(monkeypatch, capsys):
    import pycoop.benchmarks.run
    from pycoop.cli import main
    seen = {}

    def fake(repeats, spatial=True):
        seen.update(repeats=repeats, spatial=spatial)
        return {"planar": "figures"}

    monkeypatch.setattr(pycoop.benchmarks.run, "run_benchmarks", fake)
    assert main(["bench", "--json", "--no-spatial", "--repeats", "2"]) == 0
    assert seen == {"repeats": 2, "spatial": False}
    assert json.loads(capsys.readouterr().out) == {"planar": "figures"}
    assert main(["bench", "--json", "--repeats", "1"]) == 0
    assert seen == {"repeats": 1, "spatial": True}
