"""The spatial closed chain of N arms with n_i ≥ 6 joints (held joints, symbolic/spatial_chain.py)
against an independent full-coordinate Pinocchio reference.

Models: two Pandas (example-robot-data's panda.urdf, chain panda_link0 → panda_link8, joint 3
held: ``PANDA_HELD``), a Panda and a UR5 in both orders (arm a redundant, then arm b), three UR5s.
The kernels' description, kin and Θ come from the production URDF reader (``pycoop.urdf``: the
Panda's fingers locked at 0 and their inertia merged into link 7); the reference is Pinocchio's
own parse of the same files (the fingers locked by ``pin.buildReducedModel``), so the two share
only the URDF text.

Reference (``KKT``): every arm and the object (a free-flyer body carrying the object's Θ) as
separate Pinocchio models in full coordinates, one 6-D constraint per arm (arm i's tip frame and the
object's grasp-i frame coincide; LOCAL Jacobians and LOCAL spatial accelerations as drift, as
Pinocchio's CONTACT_6D), and the KKT system written here from Pinocchio's crba, rnea (nonlinear
effects with gravity) and frame Jacobians:

    [M  −J_cᵀ] [a]   [τ − d − h]
    [J_c   0 ] [λ] = [   −γ    ],

λ_i the wrench on arm i's tip (tip axes), so F_i = −R̃_tip λ_i (the arm's wrench on the object,
world axes, at the grasp point).

Consistent states: the grasps are defined from a nominal posture of every arm (object frame =
arm a's tip · grasp_a⁻¹, grasp_i = object⁻¹ · tip_i), so the nominal posture closes; a random
state perturbs the independent coordinates by up to 0.08 rad, solves the closure by Newton with
the ``closure`` kernel's step (residual ≤ 1e-12), draws dq and takes q̇_c from the kernel's
``dqc``; the reference's constraint velocities J_c v must then vanish (checked, 1e-10).
"""

import numpy as np
import pytest

ca = pytest.importorskip("casadi")
pin = pytest.importorskip("pinocchio")

import symbolic_source  # noqa: E402,F401  (makes `import symbolic` work from a checkout)

from arm_pairs import robots_folder  # noqa: E402
from reference_n_arms import FullCoordinates, PinArm, rel_err  # noqa: E402
from pycoop import urdf  # noqa: E402
from symbolic import spatial_kernels  # noqa: E402

GRAVITY = np.array([0.2, -0.3, -9.81])
#: the Panda's held joint: joint 3 (index 2), the upper arm's roll. With it held the other six
#: (1, 2, 4, 5, 6, 7) form a 6R arm whose J_s is regular across the workspace except at the
#: wrist and elbow singularities of any 6R arm; holding joint 7 instead leaves joints 1 and 3,
#: collinear at q2 = 0 (Panda's ready posture family), in J_s, and holding joint 1 leaves no
#: base yaw to the solved joints.
PANDA_HELD = [2]
PANDA_NOMINAL = np.array([0.1, -0.5, 0.3, -2.2, 0.2, 1.9, 0.6])
UR5_NOMINAL = np.array([0.2, -1.2, 1.7, -2.1, -1.4, 0.3])
#: the object: 3 kg, COM off its frame's origin, a full inertia tensor about the COM (kg m²)
OBJECT = pin.Inertia(3.0, np.array([0.03, -0.05, 0.02]),
                     np.array([[0.05, 0.004, -0.003], [0.004, 0.04, 0.002], [-0.003, 0.002, 0.03]]))


def _vec(placement):
    return np.concatenate([placement.translation, placement.rotation.reshape(-1)])


def se3(rpy, xyz):
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.asarray(xyz, float))


ROBOTS = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_link0", "panda_link8", PANDA_HELD, PANDA_NOMINAL),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "base_link", "tool0", [], UR5_NOMINAL),
}
#: bases around the object (world), one per arm slot
BASES = [se3([0.0, 0.0, 0.1], [-0.7, 0.0, 0.0]), se3([0.0, 0.0, np.pi - 0.1], [0.7, 0.05, 0.0]),
         se3([0.0, 0.0, -np.pi / 2], [0.0, 0.75, 0.05])]
