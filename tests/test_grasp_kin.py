"""The planar kin carries each grasp's orientation as (cos γ, sin γ), not the angle γ.

- ``pycoop.mechanisms.planar.pack_kin`` writes numpy's cos/sin of the scenario's grasp angle (the
  scenario keeps grasp = [x, y, angle]); the seed's are γ_a = 0 and γ_b = π.
- With grasp angles that are neither 0 nor π (γ_a = 0.3, γ_b = π − 0.2 rad, the seed otherwise),
  the kernels that take the pair and those that form the angles from it (object_state's φ,
  the closure, forward_dynamics' q_c) agree with the independent numpy reference
  (pycoop/benchmarks/independent_dynamics.py, which reads the angle back by arctan2) to 1e-9 relative, the
  tolerance of tests/test_three_way.py; the closure and φ to 1e-12 absolute (rad, m).
- The runtime refuses a kin whose grasp (cos, sin) is off the unit circle by more than 1e-12 in
  c² + s² − 1 (cbuild/src/checks.c), in the controller's and the plant's parameter checks,
  naming both entries.
"""
import math
from importlib import resources

import numpy as np
import pytest

import pycoop
from pycoop import _abi
from pycoop._pack import pack
from pycoop.defaults import resolve
from pycoop.mechanisms.planar import kin_names, pack_kin
from conftest import random_states, rel_err
from pycoop.benchmarks import independent_dynamics as ref

SEED = (resources.files("pycoop.scenarios") / "seed.toml").read_text()
GRASPS = ("grasp = [-0.15, 0.0, 0.0]", "grasp = [0.15, 0.0, 3.141592653589793]")
TILTED = (0.3, math.pi - 0.2)     # rad: γ_a, γ_b of the tilted scenario
TOL_REF = 1e-9                    # model vs the independent reference (tests/test_three_way.py)


@pytest.fixture(scope="module")
def tilted(tmp_path_factory):
    """The seed with both grasps turned (``TILTED``), written to a file."""
    text = SEED
    for old, x, angle in zip(GRASPS, (-0.15, 0.15), TILTED):
        assert old in text, f"seed.toml does not contain {old!r}; update the test's anchors"
        text = text.replace(old, f"grasp = [{x!r}, 0.0, {angle!r}]", 1)
    path = tmp_path_factory.mktemp("grasp") / "tilted.toml"
    path.write_text(text)
    return pycoop.load_scenario(path)


def test_pack_kin_writes_the_cosine_and_sine_of_the_grasp_angle(tilted):
    names = kin_names()
    assert len(names) == 24
    for scenario, angles in ((pycoop.load_scenario("seed"), (0.0, math.pi)), (tilted, TILTED)):
        kin = dict(zip(names, pack_kin(scenario)))
        for tag, arm, angle in zip("ab", scenario.arms, angles):
            assert arm.grasp[2] == angle                     # the scenario keeps the angle
            assert (kin[f"{tag}.grasp_x"], kin[f"{tag}.grasp_y"]) == tuple(arm.grasp[:2])
            assert (kin[f"{tag}.grasp_cos"], kin[f"{tag}.grasp_sin"]) == (np.cos(angle), np.sin(angle))
        assert not any(n.endswith("grasp_angle") for n in names)


def test_tilted_grasps_agree_with_the_reference(tilted):
    model = pycoop.Model(tilted)
    rng = np.random.default_rng(7)
    states = random_states(model, 8, seed=11)
    for q, dq in states:
        q_b = model.dependent(q)
        assert np.max(np.abs(ref.closure_residual(q, q_b, model.kin))) <= 1e-12
        pose, dpose = model.object_state(q, dq)
        np.testing.assert_allclose(pose, ref.object_pose(q, model.kin), rtol=0, atol=1e-12)
        dq_b = ref.dependent_velocity(q, dq, q_b, model.kin)
        tau, d_t, d_o = rng.normal(0.0, 5.0, 6), rng.normal(0.0, 1.0, 6), rng.normal(0.0, 1.0, 3)
        got = model.forward_dynamics_full(q, dq, tau, d_t, d_o)
        want = ref.forward_dynamics(q, dq, q_b, dq_b, tau, d_t, d_o, model.kin, model.theta())
        np.testing.assert_allclose(ref.wrap_angle(got["qc"] - q_b), 0.0, rtol=0, atol=1e-12)
        for key, a, b in (("ddq", got["ddq"], want["ddq_a"]), ("F", got["F"], want["F"]),
                          ("f", got["f"], want["f"])):
            e = rel_err(a, b)
            assert e <= TOL_REF, f"{key}: model vs reference {e:.2e} at q={q}, dq={dq}"


@pytest.mark.parametrize("kind", ["controller", "plant"])
def test_a_grasp_off_the_unit_circle_is_refused_naming_its_entries(kind):
    params = getattr(pack(resolve("seed")), kind)
    names = kin_names()
    i = names.index("b.grasp_cos")
    assert names[i + 1] == "b.grasp_sin"
    kin = np.array(params.kin[:len(names)])
    copy = type(params).from_buffer_copy(params)
    copy.kin = _abi.as_pointer(kin)
    assert _abi.params_message(kind, copy) == (0, "")
    kin[i] = -(1 + 4e-13)              # c² + s² − 1 = 8e-13: within the tolerance
    assert _abi.params_message(kind, copy) == (0, "")
    kin[i] = -(1 + 1e-12)              # 2e-12: refused
    status, message = _abi.params_message(kind, copy)
    assert status == _abi.Status.ERR_ARGUMENT
    assert message == (f"{kind}.kin[{i}], kin[{i + 1}] (b.grasp_cos, b.grasp_sin): expected the cosine and "
                       f"sine of the grasp angle, a unit vector (|c^2 + s^2 - 1| <= 1e-12), got "
                       f"(-1.0000000000010001, 1.2246467991473532e-16), c^2 + s^2 - 1 = 2e-12")   # %.17g
    kin[i], kin[i + 1] = 0.6, 0.6      # arm b's grasp as an angle-like pair, far off
    assert _abi.params_message(kind, copy)[0] == _abi.Status.ERR_ARGUMENT
    kin[i], kin[i + 1] = np.cos(math.pi), np.sin(math.pi)
    j = names.index("a.grasp_sin")
    kin[j] = 0.1                       # arm a's (1, 0.1): c² + s² − 1 = 0.01
    status, message = _abi.params_message(kind, copy)
    assert status == _abi.Status.ERR_ARGUMENT
    assert message.startswith(f"{kind}.kin[{j - 1}], kin[{j}] (a.grasp_cos, a.grasp_sin): expected ")
