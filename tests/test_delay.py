"""Tests of pycoop.delay (section 4 of the paper), its figures and the `margins` CLI.

Reference values and where they come from:
- closed form (docs/corrections.md, item 8, derived in docs/delay.md):
  ω_g = ki/sqrt(1-kp²), PM = 90° + asin(kp), Δt_max = (π/2 + asin kp) sqrt(1-kp²)/ki;
  at kp = 0.5, ki = 10: ω_g = 20/sqrt(3) rad/s, PM = 120°, Δt_max = π sqrt(3)/30 s.
- kp = 0: s + ki e^{-sΔt} = 0 is solved by s = W_0(-ki Δt)/Δt (Lambert W, principal
  branch = rightmost root), an independent reference for the root finder.
- the sampled-data verdicts are checked against numpy.roots and a direct
  time-domain iteration of the controller/plant recursion (no python-control).
"""
import json
import math
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from scipy.special import lambertw

from pycoop import delay as D
from pycoop.cli import margins as margins_cli

KP_GRID = np.linspace(0.0, 0.95, 12)
KI_GRID = np.geomspace(0.5, 200.0, 12)


def closed_form(kp, ki):
    """Reference: ω_g, PM [deg], Δt_max [s] from the closed form."""
    wg = ki / math.sqrt(1.0 - kp * kp)
    pm = 90.0 + math.degrees(math.asin(kp))
    return wg, pm, math.radians(pm) / wg


# --------------------------------------------------------------------------- continuous loop
def test_three_methods_agree_over_grid():
    # reference: the closed form; tolerance required by the design: 1e-6 relative
    worst = 0.0
    for kp in KP_GRID:
        for ki in KI_GRID:
            ref = D.delay_margin(kp, ki, method="closed_form")
            for method in ("stability_margins", "frequency_response"):
                val = D.delay_margin(kp, ki, method=method)
                np.testing.assert_allclose(val, ref, rtol=1e-6, atol=0.0, err_msg=f"{method} kp={kp} ki={ki}")
                worst = max(worst, abs(val - ref) / ref)
    assert worst < 1e-6


def test_reference_values_kp05_ki10():
    # reference: the closed form evaluated by hand (module docstring); control.stability_margins gives 120°
    m = D.margins(0.5, 10.0)
    np.testing.assert_allclose(m.crossover_frequency, 20.0 / math.sqrt(3.0), rtol=1e-12)
    np.testing.assert_allclose(m.crossover_frequency, 11.547, rtol=0, atol=5e-4)
    np.testing.assert_allclose(m.phase_margin_deg, 120.0, rtol=1e-12)
    np.testing.assert_allclose(m.delay_margin, math.pi * math.sqrt(3.0) / 30.0, rtol=1e-12)
    np.testing.assert_allclose(m.delay_margin, 0.1814, rtol=0, atol=5e-5)
    for method in D.METHODS:
        np.testing.assert_allclose(D.delay_margin(0.5, 10.0, method), 0.18137993642342178, rtol=1e-12)


@pytest.mark.parametrize("kp,ki", [(0.0, 3.0), (0.3, 0.7), (0.9, 150.0)])
def test_margins_match_closed_form(kp, ki):
    # reference: closed_form() above (written independently of the module)
    wg, pm, dt = closed_form(kp, ki)
    m = D.margins(kp, ki)
    np.testing.assert_allclose([m.crossover_frequency, m.phase_margin_deg, m.delay_margin], [wg, pm, dt], rtol=1e-12)


@pytest.mark.parametrize("kp", [1.0, 1.0 + 1e-9, 1.5, 3.0])
def test_kp_at_least_one_has_zero_margin(kp):
    # reference: docs/corrections.md, item 8 — every positive delay destabilises for kp >= 1
    for method in D.METHODS:
        assert D.delay_margin(kp, 10.0, method) == 0.0
    m = D.margins(kp, 10.0, delay=1e-3)
    assert m.delay_margin == 0.0 and not math.isinf(m.delay_margin)
    assert m.crossover_frequency is None and m.phase_margin_deg is None
    assert m.stable is False
    # the neutral chain: Re s -> ln(kp)/Δt from above, so the growth rate is positive
    assert m.growth_rate > 0.0
    assert m.growth_rate >= D.neutral_chain_asymptote(kp, 1e-3)


