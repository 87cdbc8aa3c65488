"""The closed loop on the spatial model: the C runtime's controller (Newton inverse kinematics on
the generated path, the adaptive motion law, the PI force law) and plant (RK4 with arm b's joints
carried and Newton-corrected at every evaluation) on two UR5s carrying a box.

The run: 2 s at 1 kHz; the object's mass estimated from 5 kg (true 4 kg, tests/dual_ur5.py) by the
corrected adaptation law, the rest of Θ̂ exact; a 10 N squeeze. Bounds: closure below 1e-10 at
every tick (the spatial model's acceptance bound); the position error of the last 0.5 s below 1e-4 rad and 1/50 of the first
0.5 s's; m̂ within 1 % of 4 kg; the force error of the last 0.5 s below 0.01 N per channel.
"""
from pathlib import Path

import numpy as np
import pytest

import pycoop
from conftest import write_dual_ur5

pytest.importorskip("pinocchio")

EXTRA = """
[control]
kp = 0.5
ki = 20.0
gamma = 20.0
lambda_p = 10.0
boundary_layer = 0.05
adapt = ["object.m"]
adaptation_gain = 200.0

[sim]
duration = 2.0

[desired_force]
offset = [10.0, 0.0, 0.0, 0.0, 0.0, 0.0]

[estimates]
object_mass = 5.0
object_inertia = {inertia}
"""


@pytest.fixture(scope="module")
def loop(spatial_cache, tmp_path_factory):
    import dual_ur5
    inertia = "[" + ", ".join(repr(float(x)) for x in dual_ur5.OBJECT_INERTIA) + "]"
    path, _, _, _ = write_dual_ur5(tmp_path_factory.mktemp("loop"), extra=EXTRA.format(inertia=inertia))
    return path, pycoop.simulate(str(path))


def test_spatial_loop_holds_the_closure_and_converges(loop):
    _, run = loop
    assert not run.diverged and run.t[-1] == pytest.approx(2.0)
    assert np.max(run.closure) <= 1e-10
    ep = np.abs(run.e_p)
    early, late = ep[run.t < 0.5].max(), ep[run.t >= 1.5].max()
    assert late <= 1e-4 and late <= early / 50, (early, late)
    m_hat = run.theta_hat[-1, run.theta_names.index("object.m")]
    assert abs(m_hat - 4.0) <= 0.04, m_hat
    assert np.max(np.abs(run.e_f[run.t >= 1.5]), axis=0).max() <= 0.01


def test_c_controller_equals_simulate_bit_for_bit(loop):
    # replaying the run's measurements through the C controller gives its torques exactly
    # (arm b's rates are validated but not used by the law: zeros stand in for them)
    path, run = loop
    c = pycoop.Controller(str(path))
    for k in range(0, 600):
        dq = np.concatenate([run.dq[k], np.zeros(6)])
        np.testing.assert_array_equal(c.step(run.t[k], run.q[k], dq, run.f[k]), run.tau[k], err_msg=f"tick {k}")
    np.testing.assert_array_equal(c.estimates(), run.theta_hat[600])


def test_simulate_cli_on_a_spatial_scenario(loop, tmp_path):
    # figures (Fig. 5 shows the inertia tensor's diagonal), summary per channel with units
    import json
    from pycoop.cli import main
    path, _ = loop
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out), "--set", "sim.duration=0.5"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert {"final_force_error_fz_N", "final_force_error_mz_Nm"} <= set(summary)
    assert summary["max_closure_residual"] <= 1e-10
    for name in ("fig3_position_errors.png", "fig4_force_errors.png", "fig5_estimates.png"):
        assert (out / name).stat().st_size > 10_000


