"""Faults of the spatial parameters, the plant's closure and the Model's warm start (dual-ur5).

- Parameter checks (checks.c): a negative mass in Θ, a placement rotation of kin that is not a
  rotation (not orthonormal, or a reflection), a path period <= 0, a harmonic <= 0 or a negative
  path radius are refused by ``pycoop_*_params_check``, naming the field; the scenario reader
  refuses the same values first, naming its key.
- The plant's closure (plant.c): ``pycoop_plant_eval`` leaves the warm start ``qc`` as it came
  unless it succeeds, and refuses (PYCOOP_ERR_BRANCH) a Newton solution farther than
  PYCOOP_CLOSURE_MAX_CORRECTION from it: every accepted evaluation from a corrupted warm start is
  on the branch the closure follows (its internal force equals the one from the exact joints).
- The Model's closure (model.py): an answer does not depend on the calls before; where Newton
  fails from the last solution it is retried from arm b's ``start``.
"""
import ctypes

import numpy as np
import pytest

import pycoop
from pycoop import _abi
from pycoop.defaults import resolve
from pycoop.errors import ScenarioError

pytest.importorskip("casadi")


@pytest.fixture(scope="module")
def scenario(spatial_cache):
    from pycoop.scenario import load_scenario
    return load_scenario("dual-ur5")


@pytest.fixture()
def packed(scenario):
    from pycoop._pack import pack
    return pack(resolve(scenario))


@pytest.fixture(scope="module")
def start(scenario):
    """(x0, qc0): arm a at its start at rest, arm b's joints closing the chain there."""
    from pycoop._pack import closure_start, initial_state
    return initial_state(scenario), closure_start(scenario)


def _message(kind, packed):
    struct = packed.controller if kind == "controller" else packed.plant
    return _abi.params_message(kind, struct)


# ---- the spatial parameters ----

@pytest.mark.parametrize("kind, array", [("plant", "theta"), ("controller", "theta0")])
@pytest.mark.parametrize("name", ["a.link1.m", "b.link4.m", "object.m"])
def test_a_negative_mass_is_refused_naming_it(packed, kind, array, name):
    names = list(packed.library.manifest["theta_names"])
    i = names.index(name)
    assert _message(kind, packed) == (0, "")
    packed.arrays[array][i] = -0.5
    status, message = _message(kind, packed)
    assert status == _abi.Status.ERR_ARGUMENT
    assert message == f"{kind}.{array}[{i}] ({name}): expected a mass >= 0 kg, got -0.5"
    packed.arrays[array][i] = 0.0          # zero is a mass (a massless link); the scenario refuses an object's 0
    assert _message(kind, packed) == (0, "")


def _rotation_slice(packed, part):
    names = list(packed.library.manifest["kin_names"])
    i = names.index(f"{part}.R00")
    assert names[i:i + 9] == [f"{part}.R{r}{c}" for r in range(3) for c in range(3)]
    return i


@pytest.mark.parametrize("kind", ["plant", "controller"])
@pytest.mark.parametrize("part, edit, error, det", [
    ("a.base", lambda R: R * 1.1, 0.21, 1.331),                    # scaled: |RᵀR − I| = 1.1² − 1
    ("b.grasp", lambda R: R * np.array([[1.0], [1.0], [-1.0]]), 0.0, -1.0),   # a reflection (one row negated)
    ("a.grasp", lambda R: R + np.array([[0, 1e-9, 0], [0, 0, 0], [0, 0, 0]]), None, None),  # 1e-9 off
])
def test_a_placement_that_is_not_a_rotation_is_refused_naming_it(packed, kind, part, edit, error, det):
    i = _rotation_slice(packed, part)
    kin = packed.arrays["kin"]
    R = kin[i:i + 9].reshape(3, 3).copy()
    assert np.max(np.abs(R.T @ R - np.eye(3))) <= 1e-15    # the scenario's own: a rotation to round-off
    kin[i:i + 9] = edit(R).ravel()
    status, message = _message(kind, packed)
    assert status == _abi.Status.ERR_ARGUMENT, message
    assert message.startswith(f"{kind}.kin[{i}..{i + 8}] ({part}.R00..R22): expected a rotation matrix, "
                              "row-major (max |R^T R - I| <= 1e-12, det +1), got max |R^T R - I| = ")
    if error is not None:       # the values the message reports, from the edit's closed form
        got_error, got_det = message.rsplit("= ", 1)[1].split(", det ")
        assert float(got_error) == pytest.approx(error, abs=1e-12) and float(got_det) == pytest.approx(det, rel=1e-3)


