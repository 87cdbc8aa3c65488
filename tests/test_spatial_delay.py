"""The sampled-data delay margin on the spatial model: dual-ur5's internal-wrench loop (six PI
channels, kp = 0.5, ki = 100 1/s at its 2 kHz) switches from decaying to growing where
``pycoop.delay`` predicts, d_max = 35 periods of force_delay (the analysis itself is checked
against the closed form and the planar simulation in tests/test_delay*.py). The motion is
unchanged: TᵀBᵀ = 0 keeps the force loop out of it."""
import numpy as np
import pytest

import pycoop
from pycoop import delay

KP, KI, H = 0.5, 100.0, 1.0 / 2000.0


def _growth(periods, spatial_cache):
    """Simulated ratio of the largest force error over t in [2, 3) s to that over [0.5, 1) s,
    and the analysis' prediction for 1.5 s: ρ^(1.5 s / h)."""
    r = pycoop.simulate("dual-ur5", on_diverge="flag", kp=KP, ki=KI, force_delay=periods * H, duration=3.0,
                        max_force=1e4)
    assert not r.diverged, r.cause
    error, t = np.max(np.abs(r.f_d - r.f), axis=1), r.t
    window = lambda a, b: np.max(error[(t >= a) & (t < b)])
    return window(2.0, 3.0) / window(0.5, 1.0), delay.sampled_data_spectral_radius(KP, KI, H, periods) ** (1.5 / H)


def test_spatial_force_loop_switches_at_the_sampled_data_margin(spatial_cache):
    d_max = delay.sampled_data_delay_margin(KP, KI, H)
    assert d_max == 35
    inside, predicted_inside = _growth(d_max - 1, spatial_cache)
    outside, predicted_outside = _growth(d_max + 1, spatial_cache)
    assert predicted_inside < 1 < predicted_outside
    # measured: 0.066 against 0.064 predicted; 11.2 against 6.2 (peaks of a beating oscillation)
    assert inside == pytest.approx(predicted_inside, rel=0.5)
    assert outside > 2.0 and outside == pytest.approx(predicted_outside, rel=1.0)
