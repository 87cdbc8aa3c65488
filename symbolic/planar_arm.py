"""A planar serial arm of revolute joints: kinematics and Lagrangian dynamics on SX.

Inertial parameters enter linearly, as the regressor needs: per link ``m`` (kg),
``mc`` = m·com (kg m) and ``I`` = inertia about the joint (kg m²).

The dynamics are in closed form, not by differentiating the energies: in the absolute link
angles α_k (rates ω̄ = S q̇, S lower-triangular ones) the kinetic energy is ½ω̄ᵀM̄ω̄ with
M̄_ij = β_ij cos(α_i − α_j), so M = SᵀM̄S, C w = SᵀC̄(ω̄) S w with C̄_ij = β_ij sin(α_i − α_j) ω̄_j,
and G = Sᵀḡ (``_absolute``); the Jacobian is J = J̄S with J̄'s columns l_k n_k, solved by
Cramer's rule. ``energies`` stays the definition (tests/test_planar_speed.py checks the closed
forms against its automatic derivatives).
"""
from dataclasses import dataclass

import casadi as ca

from . import frames, trig

__all__ = ["PlanarArm", "InverseKinematics", "absolute_forces", "relative_rates", "suffix_sums", "times_s"]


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
        """Geometric Jacobian of the end effector, rows (vx, vy, ω): column j is
        Σ_{k≥j} l_k n_k over 1, n_k = (−sin, cos) of link k's absolute angle."""
        links, _, _ = self._links(q)
        moments = [self.lengths[k] * ca.vertcat(-s, c) for k, (_, c, s) in enumerate(links)]
        columns = _suffix_sums(moments)
        return ca.horzcat(*[ca.vertcat(col, 1) for col in columns])

    def jacobian_rate_absolute(self, q, omega, wbar):
        """J̄̇ w̄ = (−Σ_k l_k ω̄_k w̄_k u_k, 0) for absolute link rates ω̄ (ṅ_k = −ω̄_k u_k, u_k the
        (cos, sin) of link k's absolute angle)."""
        links, _, _ = self._links(q)
        acc = 0
        for k, (_, c, s) in enumerate(links):
            acc = acc - self.lengths[k] * (omega[k] * wbar[k]) * ca.vertcat(c, s)
        return ca.vertcat(acc, 0)

    def jacobian_rate(self, q, dq, w):
        """J̇(q, q̇) w in closed form: J = J̄S, so J̇w = J̄̇ (S w) with ω̄ = S q̇."""
        return self.jacobian_rate_absolute(q, ca.cumsum(dq), ca.cumsum(w))

    def jacobian_absolute(self, q):
        """J̄ with J = J̄S (ω̄ = S q̇ the absolute link rates): column k is (l_k n_k, δ_kn)."""
        links, _, _ = self._links(q)
        jac = ca.SX(3, self.n)
        for k, (_, c, s) in enumerate(links):
            jac[0, k], jac[1, k] = -self.lengths[k] * s, self.lengths[k] * c
        jac[2, self.n - 1] = 1
        return jac

    def solve_jacobian_absolute(self, q, rhs):
        """J̄⁻¹ rhs (rhs: 3 rows, any columns), the absolute link rates, in closed form for 3
        links: ω̄₃ = y₃ and [l₁n₁ l₂n₂][ω̄₁; ω̄₂] = y_xy − l₃y₃n₃ =: r by Cramer's rule
        (determinant l₁l₂ sin q₂)."""
        (_, c1, s1), (_, c2, s2), (_, c3, s3) = self._three_links(q)
        l1, l2, l3 = self.lengths[0], self.lengths[1], self.lengths[2]
        inv_sin_q2 = 1 / self.sin_q2(q)
        k1, k2 = inv_sin_q2 / l1, inv_sin_q2 / l2
        columns = []
        for j in range(rhs.size2()):
            y = rhs[:, j]
            rx, ry = y[0] + l3 * y[2] * s3, y[1] - l3 * y[2] * c3
            columns.append(ca.vertcat((rx * c2 + ry * s2) * k1, -(rx * c1 + ry * s1) * k2, y[2]))
        return ca.horzcat(*columns)

    def solve_jacobian(self, q, rhs):
        """J⁻¹ rhs = S⁻¹J̄⁻¹ rhs (``solve_jacobian_absolute``, then differences)."""
        return relative_rates(self.solve_jacobian_absolute(q, rhs))

    def solve_jacobian_transpose_absolute(self, q, z):
        """F with J̄ᵀF = z (z: 3-vector, absolute generalised forces) in closed form for 3 links:
        l₁n₁·F_xy = z₁, l₂n₂·F_xy = z₂ (a 2×2 solve) and F₃ = z₃ − l₃n₃·F_xy."""
        (_, c1, s1), (_, c2, s2), (_, c3, s3) = self._three_links(q)
        l1, l2, l3 = self.lengths[0], self.lengths[1], self.lengths[2]
        inv_sin_q2 = 1 / self.sin_q2(q)
        z1, z2 = z[0] / l1, z[1] / l2
        # [−s₁ c₁; −s₂ c₂] F_xy = (z₁, z₂), determinant sin q₂
        fx, fy = (z1 * c2 - z2 * c1) * inv_sin_q2, (z1 * s2 - z2 * s1) * inv_sin_q2
        return ca.vertcat(fx, fy, z[2] - l3 * (c3 * fy - s3 * fx))

    def solve_jacobian_transpose(self, q, rhs):
        """J⁻ᵀ rhs (rhs: 3-vector): J̄ᵀF = S⁻ᵀ rhs (``solve_jacobian_transpose_absolute``)."""
        return self.solve_jacobian_transpose_absolute(q, absolute_forces(rhs))

    def sin_q2(self, q):
        """sin q₂ = sin(α₂ − α₁) from the links' cosines and sines; det J = det J̄ = l₁l₂ sin q₂."""
        (_, c1, s1), (_, c2, s2), _ = self._three_links(q)
        return s2 * c1 - s1 * c2

    def _three_links(self, q):
        if self.n != 3:
            raise NotImplementedError("closed-form Jacobian solves are for 3-link arms")
        return self._links(q)[0]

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

    def _absolute(self, q):
        """(β, γ, cos, sin) of the Lagrangian in absolute link angles α (ω̄ = S q̇):
        M̄_ij = β_ij cos(α_i − α_j), β_ii = I_i + l_i² m_{>i}, β_ij = l_i γ_j (i < j),
        γ_i = mc_i + l_i m_{>i} (m_{>i}: the mass of the links beyond i); the potential's
        gradient is ḡ_i = −γ_i g·n_i. β is returned as a dict over i ≤ j."""
        links, _, _ = self._links(q)
        n = self.n
        m = [self.inertial[3 * k] for k in range(n)]
        tail = [sum(m[k + 1:], ca.SX(0)) for k in range(n)]
        gamma = [self.inertial[3 * k + 1] + self.lengths[k] * tail[k] for k in range(n)]
        beta = {}
        for i in range(n):
            beta[i, i] = self.inertial[3 * i + 2] + self.lengths[i] ** 2 * tail[i]
            for j in range(i + 1, n):
                beta[i, j] = self.lengths[i] * gamma[j]
        return beta, gamma, [c for _, c, _ in links], [s for _, _, s in links]

    def _pair_trig(self, c, s):
        """cos(α_i − α_j), sin(α_i − α_j) for i < j, by the angle-difference formulas."""
        n = self.n
        cos = {(i, j): c[i] * c[j] + s[i] * s[j] for i in range(n) for j in range(i + 1, n)}
        sin = {(i, j): s[i] * c[j] - c[i] * s[j] for i in range(n) for j in range(i + 1, n)}
        return cos, sin

    def mass_matrix_absolute(self, q):
        """M̄ (n×n, symmetric by construction), M̄_ij = β_ij cos(α_i − α_j): the kinetic
        energy is ½ ω̄ᵀM̄ω̄ in the absolute link rates ω̄ = S q̇."""
        beta, _, c, s = self._absolute(q)
        cos, _ = self._pair_trig(c, s)
        n = self.n
        bar = ca.SX(n, n)
        for i in range(n):
            bar[i, i] = beta[i, i]
            for j in range(i + 1, n):
                bar[i, j] = bar[j, i] = beta[i, j] * cos[i, j]
        return bar

    def mass_matrix(self, q):
        """M = SᵀM̄S (n×n, symmetric by construction), M̄_ij = β_ij cos(α_i − α_j)."""
        n = self.n
        bar = self.mass_matrix_absolute(q)
        rows = _suffix_sums([bar[i, :] for i in range(n)])             # SᵀM̄, row by row
        full = ca.vertcat(*rows)
        cols = _suffix_sums([full[:, j] for j in range(n)])           # (SᵀM̄)S, column by column
        mass = ca.SX(n, n)
        for i in range(n):
            for j in range(i, n):
                mass[i, j] = mass[j, i] = cols[j][i]
        return mass

    def christoffel_absolute(self, q, omega, wbar):
        """C̄(ω̄) w̄ = [Σ_j β_ij sin(α_i − α_j) ω̄_j w̄_j], the Christoffel product in absolute link
        rates (C w = Sᵀ C̄(S q̇) S w)."""
        beta, _, c, s = self._absolute(q)
        _, sin = self._pair_trig(c, s)
        return self._sin_beta(beta, sin, [omega[j] * wbar[j] for j in range(self.n)])

    def christoffel(self, q, dq, w, gravity=None):
        """C(q, q̇) w in the Christoffel form (Ṁ − 2C skew): Sᵀ[Σ_j β_ij sin(α_i − α_j) ω̄_j w̄_j]
        with ω̄ = S q̇, w̄ = S w (the absolute-angle Christoffel symbols, which S carries over)."""
        beta, _, c, s = self._absolute(q)
        _, sin = self._pair_trig(c, s)
        wq, ww = ca.cumsum(dq), ca.cumsum(w)
        prod = [wq[j] * ww[j] for j in range(self.n)]
        return self._apply_sin_beta(beta, sin, prod)

    def coriolis_absolute(self, q, omega):
        """c̄ with Cq̇ = Sᵀc̄: c̄_i = Σ_j β_ij sin(α_i − α_j) ω̄_j², ω̄ the absolute link rates."""
        beta, _, c, s = self._absolute(q)
        _, sin = self._pair_trig(c, s)
        return self._sin_beta(beta, sin, [omega[j] ** 2 for j in range(self.n)])

    def _apply_sin_beta(self, beta, sin, x):
        """Sᵀ y with y_i = Σ_{j≠i} β_ij sin(α_i − α_j) x_j (sin antisymmetric)."""
        return suffix_sums(self._sin_beta(beta, sin, x))

    def _sin_beta(self, beta, sin, x):
        """y_i = Σ_{j≠i} β_ij sin(α_i − α_j) x_j (sin antisymmetric)."""
        n = self.n
        y = []
        for i in range(n):
            acc = 0
            for j in range(n):
                if j > i:
                    acc = acc + beta[i, j] * sin[i, j] * x[j]
                elif j < i:
                    acc = acc - beta[j, i] * sin[j, i] * x[j]
            y.append(acc)
        return ca.vertcat(*y)

    def gravity_absolute(self, q, gravity):
        """ḡ with G = Sᵀḡ: ḡ_i = −γ_i g·n_i, the potential's gradient in the absolute angles."""
        _, gamma, c, s = self._absolute(q)
        return ca.vertcat(*[-gamma[i] * (gravity[1] * c[i] - gravity[0] * s[i]) for i in range(self.n)])

    def gravity(self, q, gravity):
        """G = Sᵀḡ, ḡ_i = −γ_i g·n_i, the gradient of the potential energy."""
        return suffix_sums(self.gravity_absolute(q, gravity))

    def dynamics(self, q, dq, gravity):
        """M (n×n), C (n×n, Christoffel form: Ṁ − 2C skew) and G (n) of the arm, in closed
        form: C = SᵀC̄S with C̄_ij = β_ij sin(α_i − α_j) ω̄_j."""
        beta, _, c, s = self._absolute(q)
        _, sin = self._pair_trig(c, s)
        n = self.n
        wq = ca.cumsum(dq)
        bar = ca.SX(n, n)
        for i in range(n):
            for j in range(n):
                if j > i:
                    bar[i, j] = beta[i, j] * sin[i, j] * wq[j]
                elif j < i:
                    bar[i, j] = -beta[j, i] * sin[j, i] * wq[j]
        rows = ca.vertcat(*_suffix_sums([bar[i, :] for i in range(n)]))
        coriolis = ca.horzcat(*_suffix_sums([rows[:, j] for j in range(n)]))
        return self.mass_matrix(q), coriolis, self.gravity(q, gravity)

    def tip_cos_sin(self, q):
        """(cos, sin) of the last link's absolute angle (the end effector's), as the kinematics use."""
        links, _, _ = self._links(q)
        return links[-1][1], links[-1][2]

    def inverse_kinematics(self, pose, cs=None):
        """Joint angles putting the end effector at ``pose`` (3-link closed form).

        Returns an ``InverseKinematics``: q with q1, q3 wrapped to (−π, π]; the same angles
        unwrapped; reach = 1 − cos²(q2), positive where the pose is reachable off the elbow
        singularity; and the cosines and sines of the absolute link angles, algebraically
        (no atan2, no sin/cos of the solution). ``cs``: (cos, sin) of pose[2] where the caller
        has them.
        """
        if self.n != 3:
            raise NotImplementedError("closed-form inverse kinematics is for 3-link arms")
        l1, l2, l3 = self.lengths[0], self.lengths[1], self.lengths[2]
        c3, s3 = frames.cos_sin(pose[2] if cs is None else cs)
        wrist = pose[0:2] - l3 * ca.vertcat(c3, s3)
        v = wrist - self.base[0:2]                      # the wrist from the first joint, world axes
        ww = ca.dot(v, v)
        c2 = (ww - l1 ** 2 - l2 ** 2) / (2 * l1 * l2)
        reach = 1 - c2 ** 2
        s2 = self.elbow * ca.sqrt(reach)
        k1, k2 = l1 + l2 * c2, l2 * s2
        # the unwrapped angles (only kernels that output them build these atan2): q1 = α₁ − θ_base
        # with α₁ = atan2(v) − atan2(k2, k1), the base angle subtracted after the atan2 rather
        # than the wrist rotated into the base frame first (no sin/cos of a constant angle; the
        # same bits where θ_base = 0, and q1 may lie θ_base beyond (−2π, 2π): it is unwrapped)
        q2 = ca.atan2(s2, c2)
        q1 = ca.atan2(v[1], v[0]) - self.base[2] - ca.atan2(k2, k1)
        q3 = pose[2] - self.base[2] - q1 - q2
        # cos, sin of the absolute angle α₁ = atan2(v) − atan2(k2, k1) (v and (k1, k2) both of
        # length |v|): no rotation into the base frame, no sin/cos of the base angle
        inv_ww = 1 / ww
        ca1, sa1 = (v[0] * k1 + v[1] * k2) * inv_ww, (v[1] * k1 - v[0] * k2) * inv_ww
        ca2, sa2 = ca1 * c2 - sa1 * s2, sa1 * c2 + ca1 * s2
        # q1 = α₁ − θ_base, q3 = α₃ − α₂ wrapped to (−π, π] from their cosines and sines
        cq1, sq1 = frames.angle_difference((ca1, sa1), frames.cos_sin(self.base[2]))
        cq3, sq3 = frames.angle_difference((c3, s3), (ca2, sa2))
        wrapped = ca.vertcat(ca.atan2(sq1, cq1), q2, ca.atan2(sq3, cq3))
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


