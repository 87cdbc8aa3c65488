"""A NULL input of a generated kernel reads as zeros (CasADi's ABI, which pycoop_model.h adopts),
after ``pycoop generate`` hoists the bodies' per-element NULL tests to the entry points
(symbolic/codegen.py, ``_hoist_null_checks``).

- Reference: the same compiled kernel called with an explicit array of zeros for that input; every
  planar kernel, every input in turn, outputs compared bit for bit (the other inputs random).
- The hoisting applies to element-wise bodies only: a body that uses ``arg`` any other way is left
  as CasADi wrote it (checked on CasADi's own output for a small function, with a body edited to
  another form).
"""
import ctypes
import re
from pathlib import Path

import numpy as np
import pytest

from pycoop._library import model_library

PLANAR = model_library()
ROOT = Path(__file__).resolve().parents[1]
_P = ctypes.POINTER(ctypes.c_double)


def _size(shape):
    return int(np.prod(shape))


def _call(kernel, inputs):
    """Outputs of the planar kernel named ``kernel`` (the model library's exported entry point)
    for ``inputs`` (arrays, or None for a NULL pointer), through the CasADi ABI."""
    spec = PLANAR.functions[kernel]
    fn = getattr(PLANAR.cdll, PLANAR.prefix + kernel)
    fn.restype, fn.argtypes = ctypes.c_int, [ctypes.POINTER(_P), ctypes.POINTER(_P), ctypes.c_void_p,
                                             ctypes.c_void_p, ctypes.c_int]
    work = getattr(PLANAR.cdll, PLANAR.prefix + kernel + "_work")
    sizes = [ctypes.c_int(0) for _ in range(4)]
    work.argtypes = [ctypes.POINTER(ctypes.c_int)] * 4
    assert work(*[ctypes.byref(s) for s in sizes]) == 0
    sz_arg, sz_res, sz_iw, sz_w = (s.value for s in sizes)
    outputs = [np.zeros(_size(o["shape"])) for o in spec["outputs"]]
    arg = (_P * max(sz_arg, 1))(*[x.ctypes.data_as(_P) if x is not None else _P() for x in inputs])
    res = (_P * max(sz_res, 1))(*[o.ctypes.data_as(_P) for o in outputs])
    iw, w = (ctypes.c_int * max(sz_iw, 1))(), (ctypes.c_double * max(sz_w, 1))()
    assert fn(arg, res, ctypes.cast(iw, ctypes.c_void_p), ctypes.cast(w, ctypes.c_void_p), 0) == 0
    return outputs


@pytest.mark.parametrize("kernel", sorted(PLANAR.functions))
def test_a_null_input_reads_as_zeros(kernel):
    spec = PLANAR.functions[kernel]
    rng = np.random.default_rng(11)
    base = [rng.uniform(0.2, 1.0, _size(i["shape"])) for i in spec["inputs"]]
    for k, port in enumerate(spec["inputs"]):
        zeros = list(base)
        zeros[k] = np.zeros(_size(port["shape"]))
        nulls = list(base)
        nulls[k] = None
        with np.errstate(all="ignore"):
            want, got = _call(kernel, zeros), _call(kernel, nulls)
        for o, a, b in zip(spec["outputs"], want, got):
            assert a.tobytes() == b.tobytes(), f"{kernel}: input {port['name']} NULL, output {o['name']} differs"


def test_the_planar_bodies_read_without_per_element_null_tests():
    text = (ROOT / "generated" / "planar" / f"{PLANAR.prefix}kernels.c").read_text(encoding="utf-8")
    assert not re.search(r"arg\[\d+\]\? arg", text), "a planar kernel still tests arg at every element"


def test_only_element_wise_bodies_are_rewritten():
    ca = pytest.importorskip("casadi")
    from pycoop.generate import symbolic_module, symbolic_package
    symbolic_package(ROOT)
    codegen = symbolic_module("codegen", ROOT)
    x = ca.SX.sym("x", 2)
    f = ca.Function("demo", [x], [ca.sin(x[0]) * x[1]])
    gen = ca.CodeGenerator("demo.c", {"casadi_int": "int"})
    gen.add(f)
    text = gen.dump()
    assert re.search(r"arg\[0\]\? arg\[0\]\[0\] : 0", text), "CasADi's element-wise form expected in its output"
    hoisted = codegen._hoist_null_checks(text, [f])
    assert not re.search(r"arg\[0\]\? arg", hoisted) and "in[i] = arg[i] ? arg[i] : casadi_zeros_in" in hoisted
    # a body that also uses arg another way (here: passes it on) keeps CasADi's tests
    other = text.replace("return 0;\n}", "(void)(arg + 1);\n  return 0;\n}", 1)
    assert other != text
    assert codegen._hoist_null_checks(other, [f]) == other
