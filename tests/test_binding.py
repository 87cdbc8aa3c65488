"""The CPython binding of the kernels (pycoop._binding, cbuild/python): built by `pip install .`,
it calls a kernel through its model table's function pointer and gives the same outputs, bit for
bit and of the same shapes, as the ctypes path (the reference: the same compiled kernel called
through ctypes); inputs it cannot use in place go to the converting path; health and finiteness
verdicts agree with the Python checks; user-time spatial models use it too; the C libraries do
not depend on Python.
"""
import shutil
import subprocess

import numpy as np
import pytest

import pycoop
from pycoop import _library
from pycoop._library import VERDICT_INPUT, VERDICT_NONFINITE, VERDICT_OK, VERDICT_UNHEALTHY
from pycoop.benchmarks.binding import _kernels_via
from pycoop.benchmarks.scenarios import planar_inputs
from pycoop.errors import NumericalOverflowError

#: arm a stretched out (tests/test_errors.py): arm a's Jacobian is singular
Q_SINGULAR = np.array([np.pi / 3, 0.0, -np.pi / 3])


def test_the_binding_is_built():
    # `pip install .` (what CI runs) builds it with the runtime
    module = _library.binding()
    assert module is not None, "pycoop._binding is not built: reinstall with `pip install .`"
    assert module.MODEL_ABI_VERSION == pycoop._abi.MODEL_ABI_VERSION


def _kernel_pairs(library):
    fast, slow = _kernels_via(library, True), _kernels_via(library, False)
    assert all(k.via == "binding" for k in fast.values()) and all(k.via == "ctypes" for k in slow.values())
    return fast, slow


def _assert_same(a, b, where):
    assert list(a) == list(b), where
    for key in a:
        assert a[key].shape == b[key].shape and a[key].flags.c_contiguous, (where, key)
        assert np.array_equal(a[key], b[key]), (where, key)


def test_binding_equals_ctypes_bit_for_bit_planar(seed_model):
    # control_terms takes e_v (the controller's velocity error, rad/s) since model ABI 4
    values = {"e_v": np.array([0.02, -0.01, 0.03]), **planar_inputs(seed_model)}
    fast, slow = _kernel_pairs(seed_model.library)
    rng = np.random.default_rng(2)
    for name in fast:
        for trial in range(3):
            inputs = [values[n] + (0.01 * trial * rng.normal(size=values[n].shape) if n not in ("kin", "theta") else 0)
                      for n in fast[name].input_names]
            _assert_same(fast[name](*inputs), slow[name](*inputs), name)


def test_binding_equals_ctypes_bit_for_bit_spatial(spatial_model):
    fast, slow = _kernel_pairs(spatial_model.library)
    q = np.array(spatial_model.scenario.arms[0].start, dtype=float)
    qc = spatial_model.dependent(q)
    rng = np.random.default_rng(4)
    for name in fast:
        inputs = []
        for n, (rows, cols) in zip(fast[name].input_names, fast[name].input_shapes):
            value = {"q": q, "qc": qc, "kin": spatial_model.kin, "theta": spatial_model.theta()}.get(n)
            shape = (rows,) if cols == 1 else (rows, cols)   # a matrix input C-ordered: converted, not in place
            inputs.append(value if value is not None else rng.normal(size=shape))
        _assert_same(fast[name](*inputs), slow[name](*inputs), name)


def test_inputs_not_usable_in_place_are_converted(seed_model):
    # a list, an int array, a non-contiguous slice, a column and a float32 array give the outputs of
    # the float64 vector (the binding refuses them in place; Kernel converts them)
    values = planar_inputs(seed_model)
    kernel = seed_model.create_data().kernel("object_state")
    want = kernel(values["q"], values["dq"], seed_model.kin)
    strided = np.zeros(6)
    strided[::2] = values["q"]
    for q in (values["q"].tolist(), strided[::2], values["q"][:, None]):
        _assert_same(kernel(q, values["dq"], seed_model.kin), want, repr(q))
    ints = np.array([1, 0, -1])
    _assert_same(kernel(values["q"], ints, seed_model.kin), kernel(values["q"], ints.astype(float), seed_model.kin),
                 "integers")
    assert kernel.checked((values["q"].tolist(), values["dq"], seed_model.kin)) == (VERDICT_INPUT, 0)
    assert kernel.checked((values["q"], np.array([1.0, np.nan, 0.0]), seed_model.kin)) == (VERDICT_INPUT, 1)
    assert kernel.checked((values["q"], values["dq"], seed_model.kin[:-1])) == (VERDICT_INPUT, 2)
    assert kernel.checked((values["q"], np.arange(3), seed_model.kin)) == (VERDICT_INPUT, 1)   # integers


