"""The spatial controller under bad readings: absurd joint readings, a first reading or arm b off
the closure, the limits derived from the URDF and a fast reading, on the two UR5s of
tests/dual_ur5.py.

The readings are the measurements of the scenario's own closed-loop run (``pycoop.simulate``);
a faulty tick replaces one of them. Reference values: the readings a user reported; the URDF's limits
as Pinocchio's parser reads them; a fresh controller, or one that never saw the bad reading; a
numpy eigen-decomposition for the projection of Θ̂. The rule shown for every refusal: a step
that refuses changes no byte of the controller or its memory, and the steps after it are bit for
bit those of a controller that never saw the bad reading.
"""
import ctypes

import numpy as np
import pytest

import pycoop
from pycoop import _abi, limits
from pycoop.controller import Controller, ControllerError
from pycoop.defaults import resolve
from pycoop.errors import SingularConfigurationError
from pycoop.scenario import load_scenario

pytest.importorskip("pinocchio")

TICKS = 200


@pytest.fixture(scope="module")
def scenario(dual_ur5_scenario):
    return load_scenario(str(dual_ur5_scenario[0]))


@pytest.fixture(scope="module")
def run(scenario):
    """The scenario's own closed loop, 0.25 s: its measurements are the good readings."""
    return pycoop.simulate(scenario, duration=0.25)


def reading(run, k):
    """(t, q, dq, f) of tick k; arm b's rates are checked by the controller but not used by its
    law, and zeros stand in for them (as tests/test_spatial_loop.py does)."""
    return run.t[k], run.q[k].copy(), np.concatenate([run.dq[k], np.zeros(6)]), run.f[k].copy()


def snapshot(c):
    """Every byte of the controller's struct and of its memory."""
    return bytes(memoryview(c._c).cast("B")), c._memory.tobytes()


def refused_without_a_trace(c, t, q, dq, f, status):
    """Step c at a bad reading: refused with ``status``, and nothing of c changed."""
    before = snapshot(c)
    with pytest.raises((ControllerError, SingularConfigurationError)) as err:
        c.step(t, q, dq, f)
    assert getattr(err.value, "status", _abi.Status.ERR_SINGULAR) == status, str(err.value)
    assert snapshot(c) == before
    return str(err.value)


def assert_recovers(c, scenario, run, first, last, bad_tick=None):
    """Ticks first..last-1 of c equal, bit for bit, those of a controller fed the same good
    readings from tick 0 (skipping ``bad_tick``, the tick that c refused)."""
    reference = Controller(scenario)
    for k in range(first):
        if k != bad_tick:
            reference.step(*reading(run, k))
    for k in range(first, last):
        np.testing.assert_array_equal(c.step(*reading(run, k)), reference.step(*reading(run, k)),
                                      err_msg=f"tick {k}")
    np.testing.assert_array_equal(c.estimates(), reference.estimates())


# --------------------------------------------------------------------------- absurd joint readings
@pytest.mark.parametrize("joint, value", [(0, 1e300), (0, -1e300), (3, 7.0), (8, -3.3), (11, 1e9)])
def test_an_absurd_joint_reading_is_refused_and_the_next_tick_works(scenario, run, joint, value):
    # a joint reading of 1e300 at tick 1 is refused, and the next ticks equal a controller that
    # never saw it (let in, it leaves every later step without convergence); joint 3 beyond the
    # URDF's ±2π, arm b's elbow (8) beyond ±π
    c = Controller(scenario)
    c.step(*reading(run, 0))
    t, q, dq, f = reading(run, 1)
    q[joint] = value
    message = refused_without_a_trace(c, t, q, dq, f, _abi.Status.ERR_MEASUREMENT)
    assert f"q[{joint}] = {value:g}" in message and "limits.position" in message
    assert_recovers(c, scenario, run, 1, 40, bad_tick=1)


