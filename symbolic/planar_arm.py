"""A planar serial arm of revolute joints: kinematics and Lagrangian dynamics on SX.

Inertial parameters enter linearly, as the regressor needs: per link ``m`` (kg),
``mc`` = m·com (kg m) and ``I`` = inertia about the joint (kg m²).
"""
from dataclasses import dataclass

import casadi as ca

from . import frames


@dataclass(frozen=True)
class PlanarArm:
    """Symbolic description of one planar arm.

    base : SX (3,)  pose of the first joint (x, y, θ), m and rad
    lengths : SX (n,)  joint-to-joint lengths, m
    inertial : SX (3n,)  per link [m, m·c, I_joint]
    elbow : SX scalar  inverse-kinematics branch: sign of sin(q2)
    """

    base: ca.SX
    lengths: ca.SX
    inertial: ca.SX
    elbow: ca.SX

    @property
    def n(self):
        return self.lengths.numel()

    def _links(self, q):
        """Yield (joint position, absolute angle) of every link."""
        p, a = self.base[0:2], self.base[2]
        out = []
        for k in range(self.n):
            a = a + q[k]
            out.append((p, a))
            p = p + self.lengths[k] * ca.vertcat(ca.cos(a), ca.sin(a))
        return out, p, a

    def end_effector(self, q):
        """End-effector pose (x, y, angle) at the tip of the last link."""
        _, p, a = self._links(q)
        return ca.vertcat(p, a)

    def jacobian(self, q):
        """Geometric Jacobian of the end effector, rows (vx, vy, ω)."""
        return ca.jacobian(self.end_effector(q), q)

    def energies(self, q, dq, gravity):
        """Kinetic and potential energy (J), linear in the inertial parameters."""
        links, _, _ = self._links(q)
        kinetic, potential = 0, 0
        for k, (p, a) in enumerate(links):
            m, mc, inertia = self.inertial[3 * k], self.inertial[3 * k + 1], self.inertial[3 * k + 2]
            v = ca.jtimes(p, q, dq)
            w = ca.sum1(dq[0:k + 1])
            axis = ca.vertcat(ca.cos(a), ca.sin(a))
            normal = ca.vertcat(-ca.sin(a), ca.cos(a))
            kinetic += 0.5 * m * ca.dot(v, v) + mc * w * ca.dot(v, normal) + 0.5 * inertia * w ** 2
            potential -= m * ca.dot(gravity, p) + mc * ca.dot(gravity, axis)
        return kinetic, potential

    def dynamics(self, q, dq, gravity):
        """M (n×n), C (n×n, Christoffel form: Ṁ − 2C skew) and G (n) of the arm."""
        v = ca.SX.sym("v", self.n)  # q̇ may be an expression (arm b: q̇_c = T₁q̇)
        kinetic, potential = self.energies(q, v, gravity)
        mass = ca.hessian(kinetic, v)[0]
        mass_dot = ca.jtimes(mass, q, v)
        y = ca.jacobian(mass @ v, q)
        coriolis = ca.substitute(0.5 * (mass_dot + y - y.T), v, dq)
        grav = ca.gradient(potential, q)
        return mass, coriolis, grav

    def coriolis(self, q, dq, gravity):
        """C(q, q̇) q̇ from the kinetic energy: d/dt(∂K/∂q̇) at q̈ = 0 minus ∂K/∂q (no M, no Ṁ)."""
        v = ca.SX.sym("v", self.n)
        kinetic, _ = self.energies(q, v, gravity)
        momentum = ca.gradient(kinetic, v)
        return ca.substitute(ca.jtimes(momentum, q, v) - ca.gradient(kinetic, q), v, dq)

    def christoffel(self, q, dq, w, gravity):
        """C(q, q̇) w (Christoffel form) from the kinetic energy, without forming M or Ṁ:
        ½[∂(M w)/∂q q̇ + ∂(M q̇)/∂q w − ∇_q(q̇ᵀM w)], with M v = ∂K/∂v."""
        v, a, b = (ca.SX.sym(s, self.n) for s in ("v", "a", "b"))   # a ← w, b ← q̇ held fixed
        kinetic, _ = self.energies(q, v, gravity)
        momentum = ca.gradient(kinetic, v)
        m_a, m_b = ca.substitute(momentum, v, a), ca.substitute(momentum, v, b)
        product = 0.5 * (ca.jtimes(m_a, q, b) + ca.jtimes(m_b, q, a) - ca.gradient(ca.dot(b, m_a), q))
        return ca.substitute(product, ca.vertcat(a, b), ca.vertcat(w, dq))

    def inverse_kinematics(self, pose):
        """Joint angles putting the end effector at ``pose`` (3-link closed form).

        Returns (q, q_unwrapped, reach): q with q1, q3 wrapped to (−π, π]; the same angles
        unwrapped (cheaper where only their sines and cosines matter); reach = 1 − cos²(q2),
        positive where the pose is reachable off the elbow singularity.
        """
        if self.n != 3:
            raise NotImplementedError("closed-form inverse kinematics is for 3-link arms")
        l1, l2, l3 = self.lengths[0], self.lengths[1], self.lengths[2]
        wrist = pose[0:2] - l3 * ca.vertcat(ca.cos(pose[2]), ca.sin(pose[2]))
        w = frames.rot(self.base[2]).T @ (wrist - self.base[0:2])
        c2 = (ca.dot(w, w) - l1 ** 2 - l2 ** 2) / (2 * l1 * l2)
        reach = 1 - c2 ** 2
        s2 = self.elbow * ca.sqrt(reach)
        q2 = ca.atan2(s2, c2)
        q1 = ca.atan2(w[1], w[0]) - ca.atan2(l2 * s2, l1 + l2 * c2)
        q3 = pose[2] - self.base[2] - q1 - q2
        wrapped = ca.vertcat(frames.wrap(q1), q2, frames.wrap(pose[2] - self.base[2] - frames.wrap(q1) - q2))
        return wrapped, ca.vertcat(q1, q2, q3), reach