@pytest.mark.parametrize("via", [True, False])
def test_verdicts(seed_model, via):
    values = planar_inputs(seed_model)
    kernel = _kernels_via(seed_model.library, via)["terms"]
    inputs = (values["q"], np.zeros(3), values["dq"], seed_model.kin, seed_model.theta())
    verdict, out = kernel.checked(inputs)
    assert verdict == VERDICT_OK and "health" not in out and set(out) == set(kernel.output_names) - {"health"}
    assert kernel.checked(inputs, False) == (VERDICT_OK, None)
    verdict, out = kernel.checked((Q_SINGULAR,) + inputs[1:])
    assert verdict == VERDICT_UNHEALTHY and out["health"][0] < seed_model.singular_tolerance
    # finite inputs whose outputs overflow: the kinetic energy of a rate of 1e200 rad/s is ~1e400
    energy = _kernels_via(seed_model.library, via)["energy"]
    verdict, out = energy.checked(inputs[:2] + (np.full(3, 1e200),) + inputs[3:])
    assert verdict == VERDICT_NONFINITE and not np.isfinite(out["kinetic"][0])


def test_model_api_is_the_same_either_way(seed_model):
    values = planar_inputs(seed_model)
    q, dq, dqr, ddqr, tau = (values[n] for n in ("q", "dq", "dqr", "ddqr", "tau"))
    results = []
    for via in (True, False):
        data = seed_model.create_data()
        data._kernels.update(_kernels_via(seed_model.library, via))
        M = pycoop.model
        results.append((M.terms(seed_model, data, q, dq), M.regressor(seed_model, data, q, dq, dqr, ddqr),
                        M.forward_dynamics_full(seed_model, data, q, dq, tau), M.energy(seed_model, data, q, dq)))
        with pytest.raises(pycoop.SingularConfigurationError, match=r"^terms\(q, dq\): arm a's Jacobian is singular"):
            M.terms(seed_model, data, Q_SINGULAR, dq)
        with pytest.raises(pycoop.SingularConfigurationError, match=r"^regressor: arm a's Jacobian is singular"):
            M.regressor(seed_model, data, Q_SINGULAR, dq, dqr, ddqr)
        with pytest.raises(ValueError, match=r"^dqr: expected shape \(3,\), got \(2,\)"):
            M.regressor(seed_model, data, q, dq, dqr[:2], ddqr)
        with pytest.raises(NumericalOverflowError, match=r"^energy: kinetic is not finite"):
            M.energy(seed_model, data, q, np.full(3, 1e200))
    (t1, w1, f1, e1), (t2, w2, f2, e2) = results
    for key in t1:
        assert np.array_equal(t1[key], t2[key]), key
    for key in f1:
        assert np.array_equal(f1[key], f2[key]), key
    assert np.array_equal(w1, w2) and e1 == e2


def test_user_time_models_use_the_binding(spatial_model):
    # the spatial model was compiled into the cache by pycoop.build: no extension of its own
    data = spatial_model.create_data()
    assert data.kernel("terms").via == "binding"
    assert spatial_model.library.folder.parent.name == "models"


def test_constructor_refuses_a_bad_table_or_slot(seed_model):
    module = _library.binding()
    kernel = seed_model.create_data().kernel("energy")
    args = (tuple(kernel.input_shapes), tuple(kernel.output_shapes), tuple(kernel.output_names), -1, 0.0)
    with pytest.raises(ValueError, match=r"model table: expected the address of a model table, got 0"):
        module.Kernel(0, kernel.slot, *args)
    with pytest.raises(ValueError, match="slot 9"):   # the planar model has no path kernel
        module.Kernel(seed_model.library.table, 9, *args)
    with pytest.raises(ValueError, match="inputs and .* outputs in the table"):
        module.Kernel(seed_model.library.table, kernel.slot, args[0][:-1], *args[1:])
    with pytest.raises(TypeError, match="expected a tuple of 5 inputs"):
        module.Kernel(seed_model.library.table, kernel.slot, *args).call([1.0])


@pytest.mark.skipif(shutil.which("readelf") is None, reason="readelf not installed")
def test_c_libraries_do_not_need_python(seed_model):
    from pycoop._library import runtime_path
    for path in (runtime_path(), seed_model.library.path):
        needed = subprocess.run(["readelf", "-d", str(path)], capture_output=True, text=True, check=True).stdout
        assert "python" not in needed.lower(), path


def test_closure_solve_through_the_binding_equals_ctypes(spatial_model):
    # the runtime's pycoop_closure_solve called from the binding and through ctypes: same solution
    from pycoop.model import _solve_closure
    q = np.array(spatial_model.scenario.arms[0].start, dtype=float) + 0.05
    solved = []
    for via in (True, False):
        previous = _library.use_binding(via)
        try:
            assert (_library.closure_solver() is not None) == via
            data = spatial_model.create_data()
            solved.append(_solve_closure(spatial_model, data, q, "test"))
        finally:
            _library.use_binding(previous)
    assert np.array_equal(solved[0][0], solved[1][0]) and np.array_equal(solved[0][1], solved[1][1])
    solve = _library.closure_solver()
    with pytest.raises(ValueError, match=r"closure_solve: qc: expected a writable C-contiguous float64 array of 6"):
        solve(spatial_model.library.table, spatial_model.kin, q, np.zeros(5), np.zeros(6))
