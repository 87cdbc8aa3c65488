"""The planar rigid object: Newton–Euler terms, grasp matrices D_i, D⁺ and P.

Choices (docs/conventions.md, internal wrench):
- D⁺ = ½ [D_a⁻¹, D_b⁻¹]: each arm carries half of the object's wrench (a left
  inverse of D, not the Moore–Penrose one, which would mix units of m and rad).
- P = [D_a⁻ᵀ R̃; −D_b⁻ᵀ R̃], R̃ = blockdiag(R(φ), 1): f is the squeeze wrench in the
  object frame, referred to its centre of mass. Arm a pushes with +f, arm b with −f;
  f = ½ R̃ᵀ (D_aᵀF_a − D_bᵀF_b).

The object angle ``phi`` of every function is an SX scalar (rad) or its (cos, sin) pair
(``frames.cos_sin``), so a caller that has the cosine and sine computes no new ones. A
``grasp`` is the SX vector whose first two entries are the grasp offset in the object frame
(m); only they enter here (``closed_chain._arm``: (x, y, cos γ, sin γ)).
"""
from dataclasses import dataclass

import casadi as ca

from . import frames


@dataclass(frozen=True)
class PlanarObject:
    """mass (kg), inertia (kg m², about the centre of mass) as SX scalars."""

    mass: ca.SX
    inertia: ca.SX

    n = 3

    def mass_matrix(self):
        """M_o = diag(m, m, I); C_o = 0 for a planar body described at its centre of mass."""
        return ca.diag(ca.vertcat(self.mass, self.mass, self.inertia))

    def gravity(self, gravity):
        """G_o = −m (gx, gy, 0), the left-hand side of M_o ẍ_o + G_o = D_aᵀF_a + D_bᵀF_b."""
        return -self.mass * ca.vertcat(gravity, 0)


def grasp_matrix(phi, grasp):
    """D_i with ẋ_i = D_i ẋ_o: grasp point velocity from the object's (v, ω)."""
    r = frames.rot(phi) @ grasp[0:2]
    d = ca.SX.eye(3)
    d[0:2, 2] = frames.cross2(r)
    return d


def grasp_matrix_rate_product(phi, grasp, omega, x):
    """Ḋ_i x for the object turning at ω = φ̇ (rad/s): d/dt of the column ω × r is −ω r, so
    Ḋ_i x = (−ω x₃ r, 0) with r = R(φ) grasp_xy (no differentiation)."""
    r = frames.rot(phi) @ grasp[0:2]
    return ca.vertcat(-(omega * x[2]) * r, 0)


def grasp_matrix_inverse(phi, grasp):
    """D_i⁻¹ in closed form."""
    r = frames.rot(phi) @ grasp[0:2]
    d = ca.SX.eye(3)
    d[0:2, 2] = -frames.cross2(r)
    return d


def object_rotation(phi):
    """R̃ = blockdiag(R(φ), 1): object-frame wrench to world axes."""
    r = ca.SX.eye(3)
    r[0:2, 0:2] = frames.rot(phi)
    return r


def generalized_inverse(phi, grasps):
    """D⁺ = ½ [D_a⁻¹, D_b⁻¹] (3×6)."""
    return 0.5 * ca.horzcat(*[grasp_matrix_inverse(phi, g) for g in grasps])


def internal_basis(phi, grasps):
    """P (6×3), columns spanning the null space of Dᵀ (see module docstring)."""
    rt = object_rotation(phi)
    da, db = (grasp_matrix_inverse(phi, g).T for g in grasps)
    return ca.vertcat(da @ rt, -db @ rt)


def internal_projector(phi, grasps):
    """P⁺ = ½ R̃ᵀ [D_aᵀ, −D_bᵀ] with P⁺P = I and P⁺D⁺ᵀ = 0: f = P⁺F."""
    rt = object_rotation(phi)
    da, db = (grasp_matrix(phi, g).T for g in grasps)
    return 0.5 * rt.T @ ca.horzcat(da, -db)