def test_round_off_of_a_rotation_is_accepted(packed):
    i = _rotation_slice(packed, "b.base")
    kin = packed.arrays["kin"]
    kin[i:i + 9] = np.nextafter(kin[i:i + 9], 2.0)       # one ulp up in every entry: ~1e-16 off
    assert _message("plant", packed) == (0, "")


@pytest.mark.parametrize("index, value, message", [
    (8, 0.0, "controller.reference.path[8] (period): expected > 0 s, got 0"),
    (8, -4.0, "controller.reference.path[8] (period): expected > 0 s, got -4"),
    (12, 0.0, "controller.reference.path[12] (harmonic_x): expected > 0, got 0"),
    (13, -2.0, "controller.reference.path[13] (harmonic_y): expected > 0, got -2"),
    (14, -3.0, "controller.reference.path[14] (harmonic_z): expected > 0, got -3"),
    (6, -0.05, "controller.reference.path[6] (radius): expected >= 0 m, got -0.05"),
])
def test_a_bad_path_parameter_is_refused_naming_it(packed, index, value, message):
    from pycoop.mechanisms.spatial import PATH_NAMES
    assert packed.controller.reference.path[index] > 0               # the scenario's own is valid
    assert message.split("(")[1].split(")")[0] == PATH_NAMES[index]  # the layout the message names
    packed.controller.reference.path[index] = value
    assert _message("controller", packed) == (_abi.Status.ERR_ARGUMENT, message)


def test_the_path_layout_of_the_header_is_the_path_kernels():
    """pycoop.h's PYCOOP_PATH_* indices name the entries of symbolic/spatial_path.py's PATH_NAMES."""
    from pathlib import Path
    from pycoop.mechanisms.spatial import PATH_NAMES
    header = (Path(__file__).resolve().parents[1] / "cbuild" / "include" / "pycoop.h").read_text()
    defines = dict(line.split()[1:3] for line in header.splitlines() if line.startswith("#define PYCOOP_PATH_"))
    assert int(defines["PYCOOP_PATH_SIZE"]) == len(PATH_NAMES)
    assert PATH_NAMES[int(defines["PYCOOP_PATH_RADIUS"])] == "radius"
    assert PATH_NAMES[int(defines["PYCOOP_PATH_PERIOD"])] == "period"
    first = int(defines["PYCOOP_PATH_HARMONIC"])
    assert PATH_NAMES[first:first + 3] == ("harmonic_x", "harmonic_y", "harmonic_z")
    fourier = int(defines["PYCOOP_PATH_FOURIER"])
    assert PATH_NAMES[fourier:fourier + 3] == ("fourier_x_sin1", "fourier_x_cos1", "fourier_x_sin2")
    assert PATH_NAMES[-1] == "fourier_rz_cos3" and len(PATH_NAMES) - fourier == 36


@pytest.mark.parametrize("key, value, expected", [
    ("trajectory.period", 0.0, "trajectory.period: expected a positive number, got 0.0"),
    ("trajectory.harmonics", [1.0, -2.0, 3.0], "trajectory.harmonics: expected a positive number, got"),
    ("trajectory.radius", -0.05, "trajectory.radius: expected a non-negative number, got -0.05"),
    ("trajectory.fourier", [0.0] * 35, "trajectory.fourier: expected 36 numbers (a_1 b_1 a_2 b_2 a_3 b_3 for each"),
    ("trajectory.fourier", 0.1, "trajectory.fourier: expected 36 numbers"),
    ("object.mass", -4.0, "object.mass: expected a positive number, got -4.0"),
])
def test_the_scenario_refuses_the_same_values_first(scenario, key, value, expected):
    with pytest.raises(ScenarioError, match=expected.replace("(", r"\(").replace(")", r"\)").replace(".", r"\.")):
        scenario.with_overrides({key: value})


