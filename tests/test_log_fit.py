"""The object's parameters from a run's log (pycoop.log_fit), the arms' known.

Data: the closed loop of tests/dual_ur5.py on our own plant (RK4 of the closed-chain model, 12 s at
1 kHz, the default path turning the box about all three axes), the box's COM at COM off its frame;
the truth is the scenario's Θ (tests/test_object_com.py holds the model to Pinocchio). Noisy case:
0.5 % of each joint's RMS torque as white noise and 18-bit encoders (2π/2¹⁸ rad), seeded; the
acceptance bounds: mass within 1 %, COM within 2 mm, the inertia about the COM within 5 % of its largest
entry. The same on MuJoCo as the plant: tests/test_identify_mujoco.py.
"""
import numpy as np
import pytest

import pycoop
from conftest import write_dual_ur5
from pycoop import log_fit

COM = np.array([0.05, -0.03, 0.08])


@pytest.fixture(scope="module")
def logged(spatial_cache, tmp_path_factory):
    import dual_ur5
    path, _, _, _ = write_dual_ur5(tmp_path_factory.mktemp("log_fit"),
                                   extra=f"com = {COM.tolist()}\n\n[sim]\nduration = 12.0\n")
    run = pycoop.simulate(str(path))
    model = pycoop.Model(str(path))
    return model, run, dual_ur5


def _check(fit, dual_ur5, mass_rtol, com_atol, inertia_rtol):
    for which in ("theta", "consistent"):
        m, c, inertia = fit.physical(which)
        assert abs(m - dual_ur5.OBJECT_MASS) <= mass_rtol * dual_ur5.OBJECT_MASS, (which, m)
        assert np.max(np.abs(c - COM)) <= com_atol, (which, c)
        truth = dual_ur5.OBJECT_INERTIA
        assert np.max(np.abs(inertia - truth)) <= inertia_rtol * np.max(np.abs(truth)), (which, inertia)


def test_a_clean_log_gives_the_object(logged):
    # without noise the fit is limited by the filter and the differences (measured: m 8e-7 relative,
    # COM 9e-7 m, inertia 9e-4 of the largest entry)
    model, run, dual_ur5 = logged
    fit = log_fit.fit_object(model, run.t, run.q[:, :6], run.tau)
    _check(fit, dual_ur5, 1e-5, 1e-5, 5e-3)
    assert fit.samples > 1000


def _noisy(run):
    """(q, τ) as sensors give them: arm a's joints on an 18-bit encoder, torques with 0.5 % of each
    joint's RMS torque of noise (seeded)."""
    rng = np.random.default_rng(7)
    tau = run.tau + 0.005 * np.sqrt(np.mean(run.tau ** 2, axis=0)) * rng.normal(size=run.tau.shape)
    resolution = 2 * np.pi / 2 ** 18
    return np.round(run.q[:, :6] / resolution) * resolution, tau


def test_noisy_torques_and_quantised_encoders(logged):
    # measured: m 7e-5 relative, COM 6e-5 m, inertia 3.4 % of the largest entry (its smallest
    # products of inertia are the least excited; a 60 s log: 0.9 %), every entry within 2.1 σ
    model, run, dual_ur5 = logged
    q, tau = _noisy(run)
    fit = log_fit.fit_object(model, run.t, q, tau)
    _check(fit, dual_ur5, 1e-2, 2e-3, 5e-2)
    truth = model.theta()[log_fit.object_columns(model)]
    # the estimates' spread: within 3 σ of the truth (σ the Newey–West estimate of log_fit's step 4,
    # for the filtered noise's correlation in time)
    assert np.all(np.abs(fit.theta - truth) <= 3 * fit.sigma), (fit.theta - truth) / fit.sigma


def test_a_held_out_part_is_predicted_as_well_as_by_the_truth(logged):
    # fit on the first 8 s, predict the last 4 s (noisy log as above): the projected torques'
    # residual RMS per joint equals the true parameters' own (the noise floor; measured within
    # 0.3 %), and is far below the residual with no object (its RMS)
    model, run, _ = logged
    q, tau = _noisy(run)
    k = np.searchsorted(run.t, 8.0)
    fit = log_fit.fit_object(model, run.t[:k], q[:k], tau[:k])
    held = (run.t[k:], q[k:], tau[k:])
    got, rms = log_fit.validate(model, fit.theta, *held)
    truth, _ = log_fit.validate(model, model.theta()[log_fit.object_columns(model)], *held)
    assert np.all(got <= 1.01 * truth), got / truth
    assert np.all(got <= 0.2 * rms), got / rms
    with pytest.raises(ValueError, match="theta: expected the object's 10 finite parameters"):
        log_fit.validate(model, np.zeros(7), *held)