MODELS = {"2 pandas": ["panda", "panda"], "panda + ur5": ["panda", "ur5"], "ur5 + panda": ["ur5", "panda"],
          "3 ur5s": ["ur5", "ur5", "ur5"]}


class Arm:
    """One arm: the production chain (kernel side) and Pinocchio's model (reference side)."""

    def __init__(self, robot, tag, base, nominal_offset):
        path, base_link, tip_link, held, nominal = ROBOTS[robot]
        path = robots_folder() / path
        self.chain = urdf.read_chain(path, base_link, tip_link, f"{robot} arm {tag}")
        self.held, self.base = held, base
        self.nominal = nominal + nominal_offset
        self.pin = PinArm(path, base_link, tip_link, base, GRAVITY, [j.name for j in self.chain.joints])
        self.n = self.pin.n
        self.description = {"tag": tag, "urdf": path.name, "held": list(held),
                            "joints": [{"name": j.name, "type": j.type, "axis": [float(x) for x in j.axis]}
                                       for j in self.chain.joints],
                            "origins": [float(v) for v in urdf.arm_kin(self.chain, [0.0] * 6, [0.0] * 6)[12:-12]]}

    def tip(self, q):
        return self.pin.tip(q)

    def kin(self, grasp):
        block = urdf.arm_kin(self.chain, [0.0] * 6, [0.0] * 6)
        block[:12], block[-12:] = _vec(self.base), _vec(grasp)
        return block


class Chain:
    """One model: the arms, grasps from the nominal posture, the kernels and the reference."""

    def __init__(self, robots):
        tags = "abcd"
        self.arms = [Arm(r, tags[i], BASES[i], 0.05 * i) for i, r in enumerate(robots)]
        self.description = {"kind": "spatial", "task_dim": 6, "arms": [a.description for a in self.arms]}
        self.dims = spatial_kernels.dimensions(self.description)
        functions = spatial_kernels.build(self.description, "t_")
        self.kernels = {f.name()[2:]: f for f in functions}
        tips = [a.tip(a.nominal) for a in self.arms]
        grasp_a = se3([0.0, np.pi / 2, 0.0], [-0.15, 0.02, 0.01])
        self.object_pose = tips[0] * grasp_a.inverse()
        self.grasps = [grasp_a] + [self.object_pose.inverse() * t for t in tips[1:]]
        self.kin = np.concatenate([GRAVITY] + [a.kin(g) for a, g in zip(self.arms, self.grasps)])
        self.theta = np.concatenate([urdf.arm_theta(a.chain) for a in self.arms] + [OBJECT.toDynamicParameters()])
        self.ref = FullCoordinates([a.pin for a in self.arms], self.grasps, self.theta[-10:], GRAVITY)
        self.offsets = self.ref.offsets

    # ------------------------------------------------------------------ coordinates
    def joints(self, q, qc):
        """Every joint in arm order from (q, qc) (``coordinate_joint``)."""
        out = np.empty(self.dims["n_joints"])
        out[self.dims["coordinate_joint"]] = np.concatenate([q, qc])
        return out

    def split(self, qt):
        """(q, qc) from an arm-order vector."""
        x = qt[self.dims["coordinate_joint"]]
        return x[:self.dims["n_coordinates"]], x[self.dims["n_coordinates"]:]

    def call(self, name, *args):
        out = self.kernels[name](*args)
        out = out if isinstance(out, (list, tuple)) else [out]
        return [np.array(o).ravel() if min(o.shape) == 1 else np.array(o) for o in out]

    def close(self, q, qc):
        """Newton on the closure with the kernel's step, to a residual of 1e-13."""
        for _ in range(30):
            residual, step = self.call("closure", q, qc, self.kin)[:2]
            if np.max(np.abs(residual)) < 1e-13:
                return qc
            qc = qc - step
        raise AssertionError(f"closure did not converge: residual {np.max(np.abs(residual)):.3g}")

    def random_state(self, rng):
        q0, qc0 = self.split(np.concatenate([a.nominal for a in self.arms]))
        q = q0 + rng.uniform(-0.08, 0.08, q0.size)
        qc = self.close(q, qc0)
        dq = rng.normal(0, 0.6, q.size)
        return q, qc, dq

    # ------------------------------------------------------------------ reference
    def reference(self, q, qc, dq, tau, d_t, d_o):
        """(a in arm order, F (N, 6)) by the KKT solve of the module docstring."""
        qt = self.joints(q, qc)
        dqc = self.call("forward_dynamics", q, qc, dq, tau, d_t, d_o, self.kin, self.theta)[3]
        vt = self.joints(dq, dqc)
        accelerations, wrenches = self.ref.dynamics(qt, vt, tau, d_t, d_o)
        return accelerations, wrenches, self.ref.object_pose(qt)


