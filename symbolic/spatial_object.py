"""The spatial rigid object: Newton–Euler terms, grasp maps D_i, D⁺, P and P⁺ on CasADi SX.

Conventions (docs/conventions.md): the object's twist is ẋ_o = (v, ω), v the velocity of the object
frame's origin (where the grasps and the path are given; its centre of mass sits at c in that
frame), world axes; r_i = R_o g_i is the world vector from the frame's origin to grasp i. The grasp
maps D_i = [[I, −[r_i]×], [0, I]] give the grasp frame's twist ẋ_i = D_i ẋ_o, and D_iᵀF_i is the
wrench F_i moved to the frame's origin.

Choices (docs/redundancy.md), N = 2..4 arms, tags a, b, ...:
- D⁺ = (1/N) [D_a⁻¹, …, D_N⁻¹]: each arm carries an equal share of the object's wrench (a left
  inverse of D = [D_a; …; D_N], not the Moore–Penrose one, which would mix units of m and rad).
- Internal wrenches: u_i = R̃ᵀD_iᵀF_i is arm i's wrench at the frame's origin in object axes
  (R̃ = blockdiag(R_o, R_o)) and channel j = 2..N is f_j = ū − u_j, ū = (1/N) Σ u_i (how much arm
  j falls short of the equal share). P (6N × 6(N−1)) has column block j = +D_a⁻ᵀR̃ in arm a's rows
  and −D_j⁻ᵀR̃ in arm j's; f = P⁺F (P⁺P = I, P⁺D⁺ᵀ = 0). For N = 2, P = [D_a⁻ᵀR̃; −D_b⁻ᵀR̃] and
  f = ½R̃ᵀ(D_aᵀF_a − D_bᵀF_b), the squeeze wrench.
"""
from dataclasses import dataclass

import casadi as ca

from .spatial_arm import symmetric_bilinear

__all__ = ["SpatialObject", "skew", "grasp_matrix", "grasp_matrix_inverse", "grasp_matrix_rate",
           "grasp_acceleration", "generalized_inverse", "internal_basis", "internal_projector",
           "object_rotation", "N_OBJECT_PARAMETERS"]

#: the object's Θ: Pinocchio's 10 dynamic parameters about its frame, as a link's
N_OBJECT_PARAMETERS = 10


def skew(r):
    """[r]×, the 3×3 matrix with [r]× x = r × x."""
    z = ca.SX(0)
    return ca.vertcat(ca.horzcat(z, -r[2], r[1]), ca.horzcat(r[2], z, -r[0]), ca.horzcat(-r[1], r[0], z))


def _blocks(top_right):
    d = ca.SX.eye(6)
    d[0:3, 3:6] = top_right
    return d


def grasp_matrix(r):
    """D_i = [[I, −[r]×], [0, I]] (6×6) for the world vector r (m) from the object frame's origin
    to the grasp."""
    return _blocks(-skew(r))


def grasp_matrix_inverse(r):
    """D_i⁻¹ = [[I, [r]×], [0, I]] in closed form."""
    return _blocks(skew(r))


def grasp_matrix_rate(r, omega):
    """Ḋ_i = [[0, −[ω × r]×], [0, 0]] for the object's angular velocity ω (rad/s, world)."""
    d = ca.SX.zeros(6, 6)
    d[0:3, 3:6] = -skew(ca.cross(omega, r))
    return d


def grasp_acceleration(r, omega):
    """Ḋ_i ẋ_o = (ω × (ω × r), 0) (m/s², world)."""
    return ca.vertcat(ca.cross(omega, ca.cross(omega, r)), ca.SX.zeros(3))


def object_rotation(rotation):
    """R̃ = blockdiag(R_o, R_o): object-frame wrench to world axes."""
    return ca.diagcat(rotation, rotation)