def test_kp_one_growth_rate_is_positive_and_root_is_exact():
    # reference: at kp = 1, e^{sΔt} = -(1 + ki/s) gives Re s Δt = ln|1 + ki/s| > 0 on the chain
    ki, dt = 10.0, 0.05
    s = D.rightmost_root(1.0, ki, dt)
    assert s.real > 0.0
    np.testing.assert_allclose(abs(s + (s + ki) * np.exp(-s * dt)), 0.0, atol=1e-9 * abs(s))
    np.testing.assert_allclose(s.real * dt, math.log(abs(1.0 + ki / s)), rtol=1e-9)


@pytest.mark.parametrize("kp,ki", [(0.0, 10.0), (0.5, 10.0), (0.2, 150.0), (0.9, 1.0), (0.95, 40.0)])
def test_rightmost_root_crosses_at_delay_margin(kp, ki):
    # reference: Δt_max from the closed form; the root crosses the axis at j ω_g
    wg, _, dtmax = closed_form(kp, ki)
    below = D.rightmost_root(kp, ki, 0.99 * dtmax)
    above = D.rightmost_root(kp, ki, 1.01 * dtmax)
    assert below.real < 0.0 < above.real
    at = D.rightmost_root(kp, ki, dtmax)
    np.testing.assert_allclose(at.real, 0.0, atol=1e-9 * wg)
    np.testing.assert_allclose(at.imag, wg, rtol=1e-9)
    assert D.margins(kp, ki, delay=0.99 * dtmax).stable
    assert not D.margins(kp, ki, delay=1.01 * dtmax).stable


@pytest.mark.parametrize("ki,dt", [(10.0, 0.01), (10.0, 0.1), (10.0, 0.3), (2.0, 1.0), (200.0, 0.002)])
def test_rightmost_root_kp0_matches_lambert_w(ki, dt):
    # reference: scipy.special.lambertw, s = W_0(-ki Δt)/Δt
    ref = complex(lambertw(-ki * dt, 0)) / dt
    s = D.rightmost_root(0.0, ki, dt)
    np.testing.assert_allclose(s.real, ref.real, rtol=1e-10, atol=1e-10 * abs(ref))
    np.testing.assert_allclose(abs(s.imag), abs(ref.imag), rtol=1e-10, atol=1e-10 * abs(ref))


def test_growth_rate_zero_delay_is_first_order_pole():
    # reference: Δt = 0 gives (1 + kp) s + ki = 0
    np.testing.assert_allclose(D.growth_rate(0.5, 10.0, 0.0), -10.0 / 1.5, rtol=1e-15)
    # a tiny delay perturbs it only slightly (kp < 1: the neutral chain is far left)
    np.testing.assert_allclose(D.growth_rate(0.5, 10.0, 1e-5), -10.0 / 1.5, rtol=1e-3)


def test_stable_flag_agrees_with_growth_rate():
    # reference: the closed-form verdict (stable iff Δt < Δt_max, or Δt = 0) vs the root finder
    rng = np.random.default_rng(1)
    for _ in range(40):
        kp, ki = rng.uniform(0.0, 1.3), rng.uniform(0.5, 100.0)
        dt = rng.uniform(0.0, 2.0) * max(D.delay_margin(kp, ki), 0.01 / ki)
        m = D.margins(kp, ki, delay=dt)
        assert m.stable is bool(m.growth_rate < 0.0), (kp, ki, dt)
    assert D.margins(1.5, 10.0, delay=0.0).stable is True


def test_delayed_frequency_response_touches_minus_one_at_margin():
    # reference: condition 33 with equality — G(jω_g) = -1 at Δt = Δt_max
    kp, ki = 0.3, 7.0
    wg, _, dt = closed_form(kp, ki)
    g = D.delayed_frequency_response(kp, ki, dt, [wg])[0]
    np.testing.assert_allclose([g.real, g.imag], [-1.0, 0.0], atol=1e-12)