def test_the_inverse_kinematics_warm_start_stays_on_its_own_wrapped_branch(scenario, run):
    # a reading of arm a on another 2π branch (the same pose) is accepted; the desired motion
    # stays on the inverse kinematics' own branch, wrapped to [−π, π] (not the measured one)
    c, reference = Controller(scenario), Controller(scenario)
    # the last solution (n_coordinates) closes an iterative model's memory
    memory_solution = slice(-c.n_coordinates, None)
    for k in range(5):
        t, q, dq, f = reading(run, k)
        reference.step(t, q, dq, f)
        if k == 2:
            q[0] += 2 * np.pi                       # start −0.24 rad: 6.04 rad, inside its 2π + 0.1
        c.step(t, q, dq, f)
        solution = c._memory[memory_solution][:6]
        assert np.all(np.abs(solution) <= np.pi)
        np.testing.assert_allclose(solution, reference._memory[memory_solution][:6], rtol=0, atol=1e-12)
    for k in range(5, 40):
        # trig of q and q + 2π differ by round-off only
        np.testing.assert_allclose(c.step(*reading(run, k)), reference.step(*reading(run, k)), rtol=1e-9,
                                   atol=1e-9, err_msg=f"tick {k}")


# --------------------------------------------------------------------------- a first reading off the closure
def test_a_first_reading_off_the_closure_is_refused(scenario, run):
    # a glitch (arm a's shoulder +1.5 rad at tick 0 only) leaves arm b's reading off the closure
    # by far more than limits.closure: refused, and the next first tick works
    c = Controller(scenario)
    t, q, dq, f = reading(run, 0)
    q[1] += 1.5
    message = refused_without_a_trace(c, t, q, dq, f, _abi.Status.ERR_MEASUREMENT)
    assert "limits.closure" in message
    assert_recovers(c, scenario, run, 0, 40)


def test_a_glitch_in_the_first_reading_does_not_move_the_desired_branch(scenario, run):
    # with the closure check relaxed, the glitch is accepted; the inverse kinematics starts at the
    # scenario's start, not at the reading, so from tick 1 the position error is a fresh
    # controller's (before, measured on these readings: max |e_p| 2.28 rad over ticks 1-199 and
    # torques to 1.5e4 N m; a fresh controller 1.08e-2 rad)
    relaxed = scenario.with_overrides({"limits.closure": 10.0})
    c, fresh = Controller(relaxed), Controller(relaxed)
    t, q, dq, f = reading(run, 0)
    q[1] += 1.5
    c.step(t, q, dq, f)
    fresh.step(*reading(run, 0))
    np.testing.assert_array_equal(c._c.q_d[:6], fresh._c.q_d[:6])     # the same desired joints at tick 0
    worst = 0.0
    for k in range(1, TICKS):
        c.step(*reading(run, k))
        fresh.step(*reading(run, k))
        np.testing.assert_allclose(c.errors()[0], fresh.errors()[0], rtol=0, atol=1e-9, err_msg=f"tick {k}")
        worst = max(worst, np.abs(c.errors()[0]).max())
    # the run's own tracking error (its controller saw the same readings), far from a branch (2.28 rad)
    assert worst <= 1.001 * np.abs(run.e_p[1:TICKS]).max() + 1e-9 and worst < 0.1, worst


def test_a_first_solution_far_from_the_start_is_refused(scenario, run):
    # q_start moved by 1 rad on the shoulder: the first solution of the inverse kinematics is then
    # farther than PYCOOP_START_TOLERANCE from it (or Newton fails): refused, nothing changed
    c = Controller(scenario)
    c._c.p.q_start[1] += 1.0
    refused_without_a_trace(c, *reading(run, 0), _abi.Status.ERR_NO_CONVERGENCE)
    c._c.p.q_start[1] -= 1.0
    assert_recovers(c, scenario, run, 0, 20)


