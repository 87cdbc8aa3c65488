"""Many states in one call: every kernel function of pycoop.model with a leading batch
dimension equals the loop of single-state calls on the same Data bit for bit (the same compiled
kernel at the same inputs: the reference is the single-state path), for the planar seed and the
spatial dual UR5 (the session fixture of conftest.py); bad shapes are refused naming the argument
and the shape expected; the runtime's pycoop_kernel_eval_batch and pycoop_closure_solve_batch
check their arguments.
"""
import ctypes

import numpy as np
import pytest

import pycoop
from pycoop import _abi
from pycoop import model as M
from conftest import random_states

K = 40


def _planar_states(model, k=K, seed=3):
    states = random_states(model, k, seed=seed)
    rng = np.random.default_rng(seed)
    return {"q": np.array([s[0] for s in states]), "dq": np.array([s[1] for s in states]),
            "dqr": rng.normal(size=(k, 3)), "ddqr": rng.normal(size=(k, 3)), "tau": rng.normal(size=(k, 6)),
            "d": rng.normal(size=(k, 6)), "d_o": rng.normal(size=(k, 3))}


def _spatial_states(model, k=20):
    """A smooth path of arm a's joints from its start (so each closure warm start is close)."""
    q0 = np.array(model.scenario.arms[0].start, dtype=float)
    s = np.linspace(0.0, 1.0, k)[:, None]
    rng = np.random.default_rng(5)
    return {"q": q0 + 0.08 * np.sin(2 * np.pi * s * np.arange(1, 7) / 3), "dq": rng.normal(0, 0.5, (k, 6)),
            "dqr": rng.normal(0, 0.5, (k, 6)), "ddqr": rng.normal(0, 1.0, (k, 6)),
            "tau": rng.normal(0, 10, (k, 12)), "d": rng.normal(0, 1, (k, 12)), "d_o": rng.normal(0, 1, (k, 6))}


#: each public kernel function with the state arguments it takes, in order
CALLS = {
    "dependent": ("q",), "closure_residual": ("q",), "terms": ("q", "dq"),
    "forward_dynamics_full": ("q", "dq", "tau", "d", "d_o"), "regressor": ("q", "dq", "dqr", "ddqr"),
    "object_state": ("q", "dq"), "energy": ("q", "dq"),
}


def _stack(results):
    """Per-state results stacked along a new first axis, mirroring the batched structure."""
    first = results[0]
    if isinstance(first, dict):
        return {key: _stack([r[key] for r in results]) for key in first}
    if isinstance(first, tuple):
        return tuple(_stack([r[i] for r in results]) for i in range(len(first)))
    return np.array(results)


def _assert_identical(batched, looped, where):
    if isinstance(looped, dict):
        assert set(batched) == set(looped), where
        for key in looped:
            _assert_identical(batched[key], looped[key], f"{where}[{key}]")
    elif isinstance(looped, tuple):
        assert isinstance(batched, tuple) and len(batched) == len(looped), where
        for i, (b, l) in enumerate(zip(batched, looped)):
            _assert_identical(b, l, f"{where}[{i}]")
    else:
        assert batched.shape == looped.shape, (where, batched.shape, looped.shape)
        assert np.array_equal(batched, looped), f"{where}: largest difference {np.max(np.abs(batched - looped))}"


def _check_all_calls(model, states):
    for name, args in CALLS.items():
        loop_data, batch_data = model.create_data(), model.create_data()
        fn = getattr(M, name)
        looped = _stack([fn(model, loop_data, *[states[a][j] for a in args]) for j in range(len(states["q"]))])
        batched = fn(model, batch_data, *[states[a] for a in args])
        _assert_identical(batched, looped, name)
        assert np.array_equal(loop_data.qc, batch_data.qc), f"{name}: the closure's warm start after the batch"


def test_planar_batches_equal_the_loop_bit_for_bit(seed_model):
    _check_all_calls(seed_model, _planar_states(seed_model))


def test_planar_desired_batch(seed_model):
    rng = np.random.default_rng(8)
    pose = np.array([0.0, 0.5, 0.0]) + rng.uniform(-0.1, 0.1, (K, 3))
    dpose, ddpose = rng.normal(size=(K, 3)), rng.normal(size=(K, 3))
    looped = _stack([seed_model.desired(pose[j], dpose[j], ddpose[j]) for j in range(K)])
    _assert_identical(seed_model.desired(pose, dpose, ddpose), looped, "desired")


def test_spatial_batches_equal_the_loop_bit_for_bit(spatial_model):
    states = _spatial_states(spatial_model)
    _check_all_calls(spatial_model, states)
    loop_data, batch_data = spatial_model.create_data(), spatial_model.create_data()
    looped = _stack([M.frames(spatial_model, loop_data, q) for q in states["q"]])
    _assert_identical(M.frames(spatial_model, batch_data, states["q"]), looped, "frames")
    qc = M.dependent(spatial_model, spatial_model.create_data(), states["q"])   # arm b's joints given
    looped = _stack([M.frames(spatial_model, loop_data, q, c) for q, c in zip(states["q"], qc)])
    _assert_identical(M.frames(spatial_model, batch_data, states["q"], qc), looped, "frames with qc")
    with pytest.raises(ValueError, match=r"^qc: expected shape \(20, 6\), got \(19, 6\)"):
        M.frames(spatial_model, batch_data, states["q"], qc[1:])


