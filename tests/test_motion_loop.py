"""The motion loop's sampled-data analysis (pycoop.motion_loop), checked against the
closed form and against simulation on both sides of its limit; the gains derived from a
mechanism (pycoop.tuning); the two-loop check (pycoop.loop_check).

Mechanisms are in tests/scenarios/ (each file says what it is): seed_resized and
vertical_light are two a user brought, on which the seed's gains fail; heavy and unequal two
more; none is the seed."""
import json
from pathlib import Path

import numpy as np
import pytest

import pycoop
from pycoop import defaults, loop_check, motion_loop as ml, tuning

HERE = Path(__file__).resolve().parent / "scenarios"
ZERO = [0.0, 0.0, 0.0]


def scenario(name):
    return pycoop.load_scenario(HERE / f"{name}.toml")


def analysed(sc, overrides=None, **kw):
    """ml.analyse of ``sc`` with ``overrides``, its "auto" gains derived from them (the analysis
    takes numbers: pycoop.defaults.resolve)."""
    sc = pycoop.load_scenario(sc)
    return ml.analyse(defaults.resolve(sc.with_overrides(dict(overrides)) if overrides else sc), **kw)


def clean(sc, duration):
    """No disturbance, estimates at the truth, the seed's gains (the limits below scale them):
    the error is the start transient only."""
    return sc.with_overrides({**tuning.SEED_GAINS,
        "disturbance.arm_offset": ZERO, "disturbance.arm_amplitude": ZERO,
        "disturbance.object_offset": ZERO, "disturbance.object_amplitude": ZERO,
        "estimates.object_mass": sc.object_mass, "estimates.object_inertia": sc.object_inertia,
        "estimates.arm_scale": 1.0, "sim.duration": duration})


def chatter(r, start):
    """Largest tick-to-tick torque change after ``start`` s, N m."""
    return float(np.max(np.abs(np.diff(r.tau, axis=0))[r.t[1:] >= start]))


def position_error(r, start, stop):
    sel = (r.t >= start) & (r.t < stop)
    return float(np.max(np.abs(r.e_p[sel])))


# ---------------------------------------------------------------------------------------
# the analysis itself
# ---------------------------------------------------------------------------------------
def test_closed_form_limit_on_a_stationary_path():
    # radius 0: q̇_d = 0, so TᵀN = 0, and Λ_p = λ I: the module docstring's closed form
    # (μ_max(E⁻¹K) + λ) h < 2 is exact; K = γ TᵀT with the robust term off.
    sc = pycoop.load_scenario("seed").with_overrides(
        {"trajectory.radius": 0.0, "control.robust": "off", "control.adapt": []})
    loop = ml.frozen_path(sc, 1)[0]
    assert np.max(np.abs(loop.TN)) == 0.0
    h, lam = 1e-3, 10.0
    mu = np.max(np.linalg.eigvals(np.linalg.solve(loop.E, loop.TT)).real)
    a = analysed(sc, points=1, estimates=("true",), start=False)
    np.testing.assert_allclose(a.gamma_limit, (2.0 / h - lam) / mu, rtol=2e-3)
    # Λ_p's limit from the same closed form, at γ = 50
    np.testing.assert_allclose(a.lambda_p_scale * lam, 2.0 / h - 50.0 * mu, rtol=2e-3)


def test_spectral_radius_crosses_one_at_the_limit():
    sc = scenario("seed_resized").with_overrides({"control.robust": "off", "control.adapt": []})
    loops = ml.frozen_path(sc, 24)
    gains = ml.motion_gains(defaults.resolve(sc))
    limit = ml.largest_stable_scale(loops, gains, "gamma") * gains.gamma
    below = ml.worst_spectral_radius(loops, ml.replace(gains, gamma=0.99 * limit))
    above = ml.worst_spectral_radius(loops, ml.replace(gains, gamma=1.01 * limit))
    assert below < 1.0 < above


