"""What the spatial closed loop's speed-ups rest on (plant.c, controller.c, spatial_kernels.py).

- The plant integrates arm b's joints q_c with the RK4 state (q̇_c = T₁q̇, plant_rhs' second
  output) instead of solving the closure at every stage. The closure residual Φ is an exact
  invariant of that ODE (arm b's tip moves with the grasp frame it must match), so RK4 keeps it to
  its local error: over 0.2 s of free fall, never corrected, it stays below 1e-10 (the bound
  tests/test_spatial_loop.py holds a whole run to), and the measurement accepts or closes it to
  the Newton tolerance 1e-12.
- The controller's control_terms gives WΘ̂, s = T e_v and Wᵀs (the Newton–Euler passes'
  hand-built adjoint) instead of W: one step's torque and estimate update equal the same law
  written with the regressor kernel's W.
- The tick's kernels stay within their CasADi instruction budgets (the manifest's counts,
  deterministic: no timing): J_b factored once, the J̇w terms from the passes, no regressor or
  rate matrix formed (symbolic/spatial_chain.py), about a sixth fewer than before (main at 12ae693).
- Arm a's inverse kinematics starts from q_d + h q̇_d + h²/2 q̈_d; the desired kernel returns q̇_d,
  q̈_d after its Newton step: the q_d of every tick solves the path's pose to 1e-12.
- Spatial models are compiled with -march=native -ffp-contract=off unless PYCOOP_NATIVE=0.
"""
import ctypes

import numpy as np
import pytest

import pycoop
from pycoop import _abi
from conftest import rel_err

pytest.importorskip("pinocchio")

EXTRA = """
[control]
gamma = 20.0
lambda_p = 10.0
kp = 0.5
ki = 20.0
adapt = ["object.m", "object.Ixx"]
adaptation_gain = [200.0, 1.0]
boundary_layer = 0.05
object_disturbance_bound = [1.0, 1.0, 1.0, 0.1, 0.1, 0.1]

[sim]
duration = 0.3

[desired_force]
offset = [10.0, 0.0, 0.0, 0.0, 0.0, 0.0]
"""


@pytest.fixture(scope="module")
def scenario(spatial_cache, tmp_path_factory):
    from conftest import write_dual_ur5
    path, _, _, _ = write_dual_ur5(tmp_path_factory.mktemp("speed"), extra=EXTRA)
    return str(path)


@pytest.fixture(scope="module")
def packed(scenario):
    from pycoop._pack import pack
    from pycoop.scenario import load_scenario
    from pycoop.defaults import resolve
    return pack(resolve(scenario))


def _start(scenario, library):
    from pycoop._pack import closure_start, initial_state
    from pycoop.scenario import load_scenario
    sc = load_scenario(scenario)
    return np.ascontiguousarray(initial_state(sc, library)), np.ascontiguousarray(closure_start(sc, library))


def _closure_residual(library, x, qc, kin):
    return library.kernel("closure")(x[:6], qc, kin)["residual"]


#: CasADi instructions of one closed-loop tick's kernels (pycoop.benchmarks.spatial's tick budget: the
#: measurement's forward_dynamics, the controller's path, desired and control_terms, three
#: q̈-only RK4 stages; the closure kernel only when the carried q_c drifts), for the two UR5s of
#: this module (their URDF origins folded). BEFORE: main at 12ae693 (44 768 a tick); BUDGET: the
#: counts of the forms in symbolic/spatial_chain.py (plant_rhs 6249, forward_dynamics 7478,
#: control_terms 7588, desired 2351, path 924 with its Fourier series, 593 without; 37 088 a tick)
#: with about 5 % headroom.
TICK_CALLS = {"plant_rhs": 3, "forward_dynamics": 1, "control_terms": 1, "desired": 1, "path": 1}
BEFORE = {"plant_rhs": 7312, "forward_dynamics": 10013, "control_terms": 9621, "desired": 2605, "path": 593}
BUDGET = {"plant_rhs": 6560, "forward_dynamics": 7850, "control_terms": 7970, "desired": 2470, "path": 970}
TICK_BUDGET = 38600


