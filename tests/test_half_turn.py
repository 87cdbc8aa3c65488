"""A tip turned by π from its target is another root of the pose equations, and is refused.

The rotation residual of the closure and of arm a's inverse kinematics,
vee(½(R_tᵀR − RᵀR_t)), has size sin θ for a tip turned by θ from its target: it vanishes at
θ = π as at θ = 0. So Newton from a warm start about π off converges to a "closed" chain with arm
b's tip turned by 180° from its grasp (or arm a's from its desired pose). The kernels' alignment
output, cos θ, tells the two roots apart; the runtime (pycoop_closure_solve/follow,
pycoop_plant_eval, the controller's measurement and inverse kinematics) and ``check_start``
refuse the false one (PYCOOP_ERR_HALF_TURN).

Independent reference: Pinocchio's forward and inverse kinematics of the same URDF
(tests/reference_spatial.py). The false roots are Pinocchio's inverse kinematics to the true
tip pose turned by π about an axis of the tip frame; Pinocchio's log3 says the turn is 180°.
"""
import ctypes
import re
from pathlib import Path

import numpy as np
import pytest

import pycoop
from pycoop import _abi
from pycoop.controller import Controller, ControllerError
from pycoop.defaults import resolve
from pycoop.errors import ScenarioError

pytest.importorskip("casadi")
pin = pytest.importorskip("pinocchio")
from reference_spatial import random_states  # noqa: E402

HALF_TURN = _abi.Status.ERR_HALF_TURN
#: (tip-frame axis of the turn, seed offset of Pinocchio's inverse kinematics from the true joints):
#: about z the wrist's last joint turns by π; about x the whole wrist moves
AXES = {"z": (np.array([0.0, 0.0, 1.0]), np.array([0, 0, 0, 0, 0, np.pi])),
        "x": (np.array([1.0, 0.0, 0.0]), np.array([0, 0, 0, 0.0, np.pi, 0]))}


def _turned(pose, axis):
    """pin.SE3 ``pose`` turned by π about ``axis`` of its own frame."""
    return pose * pin.SE3(pin.AngleAxis(np.pi, axis).matrix(), np.zeros(3))


def _turn_angle(a, b):
    """(rotation angle of aᵀb by Pinocchio's log3 [rad], distance of the origins [m])."""
    angle = float(np.linalg.norm(pin.log3(a.rotation.T @ b.rotation)))
    return angle, float(np.linalg.norm(a.translation - b.translation))


@pytest.fixture(scope="module", params=sorted(AXES))
def false_b(request, dual_ur5_scenario):
    """Arm b's joints with its tip at its grasp's position, turned by π about a tip axis."""
    _, ref, q_a0, q_b0 = dual_ur5_scenario
    axis, seed = AXES[request.param]
    target = ref.object_pose(q_a0) * ref.grasp[1]
    q_false = ref.arms[1].inverse_kinematics(_turned(target, axis), q_b0 + seed)
    angle, distance = _turn_angle(ref.arms[1].tip_pose(q_false), target)
    assert abs(angle - np.pi) <= 1e-6 and distance <= 1e-9, (angle, distance)   # Pinocchio: 180.0°
    assert np.abs(ref.arms[1].tip_pose(q_b0).actInv(target).toActionMatrix() - np.eye(6)).max() <= 1e-9
    return q_false


@pytest.fixture(scope="module")
def false_a(dual_ur5_scenario):
    """Arm a's joints with its tip at its start pose's position, turned by π about the tip's z."""
    _, ref, q_a0, _ = dual_ur5_scenario
    axis, seed = AXES["z"]
    target = ref.arms[0].tip_pose(q_a0)
    q_false = ref.arms[0].inverse_kinematics(_turned(target, axis), q_a0 + seed)
    angle, distance = _turn_angle(ref.arms[0].tip_pose(q_false), target)
    assert abs(angle - np.pi) <= 1e-6 and distance <= 1e-9, (angle, distance)
    return q_false


def _solve(model, name, q_a, warm):
    """(status, qc, residual) of the runtime's pycoop_closure_solve or _follow from ``warm``."""
    qc, residual, iterations = np.array(warm, dtype=float), np.zeros(6), ctypes.c_int()
    p = _abi.as_pointer
    status = getattr(_abi.runtime(), name)(model.library.table, p(model.kin), p(np.asarray(q_a, float)), p(qc),
                                           p(residual), ctypes.byref(iterations))
    return status, qc, residual


def test_the_header_and_python_agree_on_the_least_alignment():
    header = (Path(__file__).resolve().parents[1] / "cbuild" / "include" / "pycoop.h").read_text()
    value = re.search(r"#define PYCOOP_MIN_ALIGNMENT (\S+)", header).group(1)
    assert float(value) == _abi.MIN_ALIGNMENT


