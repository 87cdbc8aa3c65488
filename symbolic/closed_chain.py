"""The closed chain of two arms and one object: closure, T, A and the model of eq. 16.

Everything is built on the full joint vector q_t = (q, q_c) as symbols and differentiated
in time along q̇_t = T q̇; ``substitute_closure`` then replaces q_c by Ω(q).
Corrections to the paper (docs/corrections.md): ẋ = J_t q̇_t (eq. 5); G = AᵀG_o + G_t
(eq. 16); Ȧ includes the derivative of D⁺, which depends on φ (eq. 7).
"""
from dataclasses import dataclass

import casadi as ca

from . import frames, layout, rigid_object, trig
from .planar_arm import PlanarArm, absolute_forces, relative_rates, suffix_sums, times_s
from .rigid_object import PlanarObject

__all__ = ["Symbols", "ClosedChain", "grasp_cos_sin", "ldl_solve"]


@dataclass(frozen=True)
class Symbols:
    """The SX inputs shared by all generated functions (planar and spatial models alike)."""

    q: ca.SX
    qc: ca.SX
    dq: ca.SX
    kin: ca.SX
    theta: ca.SX

    @classmethod
    def create(cls, n=layout.N_JOINTS, n_kin=len(layout.KIN_NAMES), n_theta=len(layout.THETA_NAMES)):
        """Symbols for n joints per arm, n_kin kinematic and n_theta inertial parameters."""
        return cls(ca.SX.sym("q", n), ca.SX.sym("qc", n), ca.SX.sym("dq", n),
                   ca.SX.sym("kin", n_kin), ca.SX.sym("theta", n_theta))


def _arm(sym, arm, joints=None):
    """(PlanarArm, grasp) of arm ``arm`` ("a" or "b") from kin and theta; the grasp is the SX
    4-vector (x, y, cos γ, sin γ) (m, m, 1, 1: kin carries the grasp orientation by its cosine
    and sine, ``grasp_cos_sin``). Given its joint symbols, the arm's link cosines/sines are
    carried as symbols (trig.AngleTrig)."""
    k = lambda key: sym.kin[layout.index(layout.KIN_NAMES, f"{arm}.{key}")]
    n = layout.N_JOINTS
    start = layout.index(layout.THETA_NAMES, f"{arm}.link1.m")
    base = ca.vertcat(k("base_x"), k("base_y"), k("base_theta"))
    calculus = trig.PLAIN if joints is None else trig.AngleTrig(base[2] + ca.cumsum(joints), arm)
    return (PlanarArm(base=base, lengths=ca.vertcat(*[k(f"length{i + 1}") for i in range(n)]),
                      inertial=sym.theta[start:start + 3 * n], elbow=k("elbow"), calculus=calculus),
            ca.vertcat(k("grasp_x"), k("grasp_y"), k("grasp_cos"), k("grasp_sin")))


def grasp_cos_sin(grasp):
    """(cos γ, sin γ) of a grasp from ``_arm``: its orientation, as kin carries it."""
    return grasp[2], grasp[3]


