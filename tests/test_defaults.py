"""Defaults that suit the mechanism, ``pycoop check``, the warning before a run, divergence that
explains itself, units per channel, and what a new user tripped on.

Mechanisms are tests/scenarios/*.toml (each file says what it is; none is the seed): light,
heavy, a vertical plane with gravity, unequal arms, and the seed resized."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

import pycoop
from pycoop import defaults, diagnose, tuning
from pycoop.cli import main
from pycoop.errors import ScenarioError

HERE = Path(__file__).resolve().parent / "scenarios"
MECHANISMS = ["seed_resized", "vertical_light", "heavy", "unequal", "light"]
CHANNEL_KEYS = ("fx_N", "fy_N", "mz_Nm")


def scenario(name):
    return pycoop.load_scenario(HERE / f"{name}.toml")


def chatter(r, start):
    """Largest tick-to-tick torque change after ``start`` s, N m."""
    return float(np.max(np.abs(np.diff(r.tau, axis=0))[r.t[1:] >= start]))


# ---------------------------------------------------------------------------------------
# defaults derived from the mechanism
# ---------------------------------------------------------------------------------------
ZERO = [0.0, 0.0, 0.0]
NO_DISTURBANCE = {"disturbance.arm_offset": ZERO, "disturbance.arm_amplitude": ZERO,
                  "disturbance.object_offset": ZERO, "disturbance.object_amplitude": ZERO}


@pytest.mark.parametrize("disturbed", [False, True], ids=["undisturbed", "seed-disturbance"])
@pytest.mark.parametrize("name", MECHANISMS)
def test_mechanisms_run_to_the_end_with_default_settings(name, disturbed):
    # nothing but the mechanism (and, disturbed, the seed's disturbance, which the files state):
    # every gain is "auto"
    sc = scenario(name)
    assert set(defaults.auto_keys(sc)) == set(defaults.MOTION_KEYS)
    r = pycoop.simulate(sc, on_diverge="flag", overrides=None if disturbed else NO_DISTURBANCE)
    assert not r.diverged and r.t[-1] == pytest.approx(12.0)
    s = r.summary()
    early, late = r.t < 1.0, r.t >= 11.0
    # errors shrink: undisturbed by more than 10x (measured 25x to 250x); under the seed's 2.5 N m
    # disturbance the light arms keep a bounded error (measured 0.55x to 0.9x of the first second's
    # position error): the velocity feedback a 1 kHz loop can apply to them limits the rejection
    shrink = 0.95 if disturbed else 0.1
    assert np.max(np.abs(r.e_p[late])) < shrink * np.max(np.abs(r.e_p[early]))
    assert np.max(np.abs(r.e_f[late])) < 0.1 * np.max(np.abs(r.e_f[early]))
    assert all(s[f"final_force_error_{k}"] < 1.0 for k in CHANNEL_KEYS)             # < 1 N, 1 N m
    assert chatter(r, 11.0) < 0.05                                                    # N m per tick
    assert set(s["derived_gains"]) == set(defaults.MOTION_KEYS)
    assert s["control"]["gamma"] == s["derived_gains"]["control.gamma"]["value"]


def test_without_the_experiment_sections_there_is_no_disturbance():
    sc = scenario("light")
    raw = sc._raw()
    raw.pop("disturbance")
    from pycoop.scenario import _build
    bare = _build(raw, "bare", "bare.toml")
    d = bare.sections["disturbance"]
    assert d["arm_offset"] == d["arm_amplitude"] == d["object_offset"] == d["object_amplitude"] == (0.0,) * 3
    r = pycoop.simulate(bare, on_diverge="flag", overrides={"sim.duration": 6.0})
    assert not r.diverged and r.summary()["final_force_error"] < 1.0


def test_seed_states_its_values_and_derives_nothing():
    seed = pycoop.load_scenario("seed")
    assert defaults.auto_keys(seed) == ()
    c = seed.sections["control"]
    assert (c["gamma"], c["boundary_layer"], c["lambda_p"], c["adaptation_gain"]) == (50.0, 0.005, 10.0, 1.0e4)
    assert seed.sections["disturbance"]["arm_offset"] == (2.0, 2.0, 0.0)
    assert defaults.resolve(seed) is seed


def test_explicit_gains_are_kept_and_the_others_build_on_them():
    sc = scenario("heavy").with_overrides({"control.gamma": 100.0})
    derived = defaults.derive(sc)
    assert "control.gamma" not in derived.values
    assert defaults.resolve(sc).sections["control"]["gamma"] == 100.0
    full = defaults.derive(scenario("heavy"))
    # Λ_p is a quarter of the slowest velocity mode: a lower γ gives a lower Λ_p (heavy's γ is ~470)
    assert derived.values["control.lambda_p"] < full.values["control.lambda_p"]


def test_auto_is_refused_where_it_is_not_a_default():
    with pytest.raises(ScenarioError, match="control.kp"):
        pycoop.load_scenario("seed").with_overrides({"control.kp": "auto"})
    with pytest.raises(ScenarioError, match="'auto'"):          # the message shows the accepted form
        pycoop.load_scenario("seed").with_overrides({"control.gamma": "fast"})


# ---------------------------------------------------------------------------------------
# pycoop check and the warning of pycoop simulate
# ---------------------------------------------------------------------------------------
def test_check_cli_exit_codes_and_json(capsys):
    assert main(["check", str(HERE / "seed_resized.toml"), "--points", "6"]) == 0
    text = capsys.readouterr().out
    assert "gains derived from the mechanism" in text and "control.gamma = " in text
    assert main(["check", str(HERE / "seed_resized.toml"), "--points", "6", "--json",
                 *(f"--set={k}={v}" for k, v in tuning.SEED_GAINS.items())]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["motion_loop"]["verdict"] == "unstable" and report["derived_gains"] == {}
    assert main(["check", "seed", "--set", "control.kp=-1"]) == 2
    assert "control.kp" in capsys.readouterr().err
    assert main(["check", "no-such-scenario"]) == 2


def test_simulate_warns_before_a_run_it_expects_to_fail_and_explains_the_divergence(tmp_path, capsys):
    seed_gains = [f"--set={k}={v}" for k, v in tuning.SEED_GAINS.items()]
    code = main(["simulate", str(HERE / "vertical_light.toml"), "--out", str(tmp_path), *seed_gains,
                 "--set", "control.adapt=[]", "--set", "sim.duration=1"])
    err = capsys.readouterr().err
    assert code == 1
    warning = [line for line in err.splitlines() if line.startswith("warning: pycoop check recommends")]
    assert warning and "--set control.gamma=" in warning[0] and "--set control.boundary_layer=" in warning[0]
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["diverged"] and s["check"]["motion_loop"] == "unstable"
    div = s["divergence"]
    assert div["motion_loop"] == "unstable" and "control.gamma" in div["keys"]
    assert div["keys"]["control.gamma"] < 50.0                 # the check's value, inside the limit
    assert "Change control.gamma = " in err


def test_divergence_names_the_runaway_estimate():
    # as its user reported: with the seed's gains seed_resized diverges at 2.48 s, I_o running to ~950
    r = pycoop.simulate(scenario("seed_resized"), on_diverge="flag", overrides=tuning.SEED_GAINS)
    e = diagnose.explain(r)
    kinds = [p["kind"] for p in e["before"]]
    assert "estimate running away" in kinds and "torque chatter" in kinds
    assert any(p.get("name") == "object.I" for p in e["before"])
    # the cause is γ + δd/ε past its sampled-data limit: the keys are those,
    # not Γ, whose lowering changes nothing while the velocity feedback is past its limit
    assert e["motion_loop"] == "unstable" and set(e["keys"]) == {"control.gamma", "control.boundary_layer"}
    assert "past its sampled-data limit" in e["text"]
    assert [p["time_s"] for p in e["before"]] == sorted(p["time_s"] for p in e["before"])


def test_a_stable_run_has_no_precursors():
    r = pycoop.simulate("seed", overrides={"sim.duration": 3.0})
    assert diagnose.explain(r, check=False)["before"] == []


# ---------------------------------------------------------------------------------------
# units per channel; figures
# ---------------------------------------------------------------------------------------
def test_summary_and_cli_report_force_error_per_channel(tmp_path, capsys):
    assert main(["simulate", "seed", "--out", str(tmp_path), "--set", "sim.duration=2", "--no-check"]) == 0
    out = capsys.readouterr().out
    assert "fx " in out and " N m" in out
    s = json.loads((tmp_path / "summary.json").read_text())
    for which in ("max", "final"):
        values = [s[f"{which}_force_error_{k}"] for k in CHANNEL_KEYS]
        assert max(values) == pytest.approx(s[f"{which}_force_error"], rel=1e-12)


def test_figures_name_scenario_arm_and_mark_divergence():
    import matplotlib
    matplotlib.use("Agg")
    from pycoop import figures
    r = pycoop.simulate(scenario("vertical_light"), on_diverge="flag",
                        overrides={**tuning.SEED_GAINS, "control.adapt": [], "sim.duration": 1.0})
    assert r.diverged
    for fn in (figures.position_errors, figures.force_errors, figures.estimates):
        fig = fn(r)
        titles = " ".join(ax.get_title() for ax in fig.axes)
        assert "vertical_light" in titles and "DIVERGED" in titles
        assert all(any(np.allclose(line.get_xdata(), r.fail_time) for line in ax.get_lines()) for ax in fig.axes)
    fig = figures.position_errors(r)
    assert "arm a" in fig.axes[0].get_ylabel()
    fig = figures.force_errors(pycoop.simulate("seed", overrides={"sim.duration": 2.0}))
    assert len(fig.axes) == 2 and fig.axes[1].get_yscale() == "log"
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == ["f_x (N)", "f_y (N)", "m_z (N m)"]


# ---------------------------------------------------------------------------------------
# what a new user tripped on
# ---------------------------------------------------------------------------------------
def _with_base(arm, x):
    from pycoop.scenario import _build
    raw = pycoop.load_scenario("seed")._raw()
    raw["arms"][arm]["base"] = [x, 0.0, 0.0]
    return _build(raw, "far", "far.toml")


def test_unreachable_arm_a_is_blamed_on_arm_a():
    with pytest.raises(ScenarioError) as exc:
        pycoop.Model(_with_base(0, -3.0))
    msg = str(exc.value)
    assert "arm a cannot reach" in msg and "arms[0] (arm a) is out of reach" in msg and "arm b" not in msg
    with pytest.raises(ScenarioError, match=r"arms\[1\] \(arm b\) is out of reach"):
        pycoop.Model(_with_base(1, 3.0))


def test_set_takes_a_bare_comma_separated_list(tmp_path):
    from pycoop.cli.args import parse_set
    assert parse_set(["world.gravity=0,-9.81"]) == parse_set(["world.gravity=[0,-9.81]"]) == {
        "world.gravity": [0, -9.81]}
    assert main(["simulate", "seed", "--out", str(tmp_path), "--set", "world.gravity=0,-9.81",
                 "--set", "sim.duration=0.05", "--no-figures", "--no-check"]) == 0


def test_override_messages():
    sc = pycoop.load_scenario("seed").with_overrides({"sim.duration": 1.0}).with_overrides({"sim.duration": 2.0})
    assert sc.source.count("with overrides") == 1
    with pytest.raises(ScenarioError) as exc:
        pycoop.simulate("seed", period=3)
    msg = str(exc.value)
    assert "trajectory__period" in msg and "control__kp" not in msg


def test_short_sweep_is_not_all_unstable():
    # 1 s runs: the largest error in the last second would call every point unstable (that second
    # is the whole run); growth over the run tells the start transient (38 N at t = 0) from a
    # growing error. k_p = 1.2 is
    # unstable for any delay (docs/corrections.md, item 8); 0.3 and 0.6 are stable at 1 ms.
    from pycoop.sweep import sweep
    res = sweep("seed", grid={"control.kp": [0.3, 0.6, 1.2]}, workers=1, progress=False,
                overrides={"sim.duration": 1.0, "control.force_delay": 0.001, "sim.max_force": 1000.0})
    assert list(res.unstable()) == [False, False, True]
    assert all(r["force_error_growth"] < 0.1 for r in res.rows[:2])
    assert all(math.isfinite(r["final_force_error_fx_N"]) for r in res.rows)


def _fake_run(scenario, n_ticks=40, cause="", dq_last=None):
    """A SimResult-like record of a seed-sized run (n = 3) at rest, for the diagnosis' precursors."""
    from types import SimpleNamespace
    k = n_ticks
    dq = np.zeros((k, 3))
    if dq_last is not None:
        dq[-1] = dq_last
    return SimpleNamespace(t=np.arange(k) * 1e-3, e_p=np.zeros((k, 3)), q=np.zeros((k, 6)), dq=dq,
                           f=np.zeros((k, 3)), closure=np.zeros(k), tau=np.zeros((k, 6)),
                           theta_hat=np.zeros((k, 1)), theta_true=np.zeros(1), theta_names=("object.m",),
                           e_f=np.zeros((k, 3)), diverged=bool(cause), cause=cause,
                           fail_time=(k - 1) * 1e-3, scenario=scenario)