def _internal(wrenches, pose, radii):
    """f_j = ū − u_j, u_i = R̃ᵀD_iᵀF_i (the contract's definition, written out here)."""
    rot = pose.rotation
    u = []
    for f, r in zip(wrenches, radii):
        moment = f[3:] + np.cross(r, f[:3])          # D_iᵀF_i: the moment about the frame's origin
        u.append(np.concatenate([rot.T @ f[:3], rot.T @ moment]))
    mean = np.mean(u, axis=0)
    return np.concatenate([mean - uj for uj in u[1:]])


@pytest.fixture(scope="session", params=list(MODELS))
def chain(request):
    try:
        robots_folder()
    except FileNotFoundError as error:
        pytest.skip(str(error))
    return Chain(MODELS[request.param])


def test_dimensions(chain):
    """The contract's sizes, written out for each model."""
    d, arms = chain.dims, chain.arms
    n_a = arms[0].n
    assert d["n_arms"] == len(arms) and d["arm_joints"] == [a.n for a in arms]
    assert d["n_coordinates"] == n_a + sum(a.n - 6 for a in arms[1:])
    assert d["n_carried"] == d["n_force"] == 6 * (len(arms) - 1) and d["n_task"] == 6
    assert sorted(d["coordinate_joint"]) == list(range(d["n_joints"]))
    # q: arm a's joints, then the other arms' held joints; qc: their solved joints
    offsets = chain.offsets
    held = [offsets[i] + k for i, a in enumerate(arms[1:], 1) for k in a.held]
    solved = [offsets[i] + k for i, a in enumerate(arms[1:], 1) for k in range(a.n) if k not in a.held]
    assert d["coordinate_joint"] == list(range(n_a)) + held + solved
    fd = chain.kernels["forward_dynamics"]
    assert [fd.size1_out(k) for k in range(3)] == [d["n_coordinates"], d["n_force"], 6 * d["n_arms"]]
    assert chain.kernels["frames"].size2_out(0) == sum(a.n + 2 for a in arms)


def test_forward_dynamics_matches_pinocchio(chain):
    """10 random consistent states, random τ, d_t, d_o: q̈ (independent from forward_dynamics,
    carried as T q̈ + Ṫ dq from terms), every F_i and f against the KKT reference, 1e-9 relative."""
    rng = np.random.default_rng(22)
    n_t = chain.dims["n_joints"]
    for _ in range(10):
        q, qc, dq = chain.random_state(rng)
        tau, d_t, d_o = rng.normal(0, 10, n_t), rng.normal(0, 1, n_t), rng.normal(0, 2, 6)
        ddq, f, wrenches, dqc = chain.call("forward_dynamics", q, qc, dq, tau, d_t, d_o, chain.kin,
                                           chain.theta)[:4]
        T, tdot = [chain.call("terms", q, qc, dq, chain.kin, chain.theta)[k] for k in (4, 6)]
        accel, wrench_ref, pose = chain.reference(q, qc, dq, tau, d_t, d_o)
        full = T @ ddq + tdot @ dq
        assert rel_err(full, accel) < 1e-9
        assert rel_err(chain.split(full)[0], ddq) < 1e-12          # T's independent rows are selectors
        assert rel_err(wrenches, wrench_ref.ravel()) < 1e-9
        radii = [pose.rotation @ g.translation for g in chain.grasps]
        assert rel_err(f, _internal(wrench_ref, pose, radii)) < 1e-9
        assert rel_err(T @ dq, chain.joints(dq, dqc)) < 1e-12