class ClosedChain:
    """Symbolic closed-chain model; attributes are SX expressions of ``Symbols``."""

    def __init__(self, sym):
        self.sym = sym
        n = layout.N_JOINTS
        (arm_a, grasp_a), (arm_b, grasp_b) = _arm(sym, "a"), _arm(sym, "b", joints=sym.qc)
        self.arms, self.grasps = (arm_a, arm_b), (grasp_a, grasp_b)
        self.gravity = sym.kin[0:2]
        self.object = PlanarObject(sym.theta[-2], sym.theta[-1])
        q, qc, dq = sym.q, sym.qc, sym.dq
        self.qt = ca.vertcat(q, qc)

        # object pose from arm a, and the closure q_c = Ω(q)
        self.ee = (arm_a.end_effector(q), arm_b.end_effector(qc))
        # φ = α₃ − γ_a and the target angle φ + γ_b by their cosines and sines from the link's and
        # the grasps' (kin's; angle sums: no sin/cos of a grasp angle). The angles themselves
        # (only kernels that output angles build them): γ_a = atan2(sin γ_a, cos γ_a) and the
        # target α₃ + (γ_b − γ_a), the difference by one atan2 of its cosine and sine
        cs_a, cs_b = grasp_cos_sin(grasp_a), grasp_cos_sin(grasp_b)
        self.phi_cs = frames.angle_difference(arm_a.tip_cos_sin(q), cs_a)
        self.pose = ca.vertcat(self.ee[0][0:2] - frames.rot(self.phi_cs) @ grasp_a[0:2],
                               self.ee[0][2] - frames.angle_of(cs_a))
        target_b = frames.compose(self.pose, grasp_b, cs=self.phi_cs,
                                  angle=self.ee[0][2] + frames.angle_of(frames.angle_difference(cs_b, cs_a)))
        ik = arm_b.inverse_kinematics(target_b, cs=frames.angle_sum(self.phi_cs, cs_b))
        self.omega, self.omega_unwrapped, self.reach = ik.q, ik.q_unwrapped, ik.reach
        # q_c = Ω(q) unwrapped, and arm b's cos/sin symbols by their algebraic values
        self._closure_symbols = ca.vertcat(sym.qc, arm_b.calculus.symbols)
        self._closure_values = ca.vertcat(self.omega_unwrapped, ik.cos, ik.sin)
        self._closure_values_wrapped = ca.vertcat(self.omega, ik.cos, ik.sin)
        residual = self.ee[1] - target_b
        self.closure_residual = ca.vertcat(residual[0:2], frames.wrap(residual[2]))
        # the same without wrapping the angle: with the unwrapped Ω it is 0 up to rounding, and
        # it costs no trigonometry (the plant's per-tick closure check)
        self.closure_residual_raw = residual
        phi = self.phi_cs

        # velocity maps
        self.jac = (arm_a.jacobian(q), arm_b.jacobian(qc))
        self.D = tuple(rigid_object.grasp_matrix(phi, g) for g in self.grasps)
        self.Dinv = tuple(rigid_object.grasp_matrix_inverse(phi, g) for g in self.grasps)
        # in arm a's absolute link rates ω̄_a = S q̇ (S lower-triangular ones): ẋ_o = Ṽω̄_a and arm b's
        # absolute link rates T̃ω̄_a, from J̄ (J = J̄S) in closed form
        self.Vbar = self.Dinv[0] @ arm_a.jacobian_absolute(q)
        self.Tbar = arm_b.solve_jacobian_absolute(qc, self.D[1] @ self.Vbar)
        self.V = times_s(self.Vbar)                    # ẋ_o = V q̇ (= A T)
        self.T1 = relative_rates(times_s(self.Tbar))   # T₁ = S⁻¹T̃S
        self.T = ca.vertcat(ca.SX.eye(n), self.T1)
        self.dqt = self.T @ dq
        self.Jt = ca.diagcat(*self.jac)
        self.Dplus = rigid_object.generalized_inverse(phi, self.grasps)
        self.P = rigid_object.internal_basis(phi, self.grasps)
        self.Pplus = rigid_object.internal_projector(phi, self.grasps)
        # A = D⁺J_t = ½[D_a⁻¹J_a, D_b⁻¹J_b] = ½[V, Ū_bS], Ū_b = D_b⁻¹J̄_b
        self.Ubar_b = self.Dinv[1] @ arm_b.jacobian_absolute(qc)
        self.A = 0.5 * ca.horzcat(self.V, times_s(self.Ubar_b))
        self.Tdot = self.ddt(self.T)
        self.Adot = self.ddt(self.A)
        self.dpose = self.A @ self.dqt

        # dynamics of the parts
        parts = [arm.dynamics(qi, self.dqt[i * n:(i + 1) * n], self.gravity)
                 for i, (arm, qi) in enumerate(zip(self.arms, (q, qc)))]
        self.Mt = ca.diagcat(*[p[0] for p in parts])
        self.Ct = ca.diagcat(*[p[1] for p in parts])
        self.Gt = ca.vertcat(*[p[2] for p in parts])
        self.Mo = self.object.mass_matrix()
        self.Go = self.object.gravity(self.gravity)

        # eq. 16, corrected
        self.Mbar = mbar = self.Mt + self.A.T @ self.Mo @ self.A
        self.H = mbar @ self.T
        self.N = mbar @ self.Tdot + self.Ct @ self.T + self.A.T @ self.Mo @ self.Adot @ self.T
        self.G = self.A.T @ self.Go + self.Gt
        # Bᵀ = J_tᵀP = [(D_a⁻¹J_a)ᵀR̃; −(D_b⁻¹J_b)ᵀR̃] (P's columns: rigid_object.internal_basis)
        rotation = rigid_object.object_rotation(phi)
        self.Bt = ca.vertcat(self.V.T @ rotation, -times_s(self.Ubar_b).T @ rotation)
        # E = TᵀH = M_a + T₁ᵀM_bT₁ + VᵀM_oV, written per part (no 6×6 products), symmetric
        # by construction (the upper triangle, mirrored)
        self.E = _symmetric(self.Mt[:n, :n], [(self.T1, self.Mt[n:, n:] @ self.T1), (self.V, self.Mo @ self.V)])
        # the same in arm a's absolute link angles, E = SᵀĒS: Ē = M̄_a + T̃ᵀM̄_bT̃ + ṼᵀM_oṼ
        self.Mbar_a, self.Mbar_b = arm_a.mass_matrix_absolute(q), arm_b.mass_matrix_absolute(qc)
        self.Ebar = _symmetric(self.Mbar_a, [(self.Tbar, self.Mbar_b @ self.Tbar), (self.Vbar, self.Mo @ self.Vbar)])

    def ddt(self, expr):
        """Time derivative of an expression of q_t (and arm b's cos/sin symbols) along q̇_t = T q̇."""
        return self.arms[1].calculus.jtimes(expr, self.qt, self.dqt)

    def _absolute_rates(self, w_bar):
        """(V̇w, SṪ₁w) along the motion for a rate w of arm a's joints given as w̄ = S w, from
        differentiating the constraint identities V = D_a⁻¹J_a and J_bT₁ = D_bV along q̇ (no
        derivative of a solve), with J = J̄S and arm b's absolute rates ω̄_b = T̃ω̄_a:
        V̇w = D_a⁻¹(J̄̇_a w̄ − Ḋ_a Ṽw̄),  SṪ₁w = J̄_b⁻¹(Ḋ_b Ṽw̄ + D_b V̇w − J̄̇_b T̃w̄)."""
        (arm_a, arm_b), (q, qc, dq) = self.arms, (self.sym.q, self.sym.qc, self.sym.dq)
        om_a = ca.cumsum(dq)                   # φ = α₃ − γ_a turns at ω̄_a3
        d_rate = lambda i, x: rigid_object.grasp_matrix_rate_product(self.phi_cs, self.grasps[i], om_a[-1], x)
        vw = self.Vbar @ w_bar
        vdot_w = self.Dinv[0] @ (arm_a.jacobian_rate_absolute(q, om_a, w_bar) - d_rate(0, vw))
        t1dot_w = arm_b.solve_jacobian_absolute(
            qc, d_rate(1, vw) + self.D[1] @ vdot_w - arm_b.jacobian_rate_absolute(qc, self.Tbar @ om_a, self.Tbar @ w_bar))
        return vdot_w, t1dot_w

    def inverse_dynamics(self, dqr, ddqr):
        """H q̈_r + N q̇_r + G without forming H, N (2n×n), A's derivative or M̄:
        M_t(T q̈_r + Ṫ q̇_r) + C_t(q̇_t) T q̇_r + AᵀM_o(V q̈_r + V̇ q̇_r) + G, using AT = V (so
        ȦT + AṪ = V̇) and each arm's Christoffel product; per arm in its absolute link angles,
        Sᵀ[M̄_i ā_i + C̄_i w̄_i + ḡ_i + ½Ū_iᵀ(M_o ẍ_o + G_o)] with Ū_i = D_i⁻¹J̄_i (Aᵀ = ½[J_aᵀD_a⁻ᵀ; J_bᵀD_b⁻ᵀ])."""
        (arm_a, arm_b), (q, qc) = self.arms, (self.sym.q, self.sym.qc)
        om_a = ca.cumsum(self.sym.dq)
        w_a, acc_a = ca.cumsum(dqr), ca.cumsum(ddqr)
        vdot_w, t1dot_w = self._absolute_rates(w_a)
        w_b, acc_b = self.Tbar @ w_a, self.Tbar @ acc_a + t1dot_w
        wrench = self.Mo @ (self.Vbar @ acc_a + vdot_w) + self.Go
        y_a = (self.Mbar_a @ acc_a + arm_a.christoffel_absolute(q, om_a, w_a)
               + arm_a.gravity_absolute(q, self.gravity) + 0.5 * (self.Vbar.T @ wrench))
        y_b = (self.Mbar_b @ acc_b + arm_b.christoffel_absolute(qc, self.Tbar @ om_a, w_b)
               + arm_b.gravity_absolute(qc, self.gravity) + 0.5 * (self.Ubar_b.T @ wrench))
        return ca.vertcat(suffix_sums(y_a), suffix_sums(y_b))

    def _absolute_forces(self, tau, d_t):
        """(ā, b̄, ẍ_o⁰): each arm's equation at q̈ = 0 in its absolute link angles,
        ā = S⁻ᵀ(τ_a − d_a) − ḡ_a − c̄_a(ω̄_a) and b̄ = S⁻ᵀ(τ_b − d_b) − ḡ_b − c̄_b(ω̄_b) − M̄_b ω̄̇_b⁰,
        with ω̄_a = S q̇, ω̄_b = T̃ω̄_a, and the accelerations at q̈ = 0 from the constraint identities
        (``_absolute_rates``): ẍ_o⁰ = D_a⁻¹(J̄̇_a ω̄_a − Ḋ_a ẋ_o), ω̄̇_b⁰ = J̄_b⁻¹(Ḋ_b ẋ_o + D_b ẍ_o⁰ − J̄̇_b ω̄_b)."""
        n = layout.N_JOINTS
        (arm_a, arm_b), (q, qc, dq) = self.arms, (self.sym.q, self.sym.qc, self.sym.dq)
        om_a = ca.cumsum(dq)
        om_b = self.Tbar @ om_a
        xo0, acc_b0 = self._absolute_rates(om_a)
        a_bar = (absolute_forces(tau[:n] - d_t[:n]) - arm_a.gravity_absolute(q, self.gravity)
                 - arm_a.coriolis_absolute(q, om_a))
        b_bar = (absolute_forces(tau[n:] - d_t[n:]) - arm_b.gravity_absolute(qc, self.gravity)
                 - arm_b.coriolis_absolute(qc, om_b) - self.Mbar_b @ acc_b0)
        return a_bar, b_bar, xo0

    def _absolute_accelerations(self, tau, d_t, d_o):
        """(ω̄̇_a, ā, b̄): Ē ω̄̇_a = ā + T̃ᵀb̄ − Ṽᵀ(d_o + G_o + M_o ẍ_o⁰), by the explicit LDLᵀ."""
        a_bar, b_bar, xo0 = self._absolute_forces(tau, d_t)
        rhs = a_bar + self.Tbar.T @ b_bar - self.Vbar.T @ (d_o + self.Go + self.Mo @ xo0)
        return ldl_solve(self.Ebar, rhs), a_bar, b_bar

    def joint_accelerations(self, tau, d_t, d_o):
        """q̈ of the true plant: E⁻¹Tᵀ(τ − N q̇ − G − d), d = d_t + Aᵀd_o, with TᵀBᵀ = 0
        removing the internal force. Solved in arm a's absolute link angles, where E = SᵀĒS and
        Tᵀx = Sᵀ(S⁻ᵀx_a + T̃ᵀS⁻ᵀx_b): q̈ = S⁻¹Ē⁻¹(ā + T̃ᵀb̄ − Ṽᵀ(d_o + G_o + M_oẍ_o⁰))."""
        return relative_rates(self._absolute_accelerations(tau, d_t, d_o)[0])

    def accelerations_per_torque(self):
        """∂q̈/∂τ = E⁻¹Tᵀ = S⁻¹Ē⁻¹[S⁻ᵀ, T̃ᵀS⁻ᵀ] (n×2n), sharing Ē's factors with q̈."""
        n = layout.N_JOINTS
        s_inv_t = ca.horzcat(*[absolute_forces(ca.SX.eye(n)[:, j]) for j in range(n)])
        return relative_rates(ldl_solve(self.Ebar, ca.horzcat(s_inv_t, self.Tbar.T @ s_inv_t)))

    def forward_dynamics(self, tau, d_t, d_o):
        """q̈, internal force f and grasp wrenches F (2n: F_a then F_b) of the true plant.

        q̈ from ``joint_accelerations``; then each arm's equation gives its wrench, in absolute
        link angles J̄_iᵀF_i = S⁻ᵀ(τ_i − d_i − G_i − C_i q̇_i − M_i q̈_i): ā − M̄_aω̄̇_a for arm a,
        b̄ − M̄_bT̃ω̄̇_a for arm b (one closed-form solve per arm), and f = P⁺F.
        """
        acc, a_bar, b_bar = self._absolute_accelerations(tau, d_t, d_o)
        grasp_wrench = ca.vertcat(
            self.arms[0].solve_jacobian_transpose_absolute(self.sym.q, a_bar - self.Mbar_a @ acc),
            self.arms[1].solve_jacobian_transpose_absolute(self.sym.qc, b_bar - self.Mbar_b @ (self.Tbar @ acc)))
        f = self.Pplus @ grasp_wrench
        return relative_rates(acc), f, grasp_wrench

    def regressor(self, dqr, ddqr):
        """W with W Θ = H q̈_r + N q̇_r + G (linear in Θ = theta)."""
        return ca.jacobian(self.inverse_dynamics(dqr, ddqr), self.sym.theta)

    def energies(self):
        """Kinetic and potential energy of arms and object (J)."""
        kin, pot = 0, 0
        n = layout.N_JOINTS
        for i, (arm, qi) in enumerate(zip(self.arms, (self.sym.q, self.sym.qc))):
            k, p = arm.energies(qi, self.dqt[i * n:(i + 1) * n], self.gravity)
            kin, pot = kin + k, pot + p
        kin += 0.5 * ca.dot(self.dpose, self.Mo @ self.dpose)
        pot += ca.dot(self.Go, self.pose)
        return kin, pot

    def substitute_closure(self, exprs, wrapped=False):
        """Replace q_c by Ω(q) in a list of expressions: the unwrapped angles (wrapping would
        cost an atan2 per angle), or with ``wrapped`` the wrapped ones (then the unwrapped
        angles' two atan2 are not needed), and arm b's link cosines and sines algebraically."""
        values = self._closure_values_wrapped if wrapped else self._closure_values
        return ca.substitute(exprs, [self._closure_symbols], [values])


