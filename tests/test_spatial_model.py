"""The spatial model (two UR5s from example-robot-data carrying a box, generated and compiled
at test time) against the independent Pinocchio reference (tests/reference_spatial.py: CRBA,
RNEA, frame Jacobians and a full-coordinate KKT solve, sharing no derivation with symbolic/),
and its own ladder: TᵀBᵀ = 0, the projected equation, the W identity, the closure.

States: ``reference_spatial.random_states`` around the nominal pose of tests/dual_ur5.py (seeded;
σ_min of both Jacobians ≥ 0.05). Tolerances: 1e-9 relative, the spatial model's acceptance bound.
"""
import numpy as np
import pytest

import pycoop
from conftest import rel_err

pytest.importorskip("pinocchio")
from reference_spatial import random_states  # noqa: E402

COUNT = 200


@pytest.fixture(scope="module")
def states(dual_ur5_scenario):
    _, ref, q_a0, q_b0 = dual_ur5_scenario
    return random_states(ref, q_a0, q_b0, COUNT, seed=11)


def _data_at(model, state):
    """A Data whose closure warm start is the reference's arm-b joints (the same branch)."""
    data = model.create_data()
    data.qc = state.q_b.copy()
    return data


def test_model_is_spatial_with_the_contract_dimensions(spatial_model):
    m = spatial_model
    assert (m.n, m.n_task, m.closure.kernels_close) == (6, 6, False)
    assert len(m.kin_names) == 219 and len(m.theta_names) == 130
    assert m.theta_names[:10] == ("a.link1.m", "a.link1.mcx", "a.link1.mcy", "a.link1.mcz", "a.link1.Ixx",
                                  "a.link1.Ixy", "a.link1.Iyy", "a.link1.Ixz", "a.link1.Iyz", "a.link1.Izz")
    assert m.theta_names[-10:] == ("object.m", "object.mcx", "object.mcy", "object.mcz", "object.Ixx",
                                   "object.Ixy", "object.Iyy", "object.Ixz", "object.Iyz", "object.Izz")


def test_layouts_equal_the_references(spatial_model, dual_ur5_scenario):
    # kin and Θ packed by pycoop.urdf from the scenario equal the reference's, from Pinocchio's parse
    ref = dual_ur5_scenario[1]
    assert rel_err(spatial_model.kin, ref.kin()) <= 1e-12
    assert rel_err(spatial_model.theta(), ref.theta()) <= 1e-12


def test_closure_equals_the_reference(spatial_model, states):
    for s in states[:50]:
        data = _data_at(spatial_model, s)
        qc = pycoop.model.dependent(spatial_model, data, s.q_a)
        assert np.max(np.abs(qc - s.q_b)) <= 1e-10, (qc, s.q_b)
        assert np.max(np.abs(pycoop.model.closure_residual(spatial_model, data, s.q_a))) <= 1e-12


def test_forward_dynamics_equal_the_kkt_reference(spatial_model, dual_ur5_scenario, states):
    ref = dual_ur5_scenario[1]
    worst = {"ddq": 0.0, "F": 0.0, "f": 0.0}
    for s in states:
        data = _data_at(spatial_model, s)
        out = pycoop.model.forward_dynamics_full(spatial_model, data, s.q_a, s.dq_a, s.tau, s.d_t, s.d_o)
        want = ref.forward_dynamics(s.q_a, s.q_b, s.dq_a, s.tau, s.d_t, s.d_o)
        for key, got, ref_value in (("ddq", out["ddq"], want.ddq_a), ("F", out["F"], want.F), ("f", out["f"], want.f)):
            worst[key] = max(worst[key], rel_err(got, ref_value))
        assert rel_err(out["dqc"], ref.dependent_rates(s.q_a, s.q_b, s.dq_a)) <= 1e-9
    assert max(worst.values()) <= 1e-9, worst


def test_reduced_terms_equal_the_reference(spatial_model, dual_ur5_scenario, states):
    # H, G, T, Bᵀ and N q̇ (N itself is not unique) from full coordinates
    ref = dual_ur5_scenario[1]
    for s in states[:100]:
        t = pycoop.model.terms(spatial_model, _data_at(spatial_model, s), s.q_a, s.dq_a)
        r = ref.reduced_terms(s.q_a, s.q_b, s.dq_a)
        for key, got, want in (("H", t["H"], r.H), ("G", t["G"], r.G), ("T", t["T"], r.T),
                               ("Bt", t["B"].T, r.Bt), ("Ndq", t["N"] @ s.dq_a, r.Ndq), ("A", t["A"], r.A),
                               ("Tdot_dq", t["Tdot"] @ s.dq_a, r.Tdot_dq)):
            assert rel_err(got, want) <= 1e-9, key


