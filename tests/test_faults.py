"""Faults, bad samples and hostile input: atomic steps, a singular configuration, torque limits,
counts and ints, finite results or a refusal, documented exceptions, bounded messages, sweeps.
Reference values are inputs that reproduce each fault (e.g. SINGULAR_Q); the limits come from
pycoop.limits and pycoop.h."""
import ctypes
import json
import os

import numpy as np
import pytest

import pycoop
from pycoop import _abi, limits
from pycoop._pack import initial_state, pack
from pycoop.controller import Controller, ControllerError
from pycoop.defaults import resolve
from pycoop.errors import NumericalOverflowError, ScenarioError, SingularConfigurationError
from pycoop.scenario import load_scenario

#: arm a where arm b's reach measure is 8.4e-8 (< the tolerance 1e-6): a singular configuration
SINGULAR_Q = np.array([1.35584873413721, -1.539477489831984, -1.8074466975390309])


@pytest.fixture(scope="module")
def seed_sample():
    """(q, dq, f) measured by the seed's own run at its first tick (2n, 2n, n_task)."""
    r = pycoop.simulate("seed", duration=0.01)
    return r.q[0].copy(), np.concatenate([r.dq[0], np.zeros(3)]), r.f[0].copy()


def _state(c):
    return (c.estimates().tolist(), [e.tolist() for e in c.errors()], np.ctypeslib.as_array(c._c.force_integral).tolist(),
            int(c._c.tick))


# --------------------------------------------------------------------------- atomic step
@pytest.mark.parametrize("bad", [{"dq": 1e200}, {"f": 1e306}, {"q": "singular"}, {"tick": -5}])
def test_a_refused_step_changes_nothing_and_the_next_step_works(seed_sample, bad):
    q, dq, f = seed_sample
    reference = Controller("seed")
    expected = [reference.step(k * 1e-3, q, dq, f) for k in range(3)]
    c = Controller("seed")
    c.step(0.0, q, dq, f)
    before = _state(c)
    args = [q.copy(), dq.copy(), f.copy()]
    if "dq" in bad:
        args[1][0] = bad["dq"]
    if "f" in bad:
        args[2][0] = bad["f"]
    if "q" in bad:
        args[0][:3] = SINGULAR_Q
    if "tick" in bad:       # an uninitialised tick must not index the delay line
        c._c.tick = -5
        with pytest.raises(ControllerError) as err:
            c.step(1e-3, q, dq, f)
        assert err.value.status == _abi.Status.ERR_ARGUMENT
        return
    with pytest.raises((ControllerError, SingularConfigurationError)) as err:
        c.step(1e-3, *args)
    if "q" not in bad:
        assert err.value.status == _abi.Status.ERR_MEASUREMENT and "limits." in str(err.value)
    assert _state(c) == before
    # the controller keeps working: bit for bit what a controller that never saw the bad sample does
    np.testing.assert_array_equal(c.step(1e-3, q, dq, f), expected[1])
    np.testing.assert_array_equal(c.step(2e-3, q, dq, f), expected[2])


# --------------------------------------------------------------------------- singular
def test_the_singular_reproducer_is_refused_by_the_controller(seed_sample):
    q, dq, f = seed_sample
    with pytest.raises(SingularConfigurationError):
        Controller("seed").step(0.0, np.concatenate([SINGULAR_Q, q[3:]]), dq, f)


# --------------------------------------------------------------------------- torque limits
def test_torque_limits_saturate_and_hold_the_force_integral(seed_sample):
    q, dq, f = seed_sample
    free = Controller("seed")
    tau_free = free.step(0.0, q, dq, f)
    limit = 0.5 * np.max(np.abs(tau_free))
    c = Controller(load_scenario("seed").with_overrides({"limits.torque": float(limit)}))
    for k in range(5):
        tau = c.step(k * 1e-3, q, dq, f)
        assert np.max(np.abs(tau)) <= limit
        assert c.saturated, "the largest free torque is twice the limit"
        np.testing.assert_array_equal(np.ctypeslib.as_array(c._c.force_integral)[:3], 0.0)   # anti-windup
    free.step(1e-3, q, dq, f)
    assert np.any(np.ctypeslib.as_array(free._c.force_integral)[:3] != 0.0)   # unsaturated: it integrates


