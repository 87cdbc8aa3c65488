"""pycoop.feasibility: a spatial path checked before the run.

References: Pinocchio's tip Jacobians of the same URDF (``reference_spatial``, σ_min of each
arm); the model's own forward dynamics driven by the path's inverse-dynamics torque (it must give
back the desired q̈_d and f_d); a user's measurements of dual-ur5 (radius 0.15 m, period 2.5 s:
arm a's elbow singularity at t = 1.009 s; radius 0.08 m: arm b's wrist 0.042 rad from singular);
a URDF whose effort limit is set below the gravity torque of the start."""
import re
from pathlib import Path

import numpy as np
import pytest

import pycoop
from pycoop.cli import main
from pycoop.desired_path import sample_path
from pycoop.feasibility import SIGMA_MARGIN, feasibility, path_dynamics

pytest.importorskip("pinocchio")
from dual_ur5 import PYCOOP_UR5, make_reference  # noqa: E402

NEAR_WRIST = {"trajectory.radius": 0.08, "trajectory.period": 2.5}


@pytest.fixture(scope="module")
def dual(spatial_cache):
    return pycoop.Model("dual-ur5")


@pytest.fixture(scope="module")
def samples(dual):
    path = sample_path(dual, np.linspace(0.0, 4.0, 9))
    return path, path_dynamics(dual, path)


def test_jacobians_equal_pinocchios(samples):
    path, along = samples
    ref = make_reference(PYCOOP_UR5)   # the built-in's arms, bases and grasps (the object differs: unused)
    for k in range(len(path.t)):
        for i, q in enumerate((path.q_a[k], path.q_b[k])):
            np.testing.assert_allclose(along["jacobians"][i][k], ref.arms[i].jacobian(q), rtol=0, atol=1e-12)


def test_the_path_torque_gives_back_the_desired_motion_and_wrench(dual, samples):
    """Forward dynamics at the desired state under τ: q̈ = q̈_d and the internal wrench f = f_d."""
    path, along = samples
    data = dual.create_data()
    for k in range(len(path.t)):
        data.qc = path.q_b[k].copy()
        out = pycoop.model.forward_dynamics_full(dual, data, path.q_a[k], path.dq_a[k], along["tau"][k])
        np.testing.assert_allclose(out["ddq"], path.ddq_a[k], rtol=0, atol=1e-9)
        np.testing.assert_allclose(out["f"], along["f_d"][k], rtol=0, atol=1e-8)
        np.testing.assert_allclose(along["dq"][k, :6], path.dq_a[k], rtol=0, atol=0)
        np.testing.assert_allclose(along["dq"][k, 6:], out["dqc"], rtol=0, atol=1e-12)


def test_the_built_in_path_is_followable(dual):
    """dual-ur5 keeps σ_min(J_b) at 0.075 (its closest approach, near t = 5.7 s): above the
    margin; its arm b's wrist 1 exceeds the URDF's 3.2 rad/s by 2.6 % near t = 9.9 s (a limit
    our plant does not enforce: reported, not refused)."""
    report = feasibility(dual.scenario, dual)
    assert report.followable and report.verdict == "over limits"
    assert report.sigma_min["b"][0] == pytest.approx(0.075, abs=0.002) and report.sigma_min["b"][0] > SIGMA_MARGIN
    ref = make_reference(PYCOOP_UR5)
    path = sample_path(dual, [report.sigma_min["a"][1], report.sigma_min["b"][1]])
    assert report.sigma_min["a"][0] == pytest.approx(ref.sigma_min(path.q_a[0], path.q_b[0])[0], abs=1e-10)
    assert report.sigma_min["b"][0] == pytest.approx(ref.sigma_min(path.q_a[1], path.q_b[1])[1], abs=1e-10)
    (problem,) = report.problems
    assert (problem.kind, problem.arm, problem.joint, problem.limit) == ("velocity", "b", 3, -3.2)
    assert "trajectory.period" in problem.message and "wrist_1_joint" in problem.message
    assert report.as_dict()["verdict"] == "over limits"


def test_a_path_near_arm_bs_wrist_singularity_is_refused(spatial_cache):
    """Radius 0.08 m: arm b's wrist (q5) comes within 0.042 rad of singular; σ_min(J_b) there is
    far below the margin, and the report names arm b, the time and the keys."""
    sc = pycoop.load_scenario("dual-ur5").with_overrides(NEAR_WRIST)
    report = feasibility(sc)
    assert not report.followable and report.verdict == "infeasible"
    singular = [p for p in report.problems if p.kind == "singular"]
    assert [p.arm for p in singular] == ["b"]
    path = sample_path(pycoop.Model(sc), np.linspace(0.0, 12.0, 2401))
    wrist = np.abs(np.remainder(path.q_b[:, 4] + np.pi / 2, np.pi) - np.pi / 2)
    assert wrist.min() == pytest.approx(0.042, abs=0.001)
    assert singular[0].value < SIGMA_MARGIN / 5
    assert "arms[1]" in singular[0].message and "trajectory.radius" in singular[0].message
    assert re.search(r"at t = \d", singular[0].message)
    # the lines join the joints of one arm over one limit: one line each, naming every joint
    speed = [p for p in report.problems if p.kind == "velocity" and p.arm == "b"]
    (line,) = [l for l in report.lines() if "the speed of" in l]
    assert f"the speed of {len(speed)} joints" in line and all(p.joint_name in line for p in speed)


def test_a_path_out_of_reach_names_time_and_arm(spatial_cache):
    sc = pycoop.load_scenario("dual-ur5").with_overrides({"trajectory.radius": 0.15, "trajectory.period": 2.5})
    report = feasibility(sc)
    reach = [p for p in report.problems if p.kind == "reach"]
    assert len(reach) == 1 and reach[0].arm == "a" and 0.95 <= reach[0].t <= 1.05
    assert report.t_end == reach[0].t and "arms[0].base" in reach[0].message


