"""A designed path makes the object identifiable (pycoop.excitation, pycoop identify --design).

On the two UR5s of tests/dual_ur5.py (the scenario of tests/test_log_fit.py: the box's COM at COM
off its frame, 12 s runs at 1 kHz, the scenario's own path the schema's default [trajectory]), the
design (differential evolution over the old keys, 3 generations of 28, seed 0; then its Fourier
coefficients, 1 generation of 36) is compared with the default path: its condition number, its
feasibility by the check ``pycoop simulate`` makes, and the object's parameters fitted (pycoop.log_fit.fit_object) from a 12 s run of each on our own plant with the
noise of tests/test_log_fit.py (0.5 % of each joint's RMS torque, 2¹⁸ encoder counts a turn).
"""
import json
import tomllib

import numpy as np
import pytest

import pycoop
from conftest import write_dual_ur5
from pycoop import excitation, log_fit
from pycoop.cli import main
from pycoop.desired_path import sample_path
from pycoop.feasibility import feasibility

COM = np.array([0.05, -0.03, 0.08])
EXTRA = f"com = {COM.tolist()}\n\n[sim]\nduration = 12.0\n"


@pytest.fixture(scope="module")
def designed(spatial_cache, tmp_path_factory):
    path, _, _, _ = write_dual_ur5(tmp_path_factory.mktemp("excitation"), extra=EXTRA)
    model = pycoop.Model(str(path))
    # a time limit far above the search's (about a minute alone): the result does not depend on load
    return model, excitation.design(model.scenario, model, maxiter=3, popsize=4, seed=0, time_limit=1800.0,
                                    family="keys")


def _errors(model, scenario_path):
    """(mass relative error, COM error m, inertia error / its largest entry) of a noisy 12 s run."""
    import dual_ur5
    run = pycoop.simulate(str(scenario_path))
    assert run.t[-1] == pytest.approx(12.0, abs=2e-3)
    rng = np.random.default_rng(7)
    tau = run.tau + 0.005 * np.sqrt(np.mean(run.tau ** 2, axis=0)) * rng.normal(size=run.tau.shape)
    resolution = 2 * np.pi / 2 ** 18
    q = np.round(run.q[:, :6] / resolution) * resolution
    mass, com, inertia = log_fit.fit_object(model, run.t, q, tau).physical()
    truth = dual_ur5.OBJECT_INERTIA
    return (abs(mass - dual_ur5.OBJECT_MASS) / dual_ur5.OBJECT_MASS, float(np.max(np.abs(com - COM))),
            float(np.max(np.abs(inertia - truth)) / np.max(np.abs(truth))))


def test_the_designed_path_is_better_conditioned_and_feasible(designed):
    # measured: 5.17 against the default path's 5.81 (the base regressor of the whole chain: 636
    # against 1110); the designed keys within their bounds, the harmonics distinct integers
    model, found = designed
    assert found.condition < 0.95 * found.default_condition, (found.condition, found.default_condition)
    tr = found.trajectory
    for key, value in (("radius", tr["radius"]), ("height", tr["height"]), ("period", tr["period"]),
                       *((f"amplitude_{a}", v) for a, v in zip("xyz", tr["amplitude"]))):
        low, high = excitation.BOUNDS[key]
        assert low <= value <= high, (key, value)
    assert len(set(tr["harmonics"])) == 3 and set(tr["harmonics"]) <= set(map(float, excitation.HARMONICS))
    # the check pycoop simulate makes, run afresh on the designed scenario
    scenario = model.scenario.with_overrides(found.overrides())
    assert feasibility(scenario).ok
    assert found.feasibility.ok
    # its condition number recomputed from the overridden scenario's own model
    again, _ = excitation.conditioning(pycoop.Model(scenario))
    assert again == pytest.approx(found.condition, rel=1e-12)


@pytest.fixture(scope="module")
def fourier(designed):
    """The Fourier coefficients designed on top of the keys' design (1 generation of 36, seed 0)."""
    model, keys = designed
    scenario = model.scenario.with_overrides(keys.overrides())
    return scenario, excitation.design(scenario, pycoop.Model(scenario, library=model.library), maxiter=1,
                                       popsize=1, seed=0, time_limit=1800.0, family="fourier")


@pytest.fixture(scope="module")
def accuracy(designed, fourier, tmp_path_factory):
    """{path: (mass, COM, inertia errors)} of noisy 12 s runs of the scenario file with each
    designed ``[trajectory]`` fragment appended (default: none)."""
    out = {}
    for name, found in (("default", None), ("keys", designed[1]), ("fourier", fourier[1])):
        fragment = "" if found is None else found.toml()
        path, _, _, _ = write_dual_ur5(tmp_path_factory.mktemp(name), extra=EXTRA + "\n" + fragment)
        model = pycoop.Model(str(path))
        if found is not None:
            assert tomllib.loads(fragment)["trajectory"] == found.trajectory
            assert {k: model.scenario.sections["trajectory"][k] for k in ("period", "fourier")} == {
                "period": found.trajectory["period"], "fourier": tuple(found.trajectory["fourier"])}
        out[name] = _errors(model, path)
    return out


def test_the_designed_path_identifies_the_inertia_better(accuracy):
    # the TOML fragment, appended to the scenario file, runs in the simulator and the C controller;
    # measured: default path mass 6.7e-5, COM 6.0e-5 m, inertia 3.3 % of its largest entry; designed
    # mass 1.5e-4, COM 5.4e-5 m, inertia 0.47 %. Both within the bounds (1 %, 2 mm, 5 %).
    default, design = accuracy["default"], accuracy["keys"]
    for errors in (default, design):
        assert errors[0] <= 1e-2 and errors[1] <= 2e-3 and errors[2] <= 5e-2, errors
    assert design[2] < 0.5 * default[2], (design, default)