def test_margins_per_channel_binding():
    # reference: per-channel closed form; channel 1 has the largest ki, so the smallest margin
    res = D.margins_per_channel([0.5, 0.5, 0.2], [10.0, 40.0, 10.0], delay=0.01)
    assert len(res.channels) == 3
    assert res.binding_channel == 1
    np.testing.assert_allclose(res.delay_margin, closed_form(0.5, 40.0)[2], rtol=1e-12)
    assert res.stable is True
    res = D.margins_per_channel(0.5, [10.0, 100.0], delay=0.02)
    assert res.binding_channel == 1 and res.stable is False


# --------------------------------------------------------------------------- sampled-data loop
def test_polynomial_coefficients_and_integrator_root():
    # reference: the derivation in sampled_data_polynomial's docstring
    np.testing.assert_array_equal(D.sampled_data_polynomial(0.5, 10.0, 0.01, 2), [1, -1, 0, 0.6, -0.5])
    np.testing.assert_array_equal(D.sampled_data_polynomial(0.5, 10.0, 0.01, 0), [1, -1 + 0.6, -0.5])
    # P(1) = ki h: as ki -> 0 the integrator root z = 1 appears, P = (z - 1)(z^{d+1} + kp)
    c = D.sampled_data_polynomial(0.3, 1e-300, 0.1, 3)
    np.testing.assert_allclose(c, np.polymul([1.0, -1.0], [1.0, 0, 0, 0, 0.3]), atol=1e-300)
    np.testing.assert_allclose(np.polyval(D.sampled_data_polynomial(0.3, 2.0, 0.1, 3), 1.0), 0.2, rtol=1e-14)


@pytest.mark.parametrize("d", [0, 1, 5, 20, 120])
def test_closed_loop_poles_are_polynomial_roots(d):
    # reference: numpy.roots of the characteristic polynomial
    kp, ki, h = 0.5, 10.0, 0.001
    poles = np.sort_complex(D.sampled_data_closed_loop(kp, ki, h, d).poles())
    roots = np.sort_complex(np.roots(D.sampled_data_polynomial(kp, ki, h, d)))
    np.testing.assert_allclose(np.max(np.abs(poles)), np.max(np.abs(roots)), rtol=1e-9)
    assert len(poles) == d + 2


def test_sampled_margin_brute_force():
    # reference: numpy.roots for every d from 0 to d_max + 5
    for kp in (0.0, 0.4, 0.8, 0.95):
        for ki, h in ((10.0, 0.01), (50.0, 0.01), (200.0, 0.001)):
            dmax = D.sampled_data_delay_margin(kp, ki, h)
            verdict = [np.max(np.abs(np.roots(D.sampled_data_polynomial(kp, ki, h, d)))) < 1.0
                       for d in range(dmax + 6)]
            assert verdict == [d <= dmax for d in range(dmax + 6)], (kp, ki, h)
            if dmax >= 0:
                assert D.sampled_data_stable(kp, ki, h, dmax)
            assert not D.sampled_data_stable(kp, ki, h, dmax + 1)


def test_sampled_kp_at_least_one_never_stable():
    # reference: the product of the d+2 roots has modulus kp >= 1
    for d in (0, 1, 7):
        assert not D.sampled_data_stable(1.0, 5.0, 0.01, d)
        assert not D.sampled_data_stable(1.5, 5.0, 0.01, d)
    assert D.sampled_data_delay_margin(1.0, 5.0, 0.01) == -1
    sm = D.sampled_data_margin(1.2, 5.0, 0.01)
    assert sm.delay_seconds is None and sm.loop_delay_seconds == 0.0


def test_sampled_margin_converges_to_continuous():
    # reference: Δt_max = π sqrt(3)/30 s (closed form); the total loop delay margin (d_max+1) h
    # lies within one period of the fractional one, which tends to Δt_max as O(h)
    kp, ki = 0.5, 10.0
    dtmax = closed_form(kp, ki)[2]
    errors = []
    for h in (1e-2, 3e-3, 1e-3, 5e-4):
        sm = D.sampled_data_margin(kp, ki, h)
        loop = sm.loop_delay_seconds
        assert loop == pytest.approx((sm.delay_periods + 1) * h, rel=1e-12)
        assert abs(loop - dtmax) <= 2.0 * h
        frac = (sm.fractional_periods + 1.0) * h
        assert frac - h <= loop < frac
        errors.append(abs(frac - dtmax))
    assert all(b < a for a, b in zip(errors, errors[1:]))
    np.testing.assert_allclose(sm.loop_delay_seconds, dtmax, rtol=3e-3)  # the last, h = 0.5 ms