# --------------------------------------------------------------------------- arm b off the closure
def test_arm_b_off_the_closure_is_refused(scenario, run, dual_ur5_scenario):
    ref = dual_ur5_scenario[1]
    c = Controller(scenario)
    c.step(*reading(run, 0))
    t, q, dq, f = reading(run, 1)
    # 2 rad on every joint of arm b: refused, the torques unchanged
    bad = q.copy()
    bad[6:] += 2.0
    refused_without_a_trace(c, t, bad, dq, f, _abi.Status.ERR_MEASUREMENT)
    # within the joints' ranges and off the closure: the closure check itself; Pinocchio's
    # residual (position m, rotation rad) says how far the reading is from closing the chain
    limit = c.limits["max_closure"]
    for offset, accepted in ((1e-4, True), (0.4, False)):
        bad = q.copy()
        bad[6:] += offset
        residual = np.abs(ref.closure_residual(bad[:6], bad[6:])).max()
        assert (residual < 0.5 * limit) if accepted else (residual > 2 * limit), residual
        if accepted:
            np.testing.assert_allclose(Controller(scenario).step(t, bad, dq, f), Controller(scenario).step(t, q, dq, f),
                                       rtol=0, atol=1.0)     # a sub-mm reading error moves τ a little
        else:
            message = refused_without_a_trace(c, t, bad, dq, f, _abi.Status.ERR_MEASUREMENT)
            assert "limits.closure" in message
    assert_recovers(c, scenario, run, 1, 40)


# --------------------------------------------------------------------------- limits from the URDF, and a fast reading
def test_auto_limits_are_the_urdfs(scenario, dual_ur5_scenario):
    import pinocchio as pin
    import dual_ur5
    model = pin.buildModelFromUrdf(str(dual_ur5.example_robot_data_ur5()))
    lower, upper = model.lowerPositionLimit[:6], model.upperPositionLimit[:6]
    auto = Controller(scenario).limits
    # both arms are the same UR5: its limits twice
    assert auto["max_speed"] == pytest.approx(limits.URDF_SPEED_FACTOR * model.velocityLimit[:6].max(), rel=1e-15)
    np.testing.assert_allclose(auto["max_torque"], np.tile(model.effortLimit[:6], 2), rtol=1e-15)
    np.testing.assert_allclose(auto["max_position"],
                               np.tile(np.maximum(-lower, upper) + limits.POSITION_MARGIN, 2), rtol=1e-15)
    assert auto["max_closure"] == limits.CLOSURE_BOUND
    assert auto["max_speed"] == pytest.approx(4.8) and max(auto["max_torque"]) == 150.0   # was 200 rad/s, 4.8e5 N m


def test_set_limits_override_the_auto_ones(scenario):
    c = Controller(scenario.with_overrides({"limits.position": [3.0] * 6, "limits.closure": 0.002,
                                            "limits.speed": 2.0, "limits.torque": 99.0}))
    assert c.limits["max_position"] == (3.0,) * 12 and c.limits["max_closure"] == 0.002
    assert c.limits["max_speed"] == 2.0 and c.limits["max_torque"] == (99.0,) * 12


def test_a_fast_reading_is_refused(scenario, run):
    # dq = ±20 rad/s at tick 1, past the "auto" limits.speed (1.5 × the URDF's velocity limit):
    # refused
    # (let in, it gives 8.9e4 N m and m̂ = 557 kg for good)
    c = Controller(scenario)
    c.step(*reading(run, 0))
    t, q, dq, f = reading(run, 1)
    dq[:6] = 20.0 * np.array([-1, 1, -1, 1, -1, 1])
    message = refused_without_a_trace(c, t, q, dq, f, _abi.Status.ERR_MEASUREMENT)
    assert "limits.speed" in message
    assert_recovers(c, scenario, run, 1, 40, bad_tick=1)


