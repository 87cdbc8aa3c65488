"""Work–precision of ``pycoop bench`` (pycoop.benchmarks.work_precision): our RK4's order and closure, MuJoCo's
welds and torque replay, the JSON section, the table and the plot, on the planar seed.

References: RK4's global error is O(h⁴), 16× per halving of the step (allowed 8×–32×), against
our own plant at 0.05 ms, whose own error is bounded by halving its step once more; the planar
closure is closed-form (its residual is round-off); MuJoCo's soft welds open more with its default
solref (0.02 s) than with stiff ones (time constant 2 Δt, solimp 0.9999): measured by hand in 50 ms
of the spatial free fall, 0.1 mm against 0.002 mm.
"""
import json
import math

import numpy as np
import pytest

import pycoop
from pycoop.benchmarks import work_precision as wp


@pytest.fixture(scope="module")
def seed():
    return pycoop.load_scenario("seed")


def _short(seed, seconds):
    """The seed's two motions cut to ``seconds``."""
    return wp.motions(seed, free_fall_seconds=seconds, torque_seconds=seconds)


@pytest.mark.parametrize("name", ["free_fall", "torque"])
def test_our_rk4_converges_at_fourth_order_with_the_chain_closed(seed, name):
    # the bench's motions (0.2 s of free fall, 0.5 s of torque profile): shorter ones put the
    # 0.5 ms error at round-off
    motion = wp.motions(seed)[name]
    ref = wp.plant_run(seed, motion, wp.REFERENCE_STEP)
    half = wp.plant_run(seed, motion, wp.REFERENCE_STEP / 2)
    assert np.max(np.abs(ref["q_a"] - ref["q_a"][0])) > 0.2  # it moves (measured 0.58 and 0.23 rad)
    errors, worst_closure = [], 0.0
    for step in (5e-4, 1e-3, 2e-3):
        run = wp.plant_run(seed, motion, step)
        np.testing.assert_array_equal(run["t"], ref["t"])
        errors.append(float(np.max(np.abs(run["q_a"] - ref["q_a"]))))
        worst_closure = max(worst_closure, float(np.max(run["closure"])))
    ratios = [coarse / fine for fine, coarse in zip(errors, errors[1:])]
    assert all(8.0 <= r <= 32.0 for r in ratios), (errors, ratios)  # measured 15.8-16.0
    # the reference's own error (its halving; measured 2e-14, round-off of 1e4 steps) is far below
    # the smallest error it measures (measured 2e-12 and 4e-13 at 0.5 ms)
    assert np.max(np.abs(half["q_a"] - ref["q_a"])) <= min(1e-13, 0.1 * errors[0]), errors
    assert worst_closure < 1e-10
    assert ref["health"] > 0.5  # away from singular configurations (|det J| measures; singular at 1e-6)


def test_steps_that_do_not_divide_the_checkpoint_are_refused(seed):
    motion = _short(seed, 0.02)["free_fall"]
    with pytest.raises(ValueError, match=r"step: expected a positive step dividing 0.01 s, got 0.003 s"):
        wp.plant_run(seed, motion, 3e-3)
    with pytest.raises(ValueError, match=r"weld: expected 'default' or 'stiff', got 'soft'"):
        wp.weld_settings("soft", 1e-3)


def test_torque_motion_holds_gravity_and_drives_both_arms(seed):
    # the seed has no gravity: its free fall is under (0, -9.81) and its torque profile holds G = 0;
    # the torque is the same sinusoid on both arms' joints
    m = wp.motions(seed)
    assert m["free_fall"].gravity == (0.0, -9.81) and m["torque"].gravity is None
    tau = m["torque"].torque([0.0, 0.125])
    np.testing.assert_allclose(tau[0], 0.0, rtol=0, atol=0)
    np.testing.assert_allclose(tau[1], [20.0, 10.0, 5.0, 20.0, 10.0, 5.0], rtol=1e-15, atol=0)


@pytest.fixture(scope="module")
def mujoco_runs(seed):
    pytest.importorskip("mujoco")
    motion = _short(seed, 0.05)["free_fall"]
    out = {}
    for integrator in wp.MUJOCO_INTEGRATORS:
        for dt in wp.MUJOCO_STEPS:
            for weld in ("default", "stiff"):
                run = wp.mujoco_run(wp.mujoco_model(seed, motion, integrator, dt, weld), motion)
                out[integrator, dt, weld] = float(np.max(run["weld"][:, 0]))
    return out


