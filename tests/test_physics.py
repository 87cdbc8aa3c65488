"""Rung 2: free motion conserves energy; with gravity and torques, power balances."""
import numpy as np

import pycoop
from conftest import random_states, rk4_step


def _rk4(model, q, dq, h, steps, tau):
    def f(x):
        ddq, _ = model.forward_dynamics(x[:3], x[3:], tau)
        return np.concatenate([x[3:], ddq])
    x = np.concatenate([q, dq])
    for _ in range(steps):
        x = rk4_step(f, x, h)
    return x


def test_free_motion_conserves_kinetic_energy(seed_model):
    # RK4 on the independent coordinates, h = 1 ms, 2 s, τ = 0, no gravity, no disturbance:
    # the closed chain is conservative, so E = ½ q̇ᵀEq̇ is constant up to RK4's O(h⁴) error.
    q, dq = random_states(seed_model, 1, seed=0, speed=0.1)[0]
    e0 = seed_model.energy(q, dq)[0]
    x = _rk4(seed_model, q, dq, 1e-3, 2000, np.zeros(6))
    e1 = seed_model.energy(x[:3], x[3:])[0]
    assert abs(e1 - e0) / e0 <= 1e-6
    # E from the energy kernel equals ½ q̇ᵀ(TᵀH)q̇ from the model terms
    t = seed_model.terms(q, dq)
    np.testing.assert_allclose(e0, 0.5 * dq @ t["E"] @ dq, rtol=1e-12)


def test_power_balance_with_gravity():
    # d(KE + PE)/dt = q̇_tᵀ(τ − d_t) − ẋ_oᵀd_o; dE/dt by a central difference along the
    # state derivative (h = 1e-6: truncation ~1e-12, rounding ~1e-10 of E), tolerance 1e-7 W.
    model = pycoop.Model(pycoop.load_scenario("seed").with_overrides({"world.gravity": [0.0, -9.81]}))
    rng = np.random.default_rng(6)
    for q, dq in random_states(model, 5, seed=7):
        tau, d_t, d_o = rng.normal(size=6), rng.normal(size=6) * 0.3, rng.normal(size=3) * 0.3
        ddq, _ = model.forward_dynamics(q, dq, tau, d_t, d_o)
        h = 1e-6
        e = lambda s: sum(model.energy(q + s * dq, dq + s * ddq))
        de_dt = (e(h) - e(-h)) / (2 * h)
        t = model.terms(q, dq)
        dqt = t["T"] @ dq
        dxo = model.object_state(q, dq)[1]
        power = dqt @ (tau - d_t) - dxo @ d_o
        assert abs(de_dt - power) <= 1e-7 * max(1.0, abs(power))