def generalized_inverse(radii):
    """D⁺ = (1/N) [D_a⁻¹, …, D_N⁻¹] (6 × 6N) for the N grasp vectors ``radii``."""
    return (1.0 / len(radii)) * ca.horzcat(*[grasp_matrix_inverse(r) for r in radii])


def internal_basis(rotation, radii):
    """P (6N × 6(N−1)): column block j = 2..N is +D_a⁻ᵀR̃ in arm a's rows, −D_j⁻ᵀR̃ in arm j's;
    its columns span the null space of Dᵀ (F = P f changes no net wrench)."""
    rt = object_rotation(rotation)
    moved = [grasp_matrix_inverse(r).T @ rt for r in radii]
    n = len(radii)
    columns = []
    for j in range(1, n):
        columns.append(ca.vertcat(*[moved[0] if i == 0 else -moved[i] if i == j else ca.SX(6, 6)
                                    for i in range(n)]))
    return ca.horzcat(*columns)


def internal_projector(rotation, radii):
    """P⁺ (6(N−1) × 6N): f_j = ū − u_j with u_i = R̃ᵀD_iᵀF_i and ū = (1/N) Σ u_i."""
    rt = object_rotation(rotation)
    moved = [rt.T @ grasp_matrix(r).T for r in radii]
    n = len(radii)
    share = (1.0 / n) * ca.horzcat(*moved)
    rows = [share - ca.horzcat(*[moved[i] if i == j else ca.SX(6, 6) for i in range(n)]) for j in range(1, n)]
    return ca.vertcat(*rows)