def test_users_mechanisms_are_past_the_limit_with_the_seed_gains():
    # the vertical pair has λ_min(E) ≈ 0.020 kg m² and γ h / λ_min(E) ≈ 2.5 > 2 (γ = 50, h = 1 ms)
    vertical = analysed(scenario("vertical_light"), tuning.SEED_GAINS)
    assert 0.018 < vertical.lambda_min_E < 0.022
    assert 50.0 * 1e-3 / vertical.lambda_min_E > 2.0
    assert not vertical.stable
    assert vertical.gamma_limit == 0.0   # the robust term alone (δd/ε = 500) is past the limit
    user = analysed(scenario("seed_resized"), tuning.SEED_GAINS)
    assert not user.stable and user.velocity_scale < 0.6
    seed = analysed("seed")
    assert seed.stable and seed.velocity_scale > 1.5


def test_unexcited_adaptation_direction_is_counted_not_reported_as_marginal():
    # orientation held: the object's inertia never enters W on the path
    a = analysed("seed", points=4)
    assert a.excited_directions == 1 and a.unexcited_directions == 1
    assert a.worst_spectral_radius < 1.0


def test_bad_arguments_name_themselves():
    with pytest.raises(ValueError, match="which"):
        ml.estimate_theta("seed", "guess")
    with pytest.raises(ValueError, match="points"):
        ml.path_times("seed", 0)
    with pytest.raises(ValueError, match="estimates"):
        analysed("seed", estimates=("later",))
    with pytest.raises(ValueError, match="which"):
        ml.largest_stable_scale([], ml.motion_gains(defaults.resolve("seed")), "kp")
    with pytest.raises(ValueError, match="fraction"):
        tuning.recommended_gains("seed", fraction=1.5)


# ---------------------------------------------------------------------------------------
# against simulation: 0.7x the predicted limit is stable, 1.3x is not
# ---------------------------------------------------------------------------------------
DURATION = 1.5
TIMES = np.linspace(0.0, DURATION, 13)     # the path points a 1.5 s run visits
OFF = {"control.robust": "off", "control.adapt": []}


@pytest.mark.parametrize("name", ["seed_resized", "vertical_light", "heavy"])
def test_gamma_limit_matches_simulation(name):
    sc = clean(scenario(name), DURATION)
    limit = analysed(sc, OFF, times=TIMES).gamma_limit
    inside = pycoop.simulate(sc, on_diverge="flag", overrides={**OFF, "control.gamma": 0.7 * limit})
    assert not inside.diverged
    assert position_error(inside, 1.25, 1.5) < 1e-2 * position_error(inside, 0.0, 0.25)   # decays
    assert chatter(inside, 1.0) < 0.05
    outside = pycoop.simulate(sc, on_diverge="flag", overrides={**OFF, "control.gamma": 1.3 * limit})
    assert outside.diverged and outside.fail_time < 0.2


@pytest.mark.parametrize("name", ["seed_resized", "vertical_light", "heavy"])
def test_robust_term_limit_matches_simulation(name):
    # γ and δd/ε scaled together (ε divided): past the limit the linear region is unstable and
    # the saturation holds the oscillation at ~δd, so the torque chatters instead of diverging
    sc = clean(scenario(name), DURATION)
    on = {"control.adapt": []}
    scale = analysed(sc, on, times=TIMES).velocity_scale
    gamma, eps = sc.get("control", "gamma"), sc.get("control", "boundary_layer")

    def run(f):
        return pycoop.simulate(sc, on_diverge="flag", overrides={
            **on, "control.gamma": f * scale * gamma, "control.boundary_layer": eps / (f * scale)})

    inside = run(0.7)
    assert not inside.diverged and chatter(inside, 1.0) < 0.05
    assert position_error(inside, 1.25, 1.5) < 1e-2 * position_error(inside, 0.0, 0.25)
    outside = run(1.3)
    assert outside.diverged or chatter(outside, 1.0) > 2.0


def test_adaptation_limit_is_conservative_by_at_most_three():
    # Γ on the object's mass only: the start (arms at rest, q̈_r = q̈_d + Λ_p q̇_d) binds;
    # the excitation decays within milliseconds, so the simulated switch lies above the
    # prediction (measured between 1.3x and 2x): stable at 0.7x, diverged at 3x
    sc = clean(pycoop.load_scenario("seed"), DURATION)
    only_m = {"control.adapt": ["object.m"]}
    scale = analysed(sc, only_m, times=TIMES).adaptation_scale
    gain = sc.get("control", "adaptation_gain")
    inside = pycoop.simulate(sc, on_diverge="flag", overrides={**only_m, "control.adaptation_gain": 0.7 * scale * gain})
    assert not inside.diverged
    np.testing.assert_allclose(inside.theta_hat[-1][-2], sc.object_mass, rtol=1e-3)   # estimates at truth stay
    outside = pycoop.simulate(sc, on_diverge="flag", overrides={**only_m, "control.adaptation_gain": 3.0 * scale * gain})
    assert outside.diverged and outside.fail_time < 0.05