def test_auto_limits_and_the_projection_never_act_on_the_normal_run(scenario):
    long_run = pycoop.simulate(scenario, duration=6.0)        # one period of the path
    assert not long_run.diverged
    lim = Controller(scenario).limits
    assert np.abs(long_run.dq).max() < 0.25 * lim["max_speed"]          # 0.51 rad/s against 4.8
    assert np.all(np.abs(long_run.tau).max(axis=0) < 0.5 * np.array(lim["max_torque"]))   # 52 N m of 150
    assert np.all(np.abs(long_run.q).max(axis=0) < np.array(lim["max_position"]))
    # Θ̂'s object body stays well inside the consistent set along the run (so the projection never acted)
    names = long_run.theta_names
    for theta in long_run.theta_hat[::100]:
        assert min_pseudo_inertia_eigenvalue(object_body(theta, names)) > 1e3 * _abi.MIN_PSEUDO_INERTIA


def object_body(theta, names):
    """The object's 10 parameters in Θ (m, m c, Ixx, Ixy, Iyy, Ixz, Iyz, Izz about its frame)."""
    start = names.index("object.m")
    return np.array(theta[start:start + 10], dtype=float)


def min_pseudo_inertia_eigenvalue(body):
    return np.linalg.eigvalsh(link_pseudo_inertia(body)).min()


def projected_reference(body, floor=_abi.MIN_PSEUDO_INERTIA):
    """A body's 10 parameters with its pseudo-inertia's eigenvalues raised to ``floor`` (numpy)."""
    w, V = np.linalg.eigh(link_pseudo_inertia(body))
    P = V @ np.diag(np.maximum(w, floor)) @ V.T
    sigma, m = P[:3, :3], P[3, 3]
    inertia = np.trace(sigma) * np.eye(3) - sigma
    return np.array([m, *P[:3, 3], inertia[0, 0], inertia[0, 1], inertia[1, 1], inertia[0, 2], inertia[1, 2],
                     inertia[2, 2]])


def test_the_projection_keeps_the_estimates_physical(scenario, run):
    # Θ̂'s object inertia set to one that breaks the triangle inequality (0.02 + 0.02 < 0.1) and a
    # negative mass; one step adapts it (by an increment that does not depend on Θ̂: W and s do
    # not) and projects it. Reference: numpy's eigen-decomposition of the same pseudo-inertia.
    names = Controller(scenario).theta_names
    start = names.index("object.m")
    c, plain = Controller(scenario), Controller(scenario)
    for ctl in (c, plain):
        ctl.step(*reading(run, 0))
    bad = np.array([-0.5, 0.0, 0.0, 0.0, 0.02, 0.001, 0.02, 0.0, 0.002, 0.1])
    theta_hat = np.ctypeslib.as_array(c._c.theta_hat, shape=(len(names),))
    theta_hat[start:start + 10] = bad
    before = plain.estimates()
    c.step(*reading(run, 1))
    plain.step(*reading(run, 1))
    increment = plain.estimates() - before
    assert plain.projected == () and c.projected == (12,)     # bodies: six links per arm, then the object
    got = c.estimates()
    want = projected_reference(bad + increment[start:start + 10])
    np.testing.assert_allclose(got[start:start + 10], want, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(got[:start], plain.estimates()[:start])     # the links are not adapted
    # physical: positive mass, principal moments within the triangle inequalities
    assert got[start] >= 0.999 * _abi.MIN_PSEUDO_INERTIA
    m, _, _, _, ixx, ixy, iyy, ixz, iyz, izz = got[start:start + 10]
    moments = np.linalg.eigvalsh(np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]))
    assert moments[0] + moments[1] >= moments[2] - 1e-15
    # and so at the next steps, projected or not
    for k in range(2, 6):
        c.step(*reading(run, k))
        assert min_pseudo_inertia_eigenvalue(c.estimates()[start:start + 10]) >= 0.5 * _abi.MIN_PSEUDO_INERTIA


def test_an_inconsistent_refused_step_keeps_the_projection_bit(scenario, run):
    # the status bit is part of the state a refused step leaves as it was
    c = Controller(scenario)
    c.step(*reading(run, 0))
    c._c.projected = 1 << 12
    t, q, dq, f = reading(run, 1)
    dq[0] = 1e3
    refused_without_a_trace(c, t, q, dq, f, _abi.Status.ERR_MEASUREMENT)
    assert c.projected == (12,)