def test_divergence_names_the_arms_off_their_path_and_a_far_initial_estimate():
    """Reference: the record itself (arm a's joint 2 off by 0.5 rad from tick 10; an estimate 5x
    the seed's object mass)."""
    sc = pycoop.load_scenario("seed")
    heavy = sc.with_overrides({"estimates.object_mass": 5.0 * sc.object_mass})
    run = _fake_run(heavy)
    run.e_p[10:, 1] = 0.5
    out = diagnose.explain(run, check=False)
    (off,) = [p for p in out["before"] if p["kind"] == "off the path"]
    assert off["time_s"] == pytest.approx(0.010) and "joint 2" in off["detail"]
    assert "estimates.object_mass" in off["detail"] and "[estimates] object_mass" in out["text"]
    assert not [p for p in diagnose.explain(_fake_run(sc), check=False)["before"] if p["kind"] == "off the path"]


def test_a_refused_measurement_names_the_channel_nearest_its_limit():
    """Reference: the controller's own limits (pycoop.Controller(seed).limits); arm a's joint 3
    measured at 99 % of limits.speed on the last tick."""
    sc = pycoop.load_scenario("seed")
    speed = pycoop.Controller(sc).limits["max_speed"]
    run = _fake_run(sc, cause="implausible measurement (...)", dq_last=[0.0, 0.0, 0.99 * speed])
    (at,) = [p for p in diagnose.explain(run, check=False)["before"] if p["kind"] == "measurement at its limit"]
    assert at["key"] == "limits.speed" and "arm a's joint 3" in at["detail"] and "(99 %)" in at["detail"]