def test_batch_shapes(seed_model):
    s = _planar_states(seed_model, 5)
    p = len(seed_model.theta_names)
    assert seed_model.regressor(s["q"], s["dq"], s["dqr"], s["ddqr"]).shape == (5, 6, p)
    t = seed_model.terms(s["q"], s["dq"])
    assert (t["H"].shape, t["G"].shape, t["B"].shape, t["qc"].shape) == ((5, 6, 3), (5, 6), (5, 3, 6), (5, 3))
    ddq, F = seed_model.forward_dynamics(s["q"], s["dq"], s["tau"])
    assert ddq.shape == (5, 3) and F.shape == (5, 2, 3)
    kinetic, potential = seed_model.energy(s["q"], s["dq"])
    assert kinetic.shape == potential.shape == (5,)
    # a batch of one keeps its batch axis; the column (n, 1) stays one state, as before
    assert seed_model.regressor(s["q"][:1], s["dq"][:1], s["dqr"][:1], s["ddqr"][:1]).shape == (1, 6, p)
    assert seed_model.regressor(s["q"][0][:, None], s["dq"][0], s["dqr"][0], s["ddqr"][0]).shape == (6, p)
    # no states: empty results of the batched shapes
    empty = np.zeros((0, 3))
    assert seed_model.regressor(empty, empty, empty, empty).shape == (0, 6, p)
    assert seed_model.terms(empty, empty)["H"].shape == (0, 6, 3)


def test_d_and_d_o_default_to_zero_in_a_batch(seed_model):
    s = _planar_states(seed_model, 6)
    zero = seed_model.forward_dynamics_full(s["q"], s["dq"], s["tau"], np.zeros((6, 6)), np.zeros((6, 3)))
    _assert_identical(seed_model.forward_dynamics_full(s["q"], s["dq"], s["tau"]), zero, "defaults")


@pytest.mark.parametrize("call, args, message", [
    ("terms", lambda s: (s["q"], s["dq"][:-1]), r"^dq: expected shape \(6, 3\), got \(5, 3\)"),
    ("terms", lambda s: (s["q"][:, :2], s["dq"][:, :2]), r"^q: expected shape \(6, 3\), got \(6, 2\)"),
    ("regressor", lambda s: (s["q"], s["dq"], s["dqr"][0], s["ddqr"]), r"^dqr: expected shape \(6, 3\), got \(3,\)"),
    ("forward_dynamics", lambda s: (s["q"], s["dq"], s["tau"][:, :3]), r"^tau: expected shape \(6, 6\)"),
    ("forward_dynamics", lambda s: (s["q"], s["dq"], s["tau"], s["d"][:2]), r"^d: expected shape \(6, 6\)"),
    ("forward_dynamics", lambda s: (s["q"], s["dq"], s["tau"], None, s["d_o"][:, :1]),
     r"^d_o: expected shape \(6, 3\)"),
    ("energy", lambda s: (s["q"], np.where(np.arange(18).reshape(6, 3) == 7, np.nan, s["dq"])),
     r"^dq: expected finite values"),
    ("object_state", lambda s: (s["q"], "dq"), r"^dq: expected real numbers of shape \(6, 3\)"),
    ("desired", lambda s: (s["q"], s["dq"], s["dq"][:, :2]), r"^ddpose: expected shape \(6, 3\)"),
])
def test_bad_batch_shapes_are_refused(seed_model, call, args, message):
    with pytest.raises(ValueError, match=message):
        getattr(seed_model, call)(*args(_planar_states(seed_model, 6)))


def test_a_singular_state_is_named(seed_model):
    s = _planar_states(seed_model, 6)
    q = s["q"].copy()
    q[4] = [np.pi / 3, 0.0, -np.pi / 3]   # arm a stretched out (tests/test_errors.py, Q_SINGULAR)
    for call, args in (("terms", (q, s["dq"])), ("regressor", (q, s["dq"], s["dqr"], s["ddqr"])),
                       ("forward_dynamics", (q, s["dq"], s["tau"])), ("dependent", (q,))):
        with pytest.raises(pycoop.SingularConfigurationError, match=r", state 4: arm a's Jacobian is singular"):
            getattr(seed_model, call)(*args)


def test_a_spatial_closure_failure_is_named_and_keeps_the_warm_start(spatial_model):
    s = _spatial_states(spatial_model, 5)
    q = s["q"].copy()
    q[3, 2] = 0.0   # arm a stretched out: its Jacobian is singular (tests/test_spatial_model.py)
    data = spatial_model.create_data()
    with pytest.raises(pycoop.SingularConfigurationError, match=r"terms\(q, dq\), state 3: arm b's closure failed"):
        M.terms(spatial_model, data, q, s["dq"])
    want = spatial_model.create_data()
    for j in range(3):
        M.dependent(spatial_model, want, q[j])
    assert np.array_equal(data.qc, want.qc)   # as after three single calls


