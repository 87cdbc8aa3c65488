"""Planar frame algebra on CasADi SX: poses (x, y, angle), rotations, composition."""
import casadi as ca


def rot(angle):
    """2x2 rotation matrix of ``angle`` (rad)."""
    c, s = ca.cos(angle), ca.sin(angle)
    return ca.vertcat(ca.horzcat(c, -s), ca.horzcat(s, c))


def compose(a, b):
    """Pose a ∘ b: frame b given in frame a, returned in a's parent frame."""
    p = a[0:2] + rot(a[2]) @ b[0:2]
    return ca.vertcat(p, a[2] + b[2])


def inverse(a):
    """Pose a⁻¹ such that a ∘ a⁻¹ is the identity."""
    p = -(rot(a[2]).T @ a[0:2])
    return ca.vertcat(p, -a[2])


def wrap(angle):
    """Angle wrapped to (-π, π] (rad)."""
    return ca.atan2(ca.sin(angle), ca.cos(angle))


def cross2(r):
    """Column that maps ω to the velocity ω × r of a point at r (2-vector)."""
    return ca.vertcat(-r[1], r[0])
