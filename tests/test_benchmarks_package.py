"""The benchmarks stay outside the runtime: the Python package ``pycoop.benchmarks`` is loaded by no
runtime module, and its C timing loops are a library of their own (libpycoop_bench), linked to the
runtime and sharing its one loaded copy; its two functions refuse bad arguments with a status the
Python side names."""
import ctypes
import subprocess
import sys

import numpy as np
import pytest

import pycoop
from pycoop import _abi
from pycoop._library import runtime_path
from pycoop.benchmarks import _native
from pycoop.benchmarks.scenarios import planar_inputs

#: what the runtime must not load: the benchmarks, the bench command, and the tests' own modules
#: (the geometry and the references under tests/)
#: the command line registers ``pycoop.cli.bench``, which imports the benchmarks when it runs
_FORBIDDEN = ("pycoop.benchmarks", "dual_ur5", "reference_spatial", "reference_dynamics")


def test_no_runtime_module_loads_the_benchmarks():
    # every module of the package but the benchmarks, the bench command, the ``python -m`` entry
    # points and the generator's symbolic sources, imported in a fresh interpreter; then a planar run
    code = f"""
import importlib, os, pkgutil, sys
import pycoop
skip = ("pycoop.benchmarks", "pycoop.cli.bench", "pycoop.symbolic")
def names(folder, prefix):   # the modules under folder, without importing a skipped package
    for info in pkgutil.iter_modules([folder], prefix):
        if not info.name.startswith(skip) and not info.name.endswith("__main__"):
            yield info.name
            if info.ispkg:
                yield from names(os.path.join(folder, info.name.rsplit(".", 1)[1]), info.name + ".")
for name in names(pycoop.__path__[0], "pycoop."):
    try:
        importlib.import_module(name)
    except ModuleNotFoundError as exc:   # an optional extra not installed (viser): not ours
        if (exc.name or "").startswith("pycoop"):
            raise
pycoop.simulate("seed", duration=0.01)
print(sorted(m for m in sys.modules if m.startswith({_FORBIDDEN!r})))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "[]", out.stdout


def test_the_timing_loops_live_in_their_own_library():
    runtime = ctypes.CDLL(str(runtime_path()))
    bench = _native.library()
    for name in _native.SYMBOLS:
        assert not hasattr(runtime, name), name
        assert hasattr(bench, name), name
    # one copy of the runtime in the process: libpycoop_bench resolved its libpycoop to the file
    # the package loaded (the maps list each mapped file by its path)
    with open("/proc/self/maps") as maps:
        mapped = {line.split()[-1] for line in maps if "/" in line}
    runtimes = {path for path in mapped if path.endswith("/libpycoop.so")}
    assert runtimes == {str(runtime_path().resolve())}, runtimes
    assert any(path.endswith("/libpycoop_bench.so") for path in mapped)


@pytest.fixture(scope="module")
def terms():
    """The planar ``terms`` kernel with the bench's inputs in its buffers."""
    model = pycoop.Model("seed")
    kernel = model.library.kernel("terms")
    values = planar_inputs(model)
    for buf, name in zip(kernel._in, kernel.input_names):
        buf[...] = values[name]
    return kernel


def test_kernel_loop_times_the_kernel_and_refuses_bad_arguments(terms):
    assert np.isfinite(_native.kernel_c_loop_ns(terms, 10)) and _native.kernel_c_loop_ns(terms, 10) > 0
    with pytest.raises(RuntimeError, match=r"pycoop_bench_kernel\(terms\): .*argument"):
        _native.kernel_c_loop_ns(terms, 0, "terms")   # no iterations
    lib = _native.library()
    ns = ctypes.c_double()
    # a slot past the table, more inputs than the kernel takes, no model table
    assert lib.pycoop_bench_kernel(terms.table, 99, terms._arg, len(terms._in), terms._res, len(terms._out), 1,
                                   ctypes.byref(ns)) == _abi.Status.ERR_ARGUMENT
    assert lib.pycoop_bench_kernel(terms.table, terms.slot, terms._arg, 65, terms._res, len(terms._out), 1,
                                   ctypes.byref(ns)) == _abi.Status.ERR_ARGUMENT
    assert lib.pycoop_bench_kernel(None, terms.slot, terms._arg, len(terms._in), terms._res, len(terms._out), 1,
                                   ctypes.byref(ns)) == _abi.Status.ERR_MODEL


def test_controller_loop_refuses_no_samples_and_an_uninitialised_controller():
    with pytest.raises(RuntimeError, match="pycoop_bench_controller: .*argument"):
        _native.controller_samples(_abi.Controller(), np.zeros(6), np.zeros(6), np.zeros(3), 0)
    with pytest.raises(RuntimeError, match="pycoop_bench_controller: "):
        _native.controller_samples(_abi.Controller(), np.zeros(6), np.zeros(6), np.zeros(3), 3)


def test_planar_figures_have_the_keys_of_the_kept_run():
    # the planar part of pycoop bench (one repeat: keys and consistency, no timing asserts) gives
    # every top-level key of the kept run docs/bench.json but those of the other parts (binding and
    # batch, spatial, work_precision), and its kernels' rows the kept run's columns
    import json
    from pathlib import Path
    from pycoop.benchmarks.planar import planar_benchmarks
    kept = json.loads((Path(__file__).resolve().parents[1] / "docs" / "bench.json").read_text())
    out = planar_benchmarks(repeats=1)
    manifest = {f["name"].removeprefix("pycoop_planar_"): f for f in json.loads((Path(__file__).resolve().parents[1] / "generated" / "planar" /
                                                 "manifest.json").read_text())["functions"]}
    json.dumps(out)   # JSON-ready
    others = {"binding", "batch", "spatial", "work_precision"}
    optional = {"casadi_skipped", "closed_loop_instructions_per_tick"}   # present where CasADi is missing / valgrind is there
    assert set(kept) - others - optional <= set(out) <= set(kept) | optional, set(out) ^ (set(kept) - others)
    assert list(out["kernels"]) == list(kept["kernels"])
    for name, row in out["kernels"].items():
        assert set(row) == set(kept["kernels"][name]), name
        # the CasADi instruction count is the built-in model's own (its manifest), not the kept run's
        assert row["c_loop_ns"] > 0 and row["instructions"] == manifest[name]["instructions"], name
    assert out["controller_step_ns_p50"] <= out["controller_step_ns_p99"] <= out["controller_step_ns_p999"]