# ---- the plant's closure ----

def _eval(packed, x, qc, tau=None):
    """(status, f, qc after) of pycoop_plant_eval at x from the warm start qc (a copy is passed)."""
    qc = np.ascontiguousarray(qc, dtype=float).copy()
    f, ddq, F, dqc = np.zeros(6), np.zeros(6), np.zeros(12), np.zeros(6)
    tau = np.zeros(12) if tau is None else tau
    p = _abi.as_pointer
    status = _abi.runtime().pycoop_plant_eval(ctypes.byref(packed.plant), 0.0, p(x), p(tau), p(ddq), p(f), p(F),
                                              p(qc), p(dqc))
    return status, f, qc


def test_a_failed_evaluation_leaves_the_warm_start_as_it_came(packed, start):
    x0, qc0 = start
    far = x0.copy()
    far[1] += 1.4                                # arm a's shoulder 1.4 rad off: Newton from qc0 fails
    warm = qc0 + 0.01                            # off the closure at x0 too: Newton must run
    status, _, after = _eval(packed, far, warm)
    assert status != 0
    assert after.tobytes() == warm.tobytes()
    status, f, after = _eval(packed, x0, warm)   # the retry from it is the measurement at qc0
    _, f_exact, _ = _eval(packed, x0, qc0)
    assert status == 0 and np.max(np.abs(after - qc0)) <= 1e-9
    assert np.max(np.abs(f - f_exact)) <= 1e-6


def test_an_evaluation_is_on_the_followed_branch_or_refused(packed, start):
    """54 corrupted warm starts (each joint of arm b off by up to ±1.5 rad, seeded): each
    evaluation is refused, leaving qc as it came, or lands on qc0's branch, with the internal
    force of the exact joints (to 1e-6 N); small corruptions (<= 0.2 rad) are all accepted."""
    x0, qc0 = start
    status, f_exact, same = _eval(packed, x0, qc0)
    assert status == 0 and np.array_equal(same, qc0)
    rng = np.random.default_rng(20)
    outcomes = {"accepted": 0, "branch": 0, "other": 0}
    for k in range(54):
        size = 0.2 if k < 10 else 1.5
        warm = qc0 + rng.uniform(-size, size, 6)
        status, f, after = _eval(packed, x0, warm)
        if status == 0:
            outcomes["accepted"] += 1
            assert np.max(np.abs(_abi_wrap(after - qc0))) <= 1e-9, (k, after - qc0)
            assert np.max(np.abs(f - f_exact)) <= 1e-6, (k, f - f_exact)
        else:
            outcomes["branch" if status == _abi.Status.ERR_BRANCH else "other"] += 1
            assert after.tobytes() == warm.tobytes()
            assert k >= 10, (k, _abi.status_message(status))
    assert outcomes["accepted"] >= 10 and outcomes["branch"] >= 1, outcomes


def _abi_wrap(x):
    return np.remainder(x + np.pi, 2 * np.pi) - np.pi


# ---- the Model's closure ----

def test_dependent_does_not_depend_on_the_calls_before(scenario):
    """After dependent(q) at a far q (its Newton lands ~80 rad away, a valid but distant solution),
    dependent(q0) from that warm start does not converge; it is retried from arm b's start and
    equals a fresh Model's answer."""
    q0 = np.array(scenario.arms[0].start)
    fresh = pycoop.Model(scenario).dependent(q0)
    model = pycoop.Model(scenario)
    model.dependent([-0.524, -0.034, 0.766, -3.1, -1.431, 2.681])
    assert np.max(np.abs(model._data().qc - fresh)) > 10    # the warm start it leaves is far off
    assert np.array_equal(model.dependent(q0), fresh)
    model.dependent([-0.524, -0.034, 0.766, -3.1, -1.431, 2.681])
    batch = model.dependent(np.stack([q0, q0]))              # a batch retries the same way
    assert np.array_equal(batch[0], fresh) and np.array_equal(batch[1], fresh)