def _suffix_sums(items):
    """[Σ_{k≥0} x_k, Σ_{k≥1} x_k, …]: Sᵀ applied to a list (S lower-triangular ones)."""
    out, acc = [], None
    for x in reversed(items):
        acc = x if acc is None else acc + x
        out.append(acc)
    return out[::-1]


def absolute_forces(tau):
    """S⁻ᵀτ: generalised forces of the relative joints as forces of the absolute link angles
    (τ_k − τ_{k+1}, the last one as is)."""
    n = tau.numel()
    return ca.vertcat(*[tau[k] - tau[k + 1] for k in range(n - 1)], tau[n - 1])


def relative_rates(omega):
    """S⁻¹ω̄ row by row: relative joint rates (or accelerations) from absolute link ones
    (ω̄₁, ω̄₂ − ω̄₁, …); ``omega`` may have several columns."""
    rows = [omega[k, :] for k in range(omega.size1())]
    return ca.vertcat(rows[0], *[rows[k] - rows[k - 1] for k in range(1, len(rows))])


def times_s(matrix):
    """M S (S lower-triangular ones): column j of the result is Σ_{k≥j} M[:, k]."""
    return ca.horzcat(*_suffix_sums([matrix[:, j] for j in range(matrix.size2())]))


def suffix_sums(vector):
    """Sᵀx for a column vector x: (Σ_{k≥0} x_k, Σ_{k≥1} x_k, …)."""
    return ca.vertcat(*_suffix_sums(ca.vertsplit(vector)))
