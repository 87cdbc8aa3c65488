"""Three-way agreement: CasADi (symbolic/) == compiled C (libpycoop) == numpy reference.

(a) Every function in the manifest is evaluated twice, by the CasADi Function that
    ``symbolic.kernels.build()`` returns and by the compiled C through
    ``pycoop._library.Kernel``, at the same inputs; they must agree to 1e-13 relative.
    This checks code generation, compilation, the ctypes ABI, buffer layouts
    (column-major) and the manifest's input/output order.
(b) The closed-chain forward dynamics of ``Model`` (ddq, F, f, q̈_c) agree with the
    independent full-coordinate multiplier solve in ``pycoop/benchmarks/independent_dynamics.py``
    to 1e-9 relative, with and without gravity.

State provenance: every (q, q̇) comes from ``conftest.random_states``, i.e. the object is
placed uniformly within ±0.12 m, ±0.3 rad of the seed ellipse's centre (0, 0.5, 0),
arm a's q by the model's inverse kinematics (``desired``), q̇ ~ N(0, 0.4) rad/s, and
every state is at least 0.2 from the singular measures (|sin q2| of both arms).
The other inputs (q̇_r, q̈_r, τ, d_t, d_o, e_v, ẍ_o) are Gaussian from a seeded generator.
"""
import numpy as np
import pytest

import pycoop
from pycoop._library import model_library
from conftest import random_states, rel_err
from pycoop.benchmarks import independent_dynamics as ref

casadi = pytest.importorskip("casadi")

TOL_C = 1e-13      # CasADi vs C: same operation sequence, only compiler rounding may differ
TOL_REF = 1e-9     # model vs an independent derivation (different operation order, solves)
GRAVITY = {"world.gravity": [0.0, -9.81]}

# max errors seen, printed by the last test (pytest -s) for the report
MEASURED = {}


def _note(key, value):
    MEASURED[key] = max(MEASURED.get(key, 0.0), value)


PLANAR = model_library()


@pytest.fixture(scope="module")
def casadi_functions():
    from pycoop.generate import symbolic_package
    return {f.name(): f for f in symbolic_package().kernels.build(PLANAR.prefix)}


def _models():
    seed = pycoop.load_scenario("seed")
    return {"no gravity": pycoop.Model(seed), "gravity": pycoop.Model(seed.with_overrides(GRAVITY))}


@pytest.fixture(scope="module")
def models():
    return _models()


def _inputs(model, count, seed):
    """Named inputs for every kernel at ``count`` realistic states (see module docstring)."""
    rng = np.random.default_rng(seed)
    for q, dq in random_states(model, count, seed=seed):
        pose, dpose = model.object_state(q, dq)
        yield {
            "q": q, "dq": dq, "kin": model.kin, "theta": model.theta(),
            # the planar kernels ignore qc (Ω(q) in closed form) and qguess (closed-form IK):
            # random values show that they are not read
            "qc": rng.normal(0.0, 1.0, 3), "qguess": rng.normal(0.0, 1.0, 3),
            "dqr": rng.normal(0.0, 0.5, 3), "ddqr": rng.normal(0.0, 2.0, 3),
            "tau": rng.normal(0.0, 5.0, 6), "d_t": rng.normal(0.0, 1.0, 6),
            "d_o": rng.normal(0.0, 1.0, 3), "e_v": rng.normal(0.0, 0.5, 3),
            # desired(): the object pose/velocity of the state, a random acceleration
            "xo": pose, "dxo": dpose, "ddxo": rng.normal(0.0, 0.5, 3),
        }


def test_manifest_matches_casadi_signatures(casadi_functions):
    # the C side is driven by the manifest; it must describe exactly what build() gives
    specs = PLANAR.manifest["functions"]
    assert [s["name"] for s in specs] == list(casadi_functions)
    for spec in specs:
        f = casadi_functions[spec["name"]]
        assert [p["name"] for p in spec["inputs"]] == f.name_in()
        assert [p["name"] for p in spec["outputs"]] == f.name_out()
        assert [tuple(p["shape"]) for p in spec["inputs"]] == [f.size_in(i) for i in range(f.n_in())]
        assert [tuple(p["shape"]) for p in spec["outputs"]] == [f.size_out(i) for i in range(f.n_out())]