# --------------------------------------------------------------------------- time
@pytest.mark.parametrize("when", ["same", "backwards", "jump", "nan"])
def test_time_that_does_not_advance_by_one_step_is_refused(scenario, run, when):
    c = Controller(scenario)
    for k in range(3):
        c.step(*reading(run, k))
    t, q, dq, f = reading(run, 3)
    h = c.params.period
    bad = {"same": run.t[2], "backwards": run.t[2] - 5 * h, "jump": run.t[2] + (_abi.MAX_TICK_GAP + 1) * h,
           "nan": float("nan")}[when]
    if when == "nan":                 # refused before it reaches C, naming the argument
        before = snapshot(c)
        with pytest.raises(ValueError, match="t: expected finite values"):
            c.step(bad, q, dq, f)
        assert snapshot(c) == before
    else:
        message = refused_without_a_trace(c, bad, q, dq, f, _abi.Status.ERR_MEASUREMENT)
        assert "expected after the last step's t" in message
    assert_recovers(c, scenario, run, 3, 30)


def test_a_few_missed_ticks_are_accepted(scenario, run):
    # a real-time loop that overran: the next reading comes PYCOOP_MAX_TICK_GAP periods later
    c = Controller(scenario)
    c.step(*reading(run, 0))
    c.step(*reading(run, _abi.MAX_TICK_GAP))
    assert int(c._c.tick) == 2 and c._c.t == run.t[_abi.MAX_TICK_GAP]


def test_reset_forgets_the_last_time(scenario, run):
    c = Controller(scenario)
    for k in range(3):
        c.step(*reading(run, k))
    c.reset()
    np.testing.assert_array_equal(c.step(*reading(run, 0)), Controller(scenario).step(*reading(run, 0)))


def test_the_new_fields_are_in_the_params_file(scenario, tmp_path):
    from pycoop.params_file import read_params, write_params
    values = read_params(write_params(scenario, tmp_path / "dual.params"))
    c = Controller(scenario)
    assert values["controller.max_position"][:12] == list(c.limits["max_position"])
    assert values["controller.max_closure"] == [c.limits["max_closure"]]
    np.testing.assert_array_equal(values["controller.q_start"][:6], scenario.arms[0].start)
    assert ctypes.sizeof(_abi.ControllerParams) > 0


def test_without_urdf_velocity_limits_the_speed_limit_is_a_multiple_of_the_paths(scenario, run, monkeypatch):
    # the URDF's velocity limits taken away: max_speed = PATH_FACTOR × the largest joint speed of
    # the desired path (either arm); reference: the closed-loop run follows the path to 1e-2 rad,
    # so its largest joint speed (arm a measured, arm b's by differences) is the path's to a few per cent
    from pycoop.urdf import Chain
    given = Chain.joint_limits
    monkeypatch.setattr(Chain, "joint_limits", lambda self: dict(given(self), velocity=np.full(6, np.inf)))
    assert not limits.urdf_speeds_known(scenario)
    speed = Controller(scenario).limits["max_speed"] / limits.PATH_FACTOR
    run6 = pycoop.simulate(scenario, duration=6.0)
    rate_b = np.gradient(run6.q[:, 6:], run6.t, axis=0)
    assert speed == pytest.approx(max(np.abs(run6.dq).max(), np.abs(rate_b).max()), rel=0.05)
    # a set limits.speed needs no path; an auto one is not derived without it
    assert Controller(scenario.with_overrides({"limits.speed": 2.5})).limits["max_speed"] == 2.5
    with pytest.raises(ValueError, match="speed_need"):
        limits.controller_limits(scenario, 6)


