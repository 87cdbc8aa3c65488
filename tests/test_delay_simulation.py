"""The delay analysis predicts where the simulated internal-force loop turns unstable.

k_p = 0.5, k_i = 100 /s: the continuous margin (closed form) is Δt_max = 18.14 ms, 18 periods at
1 kHz; the sampled-data analysis (characteristic polynomial of the loop as the controller
implements it) allows d_max = 17 periods of force_delay (plus the one period the digital loop
always has). The closed-loop simulation of the seed scenario must agree."""
import numpy as np
import pytest

import pycoop
from pycoop import delay

KP, KI, H = 0.5, 100.0, 1e-3


def _run(d, duration=3.0, kp=KP):
    return pycoop.simulate("seed", on_diverge="flag", kp=kp, ki=KI, force_delay=d * H, duration=duration,
                           max_force=1e4)


def _force_error(r, start, stop):
    sel = (r.t >= start) & (r.t < stop)
    return float(np.max(np.abs(r.e_f[sel])))


def test_analysis_reference_values():
    # closed form: Δt_max = (π/2 + asin k_p) √(1 − k_p²) / k_i
    np.testing.assert_allclose(delay.delay_margin(KP, KI), (np.pi / 2 + np.arcsin(KP)) * np.sqrt(0.75) / KI,
                               rtol=1e-12)
    assert delay.sampled_data_delay_margin(KP, KI, H) == 17


def test_bounded_at_0_7_margin_and_growing_at_1_3_margin():
    margin = delay.delay_margin(KP, KI)
    stable = _run(int(round(0.7 * margin / H)))
    assert not stable.diverged
    assert _force_error(stable, 2.0, 3.0) < 0.1          # converged: seed bound is 0.03 N
    unstable = _run(int(round(1.3 * margin / H)))
    assert unstable.diverged and "max_force" in unstable.cause
    assert unstable.fail_time < 1.5


def test_simulated_boundary_matches_sampled_data_prediction():
    d_max = delay.sampled_data_delay_margin(KP, KI, H)
    inside = _run(d_max - 1)
    assert not inside.diverged
    assert _force_error(inside, 2.0, 3.0) < 0.2 * _force_error(inside, 0.5, 1.0)   # decaying
    outside = _run(d_max + 1)
    assert outside.diverged                                 # spectral radius 1.0027 per period
    # at d_max itself the radius is 0.99999: the oscillation neither grows nor decays visibly
    edge = _run(d_max)
    assert not edge.diverged


@pytest.mark.parametrize("periods", [0, 1, 2, 5])
def test_kp_above_one_diverges_for_any_delay(periods):
    # k_p = 1.2: the roots' product has modulus k_p > 1, so no delay is stable; even
    # force_delay = 0 is one period of delay in the digital loop
    assert delay.sampled_data_delay_margin(1.2, KI, H) == -1
    r = _run(periods, duration=2.0, kp=1.2)
    assert r.diverged and r.fail_time < 1.0
