"""The closed loop on the spatial model: the C runtime's controller (Newton inverse kinematics on
the generated path, the adaptive motion law, the PI force law) and plant (RK4 with arm b's joints
carried and Newton-corrected at every evaluation) on two UR5s carrying a box.

The run: 2 s at 1 kHz; the object's mass estimated from 5 kg (true 4 kg, tests/dual_ur5.py) by the
corrected adaptation law, the rest of Θ̂ exact; a 10 N squeeze. Bounds: closure below 1e-10 at
every tick (issue 10); the position error of the last 0.5 s below 1e-4 rad and 1/50 of the first
0.5 s's; m̂ within 1 % of 4 kg; the force error of the last 0.5 s below 0.01 N per channel.
"""
import numpy as np
import pytest

import pycoop
from conftest import write_dual_ur5

pytest.importorskip("pinocchio")

EXTRA = """
[control]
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
    # without --model the built-in planar model is linked: the file is refused, naming both
    refused = subprocess.run([str(exe), str(params), "--no-sleep"], capture_output=True, text=True, timeout=60)
    assert refused.returncode == 2 and "written for model" in refused.stderr