def test_the_consistent_estimate_is_a_body():
    # the log-Cholesky map gives a physical body for any φ, and inverts on one
    rng = np.random.default_rng(3)
    for _ in range(20):
        theta = log_fit.from_log_cholesky(rng.normal(size=10))
        m, c, inertia = log_fit._physical(theta)
        ixx, iyy, izz, ixy, ixz, iyz = inertia
        moments = np.linalg.eigvalsh(np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]))
        assert m > 0 and moments[0] > -1e-12 * moments[2] and moments[0] + moments[1] >= moments[2] * (1 - 1e-12)
        np.testing.assert_allclose(log_fit.from_log_cholesky(log_fit.to_log_cholesky(theta, floor=0.0)), theta,
                                   rtol=1e-9, atol=1e-12)
    # a negative mass is moved into the set
    assert log_fit.from_log_cholesky(log_fit.to_log_cholesky(np.array([-1.0] + [0.0] * 9)))[0] > 0


def test_bad_logs_are_refused(logged):
    model, run, _ = logged
    t, q, tau = run.t, run.q[:, :6], run.tau
    with pytest.raises(ValueError, match="t: expected uniform sampling"):
        log_fit.fit_object(model, t ** 1.01, q, tau)
    with pytest.raises(ValueError, match="cutoff: expected between 0 and the Nyquist frequency 500 Hz"):
        log_fit.fit_object(model, t, q, tau, cutoff=600.0)
    with pytest.raises(ValueError, match="t, q, tau: expected ≥ 20 samples"):
        log_fit.fit_object(model, t, q[:-1], tau)
    still = np.repeat(q[:1], len(t), axis=0)
    with pytest.raises(ValueError, match="the log shows [0-9] of the object's 10 parameters"):
        log_fit.fit_object(model, t, still, np.repeat(tau[:1], len(t), axis=0))
    # the planar seed's object block: its m and I (tests/test_identify_planar.py fits them)
    seed = pycoop.Model("seed")
    assert [seed.theta_names[j] for j in log_fit.object_columns(seed)] == ["object.m", "object.I"]


def test_a_simulated_trajectory_file_loads(logged, tmp_path):
    _, run, _ = logged
    np.savez(tmp_path / "trajectory.npz", t=run.t, q=run.q, tau=run.tau)
    t, q, tau = log_fit.load_trajectory(tmp_path / "trajectory.npz")
    assert q.shape == (len(t), 6) and tau.shape == (len(t), 12)
    np.savez(tmp_path / "bad.npz", t=run.t)
    with pytest.raises(ValueError, match="expected the arrays t, q and tau, missing q, tau"):
        log_fit.load_trajectory(tmp_path / "bad.npz")