# ---------------------------------------------------------------------------------------
# derived gains: held-out-style mechanisms run to the end; the seed's gains do not
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["seed_resized", "vertical_light", "heavy", "unequal", "light"])
def test_recommended_gains_run_to_the_end(name):
    sc = scenario(name)
    rec = tuning.recommended_gains(sc)
    why = rec.pop("why")
    assert set(why) == set(rec)
    analysis = analysed(sc, rec)
    assert analysis.stable and 2.8 < analysis.velocity_scale < 3.2   # FRACTION = 1/3 of the limit
    r = pycoop.simulate(sc, on_diverge="flag", overrides=rec)
    assert not r.diverged and r.t[-1] == pytest.approx(12.0)
    late = r.t >= 11.0
    assert position_error(r, 11.0, 12.01) < position_error(r, 0.0, 1.0)
    assert np.all(np.max(np.abs(r.e_f[late]), axis=0) < 1.0)          # N, N, N m per channel
    assert chatter(r, 11.0) < 0.05                                    # N m tick to tick


def test_seed_gains_fail_on_the_users_mechanisms_as_reported():
    user = scenario("seed_resized")
    r = pycoop.simulate(user, on_diverge="flag", overrides=tuning.SEED_GAINS)
    assert r.diverged and "max_speed" in r.cause and 2.3 < r.fail_time < 2.7    # reported: 2.48 s
    assert r.theta_hat[-1][-1] > 100.0                                          # reported: I_o → ~950
    r = pycoop.simulate(user, on_diverge="flag", overrides={**tuning.SEED_GAINS, "control.adapt": []})
    assert not r.diverged and chatter(r, 11.0) > 5.0                            # reported: 18 N m
    assert np.max(np.abs(r.e_f[r.t >= 11.0])) > 5.0                             # reported: 17.5 N
    r = pycoop.simulate(scenario("vertical_light"), on_diverge="flag",
                        overrides={**tuning.SEED_GAINS, "control.adapt": []})
    assert r.diverged and r.fail_time < 0.01          # reported: within 5 ms (their arms); ours 7 ms


# ---------------------------------------------------------------------------------------
# the two-loop check
# ---------------------------------------------------------------------------------------
def test_check_reports_both_loops_and_recommends_settings_that_pass():
    sc = scenario("seed_resized")
    report = loop_check.check(sc, tuning.SEED_GAINS, points=12)
    json.dumps(report)                                      # plain data
    assert report["motion_loop"]["verdict"] == "unstable" and not report["ok"]
    assert report["force_loop"]["verdict"] == "stable"
    rec = {k: v for k, v in report["recommended"].items() if k != "why"}
    assert set(rec) == {"control.gamma", "control.boundary_layer", "control.lambda_p", "control.adaptation_gain"}
    fixed = loop_check.check(sc, rec, points=12)
    assert fixed["ok"] and fixed["motion_loop"]["verdict"] == "stable"


def test_check_force_loop_uses_the_delay_analysis():
    # k_p = 1.2: unstable for any delay (docs/corrections.md, item 8); k_i = 100 /s with
    # force_delay 17 ms is the delay test's sampled margin d_max = 17 (tests/test_delay_simulation.py)
    report = loop_check.check("seed", {"control.kp": 1.2}, points=4)
    assert report["force_loop"]["verdict"] == "unstable" and not report["ok"]
    rec = report["recommended"]
    assert rec["control.kp"] == [0.5] * 3 and "control.ki" in rec["why"]
    fixed = loop_check.check("seed", {"control.kp": rec["control.kp"], "control.ki": rec["control.ki"]}, points=4)
    assert fixed["force_loop"]["verdict"] == "stable"
    edge = loop_check.check("seed", {"control.ki": 100.0, "control.force_delay": 0.017}, points=4)
    assert edge["force_loop"]["channels"][0]["sampled_delay_margin_periods"] == 17
    assert edge["force_loop"]["verdict"] == "marginal"
