"""The motion-loop analysis, the "auto" gains and the check on spatial mechanisms.

Three pairs of different arms from example-robot-data (tests/arm_pairs.py: a UR10 facing a
Kinova Jaco2, a Unitree Z1 beside a UR3, a UR5 facing a UR10), every gain left "auto" (the
motion gains and the force PI): they run 12 s without diverging, errors shrinking. The
predicted γ limit (pycoop.motion_loop, the same analysis as the planar one) is confirmed by
simulation: at 0.95× the limit a 1 s run is stable and quiet, at 1.05× it diverges or its
torque chatters. Each pair's model is generated once per session (about a minute each).
"""
import json
import time

import numpy as np
import pytest

import pycoop
from pycoop import defaults, diagnose, motion_loop as ml, tuning
from pycoop.cli import main

pytest.importorskip("pinocchio")
import arm_pairs  # noqa: E402

DURATION = 1.0
TIMES = np.linspace(0.0, DURATION, 11)        # the path points a 1 s run visits


@pytest.fixture(scope="session")
def pairs(spatial_cache, tmp_path_factory):
    """{name: scenario path} of the three pairs (all gains "auto"), their models generated."""
    folder = tmp_path_factory.mktemp("arm_pairs")
    out = {}
    for name in arm_pairs.PAIRS:
        out[name] = arm_pairs.write_pair(folder, name, arm_pairs.TRAJECTORY)
        pycoop.Model(str(out[name]))
    return out


@pytest.mark.parametrize("name", list(arm_pairs.PAIRS))
def test_start_postures_hold_the_box_at_its_pose(name):
    # the stored starts (rounded to 1e-4 rad) against Pinocchio's forward kinematics: each tip at
    # pose · grasp within the rounding, within the URDF limits, away from a singularity
    import pinocchio as pin
    from reference_spatial import pose_se3
    pair = arm_pairs.PAIRS[name]
    for spec, start in zip(pair.arms, arm_pairs.STARTS[name]):
        chain = arm_pairs._Chain(spec)
        q = chain.config(start)
        err = pin.log6(chain.tip_pose(q).actInv(pose_se3(pair.pose) * pose_se3(spec.grasp))).vector
        assert np.max(np.abs(err)) < 1e-3, (spec.urdf, err)
        # (a continuous joint's range is taken as [-π, π]; the starts are rounded to 1e-4 rad)
        assert all(lo - 1e-4 <= a <= hi + 1e-4 for a, (lo, hi) in zip(start, chain.limits))
        assert chain.sigma_min(q) > 0.1


def chatter(r, start):
    """Largest tick-to-tick torque change after ``start`` s, N m."""
    return float(np.max(np.abs(np.diff(r.tau, axis=0))[r.t[1:] >= start]))


def clean(sc):
    """Velocity feedback γ alone (robust term and adaptation off), estimates at the truth, Λ_p as
    derived for the scenario: the run's only excitation is the start (at rest, q̇_d(0) ≠ 0)."""
    lam = defaults.derive(sc).values["control.lambda_p"]
    return {"control.robust": "off", "control.adapt": [], "control.lambda_p": lam,
            "estimates.object_mass": sc.object_mass, "estimates.object_inertia": list(sc.object_inertia),
            "sim.duration": DURATION}


@pytest.mark.parametrize("name", list(arm_pairs.PAIRS))
def test_gamma_limit_is_confirmed_by_simulation(pairs, name):
    sc = pycoop.load_scenario(str(pairs[name]))
    off = clean(sc)
    limit = ml.analyse(sc, {**off, "control.gamma": 1.0}, times=TIMES).gamma_limit
    assert 1.0 < limit < 200.0                       # measured 27 (UR10 + Kinova), 11 (Z1 + UR3), 38 N m s/rad

    inside = pycoop.simulate(sc, on_diverge="flag", overrides={**off, "control.gamma": 0.95 * limit})
    assert not inside.diverged
    assert chatter(inside, 0.5) < 0.2                # measured 0.05, 0.007, 0.03 N m per tick
    assert np.max(np.abs(inside.e_p)) < 1e-3 and np.max(inside.closure) < 1e-10
    outside = pycoop.simulate(sc, on_diverge="flag", overrides={**off, "control.gamma": 1.05 * limit})
    # diverged (Z1 + UR3 at 0.51 s, UR5 + UR10 at 0.24 s) or chattering (UR10 + Kinova: 3.8 N m per tick)
    assert outside.diverged or chatter(outside, 0.5) > 20.0 * chatter(inside, 0.5)


