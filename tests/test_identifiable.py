"""A spatial scenario's defaults identify the whole inertia tensor; Fig. 5 and the sweep table show it.

References: the scenario's own true inertia (dual-ur5's box) against the adaptive estimates after
36 s on the default path; the same run with the old default (no rotation about z) leaves I_zz
28 % off (measured; a user saw 22 % on their scenario); the run's own summary for the sweep row."""
import matplotlib
import numpy as np
import pytest

import pycoop
from pycoop.mechanisms.spatial import SCHEMA as SPATIAL_SCHEMA

matplotlib.use("Agg")

#: dual-ur5 with its [trajectory] put back to the spatial defaults (it sets its own), 36 s
DEFAULT_PATH = {key: SPATIAL_SCHEMA["trajectory"][key]["default"] for key in SPATIAL_SCHEMA["trajectory"]}
INERTIA = ("object.Ixx", "object.Iyy", "object.Izz", "object.Ixy", "object.Ixz", "object.Iyz")


def _run(**trajectory):
    values = dict(DEFAULT_PATH, **trajectory)
    overrides = {f"trajectory.{k}": v for k, v in values.items()}
    overrides["sim.duration"] = 36.0
    return pycoop.simulate(pycoop.load_scenario("dual-ur5").with_overrides(overrides))


def _errors(run):
    names = list(run.theta_names)
    return {n: abs(run.theta_hat[-1, names.index(n)] / run.theta_true[names.index(n)] - 1.0) for n in INERTIA}


def test_the_default_path_rotates_about_all_three_axes():
    assert all(a > 0 for a in DEFAULT_PATH["amplitude"])
    assert len(set(DEFAULT_PATH["harmonics"])) == 3


def test_the_default_path_identifies_izz(spatial_cache):
    now = _errors(_run())
    before = _errors(_run(amplitude=[0.1, 0.1, 0.0]))
    assert before["object.Izz"] > 0.2          # no rotation about z: I_zz barely enters the motion
    assert now["object.Izz"] < 0.02
    assert max(now.values()) < 0.15 < max(before.values())


def test_fig5_shows_every_inertia_entry(spatial_cache, tmp_path):
    from pycoop import figures
    run = pycoop.simulate("dual-ur5", duration=0.2)
    fig = figures.estimates(run)
    labels = {line.get_label() for ax in fig.axes for line in ax.get_lines()}
    assert {f"estimate {n.split('.')[1]}" for n in INERTIA} <= labels
    assert len(fig.axes) == 3


def test_a_spatial_sweep_row_has_six_channels_and_six_inertia_entries(spatial_cache):
    from pycoop.sweep.result import COLUMNS_METRICS, SPATIAL_COLUMNS_METRICS
    from pycoop.sweep.runner import run_point
    scenario = pycoop.load_scenario("dual-ur5").with_overrides({"sim.duration": 0.2})
    _, row = run_point(scenario, 0, {})
    assert not row["error"] and tuple(row) == SPATIAL_COLUMNS_METRICS
    run = pycoop.simulate(scenario)
    summary, names = run.summary(), list(run.theta_names)
    for ch in ("fx_N", "fy_N", "fz_N", "mx_Nm", "my_Nm", "mz_Nm"):
        assert row[f"max_force_error_{ch}"] == summary[f"max_force_error_{ch}"]
    for name in INERTIA:
        assert row[f"final_object_{name.split('.')[1]}_kgm2"] == run.theta_hat[-1, names.index(name)]
    _, planar = run_point(pycoop.load_scenario("seed").with_overrides({"sim.duration": 0.05}), 0, {})
    assert tuple(planar) == COLUMNS_METRICS and np.isfinite(planar["final_object_I_kgm2"])