def _iterate(kp, ki, h, d, steps, forced):
    """The controller/plant recursion as the simulation implements it (python_loop.py).

    Returns |e_k| for k = 0..steps, e_k = f_d(t_k) - f(t_k^-).
    """
    fd = (lambda t: 10.0 + 2.0 * np.sin(np.pi * t / 3.0)) if forced else (lambda t: 10.0)
    alpha = (lambda t: 0.3 * np.sin(2.0 * t)) if forced else (lambda t: 0.0)
    f_hist, fd_hist = [], []
    f = fd(0.0) + 1.0  # an initial force error of 1 N
    integral = 0.0
    err = np.empty(steps + 1)
    for k in range(steps + 1):
        t = k * h
        f_hist.append(f)
        fd_hist.append(fd(t))
        err[k] = abs(fd_hist[k] - f_hist[k])
        eps = 0.0
        if k >= d:
            eps = fd_hist[k - d] - f_hist[k - d]
            integral += h * eps
        f_c = fd(t) + kp * eps + ki * integral
        f = f_c - alpha(t + h)  # plant: f(t_{k+1}^-) = f_c,k - α
    return err


def test_time_domain_recursion_agrees_with_polynomial():
    # reference: a direct numpy iteration (no python-control) of the recursion
    kp, ki, h = 0.5, 10.0, 0.02
    dmax = D.sampled_data_delay_margin(kp, ki, h)
    assert dmax >= 1
    steps, win = 1500, 500  # the stable case decays to ~1e-8: well above rounding
    for d, stable in ((dmax, True), (dmax + 1, False)):
        e = _iterate(kp, ki, h, d, steps, forced=False)
        late, early = np.max(e[-win:]), np.max(e[-2 * win:-win])
        rate = (late / early) ** (1.0 / win)
        rho = D.sampled_data_spectral_radius(kp, ki, h, d)
        assert (rho < 1.0) is stable
        assert bool(late < early) is stable
        np.testing.assert_allclose(rate, rho, rtol=1e-3)
        # the paper's desired force and a bounded α: bounded error vs growth (ρ^20000 > 1e9 here)
        ef = _iterate(kp, ki, h, d, 20000, forced=True)
        if stable:
            assert np.max(ef[-win:]) < 5.0
        else:
            assert np.max(ef[-win:]) > 1e3 * np.max(ef[:win])


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("call,match", [
    (lambda: D.delay_margin(-0.1, 10.0), r"^kp: expected a non-negative number, got -0.1"),
    (lambda: D.delay_margin(0.5, -1.0), r"^ki: expected a positive number, got -1.0"),
    (lambda: D.delay_margin(0.5, 0.0), r"^ki: expected a positive number, got 0.0"),
    (lambda: D.delay_margin(float("nan"), 1.0), r"^kp: expected a finite number"),
    (lambda: D.delay_margin(0.5, 1.0, method="bode"), r"^method: expected one of"),
    (lambda: D.margins(0.5, 10.0, delay=-0.01), r"^delay: expected a non-negative number, got -0.01"),
    (lambda: D.margins(0.5, 10.0, period=0.0), r"^period: expected a positive number, got 0.0"),
    (lambda: D.margins(0.5, 10.0, delay=0.0105, period=0.001), r"^delay: expected a whole number of periods"),
    (lambda: D.rightmost_root(0.5, 10.0, -1.0), r"^delay: expected a non-negative number"),
    (lambda: D.sampled_data_stable(0.5, 10.0, -0.001, 2), r"^period: expected a positive number"),
    (lambda: D.sampled_data_stable(0.5, 10.0, 0.001, -1), r"^delay_periods: expected a non-negative integer"),
    (lambda: D.sampled_data_stable(0.5, 10.0, 0.001, 1.5), r"^delay_periods: expected a non-negative integer"),
    (lambda: D.sampled_data_delay_margin(0.5, 10.0, 0.0), r"^period: expected a positive number"),
    (lambda: D.margins_per_channel([0.5, -0.5], [1.0, 1.0]), r"^kp\[1\]: expected a non-negative number"),
    (lambda: D.margins_per_channel([0.5, 0.5, 0.5], [1.0, 1.0]), r"^ki: expected 3 values"),
])
def test_bad_input_names_the_argument(call, match):
    with pytest.raises(ValueError, match=match):
        call()