def test_regressor_and_control_terms(chain):
    """W Θ = H q̈_r + N q̇_r + G (regressor vs terms) to 1e-12; control_terms' WΘ̂, s = T e_v and
    Wᵀs (Θ̂ = Θ) agree with them; E = TᵀH."""
    rng = np.random.default_rng(23)
    for _ in range(5):
        q, qc, dq = chain.random_state(rng)
        dqr, ddqr, e_v = (rng.normal(0, 1, q.size) for _ in range(3))
        H, N, G, B, T, E = chain.call("terms", q, qc, dq, chain.kin, chain.theta)[:6]
        W = chain.call("regressor", q, qc, dq, dqr, ddqr, chain.kin)[0]
        want = H @ ddqr + N @ dqr + G
        assert rel_err(W @ chain.theta, want) < 1e-12
        w_theta, s, w_ts, T2, Bt = chain.call("control_terms", q, qc, dq, dqr, ddqr, chain.kin, chain.theta,
                                              e_v)[:5]
        assert rel_err(w_theta, want) < 1e-12 and rel_err(s, T @ e_v) < 1e-12
        assert rel_err(w_ts, W.T @ (T @ e_v)) < 1e-12 and rel_err(T2, T) < 1e-14
        assert rel_err(E, T.T @ H) < 1e-12 and rel_err(Bt, B.T) < 1e-14
        assert np.max(np.abs(T.T @ Bt)) < 1e-12 * np.max(np.abs(Bt))     # internal wrenches do no work


def test_energy_balance(chain):
    """dE/dt = q̇_tᵀ(τ − d_t) + ẋ_oᵀd_o along the forward dynamics (E = the energy kernel's
    kinetic + potential, differentiated by CasADi along (dq, dqc, q̈)), 1e-9 of the power's scale."""
    sym = [ca.SX.sym(n, k) for n, k in (("q", chain.dims["n_coordinates"]), ("qc", chain.dims["n_carried"]),
                                         ("dq", chain.dims["n_coordinates"]))]
    kin, theta = ca.SX.sym("kin", chain.kin.size), ca.SX.sym("theta", chain.theta.size)
    rates = [ca.SX.sym("r" + str(k), s.numel()) for k, s in enumerate(sym)]
    kinetic, potential = chain.kernels["energy"](*sym, kin, theta)
    x, v = ca.vertcat(*sym), ca.vertcat(*rates)
    edot = ca.Function("edot", [*sym, *rates, kin, theta], [ca.jtimes(kinetic + potential, x, v)])
    rng = np.random.default_rng(24)
    n_t = chain.dims["n_joints"]
    for _ in range(5):
        q, qc, dq = chain.random_state(rng)
        tau, d_t, d_o = rng.normal(0, 10, n_t), rng.normal(0, 1, n_t), rng.normal(0, 2, 6)
        ddq, _, _, dqc = chain.call("forward_dynamics", q, qc, dq, tau, d_t, d_o, chain.kin, chain.theta)[:4]
        twist = chain.call("object_state", q, dq, chain.kin)[2]
        power = chain.joints(dq, dqc) @ (tau - d_t) + twist @ d_o
        got = float(edot(q, qc, dq, dq, dqc, ddq, chain.kin, chain.theta))
        scale = np.abs(chain.joints(dq, dqc)) @ np.abs(tau - d_t) + np.abs(twist) @ np.abs(d_o)
        assert abs(got - power) < 1e-9 * scale


