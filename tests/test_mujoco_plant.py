"""MuJoCo as an independent plant of the C controller (pycoop.mujoco_plant).

References: our closed-chain model's F and f (``Model.forward_dynamics_full``, itself equal to the
Pinocchio KKT reference to 1e-9 in tests/test_spatial_model.py) at MuJoCo's keyframe ``start``
(the same state: arm a at its start, arm b and the object closing the chain), and MuJoCo's own
constraint rows for the object's side of the welds.
"""
import json

import numpy as np
import pytest

import pycoop

mujoco = pytest.importorskip("mujoco")

from pycoop.mujoco_plant import (MujocoPlant, _at_origin, grasp_wrenches, internal_wrench,  # noqa: E402
                                 object_wrench, rigid_weld_forces, simulate_mujoco)

#: The closed-loop run's experiment (as tests/test_spatial_loop.py: m̂ from 5 kg, a 10 N squeeze).
RUN = {"sim.duration": 1.5, "control.gamma": 20.0, "control.lambda_p": 10.0, "control.boundary_layer": 0.05,
       "control.adapt": ["object.m"], "control.adaptation_gain": 200.0, "control.kp": 0.5, "control.ki": 20.0,
       "desired_force.offset": [10.0, 0.0, 0.0, 0.0, 0.0, 0.0], "estimates.object_mass": 5.0}


def _static(path, overrides=None):
    """(scenario, model, τ, our F, our f) at the start, at rest, under the controller's first torque."""
    from pycoop import defaults
    from pycoop.scenario import load_scenario
    scenario = defaults.resolve(load_scenario(str(path)).with_overrides({**RUN, **(overrides or {})}))
    model = pycoop.Model(scenario)
    plant = MujocoPlant(scenario, model=model)
    q, _ = plant.joints()
    tau = pycoop.Controller(scenario).step(0.0, q, np.zeros(12), np.zeros(6))
    ours = model.forward_dynamics_full(np.array(scenario.arms[0].start), np.zeros(6), tau)
    return scenario, model, tau, ours["F"], ours["f"]


@pytest.fixture(scope="module")
def static(dual_ur5_scenario):
    return _static(dual_ur5_scenario[0])


def _plant(static, **kw):
    scenario, model, tau, _, _ = static
    plant = MujocoPlant(scenario, model=model, **kw)
    plant.measure(tau)
    assert max(plant.weld_violation()) <= 1e-12   # the keyframe closes both welds (our Newton closure)
    return plant


def test_weld_wrenches_equal_ours_at_a_static_state(static):
    # MuJoCo's constraint forces in the rigid limit (its soft model without the regulariser R) through
    # grasp_wrenches/internal_wrench equal our model's F and f: the same masses, inertias and
    # kinematics (MJCF written with repr) and a correct map from weld rows to F_i and f. Measured
    # 8e-14 relative; 1e-9 is the bound the spatial model's own reference tests use.
    _, _, _, F_ours, f_ours = static
    plant = _plant(static)
    F = grasp_wrenches(plant, rigid_weld_forces(plant))
    scale = np.abs(F_ours).max()
    assert np.abs(F - F_ours).max() <= 1e-9 * scale
    assert np.abs(internal_wrench(plant, F) - f_ours).max() <= 1e-9 * scale
    # Newton's third law through the welds: the object's side of the same rows is D_aᵀF_a + D_bᵀF_b
    assert np.abs(object_wrench(plant, rigid_weld_forces(plant)) - _at_origin(plant, F).sum(0)).max() <= 1e-12 * scale


def test_weld_wrenches_equal_ours_with_the_com_off_the_object_frame(dual_ur5_scenario):
    # the box's COM 5-8 cm off its frame: MuJoCo's object body keeps the frame (the free joint and
    # the grasp sites) with its inertial at ipos = com; its rigid-limit weld forces equal our F and f
    # (measured 8e-13 relative, as at com = 0 in this run)
    static = _static(dual_ur5_scenario[0], {"object.com": [0.05, -0.03, 0.08]})
    _, _, _, F_ours, f_ours = static
    plant = _plant(static)
    body = plant.object
    np.testing.assert_array_equal(plant.m.body_ipos[body], [0.05, -0.03, 0.08])
    F = grasp_wrenches(plant, rigid_weld_forces(plant))
    scale = np.abs(F_ours).max()
    assert np.abs(F - F_ours).max() <= 1e-9 * scale
    assert np.abs(internal_wrench(plant, F) - f_ours).max() <= 1e-9 * scale
    assert np.abs(object_wrench(plant, rigid_weld_forces(plant)) - _at_origin(plant, F).sum(0)).max() <= 1e-12 * scale


