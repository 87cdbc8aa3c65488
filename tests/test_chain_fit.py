"""The whole closed chain's parameters from a log (pycoop.chain_fit): arms, object, friction.

Data: the closed loop of tests/dual_ur5.py on our own plant (RK4 of the closed-chain model, 12 s at
1 kHz, the default path), the box's COM off its frame as in tests/test_log_fit.py. Friction is added
to the logged torques with known coefficients (τ + F_v q̇ + F_c smooth_sign(q̇), q̇ the run's own by
differences): the run is then one on a plant with that friction whose controller applied those
torques. Noisy case: 0.5 % of each joint's RMS torque as white noise and 18-bit encoders. The truth
of each base parameter is the log's regrouping applied to the scenario's Θ and the added friction.
"""
import dataclasses
import re

import numpy as np
import pytest

import pycoop
from conftest import write_dual_ur5
from pycoop import chain_fit, identify

COM = [0.05, -0.03, 0.08]


@pytest.fixture(scope="module")
def logged(spatial_cache, tmp_path_factory):
    path, _, _, _ = write_dual_ur5(tmp_path_factory.mktemp("chain_fit"),
                                   extra=f"com = {COM}\n\n[sim]\nduration = 12.0\n")
    run = pycoop.simulate(str(path))
    model = pycoop.Model(str(path))
    rng = np.random.default_rng(5)
    fv, fc = rng.uniform(0.5, 2.0, 12), rng.uniform(0.5, 3.0, 12)
    dq = np.gradient(run.q, run.t, axis=0)
    tau = run.tau + fv * dq + fc * chain_fit.smooth_sign(dq)
    noise = np.random.default_rng(7)
    noisy = tau + 0.005 * np.sqrt(np.mean(tau ** 2, axis=0)) * noise.normal(size=tau.shape)
    resolution = 2 * np.pi / 2 ** 18
    quantised = np.round(run.q / resolution) * resolution
    truth = np.concatenate([model.theta(), fv, fc])
    return model, run, quantised, noisy, truth


def test_a_clean_log_without_friction_gives_the_base_parameters(logged):
    # no friction, no noise: the log's base (62 of 130; W itself over this log has the dynamics'
    # whole base, 72 as pycoop.identify finds, and the projection by Tᵀ hides 10 more)
    # recovered within 2.5 σ (measured 1.6 σ; σ the Newey–West estimate of log_fit's step 4: the
    # residual is the filter's and the differences' bias, correlated in time)
    model, run, _, _, _ = logged
    fit = chain_fit.fit_chain(model, run.t, run.q, run.tau, consistent=False)
    assert fit.rank <= identify.base_parameters(model).rank
    assert fit.rank == 62
    z = (fit.beta - fit.values(model.theta())) / fit.sigma
    assert np.all(np.abs(z) <= 2.5), np.max(np.abs(z))


def test_logged_grasp_wrenches_give_the_full_equation(logged):
    # the full joint-torque equation τ − Bᵀf = WΘ with the run's logged wrenches (its internal-force
    # channels, the model's B): 2n equations per sample show the dynamics' whole base, the 72 of
    # pycoop.identify, where the projected equation shows 62. No friction; 0.5 % noise on τ and on
    # f (of each channel's RMS), 18-bit encoders: measured within 5.5 σ, RMS 1.8 σ (the residual
    # holds 1e-3 N m of filter bias beside the noise, which the Newey–West σ does not cover: on the
    # clean log the same fit is within 15 σ, an error of 1e-5 of the torques' RMS)
    model, run, q, _, _ = logged
    rng = np.random.default_rng(7)
    tau = run.tau + 0.005 * np.sqrt(np.mean(run.tau ** 2, axis=0)) * rng.normal(size=run.tau.shape)
    f = run.f + 0.005 * np.sqrt(np.mean(run.f ** 2, axis=0)) * rng.normal(size=run.f.shape)
    fit = chain_fit.fit_chain(model, run.t, q, tau, consistent=False, wrench=f)
    assert fit.rank == identify.base_parameters(model).rank == 72
    z = (fit.beta - fit.values(model.theta())) / fit.sigma
    assert np.all(np.abs(z) <= 8.0), np.max(np.abs(z))
    assert np.sqrt(np.mean(z ** 2)) <= 2.5
    with pytest.raises(ValueError, match="wrench: expected the model's 6 force channels per sample, got 5"):
        chain_fit.fit_chain(model, run.t, q, tau, consistent=False, wrench=f[:, :5])


