"""The closed chain of two arms and one object: closure, T, A and the model of eq. 16.

Everything is built on the full joint vector q_t = (q, q_c) as symbols and differentiated
in time along q̇_t = T q̇; ``substitute_closure`` then replaces q_c by Ω(q).
Corrections to the paper (README, "Corrections"): ẋ = J_t q̇_t (eq. 5); G = AᵀG_o + G_t
(eq. 16); Ȧ includes the derivative of D⁺, which depends on φ (eq. 7).
"""
from dataclasses import dataclass

import casadi as ca

from . import frames, layout, rigid_object
from .planar_arm import PlanarArm
from .rigid_object import PlanarObject


@dataclass(frozen=True)
class Symbols:
    """The SX inputs shared by all generated functions."""

    q: ca.SX
    qc: ca.SX
    dq: ca.SX
    kin: ca.SX
    theta: ca.SX

    @classmethod
    def create(cls):
        n = layout.N_JOINTS
        return cls(ca.SX.sym("q", n), ca.SX.sym("qc", n), ca.SX.sym("dq", n),
                   ca.SX.sym("kin", len(layout.KIN_NAMES)), ca.SX.sym("theta", len(layout.THETA_NAMES)))


def _arm(sym, arm):
    k = lambda key: sym.kin[layout.index(layout.KIN_NAMES, f"{arm}.{key}")]
    n = layout.N_JOINTS
    start = layout.index(layout.THETA_NAMES, f"{arm}.link1.m")
    return (PlanarArm(base=ca.vertcat(k("base_x"), k("base_y"), k("base_theta")),
                      lengths=ca.vertcat(*[k(f"length{i + 1}") for i in range(n)]),
                      inertial=sym.theta[start:start + 3 * n], elbow=k("elbow")),
            ca.vertcat(k("grasp_x"), k("grasp_y"), k("grasp_angle")))


