"""The planar kernels' closed forms: fewer operations, the same quantities.

Three kinds of check:
- op-count regressions from ``generated/planar/manifest.json`` and the generated C (both
  deterministic: no timing): the closed-loop tick's kernels stay below their budgets, far below the
  counts before the closed forms (main at 180b690), and their libm calls do not come back (kin
  carries the grasps' orientations as cos/sin, so no kernel takes sin/cos of a grasp angle);
- the controller's control_terms kernel (the spatial form: WΘ̂, s = T e_v, Wᵀs, T, Bᵀ, A,
  health) equals the law written with the regressor and terms kernels, to 1e-13 relative;
- the closed forms of ``symbolic/planar_arm.py`` (mass matrix, Christoffel product, gravity,
  Jacobian, J̇w, Jacobian solves) and ``closed_chain.ldl_solve`` equal what they replaced: CasADi's
  automatic differentiation of the arm's Lagrangian (``PlanarArm.energies``), ``ca.jacobian`` and
  numpy's dense solves, at random states and parameters, to 1e-12 relative.
"""
import json
import re
from pathlib import Path

import numpy as np
import pytest

from conftest import random_states, rel_err

ROOT = Path(__file__).resolve().parents[1]
GENERATED = ROOT / "generated" / "planar"

#: CasADi instructions of the kernels of one closed-loop tick (the controller's desired and
#: control_terms, which also gives the measured health, so the closure kernel runs only where the
#: inverse kinematics fails; the measurement's forward_dynamics; three q̈-only RK4 stages).
#: BEFORE: main at 180b690 (control_terms then gave the 6 × 20 W, contracted by the runtime);
#: BUDGET: the counts of the spatial-form control_terms (WΘ̂, s = T e_v, Wᵀs, T, Bᵀ, A, health:
#: 790; the dense W alone was 702 plus 2 × 120 multiply-adds in C) and the closed forms' (closure
#: 174, desired 164, forward_dynamics 843, plant_rhs 543; 3426 a tick) with about 5 % headroom.
#: With the grasps' cos/sin in kin (c5aa002 → grasp-trig): closure 178, desired 164, control_terms
#: 788, forward_dynamics 847, plant_rhs 541, 3422 a tick (the ops stay; the libm calls go, TRIG).
TICK_CALLS = {"desired": 1, "control_terms": 1, "forward_dynamics": 1, "plant_rhs": 3}
BEFORE = {"closure": 200, "desired": 217, "control_terms": 1617, "forward_dynamics": 1452, "plant_rhs": 1176}
BUDGET = {"closure": 183, "desired": 172, "control_terms": 830, "forward_dynamics": 885, "plant_rhs": 570}
TICK_BUDGET = 3600

#: libm calls in each tick kernel's generated C, (sin, cos, atan2): one sin/cos pair per angle
#: (arm a's three links, arm b's base angle in the closure's wrapped angles; the grasps'
#: orientations come from kin as cos/sin; the unwrapped angles subtract a base angle after their
#: atan2), atan2 only where a kernel outputs angles: the IK's three, and one more for a grasp angle
#: (desired: γ_a; forward_dynamics and closure: γ_b − γ_a, from the pairs). Before (180b690):
#: plant_rhs (7, 7, 0), forward_dynamics (7, 7, 3), control_terms (7, 7, 0), closure (10, 10, 6),
#: desired (6, 6, 3); before grasp-trig (c5aa002), with sin/cos of both grasp angles: plant_rhs
#: (5, 5, 0), forward_dynamics (5, 5, 3), control_terms (5, 5, 0), closure (6, 6, 3), desired (2, 2, 3).
TRIG = {"plant_rhs": (3, 3, 0), "forward_dynamics": (3, 3, 4), "control_terms": (3, 3, 0),
        "closure": (4, 4, 4), "desired": (1, 1, 4)}


def _manifest():
    return json.loads((GENERATED / "manifest.json").read_text(encoding="utf-8"))


def test_tick_kernels_stay_within_their_op_budgets():
    functions = {f["name"]: f["instructions"] for f in _manifest()["functions"]}
    prefix = _manifest()["prefix"]
    counts = {k: functions[prefix + k] for k in BUDGET}
    for name, count in counts.items():
        assert count <= BUDGET[name], f"{name}: {count} CasADi instructions, budget {BUDGET[name]}"
        assert count < BEFORE[name], f"{name}: {count} instructions, not below {BEFORE[name]} of before"
    tick = sum(TICK_CALLS[k] * counts[k] for k in TICK_CALLS)
    before = sum(TICK_CALLS[k] * BEFORE[k] for k in TICK_CALLS)
    assert tick <= TICK_BUDGET, f"a tick's kernels: {tick} instructions, budget {TICK_BUDGET}"
    assert tick <= 0.55 * before, f"a tick's kernels: {tick} instructions against {before} before"