def test_soft_weld_forces_approach_ours_as_the_welds_stiffen(static):
    # MuJoCo's actual (soft) forces: λ = (A + R)⁻¹(a_ref − J q̈_smooth), R = (1 − d)/d · diag(A)
    # (d = solimp's impedance). At MuJoCo's stiffest d = 0.9999 F is within 1 % of ours (measured
    # 0.3 %); at its default d = 0.9 the first instant is tens of % off (measured 37 %): the
    # spring-damper of solref takes over as the weld opens.
    _, _, _, F_ours, _ = static
    scale = np.abs(F_ours).max()
    stiff = _plant(static, weld_solimp=(0.9999, 0.9999, 0.001, 0.5, 2.0))
    default = _plant(static)
    err_stiff = np.abs(grasp_wrenches(stiff) - F_ours).max() / scale
    err_default = np.abs(grasp_wrenches(default) - F_ours).max() / scale
    assert err_stiff <= 1e-2, err_stiff
    assert err_default >= 10 * err_stiff, (err_default, err_stiff)
    # the soft forces also satisfy the third law: the mapping does not depend on which λ
    assert np.abs(object_wrench(default) - _at_origin(default, grasp_wrenches(default)).sum(0)).max() <= 1e-12 * scale


def test_controller_stays_stable_and_tracks_on_mujoco(dual_ur5_scenario):
    # 1.5 s on MuJoCo (Euler, 4 substeps of 0.25 ms, MuJoCo's default welds). Measured: max joint
    # error 2.9e-3 rad, last 0.5 s ~2e-4 rad; force error of the last 0.5 s ~0.03 N / 0.02 N m;
    # welds open ≤ 0.2 mm / 16 mrad. Bounds: the brief's 1e-2 rad, and 0.5 N / 0.1 N m over the
    # last 0.5 s (the squeeze is 10 N).
    run = simulate_mujoco(str(dual_ur5_scenario[0]), overrides=RUN)
    assert not run.diverged, run.cause
    assert run.t[-1] == pytest.approx(1.5)
    assert run.extra["plant"]["integrator"] == "Euler" and run.extra["plant"]["timestep_s"] == pytest.approx(2.5e-4)
    assert np.abs(run.e_p).max() <= 1e-2
    late = run.t >= 1.0
    ef = np.abs(run.e_f[late]).max(axis=0)
    assert ef[:3].max() <= 0.5 and ef[3:].max() <= 0.1, ef
    assert np.abs(run.e_p[late]).max() <= np.abs(run.e_p[run.t < 0.5]).max()   # converging, not drifting
    assert np.max(run.extra["weld_distance_m"]) <= 1e-3 and np.max(run.extra["weld_angle_rad"]) <= 0.05
    m_hat = run.theta_hat[:, run.theta_names.index("object.m")]
    assert np.all(np.isfinite(m_hat)) and abs(m_hat[-1] - 4.0) < abs(5.0 - 4.0)   # moved toward the truth


def test_cli_plant_mujoco(dual_ur5_scenario, tmp_path, capsys):
    from pycoop.cli import main
    out = tmp_path / "run"
    assert main(["simulate", str(dual_ur5_scenario[0]), "--plant", "mujoco", "--no-figures",
                 "--set", "sim.duration=0.2", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["plant"]["name"] == "mujoco" and summary["plant"]["substeps"] == 4
    assert summary["simulated_time_s"] == pytest.approx(0.2) and not summary["diverged"]
    assert np.load(out / "trajectory.npz")["f"].shape == (201, 6)


def test_cli_plant_mujoco_refuses_a_planar_scenario(tmp_path, capsys):
    from pycoop.cli import main
    assert main(["simulate", "seed", "--plant", "mujoco", "--out", str(tmp_path / "x")]) == 2
    assert "--plant mujoco: needs a spatial scenario" in capsys.readouterr().err
