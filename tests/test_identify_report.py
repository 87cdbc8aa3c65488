"""What ``pycoop identify LOG`` hands back (pycoop.identify_report): the JSON contract, the report
folder and the scenario fragment.

Data: the closed loop of tests/dual_ur5.py on our own plant (12 s at 1 kHz, the box's COM at COM
off its frame), no noise, so the fit is the truth to the filter's round-off (tests/test_log_fit.py
measures it: mass 8e-7 relative, COM 9e-7 m, inertia 9e-4 of the largest entry); the truth is the
scenario's Θ.
"""
import csv
import json
import tomllib

import numpy as np
import pytest

import pycoop
from conftest import write_dual_ur5
from pycoop import identify, identify_report, log_fit

COM = np.array([0.05, -0.03, 0.08])


@pytest.fixture(scope="module")
def logged(spatial_cache, tmp_path_factory):
    import dual_ur5
    folder = tmp_path_factory.mktemp("identify_report")
    path, _, _, _ = write_dual_ur5(folder, extra=f"com = {COM.tolist()}\n\n[sim]\nduration = 12.0\n")
    run = pycoop.simulate(str(path))
    log = folder / "trajectory.npz"
    np.savez(log, t=run.t, q=run.q, tau=run.tau)
    return pycoop.Model(str(path)), log, dual_ur5


def test_the_json_report_and_toml_of_a_log(logged, tmp_path, capsys):
    from pycoop.cli import main
    model, log, dual_ur5 = logged
    report, fragment = tmp_path / "report", tmp_path / "object.toml"
    assert main(["identify", str(log), "--scenario", model.scenario.source, "--json", "--report", str(report),
                 "--toml", str(fragment)]) == 0
    out = json.loads(capsys.readouterr().out)
    # the contract: object {mass, com [3], inertia [6] about the COM, sigma {…}}, arms, base_parameters
    assert {"object", "arms", "base_parameters"} <= set(out)
    obj = out["object"]
    assert obj["mass"] == pytest.approx(dual_ur5.OBJECT_MASS, rel=1e-5)
    np.testing.assert_allclose(obj["com"], COM, atol=1e-5)
    np.testing.assert_allclose(obj["inertia"], dual_ur5.OBJECT_INERTIA,
                               atol=5e-3 * np.abs(dual_ur5.OBJECT_INERTIA).max())
    assert len(obj["sigma"]["com"]) == 3 and len(obj["sigma"]["inertia"]) == 6
    assert out["arms"] == identify_report.ARMS_FROM_URDF
    # the base parameters at the identified object: 72 for two UR5s (docs/identify.md), their values
    # those of the true Θ to the fit's accuracy (each β is a sum over arms' and object's entries)
    base = identify.base_parameters(model)
    assert out["base_rank"] == {"rank": 72, "parameters": 130} and len(out["base_parameters"]) == 72
    assert [e["name"] for e in out["base_parameters"]] == list(base.names)
    beta = base.values(model.theta())
    got = np.array([e["value"] for e in out["base_parameters"]])
    assert np.all(np.abs(got - beta) <= 5e-3 * np.abs(dual_ur5.OBJECT_INERTIA).max() + 1e-5 * np.abs(beta))
    # and they hold the object: with its block zeroed, β moves by far more than that tolerance
    # (measured: 0.85, the box's mass regrouped through the last links' lengths)
    no_object = model.theta().copy()
    no_object[log_fit.object_columns(model)] = 0.0
    assert np.max(np.abs(got - base.values(no_object))) >= 0.5
    # the report folder: the same JSON, the table in both forms, two PNGs
    assert sorted(p.name for p in report.iterdir()) == sorted(identify_report.REPORT_FILES)
    assert json.loads((report / "identify.json").read_text()) == out
    with open(report / "estimates.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["quantity"] for r in rows][:4] == ["mass", "com.x", "com.y", "com.z"] and len(rows) == 10
    assert float(rows[0]["estimate"]) == obj["mass"] and float(rows[1]["sigma"]) == obj["sigma"]["com"][0]
    assert float(rows[4]["consistent"]) == obj["consistent"]["inertia"][0]
    table = (report / "estimates.md").read_text()
    assert "| mass | kg | " in table and sum(line.startswith("|") for line in table.splitlines()) == 12  # header, rule, 10 rows
    for png in ("fit.png", "residuals.png"):
        assert (report / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the text form names the files written
    assert main(["identify", str(log), "--scenario", model.scenario.source, "--toml", str(fragment)]) == 0
    assert f"wrote {fragment}" in capsys.readouterr().out


def test_the_toml_fragment_is_a_scenario_override(logged, tmp_path):
    # the fragment's tables applied by Scenario.with_overrides give the identified object as the
    # plant ([object]) and as the controller's start ([estimates]), to the last digit (repr)
    model, log, dual_ur5 = logged
    t, q, tau = log_fit.load_trajectory(log)
    fit = log_fit.fit_object(model, t, q, tau)
    out = identify_report.result(model, fit, log, log_fit.CUTOFF_HZ)
    for which, key in (("consistent", out["object"]["consistent"]), ("theta", out["object"])):
        tables = tomllib.loads(identify_report.toml_fragment(out, which))
        assert set(tables) == {"object", "estimates"}
        flat = {f"{s}.{k}": v for s, table in tables.items() for k, v in table.items()}
        sc = model.scenario.with_overrides(flat)
        assert sc.object_mass == key["mass"]
        np.testing.assert_array_equal(sc.object_com, key["com"])
        np.testing.assert_array_equal(np.ravel(sc.object_inertia), key["inertia"])
        est = sc.sections["estimates"]
        assert est["object_mass"] == key["mass"] and list(est["object_com"]) == key["com"]
        assert list(est["object_inertia"]) == key["inertia"]
        assert sc.object_mass == pytest.approx(dual_ur5.OBJECT_MASS, rel=1e-5)
    # pasted into the scenario file in place of its [object] table (before its [sim]): it loads,
    # with the same values as the override
    path = identify_report.write_toml(tmp_path / "object.toml", out)
    text = open(model.scenario.source).read()
    pasted = tmp_path / "pasted.toml"
    pasted.write_text(text[:text.index("[object]")] + path.read_text() + "\n" + text[text.index("[sim]"):])
    sc = pycoop.load_scenario(str(pasted))
    cons = out["object"]["consistent"]
    assert sc.object_mass == cons["mass"] and list(sc.object_com) == cons["com"]
    assert sc.sections["estimates"]["object_mass"] == cons["mass"]
    with pytest.raises(ValueError, match="which: expected 'theta' or 'consistent'"):
        identify_report.toml_fragment(out, "best")


def test_the_plotted_series_are_the_fit(logged):
    # log_fit.projected_torques: measured minus predicted has the fit's residual RMS per equation
    # (the same prepared samples; equal to round-off)
    model, log, _ = logged
    t, q, tau = log_fit.load_trajectory(log)
    fit = log_fit.fit_object(model, t, q, tau)
    times, measured, predicted = log_fit.projected_torques(model, fit.theta, t, q, tau)
    assert measured.shape == predicted.shape == (fit.samples, 6) and times.shape == (fit.samples,)
    assert times[0] == pytest.approx(0.3, abs=2e-3) and np.all(np.diff(times) > 0)
    np.testing.assert_allclose(np.sqrt(np.mean((measured - predicted) ** 2, axis=0)), fit.residual_rms, rtol=1e-9)
    with pytest.raises(ValueError, match="theta: expected the object's 10 finite parameters"):
        log_fit.projected_torques(model, np.full(10, np.nan), t, q, tau)
