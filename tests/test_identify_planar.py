"""The planar object's m and I from a log on the seed, the arms known (pycoop.log_fit).

Data: the seed's closed loop on our own plant (12 s at 1 kHz) with two changes, so that the log can
show the object: no disturbance (the seed's 2 N m of unmodelled joint and object torques are not in
the model the fit inverts: with them the mass comes out 46 % high) and the object turning by ±0.3 rad
along the path (the seed's keeps its orientation, so its I is shown only by a direction 1.7e-3 as
excited as the mass's, and the fit returns noise). Sensors: 0.5 % of each joint's RMS torque as white
noise and 18-bit encoders (2π/2¹⁸ rad), seeded. Truth: the seed's [object] (20 kg, 5 kg m²).
Acceptance bounds: mass within 1 %, I within 5 %; the planar object has no COM parameter (its frame
is at its COM).
"""
import numpy as np
import pytest

import pycoop
from pycoop import log_fit
from pycoop.scenario_file import write_scenario

OVERRIDES = {"disturbance.arm_offset": [0.0] * 3, "disturbance.arm_amplitude": [0.0] * 3,
             "disturbance.object_offset": [0.0] * 3, "disturbance.object_amplitude": [0.0] * 3,
             "trajectory.orientation_amplitude": 0.3}


@pytest.fixture(scope="module")
def seed_log():
    model = pycoop.Model(pycoop.load_scenario("seed").with_overrides(OVERRIDES))
    run = pycoop.simulate(model.scenario)
    assert not run.diverged
    return model, run


def test_a_planar_log_gives_the_object(seed_log):
    model, run = seed_log
    truth = model.theta()[log_fit.object_columns(model)]
    assert truth.tolist() == [model.scenario.object_mass, model.scenario.object_inertia]
    # clean: measured m 3.9e-5, I 5.6e-5 relative (the filter and the differences)
    clean = log_fit.fit_object(model, run.t, run.q[:, :3], run.tau)
    np.testing.assert_allclose(clean.theta, truth, rtol=1e-3)
    # noisy: measured m 1.8e-4, I 4.7e-4 relative
    rng = np.random.default_rng(7)
    tau = run.tau + 0.005 * np.sqrt(np.mean(run.tau ** 2, axis=0)) * rng.normal(size=run.tau.shape)
    resolution = 2 * np.pi / 2 ** 18
    noisy = log_fit.fit_object(model, run.t, np.round(run.q[:, :3] / resolution) * resolution, tau)
    for estimate in (noisy.theta, noisy.consistent):
        assert abs(estimate[0] - truth[0]) <= 1e-2 * truth[0] and abs(estimate[1] - truth[1]) <= 5e-2 * truth[1]
    assert np.all(np.abs(noisy.theta - truth) <= 5 * noisy.sigma), (noisy.theta - truth) / noisy.sigma
    # the spatial object's (mass, COM, inertia) view is refused with the reason
    with pytest.raises(ValueError, match="physical: the spatial object's mass, COM and inertia"):
        noisy.physical()
    got, rms = log_fit.validate(model, noisy.theta, run.t, run.q[:, :3], run.tau)
    assert np.all(got <= 0.05 * rms)
    with pytest.raises(ValueError, match="theta: expected the object's 2 finite parameters"):
        log_fit.validate(model, np.zeros(10), run.t, run.q[:, :3], run.tau)


def test_the_command_on_a_planar_log(seed_log, tmp_path, capsys):
    # the JSON, report and TOML of a planar fit: mass and one inertia, no COM; the fragment applied
    # to the seed gives the identified object as plant and start
    import json
    import tomllib
    from pycoop.cli import main
    model, run = seed_log
    log, fragment = tmp_path / "trajectory.npz", tmp_path / "object.toml"
    np.savez(log, t=run.t, q=run.q, tau=run.tau)
    scenario = tmp_path / "seed.toml"
    write_scenario(model.scenario, scenario)
    assert main(["identify", str(log), "--scenario", str(scenario), "--json", "--report", str(tmp_path / "report"),
                 "--toml", str(fragment)]) == 0
    out = json.loads(capsys.readouterr().out)
    obj = out["object"]
    assert "com" not in obj and set(obj["sigma"]) == {"mass", "inertia"}
    assert obj["mass"] == pytest.approx(model.scenario.object_mass, rel=1e-3)
    assert obj["inertia"] == pytest.approx(model.scenario.object_inertia, rel=1e-3)
    # the seed's base parameters (10, docs/identify.md) at the identified object
    assert out["base_rank"] == {"rank": 10, "parameters": 20} and len(out["base_parameters"]) == 10
    rows = (tmp_path / "report" / "estimates.csv").read_text().splitlines()
    assert [r.split(",")[0] for r in rows] == ["quantity", "mass", "inertia"]
    tables = tomllib.loads(fragment.read_text())
    flat = {f"{s}.{k}": v for s, table in tables.items() for k, v in table.items()}
    assert set(flat) == {"object.mass", "object.inertia", "estimates.object_mass", "estimates.object_inertia"}
    sc = pycoop.load_scenario("seed").with_overrides(flat)
    assert (sc.object_mass, sc.object_inertia) == (obj["consistent"]["mass"], obj["consistent"]["inertia"])
    assert sc.sections["estimates"]["object_inertia"] == obj["consistent"]["inertia"]
    assert main(["identify", str(log), "--scenario", str(scenario)]) == 0
    assert "kg m², about the COM" in capsys.readouterr().out