def test_projected_equation_and_internal_force_direction(spatial_model, states):
    # TᵀBᵀ = 0 and Tᵀ(τ − H q̈ − N q̇ − G − d) = 0, d = d_t − Aᵀd_o (d_o applied to the object)
    for s in states[:100]:
        data = _data_at(spatial_model, s)
        t = pycoop.model.terms(spatial_model, data, s.q_a, s.dq_a)
        ddq = pycoop.model.forward_dynamics(spatial_model, data, s.q_a, s.dq_a, s.tau, s.d_t, s.d_o)[0]
        T = t["T"]
        assert np.max(np.abs(T.T @ t["B"].T)) <= 1e-9 * np.max(np.abs(T)) * np.max(np.abs(t["B"]))
        d = s.d_t - t["A"].T @ s.d_o
        residual = T.T @ (s.tau - t["H"] @ ddq - t["N"] @ s.dq_a - t["G"] - d)
        assert np.max(np.abs(residual)) <= 1e-9 * np.max(np.abs(T.T @ s.tau))


def test_regressor_identity(spatial_model, states):
    # W(q, q̇, q̇_r, q̈_r) Θ = H q̈_r + N q̇_r + G at random q̇_r, q̈_r
    rng = np.random.default_rng(3)
    theta = spatial_model.theta()
    for s in states[:100]:
        data = _data_at(spatial_model, s)
        dqr, ddqr = rng.normal(0, 0.5, 6), rng.normal(0, 2.0, 6)
        W = pycoop.model.regressor(spatial_model, data, s.q_a, s.dq_a, dqr, ddqr)
        t = pycoop.model.terms(spatial_model, data, s.q_a, s.dq_a)
        assert W.shape == (12, 130)
        assert rel_err(W @ theta, t["H"] @ ddqr + t["N"] @ dqr + t["G"]) <= 1e-9


def test_energy_equals_the_reference(spatial_model, dual_ur5_scenario, states):
    ref = dual_ur5_scenario[1]
    for s in states[:50]:
        kinetic, potential = pycoop.model.energy(spatial_model, _data_at(spatial_model, s), s.q_a, s.dq_a)
        want_k, want_p = ref.energy(s.q_a, s.q_b, s.dq_a)
        assert abs(kinetic - want_k) <= 1e-9 * max(abs(want_k), 1.0)
        assert abs(potential - want_p) <= 1e-9 * max(abs(want_p), 1.0)


def test_free_chain_conserves_energy_under_rk4(spatial_model, states):
    # zero torque, gravity as potential: RK4 at 1 ms over 0.2 s; the drift shrinks ~16× when the
    # step halves (integration error, not a model error)
    s = states[0]
    def drift(h):
        data = _data_at(spatial_model, s)
        q, dq = s.q_a.copy(), s.dq_a.copy()
        e0 = sum(pycoop.model.energy(spatial_model, data, q, dq))
        f = lambda q, dq: pycoop.model.forward_dynamics(spatial_model, data, q, dq, np.zeros(12))[0]
        for _ in range(int(round(0.2 / h))):
            k1q, k1v = dq, f(q, dq)
            k2q, k2v = dq + h / 2 * k1v, f(q + h / 2 * k1q, dq + h / 2 * k1v)
            k3q, k3v = dq + h / 2 * k2v, f(q + h / 2 * k2q, dq + h / 2 * k2v)
            k4q, k4v = dq + h * k3v, f(q + h * k3q, dq + h * k3v)
            q, dq = q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q), dq + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        return abs(sum(pycoop.model.energy(spatial_model, data, q, dq)) - e0) / abs(e0)
    coarse, fine = drift(2e-3), drift(1e-3)
    assert fine <= 1e-8 and coarse > 8 * fine, (coarse, fine)


def test_singular_arm_is_refused_naming_the_closure(spatial_model):
    # arm a stretched out (elbow joint 3 at 0): its Jacobian is singular
    q = np.array(spatial_model.scenario.arms[0].start, dtype=float)
    q[2] = 0.0
    with pytest.raises(pycoop.SingularConfigurationError, match="arm b's closure failed.*arm a's Jacobian.* singular"):
        spatial_model.terms(q, np.zeros(6))
