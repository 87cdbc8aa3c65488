"""Closed-loop simulation: C loop == Python loop, Lyapunov, the seed experiment,
the force loop's instability for k_p > 1, the CLI and the figures."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pycoop
from pycoop import _abi
from pycoop.python_loop import simulate_reference
from conftest import rel_err

NO_DISTURBANCE = {f"disturbance.{k}": [0.0, 0.0, 0.0]
                  for k in ("arm_offset", "arm_amplitude", "object_offset", "object_amplitude")}
PYCOOP = str(Path(sys.executable).with_name("pycoop"))


@pytest.fixture(scope="module")
def seed_run():
    return pycoop.simulate("seed")


@pytest.mark.parametrize("overrides", [{}, {"control.kp": 0.8, "control.force_delay": 0.003,
                                             "sim.substeps": 2, "trajectory.orientation_amplitude": 0.1}])
def test_c_loop_equals_python_loop(overrides):
    # the same algorithm on the same kernels: only rounding may differ (bound 1e-9 relative)
    a = pycoop.simulate("seed", overrides=overrides, duration=1.5)
    b = simulate_reference("seed", overrides=overrides, duration=1.5)
    assert not a.diverged and not b.diverged
    for name in ("q", "dq", "q_d", "f", "f_d", "tau", "theta_hat"):
        assert rel_err(getattr(a, name), getattr(b, name)) <= 1e-9, name


def _gains(result):
    c = result.scenario.sections["control"]
    g = c["adaptation_gain"]
    return np.array(g if isinstance(g, tuple) else [g] * len(c["adapt"]))


def _lyapunov(result, gain):
    """V = ½(e_vᵀ E e_v + Θ̃ᵀΓ⁻¹Θ̃) along a run, E = TᵀH at the true parameters."""
    model = pycoop.Model(result.scenario)
    lam = result.scenario.sections["control"]["lambda_p"]
    e_v = result.dq_d + lam * result.e_p - result.dq
    adapted = [list(result.theta_names).index(n) for n in result.scenario.sections["control"]["adapt"]]
    v = np.empty(len(result.t))
    for k in range(len(result.t)):
        e = model.terms(result.q[k, :3], result.dq[k])["E"]
        err = result.theta_hat[k, adapted] - result.theta_true[adapted]
        v[k] = 0.5 * (e_v[k] @ e @ e_v[k] + np.sum(err ** 2 / gain))
    return v


def test_lyapunov_function_does_not_increase():
    # No disturbance, no delay, no robust term: V̇ = −γ e_vᵀTᵀT e_v ≤ 0 in continuous time.
    # Discretisation (1 kHz hold, explicit-Euler adaptation) may add O(h²) per step; we
    # allow an increase of at most 1e-9 V(0) per tick (measured: V decreases at every tick).
    r = pycoop.simulate("seed", overrides=dict(NO_DISTURBANCE, **{"control.robust": "off"}), duration=6.0)
    v = _lyapunov(r, _gains(r))
    assert np.max(np.diff(v)) <= 1e-9 * v[0]
    assert v[-1] < 0.01 * v[0]


def test_paper_sign_makes_estimates_run_away():
    # eq. 22's sign (adaptation_sign = −1) feeds the error back positively: the mass estimate runs
    # from 10 kg away from the true 20 kg, down past zero, while the corrected sign converges toward
    # 20 kg. Below zero the controller's projection holds it at the physical floor (the pseudo-
    # inertia's least eigenvalue, 1e-9 kg); without the projection it ran on to large negative
    # values and V grew.
    over = dict(NO_DISTURBANCE, **{"control.robust": "off"})
    good = pycoop.simulate("seed", overrides=over, duration=6.0)
    bad = pycoop.simulate("seed", overrides=over, duration=6.0, adaptation_sign=-1, on_diverge="flag")
    m = list(good.theta_names).index("object.m")
    assert abs(good.theta_hat[-1, m] - 20.0) < 1.0
    assert not bad.diverged and bad.theta_hat[0, m] == 10.0
    floor = bad.t >= 0.5      # measured: at the floor from 0.074 s on
    np.testing.assert_allclose(bad.theta_hat[floor, m], _abi.MIN_PSEUDO_INERTIA, rtol=1e-6)
    v = _lyapunov(bad, _gains(bad))
    assert v[-1] > 10 * _lyapunov(good, _gains(good))[-1]     # the corrected sign ends far lower


def test_seed_experiment_converges(seed_run):
    # bounds measured on this model (docs/seed-experiment.md): last-second position
    # error 0.34 mrad, force error 0.03 N; we assert with a margin of about 2×.
    s = seed_run.summary()
    assert not seed_run.diverged
    assert s["final_position_error_rad"] <= 1e-3
    assert s["final_force_error"] <= 0.1
    m, i = (list(seed_run.theta_names).index(n) for n in ("object.m", "object.I"))
    assert np.all((seed_run.theta_hat[:, m] > 0) & (seed_run.theta_hat[:, m] < 40))
    assert np.all((seed_run.theta_hat[:, i] > 0) & (seed_run.theta_hat[:, i] < 10))
    assert np.max(seed_run.closure) <= 1e-10


def test_kp_above_one_with_delay_diverges():
    # |K_p| > 1 with a delayed measurement: e_k ≈ −K_p e_{k−2}, growing as 1.2^(k/2)
    with pytest.raises(pycoop.SimulationDiverged) as info:
        pycoop.simulate("seed", kp=1.2, force_delay=0.001)
    assert "diverged at t =" in str(info.value) and info.value.time < 2.0
    assert info.value.result.diverged


def test_bad_overrides_name_the_key():
    with pytest.raises(pycoop.ScenarioError, match="nonsense"):
        pycoop.simulate("seed", nonsense=1)
    with pytest.raises(pycoop.ScenarioError, match="control.kp"):
        pycoop.simulate("seed", overrides={"control.kp": "high"})
    with pytest.raises(pycoop.ScenarioError, match="period"):
        pycoop.simulate("seed", period=3.0)  # ambiguous: trajectory, desired_force, disturbance


def test_cli_writes_data_and_figures(tmp_path):
    out = tmp_path / "seed"
    run = subprocess.run([PYCOOP, "simulate", "seed", "--out", str(out), "--set", "sim.duration=2.0"],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    data = np.load(out / "trajectory.npz")
    for key in ("t", "q", "q_d", "f", "f_d", "theta_hat"):
        assert key in data and len(data[key]) == 2001
    summary = json.loads((out / "summary.json").read_text())
    assert summary["simulated_time_s"] == pytest.approx(2.0)
    assert set(summary["final_estimates"]) >= {"object.m", "object.I"}
    for name in ("fig3_position_errors.png", "fig4_force_errors.png", "fig5_estimates.png"):
        assert (out / name).stat().st_size > 10_000


def test_cli_reports_divergence(tmp_path):
    run = subprocess.run([PYCOOP, "simulate", "seed", "--out", str(tmp_path), "--no-figures",
                          "--set", "control.kp=1.2", "--set", "control.force_delay=0.001"],
                         capture_output=True, text=True)
    assert run.returncode != 0
    assert "diverged at t =" in run.stderr and "max_force" in run.stderr


def test_cli_bad_set(tmp_path):
    run = subprocess.run([PYCOOP, "simulate", "seed", "--out", str(tmp_path), "--set", "control.kq=1"],
                         capture_output=True, text=True)
    assert run.returncode == 2 and "kq" in run.stderr


def test_joint_angle_crossing_pi_is_harmless(tmp_path):
    # arm a's base turned by −0.8 rad puts its first joint near ±π along the ellipse: the plant
    # integrates q continuously while the inverse kinematics returns wrapped angles, so the
    # controller must compare them modulo 2π. Same geometry as the seed up to the base angle,
    # so the same errors (seed: 0.34 mrad, 0.031 N over the last second).
    from importlib import resources
    text = (resources.files("pycoop.scenarios") / "seed.toml").read_text()
    path = tmp_path / "turned.toml"
    path.write_text(text.replace("base  = [-0.5, 0.0, 0.0]", "base  = [-0.5, 0.0, -0.8]", 1))
    r = pycoop.simulate(path)
    assert np.min(r.q[:, 0]) < -np.pi < np.max(r.q[:, 0]) or np.max(r.q[:, 0]) > np.pi > np.min(r.q[:, 0])
    s = r.summary()
    assert s["final_position_error_rad"] <= 1e-3 and s["final_force_error"] <= 0.1