def test_an_effort_limit_below_the_gravity_torque_is_named(spatial_cache, tmp_path):
    """shoulder_lift's effort limit set to 1 N m: the arm holds itself and the 4 kg box against
    gravity with tens of N m there, from t = 0 on."""
    text = PYCOOP_UR5.read_text()
    joint = text.index('name="shoulder_lift_joint"')
    limit = text.index("effort=", joint)
    end = text.index('"', limit + len('effort="'))
    (tmp_path / "ur5_weak.urdf").write_text(text[:limit] + 'effort="1.0' + text[end:])
    scenario_text = (Path(pycoop.__file__).parent / "scenarios" / "dual-ur5.toml").read_text()
    # arm a from the weakened copy, arm b from the original
    scenario_text = scenario_text.replace('"../robots/ur5.urdf"', '"ur5_weak.urdf"', 1)
    scenario_text = scenario_text.replace('"../robots/ur5.urdf"', f'"{PYCOOP_UR5}"')
    (tmp_path / "weak.toml").write_text(scenario_text)
    sc = pycoop.load_scenario(str(tmp_path / "weak.toml")).with_overrides({"sim.duration": 1.0})
    report = feasibility(sc)
    effort = [p for p in report.problems if p.kind == "effort"]
    assert [(p.arm, p.joint) for p in effort] == [("a", 1)] and effort[0].first == 0.0
    assert abs(effort[0].value) > 10.0 and "object.mass" in effort[0].message
    assert report.followable


def test_simulate_refuses_before_the_run_and_goes_on_when_asked(spatial_cache, tmp_path, monkeypatch, capsys):
    from pycoop import simulation
    real = simulation.simulate
    monkeypatch.setattr(simulation, "simulate", lambda *a, **k: pytest.fail("ran an infeasible path"))
    sets = ["--set", "trajectory.radius=0.08", "--set", "trajectory.period=2.5", "--set", "sim.duration=2.0"]
    assert main(["simulate", "dual-ur5", "--out", str(tmp_path / "no"), "--no-figures", *sets]) == 2
    err = capsys.readouterr().err
    assert "arms[1] (arm b) passes near a singularity" in err and "--allow-infeasible" in err
    assert not (tmp_path / "no").exists()
    monkeypatch.setattr(simulation, "simulate", real)
    # forced, the run goes on until arm b's wrist 1, near its singularity, passes the controller's
    # speed limit (1.5 × the URDF's 3.2 rad/s, pycoop.limits): the measurement is refused, the run
    # ends as diverged (exit 1) with its data and the feasibility report saved
    assert main(["simulate", "dual-ur5", "--out", str(tmp_path / "yes"), "--no-figures", "--allow-infeasible",
                 *sets]) in (0, 1)
    assert "warning:" in capsys.readouterr().err
    import json
    summary = json.loads((tmp_path / "yes" / "summary.json").read_text())
    assert summary["feasibility"]["verdict"] == "infeasible"


@pytest.mark.parametrize("command", ["simulate", "export-params"])
def test_a_bad_out_is_refused_before_any_work(command, tmp_path, monkeypatch, capsys):
    from pycoop import scenario as _scenario
    monkeypatch.setattr(_scenario, "load_scenario", lambda *a, **k: pytest.fail("loaded the scenario"))
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    cases = {"simulate": [(a_file, "is a file"), (a_file / "sub", "is a file"), (Path("/proc"), "cannot write")],
             "export-params": [(tmp_path, "is a folder"), (tmp_path / "missing" / "p.txt", "does not exist"),
                               (Path("/proc/p.txt"), "cannot write")]}[command]
    for out, why in cases:
        assert main([command, "seed", "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert f"--out {out}: " in err and why in err and "Traceback" not in err


def test_generate_refuses_a_file_as_out(tmp_path, capsys):
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    assert main(["generate", "--out", str(a_file)]) == 2
    assert "is a file" in capsys.readouterr().err


def test_a_start_with_arm_bs_tip_turned_by_pi_is_refused(spatial_cache):
    """Arm b's seed at a false root of the pose error (found by damped Newton on the closure kernel
    from the random seed [1.897, 2.661, -1.469, 0.245, -0.36, 2.708], then refined): its tip is
    turned by π from the grasp (Pinocchio's log6 of the closure error has an angle of π); the
    model refuses such a start (check_start: PYCOOP_ERR_HALF_TURN), and so does feasibility."""
    import dataclasses
    from pycoop.errors import ScenarioError
    shipped = pycoop.load_scenario("dual-ur5")
    flipped = dataclasses.replace(shipped.arms[1], start=(
        3.240653804498405, 4.222642107118162, -1.8052967982106756, 0.6132464415645231, -1.5028455649466672,
        0.921709394107199))
    sc = dataclasses.replace(shipped, arms=(shipped.arms[0], flipped)).with_overrides({"sim.duration": 0.5})
    error = make_reference(PYCOOP_UR5).closure_residual(np.array(sc.arms[0].start), np.array(flipped.start))
    assert np.linalg.norm(error[:3]) <= 1e-6 and np.linalg.norm(error[3:]) == pytest.approx(np.pi, abs=1e-4)
    for build in (pycoop.Model, feasibility):
        with pytest.raises(ScenarioError, match="arm b's tip is turned by 180° from its grasp: another root of the "
                                                "closure") as err:
            build(sc)
        assert "arms[1].start" in str(err.value)
    assert feasibility(shipped.with_overrides({"sim.duration": 0.5})).followable   # the shipped branch is fine