# ---- the runtime's functions, called directly ----

def _batch_args(model, name, k):
    kernel = model.create_data().kernel(name)
    ins = [np.zeros((k, s[0] * s[1])) for s in kernel.input_shapes]
    outs = [np.zeros((k, s[0] * s[1])) for s in kernel.output_shapes]
    dp = ctypes.POINTER(ctypes.c_double)
    return (kernel, (dp * len(ins))(*[a.ctypes.data_as(dp) for a in ins]),
            (ctypes.c_long * len(ins))(*[a.shape[1] for a in ins]),
            (dp * len(outs))(*[a.ctypes.data_as(dp) for a in outs]),
            (ctypes.c_long * len(outs))(*[a.shape[1] for a in outs]), ins, outs)


def test_eval_batch_checks_its_arguments(seed_model):
    lib, status = _abi.runtime(), _abi.Status
    kernel, ins, in_stride, outs, out_stride, keep_in, keep_out = _batch_args(seed_model, "energy", 3)
    table, slot = seed_model.library.table, kernel.slot
    f = lib.pycoop_kernel_eval_batch
    assert f(table, slot, 3, ins, in_stride, outs, out_stride) == status.OK
    assert f(None, slot, 3, ins, in_stride, outs, out_stride) == status.ERR_MODEL
    for bad_slot in (-1, len(_abi.KERNEL_SLOTS), _abi.KERNEL_SLOTS.index("path")):   # planar: no path kernel
        assert f(table, bad_slot, 3, ins, in_stride, outs, out_stride) == status.ERR_ARGUMENT
    assert f(table, slot, -1, ins, in_stride, outs, out_stride) == status.ERR_ARGUMENT
    assert f(table, slot, 1 << 41, ins, in_stride, outs, out_stride) == status.ERR_ARGUMENT
    assert f(table, slot, 3, None, in_stride, outs, out_stride) == status.ERR_ARGUMENT
    assert f(table, slot, 3, ins, None, outs, out_stride) == status.ERR_ARGUMENT
    assert f(table, slot, 3, ins, in_stride, None, out_stride) == status.ERR_ARGUMENT
    null_input = (ctypes.POINTER(ctypes.c_double) * len(keep_in))(*[ins[i] for i in range(len(keep_in))])
    null_input[1] = None
    assert f(table, slot, 3, null_input, in_stride, outs, out_stride) == status.ERR_ARGUMENT
    negative = (ctypes.c_long * len(keep_in))(*[-1] * len(keep_in))
    assert f(table, slot, 3, ins, negative, outs, out_stride) == status.ERR_ARGUMENT
    shared_output = (ctypes.c_long * len(keep_out))(*[0] * len(keep_out))
    assert f(table, slot, 3, ins, in_stride, outs, shared_output) == status.ERR_ARGUMENT
    assert f(table, slot, 1, ins, in_stride, outs, shared_output) == status.OK   # one state: no overlap
    assert f(table, slot, 0, ins, in_stride, outs, out_stride) == status.OK


def test_closure_batch_checks_its_arguments(seed_model):
    lib, status = _abi.runtime(), _abi.Status
    q, qc, warm = np.tile([0.3, 1.2, -0.4], (2, 1)), np.zeros((2, 3)), np.zeros(3)
    p, kin = _abi.as_pointer, _abi.as_pointer(seed_model.kin)
    f = lib.pycoop_closure_solve_batch
    assert f(None, kin, 2, p(q), p(warm), p(qc), None, None) == status.ERR_MODEL
    assert f(seed_model.library.table, None, 2, p(q), p(warm), p(qc), None, None) == status.ERR_ARGUMENT
    assert f(seed_model.library.table, kin, -1, p(q), p(warm), p(qc), None, None) == status.ERR_ARGUMENT
    assert f(seed_model.library.table, kin, 2, p(q), None, p(qc), None, None) == status.ERR_ARGUMENT
    done = ctypes.c_long(-5)
    assert f(seed_model.library.table, kin, 2, p(q), p(warm), None, None, ctypes.byref(done)) == status.ERR_ARGUMENT
    assert done.value == 0


def test_shared_inputs_by_stride_zero(seed_model):
    # kin and Θ are passed once (stride 0) by Kernel.batch; tiled per state they give the same outputs
    s = _planar_states(seed_model, 7)
    kernel = seed_model.create_data().kernel("terms")
    zeros = np.zeros(3)
    shared = kernel.batch((s["q"], zeros, s["dq"], seed_model.kin, seed_model.theta()), 7)
    tiled = kernel.batch(tuple(np.ascontiguousarray(np.broadcast_to(v, (7, v.shape[-1]))) for v in
                               (s["q"], zeros, s["dq"], seed_model.kin, seed_model.theta())), 7)
    _assert_identical(shared, tiled, "stride 0")
    with pytest.raises(ValueError, match=r"terms input dq: expected a C-contiguous float64 array of shape"):
        kernel.batch((s["q"], zeros, s["dq"][:, :2], seed_model.kin, seed_model.theta()), 7)