@pytest.mark.parametrize("name", list(arm_pairs.PAIRS))
def test_auto_gains_sit_at_a_third_of_their_limits_and_say_why(pairs, name):
    sc = pycoop.load_scenario(str(pairs[name]))
    derived = defaults.derive(sc)
    assert set(derived.values) == set(defaults.AUTO_KEYS)
    for key, value in derived.values.items():
        assert np.all(np.asarray(value) > 0.0), key
        assert derived.why[key]
    # every adapted entry moves: a product of inertia estimated as 0 takes the moments' scale
    gains = derived.values["control.adaptation_gain"]
    assert len(gains) == len(sc.sections["control"]["adapt"]) and min(gains) > 0.0
    a = ml.analyse(defaults.resolve(sc), points=6)
    assert a.stable
    # γ at FRACTION of the velocity limit (the robust term is off by default: δd = 0)
    assert a.velocity_scale == pytest.approx(1.0 / tuning.FRACTION, rel=0.1)
    assert a.lambda_p_scale > 1.0 / tuning.FRACTION and a.adaptation_scale > 1.0 / tuning.FRACTION


@pytest.mark.parametrize("name", list(arm_pairs.PAIRS))
def test_pairs_run_12_s_with_every_gain_auto(pairs, name):
    # every gain "auto" (motion and force PI); the object's estimates 25 % heavy (dual-ur5's
    # 5 kg for 4), since the schema's default estimate (10 kg) is 2.5x to 10x these boxes
    sc = pycoop.load_scenario(str(pairs[name]))
    est = {"estimates.object_mass": 1.25 * sc.object_mass,
           "estimates.object_inertia": [1.25 * v for v in sc.object_inertia]}
    r = pycoop.simulate(sc, on_diverge="flag", overrides=est)
    assert not r.diverged and r.t[-1] == pytest.approx(12.0)
    error = np.max(np.abs(r.e_p), axis=1)
    # measured: 0.042 -> 0.0008 rad (UR10 + Kinova), 0.017 -> 0.0009, 0.045 -> 0.0009
    assert np.max(error[r.t >= 11.0]) < 0.1 * np.max(error[r.t < 1.0])
    assert np.max(r.closure) <= 1e-10
    squeeze = float(np.max(np.abs(sc.sections["desired_force"]["offset"])))       # 10 N
    assert squeeze == 10.0
    final = np.max(np.abs(r.e_f[r.t >= 11.0]), axis=0)
    assert np.all(final < 0.01 * squeeze), final          # measured at most 4e-4 N (N m)
    assert chatter(r, 11.0) < 0.1                         # N m per tick; measured at most 0.05


def test_force_pi_auto_is_a_third_of_the_sampled_limit():
    # no model needed: the rate and the force delay. References: with no delay the sampled loop
    # is stable while σ = k_p + k_i h/2 < 1 (pycoop.delay, _sampled_crossover), so the limit is
    # 2(1 − k_p)/h; with a delay of d periods the continuous closed form (README "Delay margin")
    # puts it at (π/2 + asin k_p) √(1 − k_p²) / ((d + 1) h), which the sampled limit nears
    import math
    from pycoop import delay
    h, kp = 1e-3, tuning.FORCE_KP
    rec = tuning.force_gains("seed", {"control.force_delay": 0.0})
    assert rec["control.kp"] == kp
    assert rec["control.ki"] == pytest.approx(tuning.FRACTION * 2.0 * (1.0 - kp) / h, rel=2e-4)
    rec = tuning.force_gains("seed", {"control.force_delay": 0.005})
    continuous = (0.5 * math.pi + math.asin(kp)) * math.sqrt(1.0 - kp * kp) / (6 * h)
    assert rec["control.ki"] == pytest.approx(tuning.FRACTION * continuous, rel=0.05)   # measured 3 %
    limit = rec["control.ki"] / tuning.FRACTION
    assert delay.sampled_data_stable(kp, 0.999 * limit, h, 5) and not delay.sampled_data_stable(kp, 1.001 * limit, h, 5)
    assert "0.33 of its sampled-data limit" in rec["why"]["control.ki"]


