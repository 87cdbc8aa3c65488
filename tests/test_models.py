"""Many models in one process: the per-model libraries, the ABI the runtime describes, and the
seed's results against a recording, to round-off.

``tests/data/seed_recorded_results.npz`` and ``tests/data/sweep_recorded_results.csv`` hold the
seed's closed loop, a delayed run, controller steps, Model outputs and a small sweep, recorded with
the first, single-model library (commit 3a88623). The planar kernels' closed forms (closed-form arm
dynamics and Jacobian solves, an LDLᵀ solve, angle sums) evaluate the same quantities in another
order of floating-point operations, so the results equal the recording to the round-off bounds
below, at least 10× the largest difference measured.
"""
import ctypes
import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pycoop
from pycoop import _abi
from pycoop._library import ModelLibrary, model_library
from pycoop.controller import Controller

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
RECORDED = np.load(DATA / "seed_recorded_results.npz")
TRACE = ("t", "q", "dq", "q_d", "dq_d", "f", "f_d", "tau", "theta_hat", "closure")


# --------------------------------------------------------------------------- to round-off
#: Bounds on |result − recorded| relative to the largest |recorded| of each array. Largest
#: differences measured with the closed forms, relative: closed loop (12 s): joints q
#: 1.1e-15, rates 8.6e-15, forces f 3.5e-13, torques 1.8e-13, estimates 1.1e-14; delayed run (2 s):
#: f 7.5e-13, torques 3.3e-13, estimates 6.7e-15; controller steps: torques 1.1e-15, estimates
#: 7.6e-14; Model: W 2.8e-15, q̈ 9.5e-15, F 1.5e-14, q_c 2.8e-16; sweep table ≤ 6.3e-16. The bounds
#: are at least 10× those; no growth along the run (the loop contracts, it is not chaotic).
RUN_RTOL = 1e-11        # whole closed-loop runs (q, f, τ, Θ̂ along 12 000 steps)
EVAL_RTOL = 1e-12       # single evaluations (controller steps from the same states, Model outputs)
#: the closure residual is round-off itself (≤ 4.4e-16 m, recorded and computed): compared absolutely
CLOSURE_ATOL = 1e-14


def assert_close(actual, recorded, rtol, what, atol=0.0):
    """|actual − recorded| ≤ rtol · max|recorded| + atol elementwise, naming ``what`` on failure."""
    actual, recorded = np.asarray(actual, dtype=float), np.asarray(recorded, dtype=float)
    assert actual.shape == recorded.shape, f"{what}: shape {actual.shape}, expected {recorded.shape}"
    bound = rtol * np.abs(recorded).max() + atol
    worst = np.abs(actual - recorded).max()
    assert worst <= bound, f"{what}: largest difference {worst:.3e} exceeds {bound:.3e}"


@pytest.fixture(scope="module")
def seed_run():
    return pycoop.simulate("seed")


@pytest.mark.parametrize("key", TRACE)
def test_seed_closed_loop_matches_the_recording(seed_run, key):
    if key in ("t", "q_d", "f_d"):         # time and the reference: equal bit for bit
        np.testing.assert_array_equal(getattr(seed_run, key), RECORDED[key])
    elif key == "closure":
        assert_close(seed_run.closure, RECORDED["closure"], 0.0, key, atol=CLOSURE_ATOL)
    else:
        assert_close(getattr(seed_run, key), RECORDED[key], RUN_RTOL, key)


def test_delayed_run_matches_the_recording():
    run = pycoop.simulate("seed", duration=2.0, force_delay=0.003, kp=0.3)
    for key in ("q", "f", "tau", "theta_hat"):
        assert_close(getattr(run, key), RECORDED["delayed_" + key], RUN_RTOL, "delayed " + key)


def test_controller_api_matches_the_recording(seed_run):
    c = Controller("seed")
    taus = [c.step(i * 1e-3, seed_run.q[i * 1000], np.concatenate([seed_run.dq[i * 1000], np.zeros(3)]),
                   seed_run.f[i * 1000]) for i in range(12)]
    assert_close(np.array(taus), RECORDED["controller_tau"], EVAL_RTOL, "controller tau")
    # these twelve samples, 1 s apart at ticks 1 ms apart, drive the mass estimate below zero at the
    # last step (recorded by a library without the projection: m̂ = -0.27 kg); the projection keeps
    # it at the pseudo-inertia floor and leaves every other entry as recorded
    expected = RECORDED["controller_theta"].copy()
    mass = c.theta_names.index("object.m")
    assert expected[mass] < 0 and c.projected == (6,)       # bodies: three links per arm, then the object
    expected[mass] = _abi.MIN_PSEUDO_INERTIA
    assert_close(c.estimates(), expected, EVAL_RTOL, "controller estimates")