def test_noisy_log_with_friction(logged):
    # measured: base parameters within 4.9 σ (RMS 1.6 σ); friction: Fv within 8.1 % (4.9 σ), Fc
    # within 1.0 % (4.6 σ) of the truth; the consistent estimate's β within 3.5 σ (RMS 1.4 σ), every
    # body's pseudo-inertia positive
    # definite and the undetermined splits (the object's mass against the last links') at the prior
    # (the object's mass within 0.25 %)
    model, run, q, tau, truth = logged
    fit = chain_fit.fit_chain(model, run.t, q, tau, friction=True)
    assert fit.rank == 62 + 24
    z = (fit.beta - fit.values(truth)) / fit.sigma
    assert np.all(np.abs(z) <= 6.0), np.max(np.abs(z))
    assert np.sqrt(np.mean(z ** 2)) <= 2.5
    friction = fit.friction_estimates()
    assert len(friction) == 12
    fv, fc = truth[-24:-12], truth[-12:]
    for j, f in enumerate(friction.values()):
        assert abs(f["Fv"] - fv[j]) <= 0.15 * fv[j] and abs(f["Fv"] - fv[j]) <= 6 * f["sigma_Fv"], (j, f)
        assert abs(f["Fc"] - fc[j]) <= 0.02 * fc[j] and abs(f["Fc"] - fc[j]) <= 6 * f["sigma_Fc"], (j, f)
    zc = (fit.values(fit.consistent) - fit.values(truth)) / fit.sigma
    assert np.all(np.abs(zc) <= 5.0), np.max(np.abs(zc))
    assert np.sqrt(np.mean(zc ** 2)) <= 2.5
    for k, body in chain_fit._bodies(fit.names):
        m, h = fit.consistent[k], fit.consistent[k + 1:k + 4]
        ixx, ixy, iyy, ixz, iyz, izz = fit.consistent[k + 4:k + 10]
        inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        J = np.zeros((4, 4))
        J[:3, :3] = 0.5 * np.trace(inertia) * np.eye(3) - inertia
        J[:3, 3] = J[3, :3] = h
        J[3, 3] = m
        assert np.linalg.eigvalsh(J)[0] > 0, body
    names = list(fit.names)
    assert fit.consistent[names.index("object.m")] == pytest.approx(truth[names.index("object.m")], rel=0.01)


def test_a_held_out_part_is_predicted_as_well_as_by_the_truth(logged, tmp_path):
    # fit on the first 8 s, predict the last 4 s: the residual RMS per equation within 15 % of the
    # true parameters' own (measured 0.78–1.07 of it: the fit also absorbs part of the filter's
    # bias, so it can beat the truth), far below the projected torques' RMS
    model, run, q, tau, truth = logged
    k = np.searchsorted(run.t, 8.0)
    fit = chain_fit.fit_chain(model, run.t[:k], q[:k], tau[:k], friction=True, consistent=False)
    held = (run.t[k:], q[k:], tau[k:])
    t, predicted, measured, got, rms = chain_fit.validate_chain(model, fit, *held)
    exact = dataclasses.replace(fit, beta=fit.values(truth))
    _, _, _, floor, _ = chain_fit.validate_chain(model, exact, *held)
    assert predicted.shape == measured.shape == (len(t), model.n)
    assert np.all(got <= 1.15 * floor), got / floor
    assert np.all(got <= 0.05 * rms), got / rms
    pytest.importorskip("matplotlib")
    import matplotlib
    matplotlib.use("Agg")
    from pycoop import identify_plots
    identify_plots.validation(t, predicted, measured, tmp_path / "validation.png")
    assert (tmp_path / "validation.png").stat().st_size > 10_000
    with pytest.raises(ValueError, match="which: expected 'beta' or 'consistent'"):
        chain_fit.validate_chain(model, fit, *held, which="theta")
    with pytest.raises(ValueError, match="which: 'consistent', but the fit has no consistent estimate"):
        chain_fit.validate_chain(model, fit, *held, which="consistent")
    assert fit.consistent is None and fit.bodies() == {} and "consistent" not in fit.as_dict()


def test_csv_round_trip_and_errors(logged, tmp_path):
    model, run, _, _, _ = logged
    log = chain_fit.Log(run.t[:200], run.q[:200], run.tau[:200], source="mem")
    chain_fit.save_csv(log, tmp_path / "log.csv")
    back = chain_fit.load_log(tmp_path / "log.csv")
    for name in ("t", "q", "tau"):
        np.testing.assert_array_equal(getattr(back, name), getattr(log, name))   # %.17g: exact
    assert back.dq is None and back.wrench is None
    np.savez(tmp_path / "trajectory.npz", t=run.t, q=run.q, dq=run.dq, tau=run.tau)
    npz = chain_fit.load_log(tmp_path / "trajectory.npz")
    assert npz.q.shape == (len(run.t), 12) and npz.dq.shape == run.dq.shape
    text = (tmp_path / "log.csv").read_text().splitlines()
    header = text[0].split(",")
    (tmp_path / "short.csv").write_text("\n".join(",".join(r.split(",")[:-1]) for r in text))
    with pytest.raises(ValueError, match=f"short.csv: missing column {header[-1]}"):
        chain_fit.load_log(tmp_path / "short.csv")
    (tmp_path / "no_t.csv").write_text("\n".join(",".join(r.split(",")[1:]) for r in text))
    with pytest.raises(ValueError, match="no_t.csv: missing column t"):
        chain_fit.load_log(tmp_path / "no_t.csv")
    (tmp_path / "text.csv").write_text(text[0] + "\n" + ",".join(["x"] * len(header)) + "\n")
    with pytest.raises(ValueError, match="text.csv: a non-numeric entry"):
        chain_fit.load_log(tmp_path / "text.csv")
    with pytest.raises(ValueError, match="none.csv: no such log file"):
        chain_fit.load_log(tmp_path / "none.csv")
    np.savez(tmp_path / "bad.npz", t=run.t, q=run.q)
    with pytest.raises(ValueError, match="bad.npz: expected the arrays t, q and tau, missing tau"):
        chain_fit.load_log(tmp_path / "bad.npz")
    with pytest.raises(ValueError, match="q, tau: expected every arm's 12 joints"):
        chain_fit.fit_chain(model, run.t, run.q[:, :6], run.tau)