class ClosedChain:
    """Symbolic closed-chain model; attributes are SX expressions of ``Symbols``."""

    def __init__(self, sym):
        self.sym = sym
        n = layout.N_JOINTS
        (arm_a, grasp_a), (arm_b, grasp_b) = _arm(sym, "a"), _arm(sym, "b")
        self.arms, self.grasps = (arm_a, arm_b), (grasp_a, grasp_b)
        self.gravity = sym.kin[0:2]
        self.object = PlanarObject(sym.theta[-2], sym.theta[-1])
        q, qc, dq = sym.q, sym.qc, sym.dq
        self.qt = ca.vertcat(q, qc)

        # object pose from arm a, and the closure q_c = Ω(q)
        self.ee = (arm_a.end_effector(q), arm_b.end_effector(qc))
        self.pose = frames.compose(self.ee[0], frames.inverse(grasp_a))
        target_b = frames.compose(self.pose, grasp_b)
        self.omega, self._omega_unwrapped, self.reach = arm_b.inverse_kinematics(target_b)
        residual = self.ee[1] - target_b
        self.closure_residual = ca.vertcat(residual[0:2], frames.wrap(residual[2]))
        # the same without wrapping the angle: with the unwrapped Ω it is 0 up to rounding, and
        # it costs no trigonometry (the plant's per-tick closure check)
        self.closure_residual_raw = residual
        phi = self.pose[2]

        # velocity maps
        self.jac = (arm_a.jacobian(q), arm_b.jacobian(qc))
        self.D = tuple(rigid_object.grasp_matrix(phi, g) for g in self.grasps)
        d_inv = tuple(rigid_object.grasp_matrix_inverse(phi, g) for g in self.grasps)
        t1 = ca.solve(self.jac[1], self.D[1] @ d_inv[0] @ self.jac[0])
        self.T = ca.vertcat(ca.SX.eye(n), t1)
        self.dqt = self.T @ dq
        self.Jt = ca.diagcat(*self.jac)
        self.Dplus = rigid_object.generalized_inverse(phi, self.grasps)
        self.P = rigid_object.internal_basis(phi, self.grasps)
        self.Pplus = rigid_object.internal_projector(phi, self.grasps)
        self.A = self.Dplus @ self.Jt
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
        self.Bt = self.Jt.T @ self.P
        self.E = self.T.T @ self.H

    def ddt(self, expr):
        """Time derivative of an expression of q_t along q̇_t = T q̇."""
        return ca.jtimes(expr, self.qt, self.dqt)

    def n_times(self, w):
        """N(q, q̇) w for an n-vector w, by directional derivatives (no 2n×n matrix):
        N w = M̄ Ṫ w + C_t T w + AᵀM_o Ȧ T w, with the Christoffel product
        C_t u = ½[∂(M_t u)/∂q_t q̇_t + ∂(M_t q̇_t)/∂q_t u − ∇_{q_t}(q̇_tᵀ M_t u)], u = T w."""
        n2 = self.qt.numel()
        a, b = ca.SX.sym("a", w.numel()), ca.SX.sym("b", n2)   # placeholders held fixed
        c, e = ca.SX.sym("c", n2), ca.SX.sym("e", n2)
        tdot_w = ca.substitute(ca.jtimes(self.T @ a, self.qt, self.dqt), a, w)
        u = self.T @ w
        christoffel = 0.5 * (ca.jtimes(self.Mt @ b, self.qt, c) + ca.jtimes(self.Mt @ c, self.qt, b)
                             - ca.gradient(ca.dot(c, self.Mt @ b), self.qt))
        christoffel = ca.substitute(christoffel, ca.vertcat(b, c), ca.vertcat(u, self.dqt))
        adot_u = ca.substitute(ca.jtimes(self.A @ e, self.qt, self.dqt), e, u)
        return self.Mbar @ tdot_w + christoffel + self.A.T @ self.Mo @ adot_u

    def object_acceleration(self, ddq):
        """ẍ_o = A T q̈ + (Ȧ T + A Ṫ) q̇ (eq. 14)."""
        return self.A @ (self.T @ ddq + self.Tdot @ self.sym.dq) + self.Adot @ self.dqt

    def forward_dynamics(self, tau, d_t, d_o):
        """q̈, internal force f and grasp wrenches F (2n: F_a then F_b) of the true plant.

        Uses TᵀBᵀ = 0: q̈ = E⁻¹Tᵀ r with r = τ − N q̇ − G − d and d = d_t + Aᵀd_o;
        then Bᵀf = r − H q̈ gives f = P⁺ J_t⁻ᵀ (r − H q̈) with one n×n solve per arm.
        """
        n = layout.N_JOINTS
        rhs = self.applied(tau, d_t, d_o) - self.n_times(self.sym.dq)
        ddq = ca.solve(self.E, self.T.T @ rhs)
        rest = rhs - self.H @ ddq
        wrench = ca.vertcat(*[ca.solve(self.jac[i].T, rest[i * n:(i + 1) * n]) for i in range(2)])
        f = self.Pplus @ wrench
        f_object = self.Mo @ self.object_acceleration(ddq) + self.Go + d_o
        grasp_wrench = self.Dplus.T @ f_object + self.P @ f
        return ddq, f, grasp_wrench

    def applied(self, tau, d_t, d_o):
        """τ − G − d with d = d_t + Aᵀd_o: every generalised force but inertia (2n)."""
        return tau - self.G - d_t - self.A.T @ d_o

    def joint_accelerations(self, tau, d_t, d_o):
        """q̈ alone (the RK4 stages' right-hand side): E⁻¹Tᵀ(τ − N q̇ − G − d)."""
        return ca.solve(self.E, self.T.T @ (self.applied(tau, d_t, d_o) - self.n_times(self.sym.dq)))

    def regressor(self, dqr, ddqr):
        """W with W Θ = H q̈_r + N q̇_r + G (linear in Θ = theta)."""
        return ca.jacobian(self.H @ ddqr + self.n_times(dqr) + self.G, self.sym.theta)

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

    def substitute_closure(self, exprs):
        """Replace q_c by Ω(q) in a list of expressions (the unwrapped angles: only their
        sines and cosines enter, and wrapping would cost two atan2 and two sincos)."""
        return ca.substitute(exprs, [self.sym.qc], [self._omega_unwrapped])