@pytest.mark.parametrize("name", [f["name"] for f in PLANAR.manifest["functions"]])
@pytest.mark.parametrize("world", ["no gravity", "gravity"])
def test_casadi_equals_compiled_c(name, world, casadi_functions, models):
    f = casadi_functions[name]
    kernel = PLANAR.kernel(name[len(PLANAR.prefix):])
    model = models[world]
    worst = {}
    for vals in _inputs(model, 10, seed=20 + len(name)):
        args = [vals[nm] for nm in f.name_in()]
        want = f.call(dict(zip(f.name_in(), [casadi.DM(a) for a in args])))
        got = kernel(*args)
        assert set(got) == set(f.name_out())
        for out in f.name_out():
            c = np.asarray(got[out])
            w = np.array(want[out].full())                      # (rows, cols), as CasADi has it
            w = w.reshape(c.shape, order="F") if c.ndim == 2 else w.ravel(order="F")
            assert np.all(np.isfinite(c)), f"{name}.{out}: non-finite C output {c}"
            err = rel_err(c, w)
            if out == "residual":
                # closure residual is ~1e-16 by construction: compare absolutely (m, rad)
                err = min(err, float(np.max(np.abs(c - w))))
            worst[out] = max(worst.get(out, 0.0), err)
    _note("casadi_vs_c", max(worst.values()))
    bad = {k: v for k, v in worst.items() if v > TOL_C}
    assert not bad, f"{name} ({world}): C differs from CasADi: {bad}"


@pytest.mark.parametrize("world", ["no gravity", "gravity"])
def test_forward_dynamics_equals_reference(world, models):
    """Model.forward_dynamics_full vs independent_dynamics.forward_dynamics at 12 states.

    q_b = Ω(q) from the model; q̇_b from the reference's J_b⁻¹ D_b ẋ_o (and checked
    against the model's T₁ q̇); τ ~ N(0, 5) N m, d_t ~ N(0, 1) N m, d_o ~ N(0, 1).
    """
    model = models[world]
    rng = np.random.default_rng(101)
    states = random_states(model, 12, seed=31)
    assert len(states) >= 10
    for q, dq in states:
        tau, d_t, d_o = rng.normal(0.0, 5.0, 6), rng.normal(0.0, 1.0, 6), rng.normal(0.0, 1.0, 3)
        q_b = model.dependent(q)
        dq_b = ref.dependent_velocity(q, dq, q_b, model.kin)
        t = model.terms(q, dq)
        # T = [I; T₁]: the top block maps q̇ to itself
        np.testing.assert_allclose(t["T"][:3], np.eye(3), atol=1e-15)
        np.testing.assert_allclose(t["Tdot"][:3], np.zeros((3, 3)), atol=1e-15)
        e = rel_err(t["T"][3:] @ dq, dq_b)
        _note("dq_b", e)
        assert e <= TOL_REF, f"T₁ q̇ vs reference q̇_b: {e:.2e} at q={q}"

        got = model.forward_dynamics_full(q, dq, tau, d_t, d_o)
        want = ref.forward_dynamics(q, dq, q_b, dq_b, tau, d_t, d_o, model.kin, model.theta())
        assert np.max(np.abs(want["velocity_residual"])) < 1e-12
        ddq, F = model.forward_dynamics(q, dq, tau, d_t, d_o)
        np.testing.assert_array_equal(ddq, got["ddq"])
        np.testing.assert_array_equal(F, got["F"])
        ddq_c = t["T"][3:] @ got["ddq"] + t["Tdot"][3:] @ dq
        np.testing.assert_allclose(got["qc"], q_b, rtol=0, atol=1e-15)
        for key, a, b in (("ddq", got["ddq"], want["ddq_a"]), ("F", got["F"], want["F"]),
                          ("f", got["f"], want["f"]), ("ddq_b", ddq_c, want["ddq_b"])):
            assert np.shape(a) == np.shape(b), key
            e = rel_err(a, b)
            _note(key, e)
            assert e <= TOL_REF, f"{key} ({world}): model vs reference {e:.2e} at q={q}, dq={dq}"


def test_gravity_changes_the_answer(models):
    # guards the override: with gravity the reference and model must both see it
    q, dq = random_states(models["gravity"], 1, seed=3)[0]
    a = models["no gravity"].forward_dynamics(q, dq, np.zeros(6))[0]
    b = models["gravity"].forward_dynamics(q, dq, np.zeros(6))[0]
    assert rel_err(a, b) > 1e-3
    assert np.allclose(models["gravity"].kin[:2], [0.0, -9.81])


def test_report_measured_errors():
    # prints the worst errors of the tests above (run with -s); never fails
    if MEASURED:
        print("\nthree-way max errors:", {k: f"{v:.2e}" for k, v in sorted(MEASURED.items())})
