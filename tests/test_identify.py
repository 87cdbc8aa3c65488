"""Base parameters of the closed chain (pycoop.identify, ``pycoop identify --base``).

References for the ranks:
- the seed (planar, two 3R arms, Θ per link (m, m·c along the link, I about the joint), no gravity):
  by the classical regrouping rules a link's mass moves onto its parent's m·c and I through the
  joint offset (the link length), the first link's m·c does nothing without gravity, and the
  object, rigidly held by both last links, is seen only through them (half each: D⁺ = ½[D_a⁻¹,
  D_b⁻¹] shares its wrench equally). Per arm 1 + 2 + 2 = 5, so 10 of 20, with the coefficients
  written from the scenario's link lengths below.
- dual-ur5: each arm's block has the rank of a fixed-base UR5's joint-torque regressor, computed
  here independently by Pinocchio (``computeJointTorqueRegressor``, the UR5's standard 60
  parameters): 36, the base-parameter count of the UR5 in the identification literature; the
  object's 10 regroup onto the last links, so 2 × 36 = 72 of 130.
"""
import json

import numpy as np
import pytest

import pycoop
from pycoop import identify
from pycoop.cli import main

#: W_base β = W Θ on fresh states, relative to max |W Θ| (measured ≤ 1.2e-14 on both models)
RTOL = 1e-10


@pytest.fixture(scope="module")
def seed():
    model = pycoop.Model("seed")
    return model, identify.base_parameters(model)


@pytest.fixture(scope="module")
def dual(spatial_cache):
    model = pycoop.Model("dual-ur5")
    return model, identify.base_parameters(model)


def _beta(base, name):
    return dict(zip((base.theta_names[k] for k in base.independent), base.K))[name]


def test_seed_rank_and_regrouping_are_the_closed_form(seed):
    model, base = seed
    assert (base.rank, base.n_parameters) == (10, 20)
    names = base.theta_names
    assert base.as_dict()["unidentifiable"] == ["a.link1.m", "a.link1.mc", "b.link1.m", "b.link1.mc"]
    kept, dropped = base.gap
    assert kept > 1e-3 and dropped < 1e-14          # a clear gap: round-off against O(1e-2)
    lengths = [link.length for link in model.scenario.arms[0].links]          # 0.4, 0.4, 0.15
    coefficient = dict(zip((names[j] for j in base.dependent), _beta(base, "a.link2.mc")))
    # a.link2's m·c carries link 3's mass at link 2's length, and half the object's
    assert coefficient["a.link3.m"] == pytest.approx(lengths[1], rel=1e-12)
    assert coefficient["object.m"] == pytest.approx(0.5 * lengths[1], rel=1e-12)
    coefficient = dict(zip((names[j] for j in base.dependent), _beta(base, "a.link1.I")))
    # a.link1's I: the masses beyond it at link 1's length, squared (m l²)
    assert coefficient["a.link2.m"] == pytest.approx(lengths[0] ** 2, rel=1e-12)
    assert coefficient["object.m"] == pytest.approx(0.5 * lengths[0] ** 2, rel=1e-12)
    assert "a.link3.I + 0.045 object.m + 0.5 object.I" in base.names


def test_dual_ur5_rank_is_twice_pinocchios_ur5(dual):
    pin = pytest.importorskip("pinocchio")
    import dual_ur5
    model, base = dual
    ur5 = pin.buildModelFromUrdf(str(dual_ur5.example_robot_data_ur5()))
    data = ur5.createData()
    rng = np.random.default_rng(4)
    rows = [pin.computeJointTorqueRegressor(ur5, data, rng.uniform(-3, 3, 6), rng.normal(size=6), rng.normal(size=6))
            for _ in range(60)]
    single = np.linalg.matrix_rank(np.vstack(rows))
    assert single == 36
    assert (base.rank, base.n_parameters) == (2 * single, 130)
    names = base.theta_names
    # the object's parameters are all seen, none of them independently of the last links
    assert not any(names[k].startswith("object.") for k in base.independent)
    object_columns = [i for i, j in enumerate(base.dependent) if names[j].startswith("object.")]
    assert len(object_columns) == 10 and all(np.any(base.K[:, i]) for i in object_columns)
    assert "a.link6.Iyy + 0.5 object.Ixx" in base.names