def test_auto_limits_never_act_on_the_seed():
    run = pycoop.simulate("seed", duration=2.0)
    lim = limits.controller_limits(run.scenario)
    assert np.max(np.abs(run.tau)) < 1e-2 * min(lim["max_torque"])
    assert np.max(np.abs(run.dq)) < lim["max_speed"] and np.max(np.abs(run.f)) < lim["max_force"]


# --------------------------------------------------------------------------- counts and ints
@pytest.mark.parametrize("substeps", [2 ** 32 + 1, 2 ** 31, 10 ** 20, 1001])
def test_substeps_out_of_range_are_refused_before_packing(substeps):
    with pytest.raises(ScenarioError, match="sim.substeps: expected an integer"):
        pycoop.simulate("seed", substeps=substeps)


def test_c_names_the_field_and_range():
    packed = pack(resolve("seed"))
    packed.plant.substeps = 2147483647
    assert _abi.params_message("plant", packed.plant) == (
        _abi.Status.ERR_ARGUMENT, "plant.substeps: expected 1 to 1000 RK4 steps per period, got 2147483647")
    packed.controller.gamma = -5          # the message names the field, its range and the value
    assert _abi.params_message("controller", packed.controller) == (
        _abi.Status.ERR_ARGUMENT, "controller.gamma: expected >= 0, got -5")
    packed.controller.gamma, packed.controller.max_torque[4] = 50.0, float("nan")
    assert _abi.params_message("controller", packed.controller)[1] == \
        "controller.max_torque[4]: expected a finite number, got nan"


def test_the_python_bounds_match_the_runtime():
    packed = pack(resolve("seed"))
    for value, ok in ((_abi.MAX_SUBSTEPS, True), (_abi.MAX_SUBSTEPS + 1, False)):
        packed.plant.substeps = value
        assert (_abi.params_message("plant", packed.plant)[0] == 0) == ok
    for period, ok in ((_abi.MIN_PERIOD, True), (_abi.MIN_PERIOD * 0.99, False), (_abi.MAX_PERIOD, True),
                       (_abi.MAX_PERIOD * 1.01, False)):
        packed.controller.period = period
        assert (_abi.params_message("controller", packed.controller)[0] == 0) == ok


# --------------------------------------------------------------------------- finite or refuse
@pytest.mark.parametrize("method", ["regressor", "object_state", "energy", "closure_residual", "terms"])
def test_model_methods_refuse_where_arm_b_cannot_reach(seed_model, method):
    z = np.zeros(3)
    for q in (np.array([3.0, 0.0, 0.0]), SINGULAR_Q):
        args = {"regressor": (q, z, z, z), "closure_residual": (q,)}.get(method, (q, z))
        if method in ("closure_residual", "object_state") and q is SINGULAR_Q:
            assert np.all(np.isfinite(getattr(seed_model, method)(*args)[0]))   # defined there, and finite
            continue
        with pytest.raises(SingularConfigurationError):
            getattr(seed_model, method)(*args)


def test_forward_dynamics_overflow_is_its_own_error(seed_model):
    x0 = initial_state(seed_model.scenario)
    with pytest.raises(NumericalOverflowError, match="forward_dynamics"):
        seed_model.forward_dynamics(x0[:3], np.zeros(3), np.full(6, 1e308))


def test_c_plant_reports_overflow_not_singular():
    packed = pack(resolve("seed"))
    lib = _abi.runtime()
    x = np.ascontiguousarray(initial_state(load_scenario("seed")))
    tau = np.full(6, 1e308)
    out = [np.zeros(k) for k in (3, 3, 6, 3, 3)]
    p = _abi.as_pointer
    status = lib.pycoop_plant_eval(ctypes.byref(packed.plant), 0.0, p(x), p(tau), *[p(o) for o in out])
    assert status == _abi.Status.ERR_OVERFLOW
    before = x.copy()
    status = lib.pycoop_plant_advance(ctypes.byref(packed.plant), 0.0, 1e-3, p(np.full(6, 1e300)), p(x), None)
    assert status == _abi.Status.ERR_OVERFLOW
    np.testing.assert_array_equal(x, before)      # unchanged on failure


# --------------------------------------------------------------------------- documented exceptions
@pytest.mark.parametrize("override", [{"sim.duration": 10 ** 400}, {"sim.duration": 1e308}, {"control.rate": 1e308},
                                      {"control.force_delay": 1e308}, {"sim.duration": 1e7},
                                      {"control.rate": 1e-3}])