def test_tick_kernels_stay_within_their_op_budgets(packed):
    functions = packed.library.functions
    counts = {k: int(functions[k]["instructions"]) for k in TICK_CALLS}
    for name, count in counts.items():
        assert count <= BUDGET[name], f"{name}: {count} CasADi instructions, budget {BUDGET[name]}"
    tick = sum(TICK_CALLS[k] * counts[k] for k in TICK_CALLS)
    before = sum(TICK_CALLS[k] * BEFORE[k] for k in TICK_CALLS)
    assert tick <= TICK_BUDGET, f"a tick's kernels: {tick} instructions, budget {TICK_BUDGET}"
    assert tick <= 0.86 * before, f"a tick's kernels: {tick} instructions against {before} before"


def test_rk4_keeps_the_closure_without_correction(scenario, packed):
    # 200 periods of free fall (zero torque), arm b's joints only integrated, never solved
    lib, library, kin = _abi.runtime(), packed.library, np.asarray(packed.plant.kin[:219])
    x, qc = _start(scenario, library)
    tau = np.zeros(12)
    start_residual = np.max(np.abs(_closure_residual(library, x, qc, kin)))
    worst, moved = 0.0, x.copy()
    for k in range(200):
        status = lib.pycoop_plant_advance(ctypes.byref(packed.plant), k * 1e-3, 1e-3, _abi.as_pointer(tau),
                                          _abi.as_pointer(x), _abi.as_pointer(qc))
        assert status == 0, _abi.status_message(status)
        worst = max(worst, float(np.max(np.abs(_closure_residual(library, x, qc, kin)))))
    assert np.max(np.abs(x[:6] - moved[:6])) > 0.05          # it fell: the joints moved
    assert start_residual <= 1e-12 and worst <= 1e-10, (start_residual, worst)


def test_measurement_closes_the_chain_from_the_carried_joints(scenario, packed):
    lib, library, kin = _abi.runtime(), packed.library, np.asarray(packed.plant.kin[:219])
    x, qc = _start(scenario, library)
    tau, out = np.zeros(12), [np.zeros(6), np.zeros(6), np.zeros(12), np.zeros(6)]

    def measure(qc):
        ddq, f, F, dqc = out
        status = lib.pycoop_plant_eval(ctypes.byref(packed.plant), 0.0, _abi.as_pointer(x), _abi.as_pointer(tau),
                                       _abi.as_pointer(ddq), _abi.as_pointer(f), _abi.as_pointer(F),
                                       _abi.as_pointer(qc), _abi.as_pointer(dqc))
        assert status == 0, _abi.status_message(status)
        return qc, ddq.copy()

    closed = qc.copy()
    kept, ddq = measure(qc.copy())
    assert np.array_equal(kept, closed)                      # within the tolerance: kept as it came
    solved, ddq_solved = measure(closed + 1e-6)              # 1 µrad off: Newton from it
    assert np.max(np.abs(_closure_residual(library, x, solved, kin))) <= 1e-12
    assert np.max(np.abs(solved - closed)) <= 1e-11 and rel_err(ddq_solved, ddq) <= 1e-9


