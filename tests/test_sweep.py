"""Sweeps: determinism across executors, resumability, the simulated stability boundary against
the sampled-data delay analysis, axis validation before any work, failed points, plots, CLI."""
import csv
import json
import math

import numpy as np
import pytest

import pycoop
from pycoop import sweep as sweep_mod
from pycoop.delay import sampled_data_delay_margin
from pycoop.sweep import SweepAxisError, SweepResult, sweep

SHORT = {"sim.duration": 0.3}
GRID = {"control.kp": (0.2, 0.95, 3)}
PERTURB = {"object.mass": "20%", "estimates.object_mass": "±2.0"}

# the boundary experiment: k_i = 100 /s puts the sampled-data margin at 7..17 periods of 1 ms
BOUNDARY_SET = {"control.ki": 100.0, "sim.duration": 1.5, "sim.max_force": 1000.0}
BOUNDARY_GRID = {"control.kp": (0.1, 0.9, 5), "control.force_delay": (0.0, 0.03, 31)}


def _key(table):
    """Rows with NaN made comparable."""
    return [tuple(None if isinstance(v, float) and math.isnan(v) else v for v in row) for row in table]


@pytest.fixture(scope="module")
def perturbed_1(tmp_path_factory):
    out = tmp_path_factory.mktemp("perturbed_1")
    return sweep("seed", grid=GRID, perturb=PERTURB, samples=3, seed=7, overrides=SHORT, workers=1,
                 out=out, progress=False)


@pytest.fixture(scope="module")
def boundary(tmp_path_factory):
    out = tmp_path_factory.mktemp("boundary")
    return sweep("seed", grid=BOUNDARY_GRID, overrides=BOUNDARY_SET, workers=2, out=out, progress=False)


def test_perturbed_values_follow_seed_and_index(perturbed_1):
    res = perturbed_1
    assert len(res.rows) == 9 and [r["index"] for r in res.rows] == list(range(9))
    assert res.summary["points"]["finished"] == 9 and res.summary["status"] == "complete"
    mass = res.column("object.mass")
    est = res.column("estimates.object_mass")
    assert np.all((16.0 <= mass) & (mass <= 24.0)) and np.all((8.0 <= est) & (est <= 12.0))
    assert len(set(mass)) == 9  # a fresh draw per point
    # point i's draws depend on (seed, i) only
    u = np.random.default_rng([7, 4]).random(2)
    assert mass[4] == pytest.approx(16.0 + 8.0 * u[0], rel=0, abs=1e-12)
    assert est[4] == pytest.approx(8.0 + 4.0 * u[1], rel=0, abs=1e-12)
    # the grid: 3 samples per kp value
    assert list(res.column("control.kp")) == [0.2] * 3 + [0.575] * 3 + [0.95] * 3
    assert np.all(np.isfinite(res.column("final_object_m_kg")))


def test_same_table_with_1_and_2_workers_and_dask(perturbed_1, tmp_path):
    ref = _key(perturbed_1.table())
    two = sweep("seed", grid=GRID, perturb=PERTURB, samples=3, seed=7, overrides=SHORT, workers=2,
                out=tmp_path / "two", progress=False)
    assert _key(two.table()) == ref
    # the files too: the CSV read back equals the in-memory table, sorted by index
    assert _key(SweepResult.load(tmp_path / "two").table()) == ref
    assert _key(SweepResult.load(perturbed_1.out / "results.csv").table()) == ref
    pytest.importorskip("distributed")
    dask = sweep("seed", grid=GRID, perturb=PERTURB, samples=3, seed=7, overrides=SHORT, workers=2,
                 scheduler="local", out=tmp_path / "dask", progress=False)
    assert _key(dask.table()) == ref
    # wall times are excluded from the comparison, and are there
    assert all(r["wall_time_s"] > 0 for r in dask.rows)
    other = sweep("seed", grid=GRID, perturb=PERTURB, samples=3, seed=8, overrides=SHORT, workers=1,
                  progress=False)
    assert _key(other.table()) != ref


