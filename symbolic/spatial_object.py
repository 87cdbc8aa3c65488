"""The spatial rigid object: Newton–Euler terms, grasp maps D_i, D⁺, P and P⁺ on CasADi SX.

Conventions (docs/conventions.md): the object's twist is ẋ_o = (v, ω), v the velocity of its centre of
mass, world axes; r_i = R_o g_i is the world vector from the COM to grasp i. The grasp maps
D_i = [[I, −[r_i]×], [0, I]] give the grasp frame's twist ẋ_i = D_i ẋ_o, and D_iᵀF_i is the
wrench F_i moved to the COM.

Choices, as in the planar model (rigid_object.py):
- D⁺ = ½ [D_a⁻¹, D_b⁻¹]: each arm carries half of the object's wrench (a left inverse of
  D = [D_a; D_b], not the Moore–Penrose one, which would mix units of m and rad).
- P = [D_a⁻ᵀ R̃; −D_b⁻ᵀ R̃], R̃ = blockdiag(R_o, R_o): f is the squeeze wrench in the object
  frame, referred to the COM; arm a pushes with +f, arm b with −f, and f = P⁺F with
  P⁺ = ½ R̃ᵀ [D_aᵀ, −D_bᵀ] (P⁺P = I, P⁺D⁺ᵀ = 0).
"""
from dataclasses import dataclass

import casadi as ca

from .spatial_arm import symmetric_bilinear

__all__ = ["SpatialObject", "skew", "grasp_matrix", "grasp_matrix_inverse", "grasp_matrix_rate",
           "grasp_acceleration", "generalized_inverse", "internal_basis", "internal_projector",
           "object_rotation", "N_OBJECT_PARAMETERS"]

N_OBJECT_PARAMETERS = 7


def skew(r):
    """[r]×, the 3×3 matrix with [r]× x = r × x."""
    z = ca.SX(0)
    return ca.vertcat(ca.horzcat(z, -r[2], r[1]), ca.horzcat(r[2], z, -r[0]), ca.horzcat(-r[1], r[0], z))


def _blocks(top_right):
    d = ca.SX.eye(6)
    d[0:3, 3:6] = top_right
    return d


def grasp_matrix(r):
    """D_i = [[I, −[r]×], [0, I]] (6×6) for the world vector r (m) from the COM to the grasp."""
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
    """D⁺ = ½ [D_a⁻¹, D_b⁻¹] (6×12)."""
    return 0.5 * ca.horzcat(*[grasp_matrix_inverse(r) for r in radii])


def internal_basis(rotation, radii):
    """P (12×6) = [D_a⁻ᵀ R̃; −D_b⁻ᵀ R̃], columns spanning the null space of Dᵀ."""
    rt = object_rotation(rotation)
    da, db = (grasp_matrix_inverse(r).T for r in radii)
    return ca.vertcat(da @ rt, -db @ rt)


def internal_projector(rotation, radii):
    """P⁺ = ½ R̃ᵀ [D_aᵀ, −D_bᵀ] (6×12): f = P⁺F."""
    rt = object_rotation(rotation)
    da, db = (grasp_matrix(r).T for r in radii)
    return 0.5 * rt.T @ ca.horzcat(da, -db)


@dataclass(frozen=True)
class SpatialObject:
    """The object as a rigid body described at its centre of mass.

    parameters : SX (7,)  m (kg), then Ixx, Ixy, Iyy, Ixz, Iyz, Izz (kg m², about the COM,
        object axes)
    """

    parameters: ca.SX

    def __post_init__(self):
        if self.parameters.numel() != N_OBJECT_PARAMETERS:
            raise ValueError(f"the object needs {N_OBJECT_PARAMETERS} parameters (m, Ixx, Ixy, Iyy, Ixz, "
                             f"Iyz, Izz), got {self.parameters.numel()}")

    @property
    def mass(self):
        return self.parameters[0]

    @property
    def inertia(self):
        """Inertia tensor about the COM in object axes (3×3, kg m²)."""
        ixx, ixy, iyy, ixz, iyz, izz = (self.parameters[k] for k in range(1, 7))
        return ca.vertcat(ca.horzcat(ixx, ixy, ixz), ca.horzcat(ixy, iyy, iyz), ca.horzcat(ixz, iyz, izz))

    def world_inertia(self, rotation):
        """I_w = R_o I R_oᵀ (kg m², world axes)."""
        return rotation @ self.inertia @ rotation.T

    def mass_matrix(self, rotation):
        """M_o = blockdiag(m·1, I_w) (6×6)."""
        return ca.diagcat(self.mass * ca.SX.eye(3), self.world_inertia(rotation))

    def coriolis_matrix(self, rotation, omega):
        """C_o = blockdiag(0, [ω]× I_w): C_o ẋ_o = (0, ω × I_w ω), and Ṁ_o − 2C_o =
        −blockdiag(0, [ω]×I_w + I_w[ω]×) is skew."""
        return ca.diagcat(ca.SX.zeros(3, 3), skew(omega) @ self.world_inertia(rotation))

    def coriolis(self, rotation, omega, w):
        """C_o(ω) w (6) for a twist w = (w_v, w_ω), without forming C_o."""
        return ca.vertcat(ca.SX.zeros(3), ca.cross(omega, self.world_inertia(rotation) @ w[3:6]))

    def regressor_transpose(self, rotation, omega, sigma, acceleration, twist, gravity):
        """∂(σᵀw)/∂(m, Ixx, Ixy, Iyy, Ixz, Iyz, Izz) (7) of the wrench w = M_oẍ + C_o(ω)ẋ + G_o
        (linear in them) for a twist σ, without the regressor: m σ_v·(ẍ_v − g), and with
        xᵀI_wy = (R_oᵀx)ᵀI(R_oᵀy), σ_ωᵀ(ω × I_wẋ_ω) = −(ω × σ_ω)ᵀI_wẋ_ω.

        Parameters
        ----------
        rotation : SX 3×3  R_o;  omega : SX 3  ω (rad/s, world)
        sigma, acceleration, twist : SX 6  σ, ẍ (m/s², rad/s²) and ẋ (m/s, rad/s), world axes
        gravity : SX 3  (m/s², world)
        """
        rt = rotation.T
        spin = symmetric_bilinear(rt @ sigma[3:6], rt @ acceleration[3:6]) \
            - symmetric_bilinear(rt @ ca.cross(omega, sigma[3:6]), rt @ twist[3:6])
        return ca.vertcat(ca.dot(sigma[0:3], acceleration[0:3] - gravity), spin)

    def gravity(self, gravity):
        """G_o = (−m g, 0), the left-hand side of M_o ẍ_o + C_o ẋ_o + G_o = D_aᵀF_a + D_bᵀF_b."""
        return ca.vertcat(-self.mass * gravity, ca.SX.zeros(3))

    def energies(self, position, rotation, twist, gravity):
        """Kinetic ½ m|v|² + ½ ωᵀI_wω and potential −m gᵀp (J)."""
        v, omega = twist[0:3], twist[3:6]
        inertia_w = self.world_inertia(rotation)
        kinetic = 0.5 * self.mass * ca.dot(v, v) + 0.5 * ca.dot(omega, inertia_w @ omega)
        return kinetic, -self.mass * ca.dot(gravity, position)