def test_example_loop_runs_the_spatial_model_from_its_library(loop, tmp_path):
    # export-params + pycoop_rt_loop --model: the C loop on the spatial model library reproduces
    # simulate's errors over the last second (the same tick, the same C code)
    import re
    import subprocess
    from pycoop._library import package_folder
    from pycoop.params_file import write_params
    path, _ = loop
    params = write_params(str(path), tmp_path / "dual.params")
    library = re.search(r"^# model library: (.+)$", params.read_text(), re.M).group(1)
    exe = package_folder() / "bin" / "pycoop_rt_loop"
    run = subprocess.run([str(exe), str(params), "--model", library, "--no-sleep", "--duration", "1.0"],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout + run.stderr
    ep = float(re.search(r"tracking error .*: (\S+) rad", run.stdout).group(1))
    ef = float(re.search(r"force error .*: (\S+)", run.stdout).group(1))
    want = pycoop.simulate(str(path), duration=1.0)
    assert ep == pytest.approx(np.abs(want.e_p).max(), rel=1e-6)
    assert ef == pytest.approx(np.abs(want.e_f).max(), rel=1e-6)
    # without --model the built-in planar model is linked: the file is refused, naming both, and
    # the message says to pass --model
    refused = subprocess.run([str(exe), str(params), "--no-sleep"], capture_output=True, text=True, timeout=60)
    assert refused.returncode == 2 and "written for model" in refused.stderr
    assert "pass --model LIBRARY" in refused.stderr and library.split("/")[-1].split(".")[0][3:] in refused.stderr


SPATIAL_PROGRAM = r"""
#include <stdio.h>
#include <stdlib.h>
#include <pycoop.h>
#include "params_file.h"

PYCOOP_EXPORT const pycoop_model *%(prefix)smodel(void);   /* from the spatial model library */
static pycoop_controller c;

int main(int argc, char **argv)
{
    const pycoop_model *model = %(prefix)smodel();
    long size = pycoop_controller_memory_size(model), k;
    double *memory = malloc((size_t)size * sizeof(double));
    double x[2 * PYCOOP_MAX_COORDINATES], qc[PYCOOP_MAX_CARRIED], dqc[PYCOOP_MAX_CARRIED];
    double q[PYCOOP_MAX_JOINTS], dq[PYCOOP_MAX_JOINTS], f[PYCOOP_MAX_FORCE], tau[PYCOOP_MAX_JOINTS] = {0};
    const int *joint = model->coordinate_joint;
    pycoop_params_file pf;
    char err[256];
    int i, n = model->n_coordinates, nc = model->n_carried, s;
    if (argc != 2 || !memory || pycoop_params_read(argv[1], model, &pf, err, sizeof err)) {
        fprintf(stderr, "%%s\n", err);
        return 2;
    }
    s = pycoop_controller_init(&c, &pf.controller, memory, size);
    for (i = 0; i < 2 * n; ++i) x[i] = pf.x0[i];
    for (i = 0; i < nc; ++i) qc[i] = pf.qc0[i];
    for (k = 0; s == PYCOOP_OK && k <= 200; ++k) {
        double t = k * pf.controller.period;
        s = pycoop_plant_eval(&pf.plant, t, x, tau, NULL, f, NULL, qc, dqc);
        /* every joint in arm order, as the controller takes them */
        for (i = 0; i < n; ++i) { q[joint[i]] = x[i]; dq[joint[i]] = x[n + i]; }
        for (i = 0; i < nc; ++i) { q[joint[n + i]] = qc[i]; dq[joint[n + i]] = dqc[i]; }
        if (s == PYCOOP_OK) s = pycoop_controller_step(&c, t, q, dq, f, tau);
        if (s == PYCOOP_OK) printf("tau %%ld %%.17g %%.17g\n", k, tau[0], tau[model->n_joints - 1]);
        if (s == PYCOOP_OK) s = pycoop_plant_advance(&pf.plant, t, pf.controller.period, tau, x, qc);
    }
    pycoop_params_free(&pf);
    free(memory);
    return s == PYCOOP_OK ? 0 : 1;
}
"""


def test_c_program_links_the_spatial_model_library_and_the_runtime(loop, tmp_path):
    # a C program built against the installed headers, linked with the runtime and the spatial model
    # library from the cache, reproduces simulate's torques to round-off (the same controller and
    # plant; simulate's first RK4 stage reuses the measurement's q̈, this loop evaluates it again)
    import shutil
    import subprocess
    from pycoop._library import package_folder, runtime_path
    from pycoop.params_file import write_params
    from pycoop.mechanisms.spatial import model_library_for
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.skip("gcc not found")
    path, _ = loop
    library = model_library_for(pycoop.load_scenario(str(path)))
    params = write_params(str(path), tmp_path / "dual.params")
    (tmp_path / "main.c").write_text(SPATIAL_PROGRAM % {"prefix": library.prefix})
    examples = Path(__file__).resolve().parents[1] / "cbuild" / "examples"
    for name in ("params_file.c", "params_file.h"):
        shutil.copy(examples / name, tmp_path)
    libs = []
    for lib in (runtime_path(), library.path):
        libs += [f"-L{lib.parent}", f"-l:{lib.name}", f"-Wl,-rpath,{lib.parent}"]
    build = subprocess.run([gcc, "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-D_POSIX_C_SOURCE=200809L",
                            f"-I{package_folder() / 'include'}", str(tmp_path / "main.c"), str(tmp_path / "params_file.c"),
                            "-o", str(tmp_path / "main"), *libs, "-lm"], capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    run = subprocess.run([str(tmp_path / "main"), str(params)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    rows = [line.split() for line in run.stdout.splitlines() if line.startswith("tau")]
    want = pycoop.simulate(str(path), duration=0.2)
    got = np.array([[float(r[2]), float(r[3])] for r in rows])
    assert got.shape == (201, 2)
    np.testing.assert_allclose(got, want.tau[:, [0, 11]], rtol=1e-9, atol=1e-9)