def test_interrupted_sweep_resumes_without_recomputing(tmp_path):
    kw = dict(grid={"control.kp": (0.2, 0.8, 4), "control.force_delay": (0.0, 0.002, 2)}, overrides=SHORT,
              workers=1, out=tmp_path / "run", progress=False)
    first = sweep("seed", max_points=5, **kw)  # "interrupted" after 5 of 8 points
    assert first.computed == 5 and first.summary["status"] == "incomplete"
    # an interruption mid-write: drop the last finished row and leave a torn line
    path = tmp_path / "run" / "results.csv"
    lines = path.read_text().splitlines(keepends=True)
    assert len(lines) == 1 + 5
    path.write_text("".join(lines[:-1]) + lines[-1][: len(lines[-1]) // 2])
    second = sweep("seed", **kw)
    assert second.skipped == 4 and second.computed == 4
    assert second.summary["points"] == {**second.summary["points"], "total": 8, "finished": 8,
                                        "computed_this_run": 4, "skipped_finished": 4}
    fresh = sweep("seed", **{**kw, "out": tmp_path / "fresh"})
    assert _key(second.table()) == _key(fresh.table())
    with open(path, newline="") as fh:
        assert [int(r["index"]) for r in csv.DictReader(fh)] == list(range(8))
    third = sweep("seed", **kw)  # nothing left to do
    assert third.computed == 0 and third.skipped == 8
    # a different sweep into the same directory is refused
    with pytest.raises(ValueError, match="different sweep"):
        sweep("seed", **{**kw, "overrides": {"sim.duration": 0.2}})


def _simulated_margin(res, kp):
    """Largest force_delay index below the first unstable one, for one kp column."""
    rows = sorted((r for r in res.rows if r["control.kp"] == kp), key=lambda r: r["control.force_delay"])
    flags = sweep_mod.unstable(rows)
    first = int(np.argmax(flags)) if flags.any() else len(rows)
    # the stable region is one interval: every larger delay is unstable too
    assert flags[first:].all(), (kp, flags)
    return first - 1


def test_stability_boundary_matches_sampled_data_prediction(boundary):
    """Criterion: unstable = diverged (|f| > sim.max_force = 1000 N within 1.5 s) or the largest
    force error in the last simulated second (the error grows); one cell = 1 ms = 1 period."""
    res = boundary
    assert res.summary["points"]["errors"] == 0
    h = 1e-3
    kps = [a for a in res.axes if a["key"] == "control.kp"][0]["values"]
    report = []
    for kp in kps:
        sim = _simulated_margin(res, kp)
        pred = sampled_data_delay_margin(kp, 100.0, h)
        report.append((kp, sim, pred))
        assert abs(sim - pred) <= 1, report
    # the prediction is not trivial here: it varies across the kp axis (7 .. 17 periods)
    assert len({p for _, _, p in report}) >= 3
    assert res.summary["points"]["diverged"] > 0


def test_bad_axes_fail_before_any_work(tmp_path, monkeypatch):
    def no_work(*a, **k):
        raise AssertionError("a point was simulated")
    from pycoop.sweep import runner
    monkeypatch.setattr(runner, "run_point", no_work)
    cases = [
        (dict(grid={"control.kpp": (0, 1, 3)}), "control.kpp"),
        (dict(grid={"nosection.kp": (0, 1, 3)}), "nosection.kp"),
        (dict(grid={"control.kp": (0.1, 0.9, 0)}), "control.kp.*empty"),
        (dict(grid={"control.kp": (0.1, 0.9, 2.5)}), "control.kp.*whole number"),
        (dict(grid={"control.kp": "0.1:0.9"}), "control.kp"),
        (dict(grid={"control.kp": (-0.5, 0.9, 3)}), "control.kp.*rejects -0.5"),
        (dict(grid={"control.force_delay": (0.0, 100.0, 3)}), "control.force_delay.*rejects 100"),
        (dict(grid={"sim.substeps": (1, 2, 3)}), "sim.substeps.*integers"),
        (dict(grid={"world.gravity": (0, 1, 3)}), "world.gravity.*scalar"),
        (dict(grid={"control.kp": [0.1, float("nan")]}), "control.kp.*finite"),
        (dict(perturb={"object.mass": "20%"}), "object.mass.*samples"),
        (dict(perturb={"object.mass": "150%"}, samples=2), "object.mass.*rejects"),
        (dict(perturb={"object.mass": "20"}, samples=2), "object.mass"),
        (dict(perturb={"object.mass": "±0"}, samples=2), "object.mass.*empty"),
        (dict(grid={"control.kp": (0.1, 0.9, 3)}, perturb={"control.kp": "5%"}, samples=2), "control.kp.*both"),
        (dict(grid={"trajectory.radius": (0.1, 3.0, 3)}), "trajectory.radius.*rejects 3.0"),
    ]
    for kw, pattern in cases:
        with pytest.raises(SweepAxisError, match=pattern):
            sweep("seed", out=tmp_path / "never", workers=1, progress=False, **kw)
        assert not (tmp_path / "never").exists()
    from pycoop.cli import main
    code = main(["sweep", "seed", "--out", str(tmp_path / "never"), "--grid", "control.kp=0.1:0.9:0"])
    assert code == 2 and not (tmp_path / "never").exists()
    code = main(["sweep", "seed", "--out", str(tmp_path / "never"), "--perturb", "object.mas=20%",
                 "--samples", "3"])
    assert code == 2


def test_a_failing_point_is_recorded_and_the_sweep_goes_on(monkeypatch, tmp_path):
    from pycoop import simulation
    real = simulation.simulate

    def flaky(scenario, *a, **k):
        if scenario.sections["control"]["kp"] == 0.5:
            raise pycoop.SingularConfigurationError("sin q2 of arm a is 1e-9 (below 1e-6)")
        return real(scenario, *a, **k)
    monkeypatch.setattr(simulation, "simulate", flaky)
    res = sweep("seed", grid={"control.kp": (0.3, 0.7, 3)}, overrides={"sim.duration": 0.1}, workers=1,
                out=tmp_path / "f", progress=False)
    err = res.column("error")
    assert err[0] == "" and err[2] == "" and err[1].startswith("SingularConfigurationError: sin q2")
    assert res.summary["points"]["errors"] == 1 and res.summary["points"]["finished"] == 3
    assert math.isnan(res.rows[1]["max_force_error_N"])
    back = SweepResult.load(tmp_path / "f")
    assert back.rows[1]["error"] == err[1]


def test_plots(boundary, perturbed_1, tmp_path):
    from matplotlib.figure import Figure

    from pycoop.sweep import plots as sweep_plots
    fig = sweep_plots.stability_map(boundary, tmp_path / "map.png")
    assert isinstance(fig, Figure) and (tmp_path / "map.png").stat().st_size > 10_000
    ax = fig.axes[0]
    assert "ms" in ax.get_ylabel() and "k_p" in ax.get_xlabel()
    assert any("sampled-data" in line.get_label() for line in ax.get_lines())
    fig = sweep_plots.stability_map(boundary.out / "results.csv", tmp_path / "map_err.png", color="force_error")
    assert (tmp_path / "map_err.png").exists()
    fig = sweep_plots.error_distribution(perturbed_1, tmp_path / "errors.png")
    # top row: position error and the force error per channel (f_x, f_y in N, m_z in N m); bottom: one per perturbation
    assert (tmp_path / "errors.png").exists() and len(fig.axes) == 6
    assert "mrad" in fig.axes[0].get_xlabel()
    assert [ax.get_xlabel()[-5:] for ax in fig.axes[1:4]] == ["x (N)", "y (N)", "(N m)"]
    with pytest.raises(ValueError, match="2 grid axes"):
        sweep_plots.stability_map(perturbed_1, tmp_path / "nope.png")


def test_cli(tmp_path, capsys):
    from pycoop.cli import main
    out = tmp_path / "cli"
    code = main(["sweep", "seed", "--out", str(out), "--grid", "control.kp=0.3:0.6:2",
                 "--grid", "control.force_delay=0:0.002:2", "--perturb", "object.mass=10%", "--samples", "2",
                 "--seed", "3", "--set", "sim.duration=0.2", "--workers", "1", "--plot", "--no-progress"])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["points"]["total"] == 8 and summary["seed"] == 3
    assert summary["overrides"] == {"sim.duration": 0.2}
    assert (out / "stability_map.png").exists() and (out / "error_distribution.png").exists()
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    assert header[:4] == ["index", "control.kp", "control.force_delay", "object.mass"]
    assert "wrote" in capsys.readouterr().out