@pytest.mark.parametrize("which", ["seed", "dual"])
def test_base_regressor_reproduces_w_theta_on_fresh_states(which, request):
    # the dynamics' W (q̇_r = q̇, q̈_r = q̈) at states none of the QR saw, for the true Θ and a random one
    model, base = request.getfixturevalue(which)
    rng = np.random.default_rng(9)
    q, dq, ddq = identify.random_states(model, 20, seed=77)
    for theta in (model.theta(), model.theta() * rng.uniform(0.5, 1.5, base.n_parameters)):
        for k in range(len(q)):
            W = model.regressor(q[k], dq[k], dq[k], ddq[k])
            want = W @ theta
            got = base.regressor(W) @ base.values(theta)
            assert np.max(np.abs(got - want)) <= RTOL * np.max(np.abs(want))


@pytest.mark.parametrize("which", ["seed", "dual"])
def test_a_second_set_of_states_agrees(which, request):
    model, base = request.getfixturevalue(which)
    second = identify.check_rank(model, base, seed=5)
    assert second.rank == base.rank and second.states > base.states


def test_too_few_states_fail_the_check(seed):
    # one state gives 6 rows: rank ≤ 6, and the second set (two states) finds more
    model, _ = seed
    few = identify.base_parameters(model, count=1)
    assert few.rank <= 6
    with pytest.raises(RuntimeError, match="not a generic set"):
        identify.check_rank(model, few)
    with pytest.raises(ValueError, match="count: expected a positive number of states, got 0"):
        identify.base_parameters(model, count=0)


def test_cli_prints_rank_and_base_parameters(capsys):
    assert main(["identify", "--base", "seed"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("<builtin seed>: rank 10 of 20 parameters")
    assert "no effect on the dynamics: a.link1.m, a.link1.mc, b.link1.m, b.link1.mc" in out
    # β at the seed's Θ: a.link3.mc = 1.0 × 0.075 (link 3: m 1 kg, c 0.075 m), object 20 kg × 0.15
    assert "a.link3.mc + 0.15 object.m = 3.075" in out
    assert main(["identify", "--base", "seed", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert (data["rank"], data["parameters"], data["check"]["rank"]) == (10, 20, 10)
    entry = next(e for e in data["base_parameters"] if e["parameter"] == "a.link3.mc")
    assert entry["regrouped"] == {"object.m": pytest.approx(0.15, rel=1e-12)}
    assert entry["value"] == pytest.approx(3.075, rel=1e-12)


def test_cli_errors_are_clear(capsys):
    assert main(["identify", "--base", "no-such-scenario"]) == 2
    assert "pycoop identify: error: scenario 'no-such-scenario': no such file" in capsys.readouterr().err
    assert main(["identify", "--base", "seed", "--states", "0"]) == 2
    assert "--states: expected a positive number of states, got 0" in capsys.readouterr().err
    assert main(["identify", "seed"]) == 2            # without --base the argument is a log
    assert "seed: a log needs --scenario SCENARIO" in capsys.readouterr().err
    assert main(["identify", "--base", "seed", "--scenario", "seed"]) == 2
    assert "--scenario: with --base the scenario is the positional argument" in capsys.readouterr().err


def test_cli_refuses_a_model_that_is_not_built(tmp_path, monkeypatch, capsys):
    # an empty cache and no CasADi to generate the model: exit 2 with the install hint
    import sys
    monkeypatch.setenv("PYCOOP_CACHE", str(tmp_path / "empty-cache"))
    monkeypatch.setitem(sys.modules, "casadi", None)      # `import casadi` raises ImportError
    assert main(["identify", "--base", "dual-ur5"]) == 2
    err = capsys.readouterr().err
    assert "pycoop identify: error: <builtin dual-ur5>: its model is not in the cache" in err
    assert 'needs CasADi: pip install "pycoop[generate]"' in err


def test_the_manual_page_snippet_runs_and_its_numbers_hold(dual):
    # docs/identify.md's Python block as printed, and the ranks and names its text states
    import re
    from pathlib import Path
    page = (Path(__file__).resolve().parents[1] / "docs" / "identify.md").read_text(encoding="utf-8")
    (code,) = re.findall(r"^```python\n(.*?)^```", page, flags=re.S | re.M)
    namespace = {}
    exec(compile(code, "docs/identify.md", "exec"), namespace)
    base = namespace["base"]
    assert base.rank == 72 and base.names[0] == "a.link2.mcx"
    assert len(namespace["beta"]) == 72
    for text in ("a.link2.mc + 0.4 a.link3.m + 0.2 object.m", "a.link3.I + 0.045 object.m + 0.5 object.I",
                 "a.link6.Iyy + 0.5 object.Ixx"):
        assert text in page