# --------------------------------------------------------------------------- CLI
def test_cli_json(capsys):
    rc = margins_cli.main(["margins", "--kp", "0.5", "--ki", "10", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("delay_margin", "crossover_frequency", "phase_margin_deg"):
        assert key in out
    np.testing.assert_allclose(out["delay_margin"], 0.18137993642342178, rtol=1e-12)  # closed form


def test_cli_json_delay_period(capsys):
    rc = margins_cli.main(["margins", "--kp", "0.5", "--ki", "10", "--delay", "0.1", "--period", "0.001", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["stable"] is True and out["growth_rate"] < 0
    assert out["sampled_delay_margin_periods"] == D.sampled_data_delay_margin(0.5, 10.0, 0.001)
    np.testing.assert_allclose(out["sampled_delay_margin_seconds"], out["sampled_delay_margin_periods"] * 0.001,
                               rtol=1e-12)
    rc = margins_cli.main(["margins", "--kp", "1.5", "--ki", "10", "--delay", "0.01", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["delay_margin"] == 0.0 and out["stable"] is False and out["crossover_frequency"] is None


def test_cli_per_channel_and_table(capsys):
    rc = margins_cli.main(["margins", "--kp", "0.5,0.9", "--ki", "10", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["binding_channel"] == 1 and len(out["channels"]) == 2
    rc = margins_cli.main(["margins", "--kp", "0.5", "--ki", "10", "--delay", "0.05"])
    text = capsys.readouterr().out
    assert rc == 0 and "delay margin" in text and "0.18138 s" in text and "stable" in text


@pytest.mark.parametrize("argv,name", [
    (["--kp", "0.5", "--ki", "-1"], "--ki"),
    (["--kp", "-0.5", "--ki", "1"], "--kp"),
    (["--kp", "0.5", "--ki", "1", "--delay", "-1"], "--delay"),
    (["--kp", "0.5", "--ki", "1", "--period", "0"], "--period"),
    (["--kp", "x", "--ki", "1"], "--kp"),
    (["--ki", "1"], "--kp"),
])
def test_cli_bad_arguments(capsys, argv, name):
    rc = margins_cli.main(["margins"] + argv)
    err = capsys.readouterr().err
    assert rc == 2
    assert name in err


def test_cli_plot_and_module_entry(tmp_path):
    target = tmp_path / "margins.png"
    proc = subprocess.run([sys.executable, "-m", "pycoop.cli.margins", "margins", "--kp", "0.5", "--ki", "10",
                           "--delay", "0.1", "--json", "--plot", str(target)],
                          capture_output=True, text=True, cwd=tmp_path, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["stable"] is True
    assert target.stat().st_size > 0


# --------------------------------------------------------------------------- plots
def test_plots_written(tmp_path):
    import matplotlib.pyplot as plt
    from matplotlib.figure import Figure

    from pycoop import delay_plots as P

    figs = {
        "bode.png": lambda p: P.bode_figure(0.5, 10.0, 0.1, p),
        "bode_kp2.png": lambda p: P.bode_figure(2.0, 10.0, None, p),
        "nyquist.png": lambda p: P.nyquist_figure(0.5, 10.0, 0.2, p),
        "both.png": lambda p: P.bode_nyquist_figure(0.5, 10.0, None, p),
        "map.png": lambda p: P.stability_map(n_kp=6, n_kidt=6, sampled_periods=[1, 4], path=p),
    }
    for name, make in figs.items():
        fig = make(tmp_path / name)
        assert isinstance(fig, Figure)
        assert (tmp_path / name).stat().st_size > 1000
        assert fig.axes[0].get_xlabel() or fig.axes[-1].get_xlabel()
        plt.close(fig)
