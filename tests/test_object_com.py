"""The object's ten inertial parameters: a centre of mass away from the object frame.

The two UR5s of tests/dual_ur5.py carry the box with its COM at ``COM`` (3–8 cm off the object
frame in every axis). The independent reference is tests/reference_spatial.py with the object as
Pinocchio's ``pin.Inertia(m, c, I_c)`` (its spatial inertia at the frame's origin, Pinocchio's
Motion/Force algebra for the bias wrench) in the full-coordinate KKT solve, which shares no
derivation with symbolic/. The model is the dual-ur5 one (the COM is a Θ entry, a kernel input, so
the compiled model is the same as at c = 0).
"""
import numpy as np
import pytest

import pycoop
from conftest import rel_err, write_dual_ur5

pytest.importorskip("pinocchio")
import pinocchio as pin  # noqa: E402
from reference_spatial import SpatialReference, random_states  # noqa: E402

COM = np.array([0.05, -0.03, 0.08])      # m, object frame
COUNT = 100
#: the relative tolerance of every reference comparison below (largest measured on these states:
#: 2e-15 for H, G and the energies, 1.3e-14 for N q̇, 3.4e-14 for q̈, F and f through the 30 × 30
#: KKT solve, 3e-14 for W Θ against the reference's τ − d − Bᵀf)
RTOL = 1e-12


@pytest.fixture(scope="module")
def offset(spatial_cache, tmp_path_factory):
    """(model, reference with the COM offset, states) of the box with its COM at COM."""
    import dual_ur5
    folder = tmp_path_factory.mktemp("object_com")
    path, ref0, q_a0, q_b0 = write_dual_ur5(folder, extra=f"com = {COM.tolist()}\n")
    urdf = dual_ur5.example_robot_data_ur5()
    ref = SpatialReference(urdf, urdf, "base_link", "tool0", dual_ur5.BASE_A, dual_ur5.BASE_B, dual_ur5.GRASP_A,
                           dual_ur5.GRASP_B, dual_ur5.OBJECT_MASS, dual_ur5.OBJECT_INERTIA, dual_ur5.GRAVITY,
                           object_com=COM)
    model = pycoop.Model(str(path))
    return model, ref, random_states(ref, q_a0, q_b0, COUNT, seed=23)


def _data_at(model, state):
    data = model.create_data()
    data.qc = state.q_b.copy()
    return data