def test_mujoco_default_welds_open_more_than_stiff_ones(mujoco_runs):
    for integrator in wp.MUJOCO_INTEGRATORS:
        for dt in wp.MUJOCO_STEPS:
            default, stiff = mujoco_runs[integrator, dt, "default"], mujoco_runs[integrator, dt, "stiff"]
            assert default > 2.0 * stiff, (integrator, dt, default, stiff)
        # at 0.1 ms the stiff welds close to a few nm, the default ones open by ~0.1 mm
        assert mujoco_runs[integrator, 1e-4, "default"] > 100.0 * mujoco_runs[integrator, 1e-4, "stiff"]


def test_mujoco_replays_the_same_torques_on_the_same_joints(seed):
    # MuJoCo's RK4 at 0.1 ms with stiff welds follows our reference along the torque profile to
    # 1e-6 rad (measured 1.6e-8 rad over 0.5 s) while the chain moves 0.02 rad in 0.1 s: a wrong
    # sign, joint or arm would show as an error of the size of the motion
    pytest.importorskip("mujoco")
    motion = _short(seed, 0.1)["torque"]
    ref = wp.plant_run(seed, motion, wp.REFERENCE_STEP)
    run = wp.mujoco_run(wp.mujoco_model(seed, motion, "RK4", 1e-4, "stiff"), motion)
    np.testing.assert_allclose(run["t"], ref["t"], rtol=0, atol=1e-12)
    assert np.max(np.abs(run["q_a"] - ref["q_a"])) < 1e-6
    assert np.max(np.abs(ref["q_a"] - ref["q_a"][0])) > 1e-2


@pytest.fixture(scope="module")
def section():
    pytest.importorskip("mujoco")
    return wp.bench_section(repeats=1, spatial=False)


def test_bench_section_has_every_row_and_key(section):
    json.dumps(section)  # JSON-ready
    rows = section["rows"]
    keys = {"model", "motion", "method", "integrator", "dt_s", "weld", "joint_error_rad", "closure_error_m",
            "closure_error_rad", "cost_s_per_s"}
    for row in rows:
        assert set(row) >= keys, row
        assert math.isfinite(row["cost_s_per_s"]) and row["cost_s_per_s"] > 0
        assert math.isfinite(row["joint_error_rad"]) and row["joint_error_rad"] >= 0
    seen = {(r["motion"], r["method"], r["dt_s"], r["weld"]) for r in rows}
    expected = {(m, "pycoop RK4", dt, "rigid") for m in ("free_fall", "torque") for dt in wp.OUR_STEPS}
    expected |= {(m, f"MuJoCo {i}", dt, w) for m in ("free_fall", "torque") for i in wp.MUJOCO_INTEGRATORS
                 for dt in wp.MUJOCO_STEPS for w in ("default", "stiff")}
    assert seen == expected and len(rows) == len(expected)
    for row in rows:
        if row["method"] == "pycoop RK4":
            assert row["closure_error_m"] < 1e-10 and row["closure_error_rad"] < 1e-10
    motions = section["planar"]["motions"]
    assert set(motions) == {"free_fall", "torque"}
    for m in motions.values():
        assert m["reference_halving_rad"] < 1e-12 and m["min_health"] > 0.5


def test_cli_prints_the_table_and_writes_the_plot(section, tmp_path, monkeypatch, capsys):
    import pycoop.benchmarks.run
    from pycoop.benchmarks.report import print_work_precision
    from pycoop.cli import main
    monkeypatch.setattr(pycoop.benchmarks.run, "run_benchmarks", lambda repeats, spatial=True: {"work_precision": section})
    assert main(["bench", "--json", "--no-spatial", "--plot", str(tmp_path / "plots")]) == 0
    out = capsys.readouterr()
    assert json.loads(out.out)["work_precision"]["rows"] == section["rows"]
    png = tmp_path / "plots" / "work_precision.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    assert str(png) in out.err
    print_work_precision(section)
    lines = capsys.readouterr().out.splitlines()
    table = [line for line in lines if line.startswith("| planar |")]
    assert len(table) == len(section["rows"])
    assert "| planar | free fall | pycoop RK4 | 0.5 | rigid |" in lines[lines.index(table[0])]


def test_plot_refuses_what_is_not_the_section(tmp_path):
    from pycoop.benchmarks.work_precision_plot import plot_work_precision
    with pytest.raises(ValueError, match=r"section: expected the work_precision key of pycoop bench"):
        plot_work_precision({"rows": []}, tmp_path)