def test_the_force_limit_is_a_multiple_of_what_the_path_needs(scenario):
    # by hand from the scenario (tests/dual_ur5.py: 4 kg, |g| = 9.81, grasps 0.15 m from the centre,
    # so the lever is 1 m; its f_d and object disturbances are zero)
    fd = scenario.sections["desired_force"]
    wrench = max(abs(o) + abs(a) for o, a in zip(fd["offset"], fd["amplitude"]))
    bound = max(scenario.sections["control"]["object_disturbance_bound"])
    want = limits.PATH_FACTOR * (wrench + 4.0 * (9.81 + limits.TORQUE_ACCELERATION) + bound)
    assert Controller(scenario).limits["max_force"] == pytest.approx(want, rel=1e-12)   # was 2e5 N


@pytest.mark.parametrize("field, value, message", [
    ("max_position", (3, -1.0), "controller.max_position[3]: expected > 0, got -1"),
    ("max_position", (11, float("nan")), "controller.max_position[11]: expected a finite number, got nan"),
    ("max_closure", 0.0, "controller.max_closure: expected > 0, got 0"),
    ("q_start", (2, float("inf")), "controller.q_start[2]: expected a finite number, got inf"),
])
def test_the_new_params_are_checked_naming_the_field(scenario, field, value, message):
    from pycoop._pack import pack
    params = pack(resolve(scenario)).controller
    if isinstance(value, tuple):
        getattr(params, field)[value[0]] = value[1]
    else:
        setattr(params, field, value)
    assert _abi.params_message("controller", params)[1] == message


def link_pseudo_inertia(body):
    """[[Σ, h], [hᵀ, m]] of a link: (m, h = m c, Ixx, Ixy, Iyy, Ixz, Iyz, Izz about its frame's origin)."""
    m, hx, hy, hz, ixx, ixy, iyy, ixz, iyz, izz = body
    inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    P = np.zeros((4, 4))
    P[:3, :3] = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    P[:3, 3] = P[3, :3] = hx, hy, hz
    P[3, 3] = m
    return P


def test_the_projection_of_an_adapted_link(scenario, run):
    # arm a's last link adapted, its estimate set to a centre of mass 1 m away from a 0.1 kg link
    # whose inertia about the link origin is far too small for it (Σ ⪰ h hᵀ/m fails); reference:
    # numpy's eigen-decomposition of the 4×4 pseudo-inertia, mapped back as consistency.c does
    names = Controller(scenario).theta_names
    link = [nm for nm in names if nm.startswith("a.link6.")]
    adapted = scenario.with_overrides({"control.adapt": link, "control.adaptation_gain": 1.0})
    start = names.index("a.link6.m")
    c, plain = Controller(adapted), Controller(adapted)
    for ctl in (c, plain):
        ctl.step(*reading(run, 0))
    bad = np.array([0.1, 0.1, 0.0, 0.0, 1e-3, 0.0, 1e-3, 0.0, 0.0, 1e-3])
    np.ctypeslib.as_array(c._c.theta_hat, shape=(len(names),))[start:start + 10] = bad
    before = plain.estimates()
    c.step(*reading(run, 1))
    plain.step(*reading(run, 1))
    assert plain.projected == () and c.projected == (5,)
    unprojected = bad + (plain.estimates() - before)[start:start + 10]
    w, V = np.linalg.eigh(link_pseudo_inertia(unprojected))
    assert w.min() < 0
    P = V @ np.diag(np.maximum(w, _abi.MIN_PSEUDO_INERTIA)) @ V.T
    sigma = P[:3, :3]
    inertia = np.trace(sigma) * np.eye(3) - sigma
    want = [P[3, 3], *P[:3, 3], inertia[0, 0], inertia[0, 1], inertia[1, 1], inertia[0, 2], inertia[1, 2],
            inertia[2, 2]]
    np.testing.assert_allclose(c.estimates()[start:start + 10], want, rtol=1e-12, atol=1e-14)
    assert np.linalg.eigvalsh(link_pseudo_inertia(c.estimates()[start:start + 10])).min() >= \
        0.999 * _abi.MIN_PSEUDO_INERTIA
