"""The C controller API: one implementation shared with simulate, independent
instances, status codes for bad input, driven through ctypes."""
import ctypes
import threading

import numpy as np
import pytest

import pycoop
from pycoop import _abi
from conftest import rel_err


@pytest.fixture(scope="module")
def run():
    return pycoop.simulate("seed", duration=2.0)


def _inputs(run, k):
    return run.t[k], run.q[k], np.concatenate([run.dq[k], np.zeros(3)]), run.f[k]


def test_controller_reproduces_simulation_torques(run):
    # the same C controller fed the simulation's measurements gives the simulation's torques
    c = pycoop.Controller("seed")
    tau = np.array([c.step(*_inputs(run, k)) for k in range(len(run.t))])
    assert rel_err(tau, run.tau) <= 1e-12
    # the trace records Θ̂ before each tick's update; the controller's is one update later
    assert rel_err(c.estimates(), run.theta_hat[-1]) <= 1e-3
    e_p, e_v, e_f = c.errors()
    np.testing.assert_allclose(e_p, run.e_p[-1], rtol=0, atol=1e-15)
    np.testing.assert_allclose(e_f, run.f_d[-1] - run.f[-1], rtol=0, atol=1e-12)


def test_reset_restarts(run):
    c = pycoop.Controller("seed")
    first = [c.step(*_inputs(run, k)) for k in range(50)]
    c.reset()
    again = [c.step(*_inputs(run, k)) for k in range(50)]
    np.testing.assert_array_equal(first, again)


def test_two_threads_are_bit_identical_to_one(run):
    alone = pycoop.Controller("seed")
    want = np.array([alone.step(*_inputs(run, k)) for k in range(len(run.t))])
    results = {}

    def worker(name):
        c = pycoop.Controller("seed")
        results[name] = np.array([c.step(*_inputs(run, k)) for k in range(len(run.t))])
    threads = [threading.Thread(target=worker, args=(i,)) for i in range(2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    for name in range(2):
        np.testing.assert_array_equal(results[name], want)


def _raw_step(c, q, dq, f, nq=6, ndq=6, nf=3, ntau=6):
    lib = _abi.runtime()
    tau = np.zeros(6)
    p = _abi.as_pointer
    return lib.pycoop_controller_step_checked(ctypes.byref(c._c), 0.0, p(q), nq, p(dq), ndq, p(f), nf, p(tau), ntau)


def test_status_codes_through_ctypes(run):
    c = pycoop.Controller("seed")
    _, q, dq, f = _inputs(run, 0)
    q, dq, f = (np.ascontiguousarray(a, dtype=float) for a in (q, dq, f))
    Status = _abi.Status
    assert _raw_step(c, q, dq, f) == Status.OK
    assert _raw_step(c, q, dq, f, nq=5) == Status.ERR_DIMENSION
    assert _raw_step(c, q, dq, f, nf=6) == Status.ERR_DIMENSION
    bad = q.copy(); bad[1] = np.nan
    assert _raw_step(c, bad, dq, f) == Status.ERR_NONFINITE
    lib = _abi.runtime()
    assert lib.pycoop_controller_step(None, 0.0, None, None, None, None) == Status.ERR_ARGUMENT
    for code in Status:
        assert lib.pycoop_status_message(code).decode() != "unknown status"
    assert lib.pycoop_status_message(max(Status) + 1).decode() == "unknown status"


def test_singular_configuration_is_a_status_not_a_crash():
    # arm a folded back on itself puts arm b's grasp out of reach: the closure has no
    # solution, W is non-finite, and the step returns PYCOOP_ERR_SINGULAR (3)
    c = pycoop.Controller("seed")
    q = np.array([0.3, np.pi, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(pycoop.SingularConfigurationError, match="ERR_SINGULAR"):
        c.step(0.0, q, np.zeros(6), np.zeros(3))


def test_bad_python_arguments_name_the_argument():
    c = pycoop.Controller("seed")
    with pytest.raises(ValueError, match="^q:"):
        c.step(0.0, np.zeros(5), np.zeros(6), np.zeros(3))
    with pytest.raises(ValueError, match="^f:"):
        c.step(0.0, np.zeros(6), np.zeros(6), [np.nan, 0, 0])
    with pytest.raises(ValueError, match="^t:"):
        c.step(float("inf"), np.zeros(6), np.zeros(6), np.zeros(3))