def test_huge_values_are_scenario_errors(override):
    with pytest.raises(ScenarioError) as err:
        pycoop.simulate("seed", overrides=override)
    assert len(str(err.value)) < 400


def test_too_many_ticks_names_the_bound():
    with pytest.raises(ScenarioError, match=f"more than the {limits.MAX_TICKS}"):
        pycoop.simulate("seed", duration=1e7)


def _seed_text():
    from importlib import resources
    return (resources.files("pycoop.scenarios") / "seed.toml").read_text()


@pytest.mark.parametrize("content, match", [
    (b"arms = [1, 2]\n[object]\nmass = 1.0\ninertia = 1.0\n", "arms\\[0\\]: expected a table"),
    (b"x = " + b"[" * 5000 + b"]" * 5000 + b"\n", "nested"),
    (b"a = " + b"[" * 40 + b"]" * 40 + b"\n", "nested deeper than 32"),
    (b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe", "not a UTF-8 text file"),
])
def test_hostile_files_are_scenario_errors_naming_the_file(tmp_path, content, match):
    path = tmp_path / "bad.toml"
    path.write_bytes(content)
    with pytest.raises(ScenarioError, match=match) as err:
        load_scenario(path)
    if "arms" not in match:
        assert str(path) in str(err.value)


def test_file_size_is_bounded(tmp_path):
    path = tmp_path / "big.toml"
    path.write_bytes(b"#" * (limits.MAX_FILE_BYTES + 1))
    with pytest.raises(ScenarioError, match=str(limits.MAX_FILE_BYTES)):
        load_scenario(path)


@pytest.mark.parametrize("name", ["", "."])
def test_empty_name_or_directory_is_a_scenario_error(name):
    with pytest.raises(ScenarioError):
        pycoop.simulate(name)


def test_a_failure_before_tick_zero_still_summarizes():
    from pycoop import simulation
    from pycoop._library import model_library
    scenario = load_scenario("seed")
    arrays = simulation._allocate(10, model_library())
    result = simulation._finish(arrays, 0, int(_abi.Status.ERR_SINGULAR), scenario, 0.0, "flag", model_library())
    summary = result.summary()
    assert summary["diverged"] and summary["simulated_time_s"] == 0.0
    json.dumps(summary)


# --------------------------------------------------------------------------- bounded messages
def test_a_huge_wrong_length_value_is_not_echoed_whole():
    with pytest.raises(ScenarioError) as err:
        load_scenario("seed").with_overrides({"world.gravity": [0.0] * 1_000_000})
    assert len(str(err.value)) < 400 and "characters" in str(err.value)
    with pytest.raises(ValueError) as err:
        pycoop.Model("seed").terms(np.full(10 ** 6, np.nan), np.zeros(3))
    assert len(str(err.value)) < 400


# --------------------------------------------------------------------------- sweeps
def _sweep(out, **kw):
    from pycoop.sweep import sweep
    return sweep("seed", grid={"control.kp": [0.2, 0.6, 0.9]}, overrides={"sim.duration": 0.05}, workers=1,
                 out=out, progress=False, **kw)


def test_a_second_sweep_into_one_directory_is_refused_naming_the_pid(tmp_path):
    from pycoop.sweep.lock import SweepLocked, acquire
    held = acquire(tmp_path)
    try:
        with pytest.raises(SweepLocked, match=f"pid {os.getpid()}"):
            _sweep(tmp_path)
    finally:
        held.release()
    assert _sweep(tmp_path).computed == 3     # released: it runs


def test_torn_and_garbage_rows_are_recomputed(tmp_path):
    first = _sweep(tmp_path)
    path = tmp_path / "results.csv"
    text = path.read_bytes()
    lines = text.splitlines(keepends=True)
    torn = b"".join(lines[:-1]) + lines[-1][:-3]          # torn inside its last cell, no newline
    path.write_bytes(torn)
    again = _sweep(tmp_path)
    assert again.computed == 1 and again.skipped == 2
    path.write_bytes(b"".join(lines[:2]) + b"\xff\xfe\x00garbage,1,2\n" + b"2,0.9,zz\n")
    again = _sweep(tmp_path)
    assert again.computed == 2 and again.skipped == 1
    assert [r["index"] for r in again.rows] == [r["index"] for r in first.rows]