def test_desired_holds_the_held_joints(chain):
    """desired: one Newton step from a posture near arm a's nominal one lands closer to the
    object pose of its nominal posture (object_state), arm a's held joints and every q entry
    beyond arm a keep step 0 and q̇_d = q̈_d = 0, and arm a's q̇_d, q̈_d reproduce the object's
    twist and acceleration (object_state of q_d, q̇_d; a central difference for ẍ)."""
    rng = np.random.default_rng(25)
    q0 = chain.split(np.concatenate([a.nominal for a in chain.arms]))[0]
    position, rotation = chain.call("object_state", q0, np.zeros(q0.size), chain.kin)[:2]
    twist, dtwist = rng.normal(0, 0.3, 6), rng.normal(0, 0.5, 6)
    guess = q0 + rng.uniform(-1e-3, 1e-3, q0.size)
    fixed = [k for k in range(q0.size) if k >= chain.arms[0].n or k in chain.arms[0].held]
    guess[fixed] = q0[fixed]
    qd = guess
    for _ in range(8):
        step, dqd, ddqd = chain.call("desired", position, rotation, twist, dtwist, qd, chain.kin)[:3]
        assert np.all(step[fixed] == 0) and np.all(dqd[fixed] == 0) and np.all(ddqd[fixed] == 0)
        qd = qd - step
    assert rel_err(qd, q0) < 1e-10
    assert rel_err(chain.call("object_state", qd, dqd, chain.kin)[2], twist) < 1e-10
    h = 1e-6
    ahead = chain.call("object_state", qd + h * dqd, dqd + h * ddqd, chain.kin)[2]
    behind = chain.call("object_state", qd - h * dqd, dqd - h * ddqd, chain.kin)[2]
    assert rel_err((ahead - behind) / (2 * h), dtwist) < 1e-6


def test_health_and_closure_shapes(chain):
    """closure: residual 6(N−1) zero on the state, step n_c, health N (arm a's |det J_a,s| from
    numpy on Pinocchio's Jacobian; the others' |det J_i,s|), alignment N − 1 at 1."""
    rng = np.random.default_rng(26)
    q, qc, dq = chain.random_state(rng)
    residual, step, health, alignment = chain.call("closure", q, qc, chain.kin)
    assert residual.size == step.size == 6 * (len(chain.arms) - 1) and np.max(np.abs(residual)) < 1e-13
    assert np.allclose(alignment, 1.0, atol=1e-12)
    qt = chain.joints(q, qc)
    want = []
    for i, arm in enumerate(chain.arms):
        qi = qt[chain.offsets[i]:chain.offsets[i + 1]]
        ref = arm.pin
        pin.computeJointJacobians(ref.model, ref.data, qi)
        pin.updateFramePlacements(ref.model, ref.data)
        jac = pin.getFrameJacobian(ref.model, ref.data, ref.tip_id, pin.LOCAL_WORLD_ALIGNED)
        want.append(abs(np.linalg.det(np.delete(jac, arm.held, axis=1))))
    assert rel_err(health, want) < 1e-10


def test_internal_wrench_basis(chain):
    """P, P⁺ and D⁺ of spatial_object at a random state (numbers from the chain's attributes):
    DᵀP = 0 (F = P f changes no net wrench: D = [D_a; …], Dᵀ F = Σ D_iᵀF_i), P⁺P = 1 and
    P⁺D⁺ᵀ = 0 (an equal share has no internal part), D⁺D = 1, to 1e-12; and P⁺ gives the f_j of
    the contract (``_internal``) for a random F."""
    from symbolic import spatial_chain, spatial_object as so
    sym = spatial_chain.spatial_symbols(chain.description)
    model = spatial_chain.SpatialClosedChain(chain.description, sym)
    grasp = ca.vertcat(*model.D)
    f = ca.Function("p", [sym.q, sym.qc, sym.kin], [model.P, model.Pplus, so.generalized_inverse(model.radii), grasp])
    rng = np.random.default_rng(27)
    q, qc, _ = chain.random_state(rng)
    P, Pplus, Dplus, D = (np.array(x) for x in f(q, qc, chain.kin))
    n = len(chain.arms)
    assert P.shape == (6 * n, 6 * (n - 1)) and Pplus.shape == (6 * (n - 1), 6 * n)
    assert np.max(np.abs(D.T @ P)) < 1e-12
    assert np.max(np.abs(Pplus @ P - np.eye(6 * (n - 1)))) < 1e-12
    assert np.max(np.abs(Pplus @ Dplus.T)) < 1e-12 and np.max(np.abs(Dplus @ D - np.eye(6))) < 1e-12
    wrenches = rng.normal(0, 5, (n, 6))
    pose = chain.reference(q, qc, np.zeros(q.size), np.zeros(chain.dims["n_joints"]),
                           np.zeros(chain.dims["n_joints"]), np.zeros(6))[2]
    radii = [pose.rotation @ g.translation for g in chain.grasps]
    assert rel_err(Pplus @ wrenches.ravel(), _internal(wrenches, pose, radii)) < 1e-12


