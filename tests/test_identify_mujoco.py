"""Identification from logs simulated on **MuJoCo as the plant** (pycoop.mujoco_plant: a free body
held by two weld constraints, MuJoCo's own integrator and constraint solver; not our model): the
whole chain's base parameters (pycoop.chain_fit, every Θ free) and the object with the arms known
(pycoop.log_fit), on the two UR5s and on a UR5 facing a UR10.

Data: 12 s at 1 kHz of the closed loop, the C controller on MuJoCo; the two UR5s as
tests/test_log_fit.py (default path, the box's COM at (5, −3, 8) cm), the pair as
tests/test_identify_pair.py (arm_pairs.TRAJECTORY, COM at (4, −3, 5) cm). Welds made stiff
(``STIFF_WELDS``) unless said. Sensors: 0.5 % of each joint's RMS torque as white noise and 18-bit
encoders (2π/2¹⁸ rad), seeded. MuJoCo has no joint friction here, so the chain is fitted without it.

Truth: the scenario's Θ (the MJCF's inertials are the URDFs' and the object's; tests/test_mujoco_plant.py
holds MuJoCo's rigid weld forces to our model's to 1e-9), regrouped by each fit's own base. Bounds:
the object's are the issue's acceptance bounds (mass 1 %, COM 2 mm, inertia 5 % of its largest
entry); each base parameter within ``Z_MAX`` σ (σ the Newey–West estimate of log_fit's step 4) and
their RMS within ``Z_RMS`` σ, from the measured values stated with each test.
"""
import numpy as np
import pytest

import arm_pairs
import pycoop
from conftest import write_dual_ur5
from pycoop import chain_fit, log_fit

mujoco = pytest.importorskip("mujoco")

from pycoop.mujoco_plant import simulate_mujoco  # noqa: E402

#: MuJoCo's welds made stiff (solimp d0 = d_width = 0.9999, its stiffest impedance)
STIFF_WELDS = (0.9999, 0.9999, 0.001, 0.5, 2.0)
#: every base parameter within this many σ of the truth (measured at most 2.7 σ on both pairs)
Z_MAX = 5.0
#: the base parameters' RMS in σ (measured 1.3 and 1.2)
Z_RMS = 2.0


def _sensors(run):
    """(t, q both arms, τ) with the noisy sensors of the module docstring."""
    rng = np.random.default_rng(7)
    tau = run.tau + 0.005 * np.sqrt(np.mean(run.tau ** 2, axis=0)) * rng.normal(size=run.tau.shape)
    resolution = 2 * np.pi / 2 ** 18
    return run.t, np.round(run.q / resolution) * resolution, tau


def _z(model, t, q, tau):
    """(fit, z): the chain's base parameters fitted and their errors in σ."""
    fit = chain_fit.fit_chain(model, t, q, tau, consistent=False)
    return fit, (fit.beta - fit.values(model.theta())) / fit.sigma


def _object_errors(model, t, q, tau, mass, com, inertia):
    """(mass error relative, COM error m, inertia error / its largest entry), the larger of the
    least-squares and the consistent estimate's, of the object fitted with the arms known."""
    fit = log_fit.fit_object(model, t, q[:, :model.n], tau)
    errors = []
    for which in ("theta", "consistent"):
        m, c, i = fit.physical(which)
        errors.append((abs(m - mass) / mass, np.max(np.abs(c - com)),
                       np.max(np.abs(i - inertia)) / np.max(np.abs(inertia))))
    return tuple(np.max(errors, axis=0))


@pytest.fixture(scope="module")
def two_ur5(spatial_cache, tmp_path_factory):
    import dual_ur5
    com = np.array([0.05, -0.03, 0.08])
    path, _, _, _ = write_dual_ur5(tmp_path_factory.mktemp("identify_mujoco"),
                                   extra=f"com = {com.tolist()}\n\n[sim]\nduration = 12.0\n")
    model = pycoop.Model(str(path))
    stiff = simulate_mujoco(model.scenario, weld_solimp=STIFF_WELDS)
    return model, stiff, (dual_ur5.OBJECT_MASS, com, dual_ur5.OBJECT_INERTIA)