def test_cli_prints_the_object_from_a_log(logged, tmp_path, capsys):
    import json
    from pycoop.cli import main
    model, run, dual_ur5 = logged
    log = tmp_path / "trajectory.npz"
    np.savez(log, t=run.t, q=run.q, tau=run.tau)
    assert main(["identify", str(log), "--scenario", model.scenario.source, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    obj = out["object"]
    assert obj["mass"] == pytest.approx(dual_ur5.OBJECT_MASS, rel=1e-5)
    np.testing.assert_allclose(obj["com"], COM, atol=1e-5)
    np.testing.assert_allclose(obj["inertia"], dual_ur5.OBJECT_INERTIA, atol=5e-3 * np.abs(dual_ur5.OBJECT_INERTIA).max())
    assert set(obj["sigma"]) == {"mass", "com", "inertia"} and 0 < obj["sigma"]["mass"] < 1e-4
    assert main(["identify", str(log), "--scenario", model.scenario.source]) == 0
    text = capsys.readouterr().out
    assert "the object from" in text and "mass     4" in text and "about the COM" in text
    assert main(["identify", str(log)]) == 2
    assert "a log needs --scenario SCENARIO" in capsys.readouterr().err
    assert main(["identify", str(tmp_path / "none.npz"), "--scenario", model.scenario.source]) != 0
    assert "none.npz" in capsys.readouterr().err


def test_physical_sigma_is_the_propagated_covariance(logged):
    # σ of the mass is σ of Θ's m itself (the map's first row is e₁); the COM's σ is that of
    # m·c / m to first order, checked against a Monte-Carlo sample of the covariance
    model, run, _ = logged
    rng = np.random.default_rng(11)
    tau = run.tau + 0.005 * np.sqrt(np.mean(run.tau ** 2, axis=0)) * rng.normal(size=run.tau.shape)
    fit = log_fit.fit_object(model, run.t, run.q[:, :6], tau)
    s_mass, s_com, s_inertia = fit.physical_sigma()
    assert s_mass == pytest.approx(fit.sigma[0], rel=1e-6)
    draws = rng.multivariate_normal(fit.theta, fit.covariance, size=4000)
    coms = np.array([log_fit._physical(d)[1] for d in draws])
    np.testing.assert_allclose(coms.std(axis=0), s_com, rtol=0.1)


def test_newey_west_sigma_matches_the_spread_of_filtered_noise():
    # a linear fit whose noise is low-passed as a log's is (white noise at 1 kHz through the 10 Hz
    # zero-phase filter, every 10th sample kept): over 400 seeded repetitions the spread of the
    # estimates is the reference (its own sampling error about 4 %). The Newey–West σ (lags from
    # correlation_lags) is within 20 % of it (measured 0.93–1.01 of it); the classical σ² (AᵀA)⁻¹
    # is less than 0.7 of it (measured 0.42–0.46): the kept samples are not independent
    h, cutoff, step = 1e-3, 10.0, 10
    t = np.arange(0.0, 12.0, h)
    keep = log_fit.kept(len(t), h, cutoff, step)
    ts = t[keep]
    # two equations per sample, three parameters: smooth columns as a motion gives
    A = np.stack([np.stack([np.sin(0.5 * np.pi * ts), np.ones_like(ts), np.cos(1.5 * np.pi * ts)], axis=1),
                  np.stack([np.cos(np.pi * ts), np.sin(2.0 * np.pi * ts), 0.5 * np.ones_like(ts)], axis=1)],
                 axis=1).reshape(-1, 3)
    joint = np.tile(np.arange(2), len(ts))
    truth = np.array([1.0, -2.0, 0.5])
    rng = np.random.default_rng(13)
    lags = log_fit.correlation_lags(h, cutoff, step)
    assert lags == 10
    estimates, nw, classical = [], [], []
    for _ in range(400):
        noise = log_fit.lowpass(h, cutoff, rng.normal(size=(len(t), 2)))[keep].reshape(-1)
        y = A @ truth + noise
        theta, cov, _, weight = log_fit.weighted_least_squares(A, y, joint, lags)
        estimates.append(theta)
        nw.append(np.sqrt(np.diag(cov)))
        Aw, r = A * weight[:, None], (A @ theta - y) * weight
        classical.append(np.sqrt(np.diag(r @ r / (len(y) - 3) * np.linalg.inv(Aw.T @ Aw))))
    spread = np.std(estimates, axis=0)
    assert np.all(np.abs(np.mean(nw, axis=0) / spread - 1.0) <= 0.2), np.mean(nw, axis=0) / spread
    assert np.all(np.mean(classical, axis=0) / spread < 0.7), np.mean(classical, axis=0) / spread
    with pytest.raises(ValueError, match="joint: expected the equations 0..1 of every sample in turn"):
        log_fit.weighted_least_squares(A, y, joint[::-1].copy(), lags)
    # newey_west's window sums equal the Bartlett sum of lagged score products written out
    r = A @ truth - y
    scores = (A * r[:, None]).reshape(-1, 2, 3).sum(axis=1)
    S = scores.T @ scores
    for lag in range(1, lags + 1):
        G = scores[lag:].T @ scores[:-lag]
        S += (1 - lag / (lags + 1)) * (G + G.T)
    bread = np.linalg.inv(A.T @ A)
    np.testing.assert_allclose(log_fit.newey_west(A, r, 2, lags), bread @ S @ bread, rtol=1e-10,
                               atol=1e-12 * np.abs(bread @ S @ bread).max())


def test_the_log_cholesky_jacobian_is_exact():
    # against central differences of from_log_cholesky (step 1e-6: truncation ~1e-12, round-off
    # ~1e-10 relative; measured 1e-10)
    rng = np.random.default_rng(4)
    for _ in range(10):
        phi = rng.normal(size=10)
        exact = log_fit.log_cholesky_jacobian(phi)
        e = 1e-6 * np.eye(10)
        numeric = np.column_stack([(log_fit.from_log_cholesky(phi + e[k]) - log_fit.from_log_cholesky(phi - e[k]))
                                   / 2e-6 for k in range(10)])
        assert np.abs(exact - numeric).max() <= 1e-8 * np.abs(exact).max()