def test_the_fourier_path_is_better_conditioned_than_the_keys_design(designed, fourier):
    # measured: 4.84 against the keys' design's 5.17 and the default path's 5.81 (the chain's base
    # regressor: 319, 636, 1110); the other keys the keys' design's, the coefficients within bounds
    _, keys = designed
    scenario, found = fourier
    assert found.default_condition == pytest.approx(keys.condition, rel=1e-12)
    assert found.condition < 0.97 * keys.condition < 0.97 * keys.default_condition, (found.condition, keys.condition)
    assert {k: v for k, v in found.trajectory.items() if k != "fourier"} == {
        k: v for k, v in keys.trajectory.items() if k != "fourier"}
    bound = np.repeat([excitation.FOURIER_BOUNDS["position"], excitation.FOURIER_BOUNDS["rotation"]], 18)
    assert np.all(np.abs(found.trajectory["fourier"]) <= bound) and np.any(found.trajectory["fourier"])
    designed_scenario = scenario.with_overrides(found.overrides())
    assert feasibility(designed_scenario).ok and found.feasibility.ok
    again, _ = excitation.conditioning(pycoop.Model(designed_scenario))
    assert again == pytest.approx(found.condition, rel=1e-12)


def test_the_fourier_path_identifies_the_object(accuracy):
    # measured: see docs/identify.md's table; within the bounds (1 %, 2 mm, 5 %) and the
    # inertia better than along the default path
    errors = accuracy["fourier"]
    assert errors[0] <= 1e-2 and errors[1] <= 2e-3 and errors[2] <= 5e-2, errors
    assert errors[2] < 0.5 * accuracy["default"][2], (errors, accuracy["default"])


def test_a_path_without_rotation_does_not_show_the_inertia(designed):
    # with the orientation held the object's inertia never enters the motion: its projected columns
    # are round-off, which fit_object refuses (rank < 10), and so does the objective (scaled to unit
    # norm they alone would look well conditioned: 25)
    model, _ = designed
    held = pycoop.Model(model.scenario.with_overrides({"trajectory.amplitude": [0.0, 0.0, 0.0]}),
                        library=model.library)
    cond, _ = excitation.conditioning(held)
    assert cond == np.inf
    path = sample_path(held, np.arange(0.0, 12.0, 0.05))
    singular = np.linalg.svd(log_fit.object_regressor(held, path.q_a, path.dq_a, path.ddq_a), compute_uv=False)
    assert singular[-1] < log_fit.EXCITATION_RTOL * singular[0]
    # the default path's are well apart (measured 1e-2 of the largest): it is finite there
    assert np.isfinite(excitation.conditioning(model)[0])


def test_cli_design_writes_a_fragment(designed, tmp_path, capsys):
    model, _ = designed
    scenario, _, _, _ = write_dual_ur5(tmp_path, extra=EXTRA)
    out = tmp_path / "trajectory.toml"
    # a small search (1 generation of 7): the command's contract, not the design's quality
    assert main(["identify", "--design", str(scenario), "--family", "keys", "--maxiter", "1", "--popsize", "1",
                 "--out", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["verdict"] == "feasible" and data["condition"] <= data["default_condition"]
    assert tomllib.loads(out.read_text())["trajectory"] == data["trajectory"]
    assert data["trajectory"]["fourier"] == [0.0] * 36
    # the Fourier coefficients, cut short by its time limit (the candidates after it are refused, the
    # best before it kept)
    assert main(["identify", "--design", str(scenario), "--family", "fourier", "--maxiter", "1", "--popsize", "1",
                 "--time-limit", "5"]) == 0
    text = capsys.readouterr().out
    assert "condition number of the projected object regressor" in text and "[trajectory]" in text
    assert tomllib.loads(text[text.index("[trajectory]\n"):text.index("condition number of the projected object")]
                         )["trajectory"]["harmonics"] == [1.0, 2.0, 3.0]


def test_cli_design_errors_are_clear(tmp_path, capsys):
    assert main(["identify", "--design", "--base", "dual-ur5"]) == 2
    assert "--base, --design: give one of them" in capsys.readouterr().err
    assert main(["identify", "--design", "dual-ur5", "--scenario", "dual-ur5"]) == 2
    assert "--scenario: with --design the scenario is the positional argument" in capsys.readouterr().err
    assert main(["identify", "--design", "dual-ur5", "--out", str(tmp_path / "no" / "t.toml")]) == 2
    assert "--out" in capsys.readouterr().err
    assert main(["identify", "--design", "dual-ur5", "--maxiter", "0"]) == 2
    assert "--maxiter: expected a positive integer, got 0" in capsys.readouterr().err
    assert main(["identify", "--design", "seed"]) == 2       # a planar scenario has no SE(3) path
    assert "pycoop identify --design: needs a spatial scenario" in capsys.readouterr().err
    with pytest.raises(ValueError, match="harmonics: expected at least three distinct positive integers"):
        excitation.design(None, harmonics=(1, 1, 2))
    with pytest.raises(ValueError, match="family: expected one of fourier, keys, got 'rpy'"):
        excitation.design(None, family="rpy")
    with pytest.raises(SystemExit):
        main(["identify", "--design", "dual-ur5", "--family", "rpy"])
    assert "--family: invalid choice: 'rpy'" in capsys.readouterr().err