def test_planar_dimensions():
    """The planar model's sizes in the same form: two 3-joint arms, q then qc, identity map."""
    from symbolic import kernels
    assert kernels.dimensions() == {"n_coordinates": 3, "n_carried": 3, "n_joints": 6, "n_arms": 2,
                                    "arm_joints": [3, 3], "coordinate_joint": [0, 1, 2, 3, 4, 5], "n_force": 3,
                                    "n_task": 3}


def test_model_table_carries_the_dimensions(chain):
    """The model table's dimensions (symbolic.codegen.spatial_dims) are the contract's: expected
    from the chain's own layout (n_q = n_a + Σ held, n_c = 6(N − 1), n_f = 6(N − 1)), one health
    entry per arm and one revolute bit per joint in arm order."""
    from symbolic import codegen
    dims = codegen.spatial_dims(chain.description)
    arms = [a.n for a in chain.arms]
    held = sum(len(arm.get("held", ())) for arm in chain.description["arms"][1:])
    assert dims["arm_joints"] == arms and dims["n_joints"] == sum(arms) and dims["n_arms"] == len(arms)
    assert dims["n_coordinates"] == arms[0] + held and dims["n_carried"] == 6 * (len(arms) - 1)
    assert dims["n_force"] == 6 * (len(arms) - 1) and dims["n_health"] == len(arms)
    assert sorted(dims["coordinate_joint"]) == list(range(sum(arms)))
    assert dims["revolute_mask"] == (1 << sum(arms)) - 1          # every joint of these arms is revolute


def test_power_balance_under_rk4(chain):
    """Gravity and constant torques, RK4 over 0.1 s with q_c corrected by Newton at every
    evaluation (as tests/test_spatial_symbolic.py does for two UR5s): E(t) − E(0) = ∫ τᵀq̇_t dt to
    1e-9 of the energy exchanged, the error falling by more than 10 when the step halves
    (RK4's truncation, not a modelling error, which would not shrink)."""
    from conftest import rk4_step
    rng = np.random.default_rng(28)
    q, qc, dq = chain.random_state(rng)
    n_q, n_t = q.size, chain.dims["n_joints"]
    tau = rng.normal(0, 5, n_t)
    zeros = np.zeros(n_t), np.zeros(6)

    def rhs(state):
        q_, dq_ = state[:n_q], state[n_q:2 * n_q]
        qc_ = chain.close(q_, state[2 * n_q:-1])
        ddq, _, _, dqc = chain.call("forward_dynamics", q_, qc_, dq_, tau, *zeros, chain.kin, chain.theta)[:4]
        return np.concatenate([dq_, ddq, dqc, [chain.joints(dq_, dqc) @ tau]])

    def energy(state):
        q_ = state[:n_q]
        kinetic, potential = chain.call("energy", q_, chain.close(q_, state[2 * n_q:-1]), state[n_q:2 * n_q],
                                        chain.kin, chain.theta)
        return float(kinetic[0] + potential[0])

    error = []
    for dt, steps in ((1e-3, 100), (5e-4, 200)):
        state = np.concatenate([q, dq, qc, [0.0]])
        energies, work = [energy(state)], [0.0]
        for _ in range(steps):
            state = rk4_step(rhs, state, dt)
            state[2 * n_q:-1] = chain.close(state[:n_q], state[2 * n_q:-1])
            energies.append(energy(state))
            work.append(state[-1])
        energies, work = np.array(energies), np.array(work)
        scale = max(np.max(np.abs(work)), np.max(np.abs(energies - energies[0])))
        assert scale > 1e-2, "the run exchanged no energy: the test would not see an error"
        error.append(np.max(np.abs(energies - energies[0] - work)) / scale)
    assert error[1] < 1e-9 and error[0] > 10 * error[1], error