def test_model_outputs_match_the_recording(seed_run):
    m = pycoop.Model("seed")
    qs = RECORDED["model_q"]
    assert_close(np.array([m.dependent(q) for q in qs]), RECORDED["model_qc"], EVAL_RTOL, "dependent")
    rows = [i * 500 for i in range(len(qs))]
    W = [m.regressor(q, seed_run.dq[k], seed_run.dq_d[k], seed_run.dq_d[k]) for q, k in zip(qs, rows)]
    assert_close(np.array(W), RECORDED["model_W"], EVAL_RTOL, "regressor")
    fd = [m.forward_dynamics(q, seed_run.dq[k], seed_run.tau[k]) for q, k in zip(qs, rows)]
    assert_close(np.array([a for a, _ in fd]), RECORDED["model_ddq"], EVAL_RTOL, "ddq")
    assert_close(np.array([F for _, F in fd]), RECORDED["model_F"], EVAL_RTOL, "F")


def test_sweep_table_matches_the_recording(tmp_path):
    from pycoop.sweep import sweep
    sweep("seed", grid={"control.kp": [0.2, 0.6]}, perturb={"object.mass": "20%"}, samples=2, seed=3,
          overrides={"sim.duration": 0.3}, workers=1, out=tmp_path, progress=False)
    timing = {"wall_time_s", "point_time_s"}
    recorded = list(csv.DictReader(open(DATA / "sweep_recorded_results.csv")))
    now = list(csv.DictReader(open(tmp_path / "results.csv")))
    columns = [k for k in recorded[0] if k not in timing]  # the recorded columns; the table may have more
    assert len(now) == len(recorded)
    # measured: the estimates and force errors differ by ≤ 6.3e-16 relative; text columns are equal
    for row, old in zip(now, recorded):
        for k in columns:
            try:
                value, expected = float(row[k]), float(old[k])
            except ValueError:
                assert row[k] == old[k], f"column {k}: {row[k]!r}, expected {old[k]!r}"
                continue
            assert value == pytest.approx(expected, rel=EVAL_RTOL, abs=0.0, nan_ok=True), \
                f"column {k}: {value!r}, expected {expected!r}"


# --------------------------------------------------------------------------- the ABI
def test_status_codes_come_from_the_runtime():
    lib = _abi.runtime()
    count = ctypes.c_int()
    table = lib.pycoop_statuses(ctypes.byref(count))
    names = {table[k].name.decode(): table[k].code for k in range(count.value)}
    assert {f"PYCOOP_{s.name}": int(s) for s in _abi.Status} == names
    assert _abi.Status.OK == 0 and "PYCOOP_ERR_SINGULAR" in names
    for s in _abi.Status:
        assert _abi.status_message(s) == lib.pycoop_status_message(int(s)).decode()


def test_every_mirror_field_is_checked_against_the_runtime():
    # the runtime's table lists every field of every public struct, and the mirrors agree
    lib = _abi.runtime()
    count = ctypes.c_int()
    table = lib.pycoop_layout(ctypes.byref(count))
    listed = {(table[k].structure.decode(), table[k].field.decode()) for k in range(count.value)}
    for struct, c_name in _abi._C_NAMES.items():
        for name, _ in struct._fields_:
            assert (c_name, name) in listed, (c_name, name)
    _abi.check_layout(lib)


def test_a_mirror_with_two_fields_swapped_is_refused_naming_the_field():
    class Swapped(ctypes.Structure):   # pycoop_plant_params with substeps and max_speed swapped
        _fields_ = [("model", ctypes.c_void_p), ("kin", ctypes.POINTER(ctypes.c_double)),
                    ("theta", ctypes.POINTER(ctypes.c_double)), ("disturbance", _abi.Disturbance),
                    ("max_speed", ctypes.c_double), ("substeps", ctypes.c_int), ("max_force", ctypes.c_double)]
    _abi._C_NAMES[Swapped] = "pycoop_plant_params"
    try:
        with pytest.raises(pycoop.LibraryMismatchError, match=r"pycoop_plant_params\.max_speed: the library "
                                                               r"has offset \d+ and size 8 bytes, the Python "
                                                               r"mirror offset \d+"):
            _abi.check_layout(_abi.runtime(), structs=(Swapped,))
    finally:
        del _abi._C_NAMES[Swapped]