def test_control_terms_law_equals_the_regressor_form(scenario, packed):
    # one controller step at the start, arm a moving (so that s = T e_v is far from round-off and
    # the adaptation step is a number to compare): τ and Θ̂ against the law written with W
    # (regressor kernel), T, Bᵀ, A (terms kernel) and q_d, q̇_d, q̈_d from the path and desired kernels
    model = pycoop.Model(scenario)
    library, kin, cp = model.library, model.kin, packed.controller
    x, qc = _start(scenario, library)
    q, dq, f = np.concatenate([x[:6], qc]), np.zeros(12), np.zeros(6)
    dq[:6] = [0.05, -0.04, 0.03, -0.02, 0.06, -0.01]   # rad/s; arm b's rates are not read
    c = pycoop.Controller(scenario)
    theta0 = c.estimates()
    tau = c.step(0.0, q, dq, f)
    path, desired = library.kernel("path"), library.kernel("desired")
    pose = path(np.array([0.0]), np.array(cp.reference.path[:library.manifest["n_path"]]))
    guess = x[:6].copy()
    for _ in range(10):
        out = desired(*pose.values(), guess, kin)
        guess = guess - out["step"]
    lam = np.array(cp.lambda_p[:6])
    e_p = guess - x[:6]
    dqr, ddqr = out["dqd"] + lam * e_p, out["ddqd"] + lam * (out["dqd"] - dq[:6])
    W = library.kernel("regressor")(x[:6], qc, dq[:6], dqr, ddqr, kin)["W"]
    terms = library.kernel("terms")(x[:6], qc, dq[:6], kin, model.theta())
    s = terms["T"] @ (dqr - dq[:6])
    robust = (np.array(cp.arm_disturbance_bound[:6] * 2) + np.abs(terms["A"]).T @ np.array(
        cp.object_disturbance_bound[:6])) * np.clip(s / cp.boundary_layer, -1, 1)
    # tick 0, no delay: ε = f_d − f = f_d, the integral h ε
    f_c = np.array(cp.reference.force_offset[:6]) * (1 + np.array(cp.kp[:6]) + np.array(cp.ki[:6]) * cp.period)
    want = W @ theta0 + cp.gamma * s + robust + terms["B"].T @ f_c
    assert rel_err(tau, want) <= 1e-10
    gain = np.array([cp.adaptation_gain[j] for j in range(len(theta0))])
    step = cp.period * cp.adaptation_sign * gain * (W.T @ s)
    adapted = gain != 0
    assert adapted.sum() == 2
    assert np.all(np.abs(step[adapted]) > 1e-9 * np.abs(theta0[adapted]))   # a step far above round-off
    assert rel_err(c.estimates()[adapted] - theta0[adapted], step[adapted]) <= 1e-9
    assert np.array_equal(c.estimates()[~adapted], theta0[~adapted])


def test_inverse_kinematics_of_every_tick_solves_the_path(scenario, packed):
    run = pycoop.simulate(scenario)
    library, kin = packed.library, np.asarray(packed.plant.kin[:219])
    path, desired = library.kernel("path"), library.kernel("desired")
    params = np.array(packed.controller.reference.path[:library.manifest["n_path"]])
    worst = 0.0
    for k in range(0, len(run.t), 7):
        pose = path(np.array([run.t[k]]), params)
        worst = max(worst, float(np.max(np.abs(desired(*pose.values(), run.q_d[k], kin)["step"]))))
    assert worst <= 1e-12, worst
    assert np.max(run.closure) <= 1e-10


def test_compile_flags(monkeypatch):
    from pycoop import build
    monkeypatch.delenv("PYCOOP_NATIVE", raising=False)
    assert build.compile_flags() == build.STRICT_FLAGS + ("-march=native", "-ffp-contract=fast")
    assert build.compile_flags(spatial=False) == build.STRICT_FLAGS     # planar: the built-in's bits
    monkeypatch.setenv("PYCOOP_NATIVE", "0")
    assert build.compile_flags() == build.STRICT_FLAGS
    monkeypatch.setenv("PYCOOP_NATIVE", "yes")
    with pytest.raises(ValueError, match="PYCOOP_NATIVE: expected 0 .* got 'yes'"):
        build.compile_flags()


@pytest.mark.parametrize("kind", ["controller", "plant"])
def test_a_kin_unlike_the_folded_one_is_refused_naming_the_entry(packed, kind):
    # the model folds its URDF chains' joint and tip placements (the description's "origins");
    # a kin that moves one of them (arm b's joint 3 by 1 mm) would silently be ignored: refused
    library = packed.library
    names = library.manifest["kin_names"]
    fixed = library.manifest["kin_fixed"]
    assert sum(v is not None for v in fixed) == 2 * 84          # joint1..6 and tip, 12 values each, per arm
    assert all(fixed[k] is None for k, nm in enumerate(names) if ".base." in nm or ".grasp." in nm or
               nm.startswith("gravity"))
    index = names.index("b.joint3.x")
    params = getattr(packed, kind)
    copy = type(params).from_buffer_copy(params)
    kin = np.array(params.kin[:len(names)])
    assert _abi.params_message(kind, copy) == (0, "")
    kin[index] += 1e-3
    copy.kin = _abi.as_pointer(kin)
    status, message = _abi.params_message(kind, copy)
    assert status == _abi.Status.ERR_ARGUMENT
    assert message.startswith(f"{kind}.kin[{index}] (b.joint3.x): expected ") and "folded into its kernels" in message
    kin[index] = fixed[index]
    assert _abi.params_message(kind, copy) == (0, "")