@dataclass(frozen=True)
class SpatialObject:
    """The object as a rigid body described at its frame's origin O (its centre of mass at c).

    parameters : SX (10,)  Pinocchio's dynamic parameters about O in object axes: m (kg),
        m·c_x, m·c_y, m·c_z (kg m), then Ixx, Ixy, Iyy, Ixz, Iyz, Izz (kg m², about O:
        I_O = I_c + m(cᵀc·1 − ccᵀ))

    With h = R_o m c (world) and I_w = R_o I_O R_oᵀ, the wrench at O that moves it (world axes) is
    w = M_o ẍ + C_o(ω) ẋ + G_o, M_o = [[m·1, −[h]×], [[h]×, I_w]], C_o = [[0, −[ω × h]×], [0, [ω]× I_w]],
    G_o = (−m g, −h × g): Newton's law for the COM's acceleration v̇ + α × R_oc + ω × (ω × R_oc),
    f = m(v̇ − g) − h × α + ω × (ω × h), and Euler's about the body point O,
    n_O = I_wα + ω × I_wω + h × (v̇ − g). Ṁ_o − 2C_o is skew; at c = 0 these are the COM's blocks.
    """

    parameters: ca.SX

    def __post_init__(self):
        if self.parameters.numel() != N_OBJECT_PARAMETERS:
            raise ValueError(f"the object needs {N_OBJECT_PARAMETERS} parameters (m, mcx, mcy, mcz, Ixx, Ixy, "
                             f"Iyy, Ixz, Iyz, Izz), got {self.parameters.numel()}")

    @property
    def mass(self):
        return self.parameters[0]

    @property
    def first_moment(self):
        """m·c (3, kg m, object axes)."""
        return self.parameters[1:4]

    @property
    def inertia(self):
        """Inertia tensor about the frame's origin in object axes (3×3, kg m²)."""
        ixx, ixy, iyy, ixz, iyz, izz = (self.parameters[k] for k in range(4, 10))
        return ca.vertcat(ca.horzcat(ixx, ixy, ixz), ca.horzcat(ixy, iyy, iyz), ca.horzcat(ixz, iyz, izz))

    def world_inertia(self, rotation):
        """I_w = R_o I_O R_oᵀ (kg m², world axes)."""
        return rotation @ self.inertia @ rotation.T

    def world_moment(self, rotation):
        """h = R_o m c (3, kg m, world axes)."""
        return rotation @ self.first_moment

    def mass_matrix(self, rotation):
        """M_o = [[m·1, −[h]×], [[h]×, I_w]] (6×6)."""
        h = skew(self.world_moment(rotation))
        return ca.vertcat(ca.horzcat(self.mass * ca.SX.eye(3), -h), ca.horzcat(h, self.world_inertia(rotation)))

    def coriolis_matrix(self, rotation, omega):
        """C_o = [[0, −[ω × h]×], [0, [ω]× I_w]]: C_o ẋ_o = (ω × (ω × h), ω × I_w ω), and
        Ṁ_o − 2C_o = [[0, [ω × h]×], [[ω × h]×, −([ω]×I_w + I_w[ω]×)]] is skew."""
        top = ca.horzcat(ca.SX.zeros(3, 3), -skew(ca.cross(omega, self.world_moment(rotation))))
        return ca.vertcat(top, ca.horzcat(ca.SX.zeros(3, 3), skew(omega) @ self.world_inertia(rotation)))

    def coriolis(self, rotation, omega, w):
        """C_o(ω) w (6) for a twist w = (w_v, w_ω), without forming C_o."""
        h = self.world_moment(rotation)
        return ca.vertcat(ca.cross(w[3:6], ca.cross(omega, h)), ca.cross(omega, self.world_inertia(rotation) @ w[3:6]))

    def regressor_transpose(self, rotation, omega, sigma, acceleration, twist, gravity):
        """∂(σᵀw)/∂Θ_o (10) of the wrench w = M_oẍ + C_o(ω)ẋ + G_o (linear in Θ_o) for a twist σ,
        without the regressor: m σ_v·(ẍ_v − g); m·c through h = R_o m c, σᵀw ∋ h·(σ_v × ẍ_ω +
        ω × (ẋ_ω × σ_v) + (ẍ_v − g) × σ_ω); and with xᵀI_wy = (R_oᵀx)ᵀI_O(R_oᵀy),
        σ_ωᵀ(ω × I_wẋ_ω) = −(ω × σ_ω)ᵀI_wẋ_ω.

        Parameters
        ----------
        rotation : SX 3×3  R_o;  omega : SX 3  ω (rad/s, world)
        sigma, acceleration, twist : SX 6  σ, ẍ (m/s², rad/s²) and ẋ (m/s, rad/s), world axes
        gravity : SX 3  (m/s², world)
        """
        rt = rotation.T
        linear = acceleration[0:3] - gravity
        moment = ca.cross(sigma[0:3], acceleration[3:6]) + ca.cross(omega, ca.cross(twist[3:6], sigma[0:3])) \
            + ca.cross(linear, sigma[3:6])
        spin = symmetric_bilinear(rt @ sigma[3:6], rt @ acceleration[3:6]) \
            - symmetric_bilinear(rt @ ca.cross(omega, sigma[3:6]), rt @ twist[3:6])
        return ca.vertcat(ca.dot(sigma[0:3], linear), rt @ moment, spin)

    def gravity(self, rotation, gravity):
        """G_o = (−m g, −h × g), the left-hand side of M_o ẍ_o + C_o ẋ_o + G_o = Σ_i D_iᵀF_i."""
        return ca.vertcat(-self.mass * gravity, -ca.cross(self.world_moment(rotation), gravity))

    def energies(self, position, rotation, twist, gravity):
        """Kinetic ½ ẋᵀM_oẋ = ½ m|v|² + v·(ω × h) + ½ ωᵀI_wω and potential −gᵀ(m p + h) (J)."""
        v, omega = twist[0:3], twist[3:6]
        h = self.world_moment(rotation)
        inertia_w = self.world_inertia(rotation)
        kinetic = 0.5 * self.mass * ca.dot(v, v) + ca.dot(v, ca.cross(omega, h)) \
            + 0.5 * ca.dot(omega, inertia_w @ omega)
        return kinetic, -ca.dot(gravity, self.mass * position + h)