def test_the_residual_alone_cannot_see_the_half_turn(spatial_model, dual_ur5_scenario, false_b):
    # what the runtime judged by before: at the false root the closure residual is zero (so
    # Newton stopped there and the closure was accepted); the alignment is −1 there, +1 at the true one
    _, _, q_a0, q_b0 = dual_ur5_scenario
    closure = spatial_model.create_data().kernel("closure")
    false, true = closure(q_a0, false_b, spatial_model.kin), closure(q_a0, q_b0, spatial_model.kin)
    assert np.abs(false["residual"]).max() <= 1e-9 and np.abs(true["residual"]).max() <= 1e-9
    assert abs(float(false["alignment"][0]) + 1.0) <= 1e-9
    assert abs(float(true["alignment"][0]) - 1.0) <= 1e-9


@pytest.mark.parametrize("name", ["pycoop_closure_solve", "pycoop_closure_follow"])
def test_the_runtime_closure_refuses_the_half_turn(spatial_model, dual_ur5_scenario, false_b, name):
    _, ref, q_a0, q_b0 = dual_ur5_scenario
    # the true root, from a warm start 0.05 rad off in every joint: accepted, Pinocchio's joints
    status, qc, _ = _solve(spatial_model, name, q_a0, q_b0 + 0.05)
    assert status == _abi.Status.OK and np.abs(qc - q_b0).max() <= 1e-10
    # the false root, from itself and from 0.05 rad off it: Newton converges (solve) to a tip
    # turned by π (about some axis: every half turn zeroes the residual, so near one the roots
    # form a surface, not a point), and the runtime refuses it; follow leaves its warm start as it came
    target = ref.object_pose(q_a0) * ref.grasp[1]
    for warm in (false_b, false_b + 0.05):
        status, qc, residual = _solve(spatial_model, name, q_a0, warm)
        assert status == HALF_TURN, _abi.Status(status).name
        if name == "pycoop_closure_solve":
            angle, distance = _turn_angle(ref.arms[1].tip_pose(qc), target)
            assert abs(angle - np.pi) <= 1e-6 and distance <= 1e-9 and np.abs(residual).max() <= 1e-12
        else:
            assert qc.tobytes() == np.asarray(warm, float).tobytes()
    assert "arm b's from its grasp: another root of the closure" in _abi.status_message(HALF_TURN)


def test_a_warm_start_three_radians_off_is_refused_not_closed(spatial_model, dual_ur5_scenario):
    # the defect as found: arm b's wrist joint 3 rad from its true value; Newton converges to the
    # joint turned by π (Pinocchio: the tip 180° from its grasp)
    _, ref, q_a0, q_b0 = dual_ur5_scenario
    warm = q_b0 + np.array([0, 0, 0, 0, 0, 3.0])
    status, qc, _ = _solve(spatial_model, "pycoop_closure_solve", q_a0, warm)
    assert status == HALF_TURN
    angle, distance = _turn_angle(ref.arms[1].tip_pose(qc), ref.object_pose(q_a0) * ref.grasp[1])
    assert abs(angle - np.pi) <= 1e-6 and distance <= 1e-9, (angle, distance)


def test_check_start_refuses_a_half_turned_start(dual_ur5_scenario, false_b, tmp_path):
    path, _, _, q_b0 = dual_ur5_scenario
    vec = lambda v: "[" + ", ".join(repr(float(x)) for x in v) + "]"
    text = Path(path).read_text()
    assert text.count(f"start = {vec(q_b0)}") == 1
    bad = tmp_path / "half_turn.toml"
    bad.write_text(text.replace(f"start = {vec(q_b0)}", f"start = {vec(false_b)}"))
    with pytest.raises(ScenarioError) as err:
        pycoop.Model(str(bad))
    message = str(err.value)
    assert str(bad) in message and "arms[1].start" in message
    assert "arm b's tip is turned by 180° from its grasp: another root of the closure" in message
    assert "ERR_HALF_TURN" in message


@pytest.fixture(scope="module")
def scenario(dual_ur5_scenario):
    from pycoop.scenario import load_scenario
    return load_scenario(str(dual_ur5_scenario[0]))


def test_plant_eval_refuses_a_half_turned_arm_b(scenario, dual_ur5_scenario, false_b):
    from pycoop._pack import pack
    _, _, q_a0, q_b0 = dual_ur5_scenario
    packed = pack(resolve(scenario))
    x = np.concatenate([q_a0, np.zeros(6)])
    p = _abi.as_pointer
    for qc0, want in ((q_b0, _abi.Status.OK), (false_b, HALF_TURN), (false_b + 1e-3, HALF_TURN)):
        qc, tau = np.array(qc0, float), np.zeros(12)
        f, ddq, F, dqc = np.zeros(6), np.zeros(6), np.zeros(12), np.zeros(6)
        status = _abi.runtime().pycoop_plant_eval(ctypes.byref(packed.plant), 0.0, p(x), p(tau), p(ddq), p(f), p(F),
                                                  p(qc), p(dqc))
        assert status == want, _abi.Status(status).name
        if want == HALF_TURN:
            assert qc.tobytes() == np.asarray(qc0, float).tobytes()


