"""Embedding: the installed CMake package, a find_package consumer, the example real-time loop.

One session-scoped fixture configures, builds and installs the top-level project (with the
example loop, cbuild/examples, when the top-level CMakeLists.txt includes it) into a temporary
prefix; the tests reuse it. Everything is written under tmp_path_factory.
"""
import importlib
import importlib.util
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import pycoop
from conftest import ROOT, rel_err


def _params_file_module():
    """pycoop.params_file, from the installed package or (not yet reinstalled) the checkout."""
    try:
        return importlib.import_module("pycoop.params_file")
    except ImportError:
        spec = importlib.util.spec_from_file_location("pycoop.params_file", ROOT / "pycoop" / "params_file.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module
        spec.loader.exec_module(module)
        return module


params_file = _params_file_module()


def _cmake():
    exe = shutil.which("cmake")
    if exe is None:
        try:
            import cmake
            exe = str(Path(cmake.CMAKE_BIN_DIR) / "cmake")
        except ImportError:
            pytest.skip("cmake not found (pip install cmake)")
    return exe


def _run(cmd, **kw):
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    if proc.returncode != 0:
        raise AssertionError(f"{' '.join(map(str, cmd))} exited {proc.returncode}\n"
                             f"stdout:\n{proc.stdout[-4000:]}\nstderr:\n{proc.stderr[-4000:]}")
    return proc


@pytest.fixture(scope="session")
def installed(tmp_path_factory):
    """(build dir, install prefix, cmake) of the top-level project, Release, installed."""
    cmake = _cmake()
    base = tmp_path_factory.mktemp("embedding")
    build, prefix = base / "build", base / "prefix"
    _run([cmake, "-S", ROOT, "-B", build, "-DCMAKE_BUILD_TYPE=Release", f"-DCMAKE_INSTALL_PREFIX={prefix}"])
    _run([cmake, "--build", build, "--parallel"])
    _run([cmake, "--install", build])
    return build, prefix, cmake


@pytest.fixture(scope="session")
def seed_params(tmp_path_factory):
    return params_file.write_params("seed", tmp_path_factory.mktemp("params") / "seed.params")


def _library_dir(prefix):
    for sub in ("lib", "lib64"):
        if list((prefix / sub).glob("libpycoop.so*")) or list((prefix / sub).glob("libpycoop*.dylib")):
            return prefix / sub
    raise AssertionError(f"no libpycoop under {prefix}/lib or lib64: {sorted(p.name for p in prefix.rglob('*'))}")


def test_install_layout(installed):
    _, prefix, _ = installed
    libdir = _library_dir(prefix)
    assert (prefix / "include" / "pycoop" / "pycoop.h").is_file()
    assert (prefix / "include" / "pycoop" / "pycoop_model.h").is_file()
    config = libdir / "cmake" / "pycoop"
    assert (config / "pycoopConfig.cmake").is_file()
    assert (config / "pycoopConfigVersion.cmake").is_file()
    assert list(config.glob("pycoopTargets*.cmake"))


def test_export_params_cli(tmp_path):
    from pycoop.cli import build_parser
    parser = build_parser()
    out = tmp_path / "p.params"
    args = parser.parse_args(["export-params", "seed", "--out", str(out), "--set", "control.kp=0.8",
                              "--set", "control.force_delay=0.003"])
    assert args.run(args) == 0
    fields = params_file.read_params(out)
    # the fixed arrays are written whole, at their capacities (pycoop.h); the model uses the first
    # n_force = 3 channels, n_joints = 6 joints (arm order), n_task = 3 object wrench entries
    assert fields["controller.kp"] == [0.8, 0.8, 0.8] + [0.0] * (pycoop._abi.MAX_FORCE - 3)
    assert len(fields["controller.max_torque"]) == len(fields["plant.disturbance.arm_offset"]) == pycoop._abi.MAX_JOINTS
    assert len(fields["controller.lambda_p"]) == len(fields["controller.q_start"]) == pycoop._abi.MAX_COORDINATES
    assert len(fields["controller.object_disturbance_bound"]) == pycoop._abi.MAX_TASK
    # a scenario's per-joint value (given for one arm) is every arm's, in arm order
    assert fields["controller.arm_disturbance_bound"][:6] == [2.5, 2.5, 0.0] * 2
    assert fields["controller.delay_periods"] == [3]
    assert len(fields["controller.kin"]) == 24 and len(fields["plant.theta"]) == 20   # symbolic/layout.py
    assert len(fields["x0"]) == 6
    planar = pycoop._library.model_library()
    assert fields["model"] == [planar.name, planar.hash, planar.prefix]
    assert len(fields["qc0"]) == 3
    # every field round-trips exactly
    packed = pycoop._pack.pack(pycoop.defaults.resolve(pycoop.load_scenario("seed").with_overrides(
        {"control.kp": 0.8, "control.force_delay": 0.003})))
    assert fields["controller.reference.center"] == list(packed.controller.reference.center)
    assert fields["plant.theta"] == list(packed.arrays["theta"])


CONSUMER_CMAKE = """\
cmake_minimum_required(VERSION 3.18)
project(consumer LANGUAGES C)
find_package(pycoop REQUIRED)
add_executable(consumer main.c "{examples}/params_file.c")
target_include_directories(consumer PRIVATE "{examples}")
set_target_properties(consumer PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(consumer PRIVATE -Wall -Wextra -pedantic -Werror)
target_link_libraries(consumer PRIVATE pycoop::pycoop pycoop::pycoop_planar)
"""

# main.c: PARAMS INPUTS; INPUTS has one line per step: t, q (6), dq (6), f (3).
# Prints the version, then the 6 torques of each step with 17 digits.
CONSUMER_MAIN = r"""
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <pycoop.h>
#include <pycoop_planar_dims.h>
#include "params_file.h"

PYCOOP_EXPORT const pycoop_model *pycoop_planar_model(void);

static pycoop_controller c;
static pycoop_params_file pf;
static double memory[PYCOOP_PLANAR_N_KIN + 3 * PYCOOP_PLANAR_N_THETA];

int main(int argc, char **argv)
{
    char err[512];
    double t, q[6], dq[6], f[3], tau[6];
    int i, status;
    FILE *in;
    if (argc != 3) return 2;
    printf("version %s\n", pycoop_version());
    if (pycoop_controller_memory_size(pycoop_planar_model()) != (long)(sizeof memory / sizeof memory[0])) return 3;
    if (pycoop_params_read(argv[1], pycoop_planar_model(), &pf, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        return 2;
    }
    if ((status = pycoop_controller_init(&c, &pf.controller, memory, sizeof memory / sizeof memory[0]))) {
        fprintf(stderr, "init: %s\n", pycoop_status_message(status));
        return 1;
    }
    if (!(in = fopen(argv[2], "r"))) return 2;
    while (fscanf(in, "%lf", &t) == 1) {
        for (i = 0; i < 6; ++i) if (fscanf(in, "%lf", &q[i]) != 1) return 2;
        for (i = 0; i < 6; ++i) if (fscanf(in, "%lf", &dq[i]) != 1) return 2;
        for (i = 0; i < 3; ++i) if (fscanf(in, "%lf", &f[i]) != 1) return 2;
        if ((status = pycoop_controller_step(&c, t, q, dq, f, tau))) {
            fprintf(stderr, "step: %s\n", pycoop_status_message(status));
            return 1;
        }
        printf("tau");
        for (i = 0; i < 6; ++i) printf(" %.17g", tau[i]);
        printf("\n");
    }
    fclose(in);
    return 0;
}
"""


def _installed_hash_matches(build):
    """The model hash compiled into the CMake build equals the Python package's."""
    text = (ROOT / "generated" / "planar" / "pycoop_planar_model.c").read_text()
    return pycoop._library.model_library().hash in text


def test_find_package_consumer(installed, seed_params, tmp_path, seed_model):
    build, prefix, cmake = installed
    if not _installed_hash_matches(build):
        pytest.skip("the installed pycoop package was built from another generated/; run `pip install .`")
    src = tmp_path / "consumer"
    src.mkdir()
    (src / "CMakeLists.txt").write_text(CONSUMER_CMAKE.format(examples=(ROOT / "cbuild" / "examples").as_posix()))
    (src / "main.c").write_text(CONSUMER_MAIN)
    _run([cmake, "-S", src, "-B", tmp_path / "cbuild", "-DCMAKE_BUILD_TYPE=Release", f"-DCMAKE_PREFIX_PATH={prefix}"])
    _run([cmake, "--build", tmp_path / "cbuild"])
    exe = tmp_path / "cbuild" / "consumer"

    # inputs: the seed's start and nearby states, arm b from the closure, random rates and forces
    rng = np.random.default_rng(5)
    x0 = pycoop.simulation.initial_state(pycoop.load_scenario("seed"))
    rows = []
    for k in range(8):
        qa = x0[:3] + rng.normal(0.0, 0.02, 3)
        q = np.concatenate([qa, seed_model.dependent(qa)])
        dq = rng.normal(0.0, 0.3, 6)
        f = np.array([10.0, 10.0, 0.0]) + rng.normal(0.0, 1.0, 3)
        rows.append((k * 1e-3, q, dq, f))
    inputs = tmp_path / "inputs.txt"
    inputs.write_text("".join(" ".join(repr(float(v)) for v in np.concatenate([[t], q, dq, f])) + "\n"
                              for t, q, dq, f in rows))
    out = _run([exe, seed_params, inputs]).stdout.splitlines()
    assert out[0] == f"version {pycoop.__version__}"
    got = np.array([[float(v) for v in line.split()[1:]] for line in out[1:] if line.startswith("tau")])
    assert got.shape == (len(rows), 6)

    ctl = pycoop.Controller("seed")
    want = np.array([ctl.step(t, q, dq, f) for t, q, dq, f in rows])
    for k in range(len(rows)):
        assert rel_err(got[k], want[k]) <= 1e-12, (k, got[k], want[k])


STAT = re.compile(r"controller step latency \(ns\): p50 (\d+) p99 (\d+) p99\.9 (\d+) max (\d+)")
ERRORS = re.compile(r"tracking error \(max \|e_p\| over the last second\): (\S+) rad\n"
                    r"force error \(max \|e_f\| over the last second\): (\S+)")


def _loop(installed):
    build, _, _ = installed
    exe = build / "cbuild" / "examples" / "pycoop_rt_loop"
    if not exe.is_file():
        pytest.skip("pycoop_rt_loop not built: the top-level CMakeLists.txt lacks add_subdirectory(cbuild/examples)")
    return exe


def _check_output(text):
    m = STAT.search(text)
    assert m, text
    p50, p99, p999, top = map(int, m.groups())
    assert 0 < p50 <= p99 <= p999 <= top, text
    e = ERRORS.search(text)
    assert e, text
    ep, ef = map(float, e.groups())
    assert np.isfinite(ep) and np.isfinite(ef) and ep >= 0 and ef >= 0
    return ep, ef


def test_example_loop_no_sleep(installed, seed_params):
    proc = _run([_loop(installed), seed_params, "--no-sleep", "--duration", "0.5"], timeout=60)
    ep, ef = _check_output(proc.stdout)
    assert "missed deadlines: n/a" in proc.stdout
    assert "ran 501 ticks" in proc.stdout
    # the same closed loop as pycoop.simulate (the plant's RK4 first stage differs in rounding only)
    if _installed_hash_matches(installed[0]):
        summary = pycoop.simulate("seed", duration=0.5).summary()
        assert ep == pytest.approx(summary["final_position_error_rad"], rel=1e-5)
        assert ef == pytest.approx(summary["final_force_error"], rel=1e-5)


def test_example_loop_sleeping(installed, seed_params):
    proc = _run([_loop(installed), seed_params, "--duration", "0.2"], timeout=60)
    _check_output(proc.stdout)
    m = re.search(r"missed deadlines: (\d+) of (\d+)", proc.stdout)
    assert m and int(m.group(2)) == 201, proc.stdout
    assert re.search(r"wake-up latency \(ns\): p50 \d+", proc.stdout)
    assert re.search(r"^scheduling: (SCHED_FIFO priority \d+|SCHED_FIFO not permitted .*)$", proc.stdout, re.M)
    assert re.search(r"^memory: mlockall", proc.stdout, re.M)


def test_example_loop_reports_failures(installed, seed_params, tmp_path):
    exe = _loop(installed)
    lines = Path(seed_params).read_text().splitlines()
    missing = tmp_path / "missing.params"
    missing.write_text("\n".join(l for l in lines if not l.startswith("plant.max_force")) + "\n")
    proc = subprocess.run([exe, missing, "--no-sleep"], capture_output=True, text=True)
    assert proc.returncode == 2 and "plant.max_force" in proc.stderr and "missing" in proc.stderr
    # a non-finite initial state: the plant's status message and the time, exit 1
    bad = tmp_path / "nan.params"
    bad.write_text("\n".join(l if not l.startswith("x0 ") else "x0 nan 0 0 0 0 0" for l in lines) + "\n")
    proc = subprocess.run([exe, bad, "--no-sleep", "--duration", "0.01"], capture_output=True, text=True)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "non-finite input or state" in proc.stdout and "t = 0.000000 s" in proc.stdout


def test_example_loop_valgrind(installed, seed_params):
    exe = _loop(installed)
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("valgrind not installed")
    proc = subprocess.run([valgrind, "--error-exitcode=3", "--leak-check=full", exe, seed_params, "--no-sleep",
                           "--duration", "0.05"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr[-4000:]
    assert "ERROR SUMMARY: 0 errors" in proc.stderr
    _check_output(proc.stdout)