def test_cli_identifies_the_arms_from_a_csv_log(logged, tmp_path, capsys):
    import json
    from pycoop.cli import main
    model, run, q, tau, truth = logged
    chain_fit.save_csv(chain_fit.Log(run.t, q, tau), tmp_path / "log.csv")
    report = tmp_path / "report"
    assert main(["identify", str(tmp_path / "log.csv"), "--scenario", model.scenario.source, "--arms",
                 "--friction", "--json", "--report", str(report)]) == 0
    out = json.loads(capsys.readouterr().out)
    # the report adds the chain's table (every base parameter ± σ, the friction) and the held-out plot
    from pycoop import identify_report
    assert sorted(p.name for p in report.iterdir()) == sorted(identify_report.REPORT_FILES
                                                              + identify_report.ARMS_REPORT_FILES)
    table = (report / "arms.md").read_text()
    assert table.count("\n| ") == 86 + 1 + 12 + 1 and "| b.joint4 |" in table
    assert "Held out: the last 0.333 of the log" in table
    assert (report / "arms_validation.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len((report / "arms.csv").read_text().splitlines()) == 86 + 1
    arms = out["arms"]
    assert arms["rank"] == 86 and len(arms["base_parameters"]) == 86 and len(arms["friction"]) == 12
    assert arms["friction"]["b.joint4"]["Fc"] == pytest.approx(truth[-12 + 9], rel=0.02)
    assert all(entry["sigma"] > 0 for entry in arms["base_parameters"])
    # the consistent estimate per body: every link and the object, each a realisable body, each of
    # its 10 entries in exactly one of identified (a base parameter on its own: the same value and
    # σ as that base parameter), combinations_only, not_shown; the object's mass at the truth
    # within 1 % (its split from the last links is the prior's: the URDFs' and the scenario's)
    bodies = arms["consistent"]["bodies"]
    assert len(bodies) == 13 and "object" in bodies and "b.link6" in bodies
    base = {entry["name"]: entry for entry in arms["base_parameters"]}
    identified = 0
    for body, entry in bodies.items():
        assert entry["mass"] > 0, body
        parts = [set(entry["identified"]), set(entry["combinations_only"]), set(entry["not_shown"])]
        assert set.union(*parts) == set(entry["theta"]) and sum(map(len, parts)) == 10, body
        for name, value in entry["identified"].items():
            assert value == {"value": base[f"{body}.{name}"]["value"], "sigma": base[f"{body}.{name}"]["sigma"]}
            identified += 1
    assert identified >= 1
    assert bodies["object"]["mass"] == pytest.approx(truth[list(model.theta_names).index("object.m")], rel=0.01)
    assert set(arms["consistent"]["friction"]) == set(chain_fit.friction_names((6, 6)))
    # the text output, on the log without friction (a log with friction fitted without it is another
    # model: its consistent bodies are not the arms')
    chain_fit.save_csv(chain_fit.Log(run.t, q, run.tau), tmp_path / "no_friction.csv")
    assert main(["identify", str(tmp_path / "no_friction.csv"), "--scenario", model.scenario.source, "--arms"]) == 0
    text = capsys.readouterr().out
    assert "the whole chain: 62 base parameters of 130" in text
    assert "physically consistent, per body" in text
    mass = float(re.search(r"\n    object: mass ([0-9.]+) kg", text).group(1))
    assert mass == pytest.approx(truth[list(model.theta_names).index("object.m")], rel=0.01)
    chain_fit.save_csv(chain_fit.Log(run.t[:1000], q[:1000], run.tau[:1000]), tmp_path / "short.csv")
    assert main(["identify", str(tmp_path / "short.csv"), "--scenario", model.scenario.source, "--arms",
                 "--report", str(tmp_path / "short")]) != 0
    assert "--report: " in capsys.readouterr().err
    assert main(["identify", str(tmp_path / "log.csv"), "--scenario", model.scenario.source, "--friction"]) == 2
    assert "--friction: identifies friction beside the arms' parameters; give --arms too" in capsys.readouterr().err
