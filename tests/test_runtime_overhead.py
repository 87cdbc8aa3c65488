"""The C runtime's per-tick shortcuts give the very bits of what they replace.

- ``pycoop_all_finite`` is one sum of x·0: no false positive (finite extremes pass) and no false
  negative (every ±inf and NaN, at every position, is refused) -- reference: IEEE 754's
  definition of finite, through the controller step's refusal (PYCOOP_ERR_NONFINITE);
- ``pycoop_wrap`` skips libm inside [−π, π]: bit for bit Python's ``math.remainder`` (the IEEE
  remainder, C's ``remainder``) by 2π, signed zeros included, at the edges and at random;
- the controller takes the measured configuration's health from its control_terms kernel (the
  closure kernel runs only where the inverse kinematics fails), and the plant from its
  forward_dynamics: the same numbers as the closure kernel's -- reference: the closure kernel
  itself, compared byte for byte at random and near-singular configurations; and the seed run
  stepped through the public ``pycoop_controller_step`` gives the loop's torques bit for bit;
- a disturbance with zero amplitudes is its offset, exactly (no sin call).
"""
import math

import numpy as np
import pytest

import pycoop
from pycoop import _abi
from pycoop.controller import Controller
from pycoop.model import Model

RNG_SEED = 20240613


@pytest.fixture(scope="module")
def planar():
    return Model("seed")


@pytest.fixture(scope="module")
def seed_run():
    return pycoop.simulate("seed", duration=0.2)


# --------------------------------------------------------------------------- health, one kernel fewer
def _configurations(n):
    """Arm a's joints: uniform over [−π, π]³, then each joint at and beside the singular angles
    (0, ±π: |sin q2| at the tolerance) and the seed's own start."""
    rng = np.random.default_rng(RNG_SEED)
    q = rng.uniform(-np.pi, np.pi, size=(n, 3))
    near = np.array([0.0, 1e-6, -1e-6, 1e-7, np.pi, -np.pi, np.pi - 1e-6, np.nextafter(np.pi, 0)])
    edges = q[:len(near) * 3].copy()
    for j in range(3):
        edges[j * len(near):(j + 1) * len(near), j] = near
    return np.ascontiguousarray(np.vstack([q, edges]))


def test_the_measured_health_is_the_closure_kernels_bit_for_bit(planar, seed_run):
    data = planar.create_data()
    q = np.ascontiguousarray(np.vstack([_configurations(20000), seed_run.q[:, :3]]))
    k = len(q)
    zeros = lambda size: np.zeros(size)
    dq = np.ascontiguousarray(seed_run.dq[:1].repeat(k, 0)[:, :3])
    closure = data.kernel("closure").batch([q, zeros(3), planar.kin], k)["health"]
    others = {
        "forward_dynamics": data.kernel("forward_dynamics").batch(
            [q, zeros(3), dq, zeros(6), zeros(6), zeros(3), planar.kin, planar.theta()], k)["health"],
        "control_terms": data.kernel("control_terms").batch(
            [q, zeros(3), dq, dq, zeros(3), planar.kin, planar.theta(), dq], k)["health"]}
    for name, health in others.items():
        assert closure.shape == health.shape == (k, 3)
        differ = np.flatnonzero((closure.view(np.uint64) != health.view(np.uint64)).any(axis=1))
        assert differ.size == 0, f"{differ.size} configurations differ, first q = {q[differ[0]]}: " \
                                 f"closure {closure[differ[0]]}, {name} {health[differ[0]]}"
    # the edges reach both verdicts, so the comparison covers the decision itself
    healthy = (closure >= planar.singular_tolerance).all(axis=1)
    assert healthy.any() and not healthy.all()


def test_the_closed_loop_equals_the_public_step_bit_for_bit(planar, seed_run):
    # pycoop_simulate steps its controller without checking the measurement's finiteness again;
    # the public step (which checks it) at the run's own measurements gives the same torques. The loop gives its
    # controller q as traced (arm b wrapped) and q̇ = (q̇_a, q̇_c): q̇_c from the measurement's
    # forward_dynamics at the traced state (it depends on neither τ nor the disturbances)
    c = Controller("seed")
    for k in range(len(seed_run.t)):
        dqc = planar.forward_dynamics_full(seed_run.q[k, :3], seed_run.dq[k], np.zeros(6))["dqc"]
        tau = c.step(seed_run.t[k], seed_run.q[k], np.concatenate([seed_run.dq[k], dqc]), seed_run.f[k])
        assert tau.tobytes() == seed_run.tau[k].tobytes(), f"tick {k}: {tau} != {seed_run.tau[k]}"