@pytest.fixture(scope="module")
def ur5_ur10(spatial_cache, tmp_path_factory):
    com = np.array([0.04, -0.03, 0.05])
    path = arm_pairs.write_pair(tmp_path_factory.mktemp("identify_mujoco_pair"), "ur5_ur10",
                                arm_pairs.TRAJECTORY + "\n[sim]\nduration = 12.0\n")
    model = pycoop.Model(pycoop.load_scenario(str(path)).with_overrides({"object.com": com.tolist()}))
    stiff = simulate_mujoco(model.scenario, weld_solimp=STIFF_WELDS)
    box = arm_pairs.PAIRS["ur5_ur10"]
    return model, stiff, (box.mass, com, np.asarray(box.inertia()))


def _check_stiff(case, weld_bound):
    """The run's welds within ``weld_bound`` (m), the chain's 62 base parameters within Z_MAX σ
    (RMS Z_RMS), the object's mass within 1 %, COM 2 mm, inertia 5 % of its largest entry."""
    model, run, (mass, com, inertia) = case
    assert not run.diverged and np.max(run.closure) <= weld_bound
    fit, z = _z(model, *_sensors(run))
    assert fit.rank == 62
    assert np.max(np.abs(z)) <= Z_MAX and np.sqrt(np.mean(z ** 2)) <= Z_RMS, (np.max(np.abs(z)), np.sqrt(np.mean(z ** 2)))
    m, c, i = _object_errors(model, *_sensors(run), mass, com, inertia)
    assert m <= 1e-2 and c <= 2e-3 and i <= 5e-2, (m, c, i)


def test_two_ur5s_stiff_welds(two_ur5):
    # welds open at most 0.04 mm (bound 0.1 mm). The chain: 62 base parameters (as on our own
    # plant, tests/test_chain_fit.py), measured within 2.7 σ, RMS 1.3 σ. The object, arms known:
    # measured m 5e-5 relative, COM 5e-5 m, inertia 3.2 % of its largest entry
    _check_stiff(two_ur5, 1e-4)


def test_two_ur5s_default_welds_break_the_rigid_grasp(two_ur5):
    # MuJoCo's default (soft) welds open up to 1.8 cm along this run: the rigid grasp both fits
    # invert does not hold. Measured: the chain's base parameters up to 84 σ off (RMS 12 σ), the
    # object's mass 4.4 % off, its COM 2 cm, its inertia 11× its largest entry (docs/identify.md)
    model, _, (mass, com, inertia) = two_ur5
    run = simulate_mujoco(model.scenario)
    assert not run.diverged and np.max(run.closure) > 1e-2
    _, z = _z(model, *_sensors(run))
    assert np.max(np.abs(z)) > 10 * Z_MAX and np.sqrt(np.mean(z ** 2)) > 3 * Z_RMS
    m, c, i = _object_errors(model, *_sensors(run), mass, com, inertia)
    assert m > 1e-2 and c > 2e-3 and i > 5e-2, (m, c, i)


def test_ur5_facing_ur10_stiff_welds(ur5_ur10):
    # welds open at most 0.3 mm (bound 0.5 mm). The chain: 62 base parameters, measured within
    # 2.7 σ, RMS 1.2 σ. The object, arms known: measured m 4.1e-4 relative, COM 2.6e-5 m, inertia
    # 4.3 % of its largest entry (the least excited entries are the products of inertia, true 0)
    _check_stiff(ur5_ur10, 5e-4)


def test_ur5_facing_ur10_default_welds_do_not_hold(ur5_ur10):
    # MuJoCo's default welds do not hold this pair: they open 4.3 cm and the run is stopped as
    # diverged after 0.02 s, no log to fit
    model, _, _ = ur5_ur10
    run = simulate_mujoco(model.scenario)
    assert run.diverged and np.max(run.closure) > 1e-2
