"""The object from a log on a pair of different arms (tests/arm_pairs.py: a UR5 facing a UR10
across a 4 kg box), the arms known (pycoop.log_fit).

Data: the pair's closed loop with arm_pairs.TRAJECTORY's path (the box turned about all three
axes, harmonics 1, 2, 3 of 1/4 Hz), 12 s at 1 kHz, the box's COM moved to COM off its frame
(``Scenario.with_overrides``), on our own plant (MuJoCo as the plant: tests/test_identify_mujoco.py).
Sensors: 0.5 % of each joint's RMS torque as white noise and 18-bit encoders (2π/2¹⁸ rad), seeded. Truth: the pair's box (a solid box's inertia about
its COM, principal axes along the object's). Acceptance bounds (issue 23): mass within 1 %, COM
within 2 mm, the inertia about the COM within 5 % of its largest entry.
"""
import numpy as np
import pytest

import arm_pairs
import pycoop
from pycoop import log_fit

COM = np.array([0.04, -0.03, 0.05])


@pytest.fixture(scope="module")
def pair(spatial_cache, tmp_path_factory):
    path = arm_pairs.write_pair(tmp_path_factory.mktemp("identify_pair"), "ur5_ur10",
                                arm_pairs.TRAJECTORY + "\n[sim]\nduration = 12.0\n")
    scenario = pycoop.load_scenario(str(path)).with_overrides({"object.com": COM.tolist()})
    return pycoop.Model(scenario), arm_pairs.PAIRS["ur5_ur10"]


def _noisy(t, q, tau):
    rng = np.random.default_rng(7)
    tau = tau + 0.005 * np.sqrt(np.mean(tau ** 2, axis=0)) * rng.normal(size=tau.shape)
    resolution = 2 * np.pi / 2 ** 18
    return t, np.round(q[:, :6] / resolution) * resolution, tau


def _errors(fit, box, which):
    """(mass error relative, COM error m, inertia error / its largest entry) of a fit."""
    m, c, inertia = fit.physical(which)
    truth = np.asarray(box.inertia())
    return (abs(m - box.mass) / box.mass, np.max(np.abs(c - COM)),
            np.max(np.abs(inertia - truth)) / np.max(np.abs(truth)))


def test_our_plant(pair):
    # measured: m 1.7e-4 relative, COM 1.0e-5 m, inertia 4.3 % of the largest entry (the least
    # excited entries are the products of inertia, true value 0)
    model, box = pair
    run = pycoop.simulate(model.scenario)
    assert not run.diverged
    fit = log_fit.fit_object(model, *_noisy(run.t, run.q, run.tau))
    for which in ("theta", "consistent"):
        mass, com, inertia = _errors(fit, box, which)
        assert mass <= 1e-2 and com <= 2e-3 and inertia <= 5e-2, (which, mass, com, inertia)