def _kernel_bodies():
    """{kernel: the C body of its casadi_fN} from the generated kernels file."""
    text = (GENERATED / "pycoop_planar_kernels.c").read_text(encoding="utf-8")
    bodies = dict(re.findall(r"static int (casadi_f\d+)\(const casadi_real\*\* arg.*?\{(.*?)\n\}", text, re.S))
    # an entry point may set up its inputs before it calls the body (symbolic/codegen.py)
    wrappers = re.findall(r"int pycoop_planar_(\w+)\(const casadi_real\*\* arg[^{]*\{[^}]*?return (casadi_f\d+)\(",
                          text)
    return {name: bodies[f] for name, f in wrappers}


@pytest.mark.parametrize("kernel", sorted(TRIG))
def test_tick_kernels_call_libm_once_per_angle(kernel):
    body = _kernel_bodies()[kernel]
    found = tuple(len(re.findall(rf"\b{fn}\(", body)) for fn in ("sin", "cos", "atan2"))
    assert found == TRIG[kernel], f"{kernel}: (sin, cos, atan2) calls {found}, expected {TRIG[kernel]}"


def test_control_terms_equal_the_regressor_form(seed_model):
    # reference: W from the regressor kernel, T, Bᵀ, A and health from the terms kernel,
    # contracted with numpy (pycoop/python_loop.py writes the law the same way); control_terms
    # forms WΘ̂ and Wᵀs with W's sparsity in CasADi, so only the summation order differs
    data = seed_model.create_data()
    control, regressor, terms = (data.kernel(k) for k in ("control_terms", "regressor", "terms"))
    rng = np.random.default_rng(17)
    theta = seed_model.theta() * rng.uniform(0.5, 1.5, seed_model.theta().size)
    for q, dq in random_states(seed_model, 20, seed=5):
        dqr, ddqr, e_v, qc = rng.normal(0, 0.5, 3), rng.normal(0, 2.0, 3), rng.normal(0, 0.3, 3), np.zeros(3)
        got = control(q, qc, dq, dqr, ddqr, seed_model.kin, theta, e_v)
        w = regressor(q, qc, dq, dqr, ddqr, seed_model.kin)["W"]
        ref = terms(q, qc, dq, seed_model.kin, seed_model.theta())
        s = ref["T"] @ e_v
        for name, want in (("Wtheta", w @ theta), ("s", s), ("Wts", w.T @ s), ("T", ref["T"]),
                           ("Bt", ref["B"].T), ("A", ref["A"]), ("health", ref["health"])):
            assert rel_err(got[name], want) < 1e-13, f"{name}: relative difference {rel_err(got[name], want):.2e}"


# --------------------------------------------------------------------------- closed forms = AD
@pytest.fixture(scope="module")
def symbolic():
    """(casadi, planar_arm, closed_chain, frames) of this checkout's symbolic package."""
    ca = pytest.importorskip("casadi")
    from pycoop.generate import symbolic_module, symbolic_package
    symbolic_package(ROOT)
    return (ca,) + tuple(symbolic_module(m, ROOT) for m in ("planar_arm", "closed_chain", "frames"))


def _arm(ca, planar_arm):
    """A symbolic 3-link arm and its symbols (base, lengths, inertial, q, dq, w, gravity)."""
    base, lengths, inertial = ca.SX.sym("base", 3), ca.SX.sym("lengths", 3), ca.SX.sym("inertial", 9)
    q, dq, w, gravity = (ca.SX.sym(s, 3) for s in ("q", "dq", "w", "g"))
    arm = planar_arm.PlanarArm(base=base, lengths=lengths, inertial=inertial, elbow=ca.SX(1))
    return arm, [base, lengths, inertial, q, dq, w, gravity[0:2]]