def test_a_mirror_missing_a_field_is_refused_naming_it():
    class Short(ctypes.Structure):
        _fields_ = [(name, ctype) for name, ctype in _abi.Trace._fields_ if name != "closure"]
    _abi._C_NAMES[Short] = "pycoop_trace"
    try:
        with pytest.raises(pycoop.LibraryMismatchError, match=r"pycoop_trace.closure: the library has this field"):
            _abi.check_layout(_abi.runtime(), structs=(Short,))
    finally:
        del _abi._C_NAMES[Short]


def test_kernel_slots_are_one_list():
    # the runtime's slot names (pycoop_model.h's enum), the Python mirror and the generator agree
    lib = _abi.runtime()
    count = ctypes.c_int()
    names = lib.pycoop_kernel_slot_names(ctypes.byref(count))
    assert tuple(names[k].decode() for k in range(count.value)) == _abi.KERNEL_SLOTS
    pytest.importorskip("casadi")
    from pycoop.generate import symbolic_package
    assert symbolic_package().codegen.SLOTS == _abi.KERNEL_SLOTS


def test_model_table_matches_its_manifest():
    lib = model_library()
    table = _abi.ModelTable.from_address(lib.table)
    m = lib.manifest
    assert (table.name.decode(), table.prefix.decode(), table.hash.decode()) == (m["name"], m["prefix"],
                                                                                m["source_hash"])
    assert (table.n_joints, table.n_task, table.n_kin, table.n_theta) == (6, 3, 24, 20)   # n_joints: both arms
    assert table.singular_tolerance == m["singular_tolerance"]
    assert [table.kin_names[i].decode() for i in range(table.n_kin)] == m["kin_names"]
    assert [table.theta_names[i].decode() for i in range(table.n_theta)] == m["theta_names"]
    # the planar model fills every slot but the path (its runtime traces the ellipse)
    names = [table.kernels[i].name for i in range(len(_abi.KERNEL_SLOTS))]
    assert [n.decode() for n in names if n] == [m["prefix"] + k for k in m["kernels"]]
    assert names[_abi.KERNEL_SLOTS.index("path")] is None and table.n_path == 0
    assert (table.closure_iterative, table.revolute_mask) == (0, 0b111111)   # both arms revolute
    assert _abi.runtime().pycoop_model_check(lib.table) == _abi.Status.OK
    assert _abi.runtime().pycoop_model_check(None) == _abi.Status.ERR_MODEL


# --------------------------------------------------------------------------- two models
@pytest.fixture(scope="module")
def user_model(tmp_path_factory):
    """The planar model generated and compiled at user time under another prefix."""
    pytest.importorskip("casadi")
    from pycoop.generate import generate_model
    folder = generate_model(out=tmp_path_factory.mktemp("models") / "planar_user", name="planar_user",
                            prefix="pycoop_planar_user_")
    return ModelLibrary(folder)


def test_user_model_library_carries_its_own_prefix(user_model):
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("nm not found")
    out = subprocess.run([nm, "-D", "--defined-only", str(user_model.path)], capture_output=True, text=True)
    symbols = [line.split()[-1] for line in out.stdout.splitlines() if len(line.split()) >= 3]
    assert symbols and all(s.startswith("pycoop_planar_user_") for s in symbols), symbols[:5]
    assert json.loads((user_model.folder / "manifest.json").read_text())["description"]["kind"] == "planar"


def test_two_model_libraries_in_one_process(user_model, seed_run):
    builtin = model_library()
    assert builtin.path != user_model.path and builtin.prefix != user_model.prefix
    a, b = pycoop.Model("seed"), pycoop.Model("seed", library=user_model)
    assert b.library is user_model
    q, dq, tau = seed_run.q[700, :3], seed_run.dq[700], seed_run.tau[700]
    # the same derivation compiled with the same flags: the same numbers, bit for bit
    for name, fa, fb in [("terms", a.terms(q, dq), b.terms(q, dq)),
                         ("forward_dynamics", a.forward_dynamics_full(q, dq, tau), b.forward_dynamics_full(q, dq, tau))]:
        for key in fa:
            np.testing.assert_array_equal(fa[key], fb[key], err_msg=f"{name}.{key}")
    # the whole closed loop on the user model, through the same runtime
    run_a = Controller("seed")
    run_b = Controller("seed", library=user_model)
    for i, k in enumerate(range(0, 2000, 250)):      # samples 0.25 s apart, at consecutive ticks
        qf, dqf = seed_run.q[k], np.concatenate([seed_run.dq[k], np.zeros(3)])
        np.testing.assert_array_equal(run_a.step(i * 1e-3, qf, dqf, seed_run.f[k]),
                                      run_b.step(i * 1e-3, qf, dqf, seed_run.f[k]))


