"""Properties of the closed-chain model at random states: the first rung of docs/verification.md's ladder
("How we know it is right")."""
import numpy as np
import pytest

from conftest import random_states, rel_err
from pycoop.benchmarks.independent_dynamics import closure_residual, dependent_newton

STATES = 20


@pytest.fixture(scope="module")
def states(seed_model):
    return random_states(seed_model, STATES, seed=1)


def test_t_transpose_b_transpose_is_zero(seed_model, states):
    # TᵀBᵀ = 0 (eq. 18); relative to |T||B|
    for q, dq in states:
        t = seed_model.terms(q, dq)
        scale = np.linalg.norm(t["T"]) * np.linalg.norm(t["B"])
        assert np.max(np.abs(t["T"].T @ t["B"].T)) <= 1e-12 * scale


def test_e_symmetric_positive_definite(seed_model, states):
    for q, dq in states:
        e = seed_model.terms(q, dq)["E"]
        assert np.max(np.abs(e - e.T)) <= 1e-12 * np.max(np.abs(e))
        assert np.min(np.linalg.eigvalsh(0.5 * (e + e.T))) > 0.0


def test_e_dot_minus_two_tn_is_skew(seed_model, states):
    # Ė by a central difference along q(t) = q + t q̇ (error O(h²) ≈ 1e-10 relative at h = 1e-5);
    # the symmetric part of Ė − 2TᵀN must vanish to that accuracy (tolerance 1e-7 of |Ė|).
    h = 1e-5
    for q, dq in states:
        t = seed_model.terms(q, dq)
        e_dot = (seed_model.terms(q + h * dq, dq)["E"] - seed_model.terms(q - h * dq, dq)["E"]) / (2 * h)
        s = e_dot - 2 * t["T"].T @ t["N"]
        assert np.max(np.abs(s + s.T)) <= 1e-7 * max(np.max(np.abs(e_dot)), 1.0)


def test_regressor_reproduces_dynamics(seed_model, states):
    rng = np.random.default_rng(2)
    theta = seed_model.theta()
    for q, dq in states:
        dqr, ddqr = rng.normal(size=3), rng.normal(size=3)
        t = seed_model.terms(q, dq)
        lhs = seed_model.regressor(q, dq, dqr, ddqr) @ theta
        rhs = t["H"] @ ddqr + t["N"] @ dqr + t["G"]
        assert rel_err(lhs, rhs) <= 1e-12


def test_regressor_with_gravity():
    import pycoop
    model = pycoop.Model(pycoop.load_scenario("seed").with_overrides({"world.gravity": [0.0, -9.81]}))
    q, dq = random_states(model, 1, seed=3)[0]
    t = model.terms(q, dq)
    lhs = model.regressor(q, dq, np.zeros(3), np.zeros(3)) @ model.theta()
    assert rel_err(lhs, t["N"] @ np.zeros(3) + t["G"]) <= 1e-12


def test_closure_residual_and_independent_newton(seed_model, states):
    # Ω(q) closes the chain, and agrees with an independent Newton solve (independent_dynamics)
    for q, _ in states:
        qc = seed_model.dependent(q)
        assert np.max(np.abs(seed_model.closure_residual(q))) <= 1e-12
        assert np.max(np.abs(closure_residual(q, qc, seed_model.kin))) <= 1e-12
        qn = dependent_newton(q, qc + 1e-3, seed_model.kin)
        np.testing.assert_allclose(qn, qc, rtol=0, atol=1e-11)


def test_plant_fast_paths_agree_with_forward_dynamics(seed_model, states):
    # plant_rhs (q̈ only, by directional derivatives) and ∂q̈/∂τ (q̈ is affine in τ) against
    # the full forward dynamics: same q̈ to 1e-12 relative, and q̈(τ + Δ) = q̈(τ) + (∂q̈/∂τ)Δ.
    data = seed_model.create_data()
    rhs, fd = data.kernel("plant_rhs"), data.kernel("forward_dynamics")
    rng = np.random.default_rng(4)
    kin, theta, qc = seed_model.kin, seed_model.theta(), np.zeros(3)
    for q, dq in states:
        tau, d_t, d_o, delta = rng.normal(size=6), rng.normal(size=6), rng.normal(size=3), rng.normal(size=6)
        full = fd(q, qc, dq, tau, d_t, d_o, kin, theta)
        assert rel_err(rhs(q, qc, dq, tau, d_t, d_o, kin, theta)["ddq"], full["ddq"]) <= 1e-12
        moved = fd(q, qc, dq, tau + delta, d_t, d_o, kin, theta)["ddq"]
        assert rel_err(full["ddq"] + full["ddq_dtau"] @ delta, moved) <= 1e-12