def _random_values(rng):
    """Random (base, lengths, inertial, q, dq, w, gravity): lengths 0.2–0.6 m, m 0.5–3 kg,
    mc = m·(0.2–0.8)·l, I above m c² (kg m²), joints away from sin q2 = 0."""
    lengths = rng.uniform(0.2, 0.6, 3)
    m = rng.uniform(0.5, 3.0, 3)
    mc = m * rng.uniform(0.2, 0.8, 3) * lengths
    inertia = mc ** 2 / m + rng.uniform(0.01, 0.1, 3)
    q = rng.uniform(-np.pi, np.pi, 3)
    q[1] = rng.choice([-1, 1]) * rng.uniform(0.3, 2.8)
    return [rng.normal(size=3), lengths, np.ravel(np.column_stack([m, mc, inertia])), q,
            rng.normal(size=3), rng.normal(size=3), np.array([rng.normal(), -9.81])]


def _evaluate(ca, symbols, exprs, values):
    f = ca.Function("f", symbols, [ca.densify(e) for e in exprs])
    return [r.full() for r in f(*values)]


def test_arm_closed_forms_equal_automatic_differentiation_of_the_lagrangian(symbolic):
    ca, planar_arm, _, _ = symbolic
    arm, symbols = _arm(ca, planar_arm)
    _, _, _, q, dq, w, gravity = symbols
    # the derivation the closed forms replaced (180b690): M, C (Christoffel), G by AD of K and U
    v = ca.SX.sym("v", 3)
    kinetic, potential = arm.energies(q, v, gravity)
    mass = ca.hessian(kinetic, v)[0]
    y = ca.jacobian(mass @ v, q)
    coriolis = ca.substitute(0.5 * (ca.jtimes(mass, q, v) + y - y.T), v, dq)
    jac = ca.jacobian(arm.end_effector(q), q)
    reference = [ca.substitute(mass, v, dq), coriolis, ca.gradient(potential, q), coriolis @ w, jac,
                 ca.jtimes(jac, q, dq) @ w]
    m_cf, c_cf, g_cf = arm.dynamics(q, dq, gravity)
    closed = [m_cf, c_cf, g_cf, arm.christoffel(q, dq, w), arm.jacobian(q), arm.jacobian_rate(q, dq, w)]
    names = ["M", "C", "G", "C w", "J", "J̇ w"]
    rng = np.random.default_rng(13)
    for _ in range(25):
        values = _random_values(rng)
        for name, a, b in zip(names, _evaluate(ca, symbols, closed, values),
                              _evaluate(ca, symbols, reference, values)):
            assert rel_err(a, b) < 1e-12, f"{name}: relative difference {rel_err(a, b):.2e}"


def test_jacobian_solves_equal_dense_solves(symbolic):
    ca, planar_arm, _, _ = symbolic
    arm, symbols = _arm(ca, planar_arm)
    q = symbols[3]
    rhs = ca.SX.sym("rhs", 3, 2)
    exprs = [arm.jacobian(q), arm.solve_jacobian(q, rhs), arm.solve_jacobian_transpose(q, rhs[:, 0])]
    rng = np.random.default_rng(7)
    for _ in range(25):
        values = _random_values(rng)
        y = rng.normal(size=(3, 2))
        jac, x, xt = _evaluate(ca, symbols + [rhs], exprs, values + [y])
        assert rel_err(x, np.linalg.solve(jac, y)) < 1e-12
        assert rel_err(xt.ravel(), np.linalg.solve(jac.T, y[:, 0])) < 1e-12


def test_ldl_solve_equals_a_dense_solve(symbolic):
    ca, _, closed_chain, _ = symbolic
    e, rhs = ca.SX.sym("e", 3, 3), ca.SX.sym("rhs", 3, 2)
    sym_e = 0.5 * (e + e.T)
    f = ca.Function("f", [e, rhs], [closed_chain.ldl_solve(sym_e, rhs)])
    rng = np.random.default_rng(3)
    for _ in range(25):
        a = rng.normal(size=(3, 3))
        spd = a @ a.T + 0.1 * np.eye(3)
        y = rng.normal(size=(3, 2))
        assert rel_err(f(spd, y).full(), np.linalg.solve(spd, y)) < 1e-12


def test_angle_sums_equal_the_trigonometry_of_the_sums(symbolic):
    ca, _, _, frames = symbolic
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    pair = lambda x: (ca.cos(x), ca.sin(x))
    f = ca.Function("f", [a, b], [ca.vertcat(*frames.angle_sum(pair(a), pair(b)),
                                             *frames.angle_difference(pair(a), pair(b)))])
    for x, y in np.random.default_rng(5).uniform(-7, 7, (20, 2)):
        expected = [np.cos(x + y), np.sin(x + y), np.cos(x - y), np.sin(x - y)]
        np.testing.assert_allclose(f(x, y).full().ravel(), expected, rtol=0, atol=1e-15)