def test_check_works_on_spatial_scenarios(pairs, capsys):
    path = str(pairs["z1_ur3"])
    assert main(["check", path, "--points", "6", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["ok"] and len(report["force_loop"]["channels"]) == 6
    assert set(report["derived_gains"]) == set(defaults.AUTO_KEYS)
    limit = report["motion_loop"]["gamma_limit"]
    # past the limit: NOT OK (exit 1), recommending a γ inside it
    assert main(["check", path, "--points", "6", "--set", f"control.gamma={1.5 * limit}"]) == 1
    text = capsys.readouterr().out
    assert "motion loop: UNSTABLE" in text and "verdict: NOT OK" in text
    recommended = float(text.split("--set control.gamma=")[1].split()[0])
    assert recommended < limit


def test_simulate_runs_the_check_first_and_records_the_derived_gains(pairs, tmp_path, capsys):
    assert main(["simulate", str(pairs["ur10_kinova"]), "--out", str(tmp_path), "--no-figures",
                 "--set", "sim.duration=0.5"]) == 0
    out = capsys.readouterr().out
    assert "derived control.gamma = " in out and "derived control.ki = " in out
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["check"]["ok"] and s["check"]["motion_loop"] == "stable"
    assert set(s["derived_gains"]) == set(defaults.AUTO_KEYS)
    assert all(item["why"] for item in s["derived_gains"].values())
    assert s["control"]["gamma"] == s["derived_gains"]["control.gamma"]["value"]


def test_check_refuses_bad_spatial_input_before_any_generation(tmp_path, monkeypatch, capsys):
    # a tip link the URDF lacks: exit 2 naming it, in under a second, with nothing generated
    cache = tmp_path / "cache"
    monkeypatch.setenv("PYCOOP_CACHE", str(cache))
    path = arm_pairs.write_pair(tmp_path, "ur10_kinova")
    path.write_text(path.read_text().replace('tip_link = "tool0"', 'tip_link = "no_such_link"'))
    start = time.perf_counter()
    assert main(["check", str(path)]) == 2
    assert time.perf_counter() - start < 1.0
    assert "no_such_link" in capsys.readouterr().err
    assert not cache.exists() or not any(cache.rglob("manifest.json"))


def test_an_auto_gain_past_the_users_own_limit_is_not_ok_not_bad_input(capsys):
    # γ set past its limit leaves no stable Λ_p to derive: the check says NOT OK (exit 1) and why,
    # not bad input (exit 2) on a key the user never set
    assert main(["check", "seed", "--set", "control.gamma=50", "--set", "control.boundary_layer=0.005"]) == 0
    capsys.readouterr()
    assert main(["check", "seed", "--set", "control.gamma=600", "--set", "control.lambda_p=auto",
                 "--set", "control.adaptation_gain=auto"]) == 1
    out = capsys.readouterr().out
    assert "motion loop: UNSTABLE" in out and "verdict: NOT OK" in out
    assert "control.lambda_p = 50: " in out and "past its own limit" in out
    # the advice is the gains derived from scratch (inside the limit), not those built on γ = 600
    recommended = float(out.split("--set control.gamma=")[1].split()[0])
    assert recommended < 300.0


def test_a_spatial_divergence_names_the_gain_past_its_limit(pairs):
    # γ past its sampled-data limit; the report must name control.gamma with the
    # analysis' value (not blame the estimates) and write units with single spaces
    sc = pycoop.load_scenario(str(pairs["ur5_ur10"]))
    off = {"sim.duration": DURATION}
    limit = ml.analyse(defaults.resolve(sc), points=6).gamma_limit
    r = pycoop.simulate(sc, on_diverge="flag", overrides={**off, "control.gamma": 2.0 * limit})
    e = diagnose.explain(r)
    # the torque saturates at the URDF's effort limits, so past its limit the loop chatters at
    # them (about 100 N m from tick to tick here) or diverges
    assert r.diverged or any(p["kind"] == "torque chatter" for p in e["before"])
    assert e["motion_loop"] == "unstable"
    assert "control.gamma" in e["keys"] and e["keys"]["control.gamma"] < limit
    assert "control.adaptation_gain" not in e["keys"]
    assert "control.gamma" in e["text"] and "past its sampled-data limit" in e["text"]
    assert "  " not in e["text"] and " )" not in e["text"]