def _symmetric(base, products):
    """base + Σ XᵀY over (X, Y) pairs, for a symmetric result: the upper triangle, mirrored."""
    n = base.size1()
    out = ca.SX(n, n)
    for i in range(n):
        for j in range(i, n):
            value = base[i, j]
            for x, y in products:
                value = value + ca.dot(x[:, i], y[:, j])
            out[i, j] = out[j, i] = value
    return out


def ldl_solve(e, rhs):
    """E⁻¹ rhs for a symmetric positive-definite E by an explicit LDLᵀ factorisation (no
    pivoting, no square roots; rhs may have several columns; the factors are built once)."""
    n = e.size1()
    low, u, inv_d = {}, {}, []                 # u_ij = L_ij d_j (i > j)
    for j in range(n):
        d = e[j, j]
        for k in range(j):
            d = d - u[j, k] * low[j, k]
        inv_d.append(1 / d)
        for i in range(j + 1, n):
            value = e[i, j]
            for k in range(j):
                value = value - u[i, k] * low[j, k]
            u[i, j], low[i, j] = value, value * inv_d[j]
    columns = []
    for c in range(rhs.size2()):
        y = []
        for i in range(n):
            value = rhs[i, c]
            for k in range(i):
                value = value - low[i, k] * y[k]
            y.append(value)
        x = [None] * n
        for i in reversed(range(n)):
            value = y[i] * inv_d[i]
            for k in range(i + 1, n):
                value = value - low[k, i] * x[k]
            x[i] = value
        columns.append(ca.vertcat(*x))
    return ca.horzcat(*columns)