def test_theta_is_pinocchios_dynamic_parameters_about_the_frame(offset):
    model, ref, _ = offset
    names = model.theta_names
    assert names[-10:] == tuple(f"object.{k}" for k in ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz",
                                                         "Iyz", "Izz"))
    # reference: pin.Inertia(m, c, I_c).toDynamicParameters() (the parallel-axis theorem by Pinocchio)
    np.testing.assert_allclose(model.theta()[-10:], ref.body.toDynamicParameters(), rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(model.theta()[-9:-6], 4.0 * COM, rtol=1e-15)


def test_forward_dynamics_equal_the_kkt_reference(offset):
    model, ref, states = offset
    worst = {"ddq": 0.0, "F": 0.0, "f": 0.0}
    for s in states:
        out = pycoop.model.forward_dynamics_full(model, _data_at(model, s), s.q_a, s.dq_a, s.tau, s.d_t, s.d_o)
        want = ref.forward_dynamics(s.q_a, s.q_b, s.dq_a, s.tau, s.d_t, s.d_o)
        for key, got, ref_value in (("ddq", out["ddq"], want.ddq_a), ("F", out["F"], want.F), ("f", out["f"], want.f)):
            worst[key] = max(worst[key], rel_err(got, ref_value))
    assert max(worst.values()) <= RTOL, worst


def test_reduced_terms_equal_the_reference(offset):
    model, ref, states = offset
    for s in states:
        t = pycoop.model.terms(model, _data_at(model, s), s.q_a, s.dq_a)
        r = ref.reduced_terms(s.q_a, s.q_b, s.dq_a)
        for key, got, want in (("H", t["H"], r.H), ("G", t["G"], r.G), ("Ndq", t["N"] @ s.dq_a, r.Ndq)):
            assert rel_err(got, want) <= RTOL, key


def test_regressor_identity_with_the_com_off_the_frame(offset):
    # W Θ = H q̈_r + N q̇_r + G at random q̇_r, q̈_r (H, N, G the model's, held to the reference
    # above), and at q̇_r = q̇, q̈_r = q̈ of the reference's KKT solve W Θ = τ − d − Bᵀf (the
    # reduced equation of reference_spatial's docstring, every term from the reference)
    model, ref, states = offset
    rng = np.random.default_rng(5)
    theta = model.theta()
    for s in states:
        data = _data_at(model, s)
        dqr, ddqr = rng.normal(0, 0.5, 6), rng.normal(0, 2.0, 6)
        W = pycoop.model.regressor(model, data, s.q_a, s.dq_a, dqr, ddqr)
        t = pycoop.model.terms(model, data, s.q_a, s.dq_a)
        assert W.shape == (12, 130)
        assert rel_err(W @ theta, t["H"] @ ddqr + t["N"] @ dqr + t["G"]) <= RTOL
        acc = ref.forward_dynamics(s.q_a, s.q_b, s.dq_a, s.tau, s.d_t, s.d_o)
        r = ref.reduced_terms(s.q_a, s.q_b, s.dq_a)
        W = pycoop.model.regressor(model, data, s.q_a, s.dq_a, s.dq_a, acc.ddq_a)
        assert rel_err(W @ theta, s.tau - (s.d_t - r.A.T @ s.d_o) - r.Bt @ acc.f) <= RTOL


def test_energy_equals_the_reference(offset):
    model, ref, states = offset
    for s in states[:30]:
        kinetic, potential = pycoop.model.energy(model, _data_at(model, s), s.q_a, s.dq_a)
        want_k, want_p = ref.energy(s.q_a, s.q_b, s.dq_a)
        assert abs(kinetic - want_k) <= RTOL * max(abs(want_k), 1.0)
        assert abs(potential - want_p) <= RTOL * max(abs(want_p), 1.0)


def test_reference_object_is_pinocchios_body():
    # the reference's object terms are Pinocchio's rigid body: its wrench at the frame's origin
    # for a classical acceleration equals Newton–Euler about the COM moved to the origin (the
    # closed form of the COM's acceleration, m(a_c − g) and I_c α + ω × I_c ω + c × m(a_c − g))
    rng = np.random.default_rng(2)
    mass, c = 3.0, np.array([0.04, 0.07, -0.05])
    inertia = np.diag([0.05, 0.04, 0.03])
    ref = SpatialReference.__new__(SpatialReference)
    ref.mass, ref.com, ref.inertia, ref.gravity = mass, c, inertia, np.array([0.0, 0.0, -9.81])
    ref.body = pin.Inertia(mass, c, inertia)
    for _ in range(20):
        pose = pin.SE3.Random()
        R = pose.rotation
        twist, acc = rng.normal(size=6), rng.normal(size=6)
        Mo, co, Go = ref._object_terms(pose, twist)
        wrench = Mo @ acc + co + Go
        v, w, dv, dw = twist[:3], twist[3:], acc[:3], acc[3:]
        cw, iw = R @ c, R @ inertia @ R.T
        a_com = dv + np.cross(dw, cw) + np.cross(w, np.cross(w, cw))
        force = mass * (a_com - ref.gravity)
        moment = iw @ dw + np.cross(w, iw @ w) + np.cross(cw, force)
        np.testing.assert_allclose(wrench, np.concatenate([force, moment]), rtol=1e-12, atol=1e-12)


LOOP = """
[control]
kp = 0.5
ki = 20.0
gamma = 20.0
lambda_p = 10.0
boundary_layer = 0.05
adapt = {adapt}
adaptation_gain = 200.0

[sim]
duration = 6.0

[desired_force]
offset = [10.0, 0.0, 0.0, 0.0, 0.0, 0.0]

[estimates]
object_mass = 5.0
object_inertia = {inertia}
object_com = [0.0, 0.0, 0.0]
"""


def _loop_run(folder, adapt):
    import dual_ur5
    inertia = "[" + ", ".join(repr(float(x)) for x in dual_ur5.OBJECT_INERTIA) + "]"
    extra = f"com = {COM.tolist()}\n" + LOOP.format(adapt=adapt, inertia=inertia)
    folder.mkdir()
    path, _, _, _ = write_dual_ur5(folder, extra=extra)
    return pycoop.simulate(str(path))


def test_closed_loop_adapts_an_unknown_com(spatial_cache, tmp_path):
    # the COM 5-8 cm off the object frame, estimated as 0 (the frame) and the mass as 5 kg (true 4):
    # adapting m and m·c, the loop converges (measured: the position error of the last second
    # 6.0e-5 rad from 1.1e-3 in the first 0.5 s, m̂ 3.998 kg, m̂c (0.190, −0.140, 0.131) against
    # (0.2, −0.12, 0.32) kg m: the default path's small rotations show m·c_z least); adapting m
    # alone leaves an error 66 times larger (4.0e-3 rad)
    run = _loop_run(tmp_path / "adapt_com", '["object.m", "object.mcx", "object.mcy", "object.mcz"]')
    assert not run.diverged and np.max(run.closure) <= 1e-10
    ep = np.abs(run.e_p)
    early, late = ep[run.t < 0.5].max(), ep[run.t >= 5.0].max()
    assert late <= 1e-4 and late <= early / 10, (early, late)
    names = list(run.theta_names)
    m_hat, mcx, mcy = (run.theta_hat[-1, names.index(f"object.{k}")] for k in ("m", "mcx", "mcy"))
    assert abs(m_hat - 4.0) <= 0.04 and abs(mcx - 4.0 * COM[0]) <= 0.02 and abs(mcy - 4.0 * COM[1]) <= 0.03
    assert np.abs(run.e_f[run.t >= 5.0]).max() <= 0.01
    mass_only = _loop_run(tmp_path / "mass_only", '["object.m"]')
    assert np.abs(mass_only.e_p[mass_only.t >= 5.0]).max() >= 20 * late