def _snapshot(c):
    return bytes(memoryview(c._c).cast("B")), c._memory.tobytes()


def _refused(c, q, status):
    """Step c at t = 0, at rest, with joints q: refused with ``status``, nothing of c changed."""
    before = _snapshot(c)
    with pytest.raises(ControllerError) as err:
        c.step(0.0, q, np.zeros(12), np.zeros(6))
    assert err.value.status == status, str(err.value)
    assert _snapshot(c) == before
    return str(err.value)


def test_the_controller_refuses_a_half_turned_arm_b_reading(scenario, dual_ur5_scenario, false_b):
    _, _, q_a0, q_b0 = dual_ur5_scenario
    c = Controller(scenario)
    message = _refused(c, np.concatenate([q_a0, false_b]), HALF_TURN)
    assert "another root of the closure" in message and "ERR_HALF_TURN" in message
    tau = c.step(0.0, np.concatenate([q_a0, q_b0]), np.zeros(12), np.zeros(6))
    np.testing.assert_array_equal(tau, Controller(scenario).step(0.0, np.concatenate([q_a0, q_b0]), np.zeros(12),
                                                                 np.zeros(6)))


def test_the_controller_inverse_kinematics_refuses_a_half_turn(scenario, dual_ur5_scenario, false_a):
    # arm a's inverse kinematics warm-started from its tip turned by π (q_start): Newton converges
    # to that root of the desired pose, refused before the start-distance check
    _, ref, q_a0, q_b0 = dual_ur5_scenario
    c = Controller(scenario)
    q = np.concatenate([q_a0, q_b0])
    start = np.ctypeslib.as_array(c._c.p.q_start)[:6].copy()
    c._c.p.q_start[:6] = false_a
    message = _refused(c, q, HALF_TURN)
    assert "arm a's from its desired pose: another root of the inverse kinematics" in message
    c._c.p.q_start[:6] = start
    np.testing.assert_array_equal(c.step(0.0, q, np.zeros(12), np.zeros(6)),
                                  Controller(scenario).step(0.0, q, np.zeros(12), np.zeros(6)))


def test_the_python_inverse_kinematics_sees_the_half_turn(spatial_model, false_a):
    # pycoop.desired_path's Newton on the same kernel: from the start it converges with alignment 1;
    # from arm a's false root it stays by it (the residual's Jacobian is singular at a half turn,
    # so its steps do not settle to 1e-12) with alignment −1, which sample_path refuses
    from pycoop.desired_path import _solve_ik, path_parameters_of
    data = spatial_model.create_data()
    out = data.kernel("path")(np.array([0.0]), path_parameters_of(spatial_model))
    parts = (out["position"], out["rotation"], out["twist"], out["dtwist"])
    start = np.array(spatial_model.scenario.arms[0].start, float)
    good, good_alignment = _solve_ik(spatial_model, parts, start, data.kernel("desired"))
    _, bad_alignment = _solve_ik(spatial_model, parts, false_a, data.kernel("desired"))
    assert good is not None and np.abs(good[0] - start).max() <= 1e-9
    assert abs(good_alignment - 1.0) <= 1e-12 and abs(bad_alignment + 1.0) <= 1e-6, (good_alignment, bad_alignment)
    assert bad_alignment <= _abi.MIN_ALIGNMENT


def test_normal_states_are_accepted_and_equal_the_kkt_reference(spatial_model, dual_ur5_scenario):
    # random closed states (reference_spatial.random_states): the runtime closes them from 0.05 rad
    # off (alignment 1), and the forward dynamics equal Pinocchio's KKT solve, as before
    _, ref, q_a0, q_b0 = dual_ur5_scenario
    fd = spatial_model.create_data().kernel("forward_dynamics")
    worst = 0.0
    for s in random_states(ref, q_a0, q_b0, 40, seed=5):
        status, qc, _ = _solve(spatial_model, "pycoop_closure_follow", s.q_a, s.q_b + 0.05)
        assert status == _abi.Status.OK and np.abs(qc - s.q_b).max() <= 1e-10
        data = spatial_model.create_data()
        data.qc = s.q_b.copy()
        out = pycoop.model.forward_dynamics_full(spatial_model, data, s.q_a, s.dq_a, s.tau, s.d_t, s.d_o)
        want = ref.forward_dynamics(s.q_a, s.q_b, s.dq_a, s.tau, s.d_t, s.d_o)
        worst = max(worst, *(np.abs(a - b).max() / np.abs(b).max()
                             for a, b in ((out["ddq"], want.ddq_a), (out["F"], want.F), (out["f"], want.f))))
        alignment = fd(s.q_a, qc, s.dq_a, s.tau, s.d_t, s.d_o, spatial_model.kin, spatial_model.theta())["alignment"]
        assert abs(float(alignment[0]) - 1.0) <= 1e-12
    assert worst <= 1e-9, worst
