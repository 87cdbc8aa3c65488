"""A planar serial arm of revolute joints: kinematics and Lagrangian dynamics on SX.

Inertial parameters enter linearly, as the regressor needs: per link ``m`` (kg),
``mc`` = m·com (kg m) and ``I`` = inertia about the joint (kg m²).
"""
from dataclasses import dataclass

import casadi as ca

from . import frames, trig


@dataclass(frozen=True)
class PlanarArm:
    """Symbolic description of one planar arm.

    base : SX (3,)  pose of the first joint (x, y, θ), m and rad
    lengths : SX (n,)  joint-to-joint lengths, m
    inertial : SX (3n,)  per link [m, m·c, I_joint]
    elbow : SX scalar  inverse-kinematics branch: sign of sin(q2)
    calculus : trig.Plain or trig.AngleTrig  how link-angle cosines/sines are formed and
        differentiated (AngleTrig: carried as symbols, substituted after derivation)
    """

    base: ca.SX
    lengths: ca.SX
    inertial: ca.SX
    elbow: ca.SX
    calculus: trig.Plain = trig.PLAIN

    @property
    def n(self):
        return self.lengths.numel()

    def link_angles(self, q):
        """Absolute angles θ + q1 + … + qk of the links (rad)."""
        return self.base[2] + ca.cumsum(q)

    def _links(self, q):
        """(joint position, cos, sin of the absolute angle) of every link; tip; tip angle."""
        p, angles = self.base[0:2], self.link_angles(q)
        out = []
        for k in range(self.n):
            c, s = self.calculus.cos_sin(k, angles[k])
            out.append((p, c, s))
            p = p + self.lengths[k] * ca.vertcat(c, s)
        return out, p, angles[self.n - 1]

    def end_effector(self, q):
        """End-effector pose (x, y, angle) at the tip of the last link."""
        _, p, a = self._links(q)
        return ca.vertcat(p, a)

    def jacobian(self, q):
        """Geometric Jacobian of the end effector, rows (vx, vy, ω)."""
        return self.calculus.jacobian(self.end_effector(q), q)

    def energies(self, q, dq, gravity):
        """Kinetic and potential energy (J), linear in the inertial parameters."""
        links, _, _ = self._links(q)
        kinetic, potential = 0, 0
        for k, (p, c, s) in enumerate(links):
            m, mc, inertia = self.inertial[3 * k], self.inertial[3 * k + 1], self.inertial[3 * k + 2]
            v = self.calculus.jtimes(p, q, dq)
            w = ca.sum1(dq[0:k + 1])
            axis = ca.vertcat(c, s)
            normal = ca.vertcat(-s, c)
            kinetic += 0.5 * m * ca.dot(v, v) + mc * w * ca.dot(v, normal) + 0.5 * inertia * w ** 2
            potential -= m * ca.dot(gravity, p) + mc * ca.dot(gravity, axis)
        return kinetic, potential

    def dynamics(self, q, dq, gravity):
        """M (n×n), C (n×n, Christoffel form: Ṁ − 2C skew) and G (n) of the arm."""
        v = ca.SX.sym("v", self.n)  # q̇ may be an expression (arm b: q̇_c = T₁q̇)
        kinetic, potential = self.energies(q, v, gravity)
        mass = ca.hessian(kinetic, v)[0]
        mass_dot = self.calculus.jtimes(mass, q, v)
        y = self.calculus.jacobian(mass @ v, q)
        coriolis = ca.substitute(0.5 * (mass_dot + y - y.T), v, dq)
        grav = self.calculus.gradient(potential, q)
        return mass, coriolis, grav

    def coriolis(self, q, dq, gravity):
        """C(q, q̇) q̇ from the kinetic energy: d/dt(∂K/∂q̇) at q̈ = 0 minus ∂K/∂q (no M, no Ṁ)."""
        v = ca.SX.sym("v", self.n)
        kinetic, _ = self.energies(q, v, gravity)
        momentum = ca.gradient(kinetic, v)
        d = self.calculus
        return ca.substitute(d.jtimes(momentum, q, v) - d.gradient(kinetic, q), v, dq)

    def christoffel(self, q, dq, w, gravity):
        """C(q, q̇) w (Christoffel form) from the kinetic energy, without forming M or Ṁ:
        ½[∂(M w)/∂q q̇ + ∂(M q̇)/∂q w − ∇_q(q̇ᵀM w)], with M v = ∂K/∂v."""
        v, a, b = (ca.SX.sym(s, self.n) for s in ("v", "a", "b"))   # a ← w, b ← q̇ held fixed
        kinetic, _ = self.energies(q, v, gravity)
        momentum = ca.gradient(kinetic, v)
        m_a, m_b = ca.substitute(momentum, v, a), ca.substitute(momentum, v, b)
        d = self.calculus
        product = 0.5 * (d.jtimes(m_a, q, b) + d.jtimes(m_b, q, a) - d.gradient(ca.dot(b, m_a), q))
        return ca.substitute(product, ca.vertcat(a, b), ca.vertcat(w, dq))

    def inverse_kinematics(self, pose):
        """Joint angles putting the end effector at ``pose`` (3-link closed form).

        Returns an ``InverseKinematics``: q with q1, q3 wrapped to (−π, π]; the same angles
        unwrapped; reach = 1 − cos²(q2), positive where the pose is reachable off the elbow
        singularity; and the cosines and sines of the absolute link angles, algebraically
        (no atan2, no sin/cos of the solution).
        """
        if self.n != 3:
            raise NotImplementedError("closed-form inverse kinematics is for 3-link arms")
        l1, l2, l3 = self.lengths[0], self.lengths[1], self.lengths[2]
        c3, s3 = ca.cos(pose[2]), ca.sin(pose[2])
        wrist = pose[0:2] - l3 * ca.vertcat(c3, s3)
        w = frames.rot(self.base[2]).T @ (wrist - self.base[0:2])
        ww = ca.dot(w, w)
        c2 = (ww - l1 ** 2 - l2 ** 2) / (2 * l1 * l2)
        reach = 1 - c2 ** 2
        s2 = self.elbow * ca.sqrt(reach)
        q2 = ca.atan2(s2, c2)
        q1 = ca.atan2(w[1], w[0]) - ca.atan2(l2 * s2, l1 + l2 * c2)
        q3 = pose[2] - self.base[2] - q1 - q2
        wrapped = ca.vertcat(frames.wrap(q1), q2, frames.wrap(pose[2] - self.base[2] - frames.wrap(q1) - q2))
        # cos, sin of q1 = atan2(w) − atan2(l2 s2, l1 + l2 c2), both vectors of length |w|
        k1, k2 = l1 + l2 * c2, l2 * s2
        cq1, sq1 = (w[0] * k1 + w[1] * k2) / ww, (w[1] * k1 - w[0] * k2) / ww
        cb, sb = ca.cos(self.base[2]), ca.sin(self.base[2])
        ca1, sa1 = cb * cq1 - sb * sq1, sb * cq1 + cb * sq1
        ca2, sa2 = ca1 * c2 - sa1 * s2, sa1 * c2 + ca1 * s2
        return InverseKinematics(wrapped, ca.vertcat(q1, q2, q3), reach,
                                 ca.vertcat(ca1, ca2, c3), ca.vertcat(sa1, sa2, s3))


@dataclass(frozen=True)
class InverseKinematics:
    """Closed-form solution: q (wrapped), q_unwrapped, reach, and the cosines and sines of
    the absolute link angles."""

    q: ca.SX
    q_unwrapped: ca.SX
    reach: ca.SX
    cos: ca.SX
    sin: ca.SX