# --------------------------------------------------------------------------- all_finite
@pytest.mark.parametrize("bad", [np.inf, -np.inf, np.nan])
@pytest.mark.parametrize("where", ["q", "dq", "f"])
def test_every_nonfinite_measurement_is_refused_at_every_position(seed_run, bad, where):
    q, dq, f = seed_run.q[0].copy(), np.zeros(6), seed_run.f[0].copy()
    arrays = {"q": q, "dq": dq, "f": f}
    c = Controller("seed")
    lib = _abi.runtime()
    tau = np.zeros(6)
    for i in range(arrays[where].size):
        args = {key: value.copy() for key, value in arrays.items()}
        args[where][i] = bad
        status = lib.pycoop_controller_step(c._c, 0.0, *(_abi.as_pointer(args[key]) for key in ("q", "dq", "f")),
                                            _abi.as_pointer(tau))
        assert status == _abi.Status.ERR_NONFINITE, f"{where}[{i}] = {bad}: status {status}"


@pytest.mark.parametrize("extreme", [np.finfo(float).max, -np.finfo(float).max, 5e-324, -0.0])
def test_finite_extremes_pass_the_finiteness_check(seed_run, extreme):
    # dq at an extreme: refused as implausible (beyond max_speed) or accepted, never as non-finite
    q, f = seed_run.q[0].copy(), seed_run.f[0].copy()
    dq = np.full(6, extreme)
    c = Controller("seed")
    status = _abi.runtime().pycoop_controller_step(c._c, 0.0, _abi.as_pointer(q), _abi.as_pointer(dq),
                                                   _abi.as_pointer(f), _abi.as_pointer(np.zeros(6)))
    expected = _abi.Status.ERR_MEASUREMENT if abs(extreme) > 1 else _abi.Status.OK
    assert status == expected


# --------------------------------------------------------------------------- wrap
def test_wrap_is_the_ieee_remainder_bit_for_bit():
    pi, two_pi = math.pi, 2 * math.pi
    edges = [0.0, -0.0, 5e-324, -5e-324, pi, -pi, np.nextafter(pi, 4), np.nextafter(-pi, -4), np.nextafter(pi, 0),
             two_pi, -two_pi, 3 * pi, -3 * pi, 1e300, -1e300, 7.0, -7.0]
    rng = np.random.default_rng(RNG_SEED)
    x = np.array(edges + list(rng.uniform(-20.0, 20.0, 5000)) + list(rng.uniform(-pi, pi, 5000)))
    expected = np.array([math.remainder(v, two_pi) for v in x])
    got = _abi.wrap_angles(x)
    differ = np.flatnonzero(got.view(np.uint64) != expected.view(np.uint64))
    assert differ.size == 0, f"x = {x[differ[:3]]}: {got[differ[:3]]} != {expected[differ[:3]]}"
    assert math.copysign(1.0, _abi.wrap_angles([-0.0])[0]) == -1.0


def test_wrap_keeps_nan():
    assert np.isnan(_abi.wrap_angles([np.nan])[0])


# --------------------------------------------------------------------------- constant disturbances
@pytest.mark.parametrize("offsets", [(2.0, 2.0, 0.0), (0.0, 0.0, 0.0), (-0.0, 1.5, -0.0)])
def test_a_disturbance_without_amplitude_is_its_offset_bit_for_bit(planar, offsets):
    # reference: the forward_dynamics kernel called from Python with d_t = (offset, offset) (the
    # disturbance holds every joint, arm order) and d_o = offset; the plant (pycoop_plant_eval)
    # evaluates offset + 0·sin(2πt/T) -- the sin skipped where that is the offset exactly, kept
    # where an offset is −0 (−0 + 0 = +0)
    import ctypes
    from pycoop._pack import initial_state, pack
    from pycoop.defaults import resolve
    packed = pack(resolve(planar.scenario))
    d = packed.plant.disturbance
    for i, value in enumerate(offsets * 2):
        d.arm_offset[i], d.arm_amplitude[i] = value, 0.0
    for i, value in enumerate(offsets):
        d.object_offset[i], d.object_amplitude[i] = value, -0.0
    x = np.ascontiguousarray(initial_state(planar.scenario))
    tau = np.linspace(-3.0, 4.0, 6)
    d_t = np.array(offsets * 2) + 0.0 * np.sin(2 * np.pi / d.period * 0.37)   # the formula, as C rounds it
    d_o = np.array(offsets) + -0.0 * np.sin(2 * np.pi / d.period * 0.37)
    expected = planar.forward_dynamics_full(x[:3], x[3:], tau, d_t, d_o)
    ddq, f = np.zeros(3), np.zeros(3)
    status = _abi.runtime().pycoop_plant_eval(ctypes.byref(packed.plant), 0.37, _abi.as_pointer(x),
                                              _abi.as_pointer(tau), _abi.as_pointer(ddq), _abi.as_pointer(f),
                                              None, None, None)
    assert status == _abi.Status.OK
    assert ddq.tobytes() == expected["ddq"].tobytes() and f.tobytes() == expected["f"].tobytes()