TWO_MODELS_C = r"""
#include <stdio.h>
#include <pycoop.h>

PYCOOP_EXPORT const pycoop_model *pycoop_planar_model(void);
PYCOOP_EXPORT const pycoop_model *pycoop_planar_user_model(void);

int main(void)
{
    const pycoop_model *models[2];
    int i;
    models[0] = pycoop_planar_model();
    models[1] = pycoop_planar_user_model();
    for (i = 0; i < 2; ++i) {
        const double q[3] = {2.3, -1.7, -0.6}, zero[3] = {0, 0, 0};
        const double *in[3];
        double qc[3], residual[3], health[3];
        double *out[PYCOOP_CLOSURE_N_OUT + 1] = {0};   /* the contract's outputs, then omega */
        int k, status;
        in[0] = q; in[1] = zero; in[2] = 0;
        out[PYCOOP_CLOSURE_residual] = residual;
        out[PYCOOP_CLOSURE_health] = health;
        out[PYCOOP_CLOSURE_N_OUT] = qc;
        if (pycoop_model_check(models[i]) != PYCOOP_OK) return 10 + i;
        {
            /* kin: the seed's bases, grasps at angles 0 and pi as (cos, sin) (the test's numpy
               values, written exactly), links of 0.4, 0.35, 0.1 m, elbow +1 */
            double kin[24] = {0, 0, -0.5, 0, 0, -0.15, 0, 1, 0, 1, 0.4, 0.35, 0.1,
                              0.5, 0, 3.141592653589793, 0.15, 0, -1, 1.2246467991473532e-16, -1, 0.4, 0.35, 0.1};
            int iw[1];
            double w[1];
            in[2] = kin;
            status = models[i]->kernels[PYCOOP_KERNEL_CLOSURE].eval(in, out, iw, w, 0);
        }
        printf("%s %s %d", models[i]->name, models[i]->prefix, status);
        for (k = 0; k < 3; ++k) printf(" %.17g", qc[k]);
        printf("\n");
    }
    return 0;
}
"""


def test_two_model_libraries_in_one_c_program(user_model, tmp_path):
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.skip("gcc not found")
    from pycoop._library import package_folder, runtime_path
    builtin = model_library()
    src = tmp_path / "two.c"
    src.write_text(TWO_MODELS_C)
    exe = tmp_path / "two"
    libs = []
    for path in (runtime_path(), builtin.path, user_model.path):
        libs += [f"-L{path.parent}", f"-l:{path.name}", f"-Wl,-rpath,{path.parent}"]
    build = subprocess.run([gcc, "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror",
                            f"-I{package_folder() / 'include'}", str(src), "-o", str(exe), *libs, "-lm"],
                           capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0, (run.returncode, run.stderr)
    lines = [line.split() for line in run.stdout.splitlines()]
    assert [line[:3] for line in lines] == [["planar", "pycoop_planar_", "0"],
                                            ["planar_user", "pycoop_planar_user_", "0"]]
    assert lines[0][3:] == lines[1][3:]
    kin = np.array([0, 0, -0.5, 0, 0, -0.15, 0, 1, 0, 1, 0.4, 0.35, 0.1,
                    0.5, 0, np.pi, 0.15, 0, np.cos(np.pi), np.sin(np.pi), -1, 0.4, 0.35, 0.1])
    assert (np.cos(np.pi), np.sin(np.pi)) == (-1.0, 1.2246467991473532e-16)   # the C program's kin
    want = builtin.kernel("closure")(np.array([2.3, -1.7, -0.6]), np.zeros(3), kin)["omega"]
    np.testing.assert_array_equal([float(v) for v in lines[0][3:]], want)


def test_generate_cli_writes_and_compiles_a_user_model(tmp_path):
    pytest.importorskip("casadi")
    exe = str(Path(sys.executable).parent / "pycoop")
    out = subprocess.run([exe, "generate", "--out", str(tmp_path / "m"), "--name", "mine", "--prefix",
                          "pycoop_mine_"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    lib = ModelLibrary(tmp_path / "m")
    assert lib.name == "mine" and lib.path.name == "libpycoop_mine.so"
    bad = subprocess.run([exe, "generate", "--out", str(tmp_path / "x"), "--prefix", "Bad-Prefix"],
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "prefix: expected lower-case letters" in bad.stderr


def test_cache_folder_is_keyed_by_hash_and_overridable(monkeypatch, tmp_path):
    from pycoop import build
    monkeypatch.setenv("PYCOOP_CACHE", str(tmp_path / "cache"))
    folder = build.cache_folder("ab" * 32, "pycoop_x_")
    assert folder == tmp_path / "cache" / "models" / ("ab" * 8 + "-pycoop_x")
    monkeypatch.delenv("PYCOOP_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert build.cache_root() == tmp_path / "xdg" / "pycoop"
