"""Planar frame algebra on CasADi SX: poses (x, y, angle), rotations, composition."""
import casadi as ca


def cos_sin(angle):
    """(cos, sin) of ``angle``: an SX scalar (rad), or already its (cos, sin) pair."""
    return angle if isinstance(angle, tuple) else (ca.cos(angle), ca.sin(angle))


def angle_sum(first, second):
    """(cos, sin) of the sum of two angles given as (cos, sin) pairs (no new sin/cos calls)."""
    (c1, s1), (c2, s2) = first, second
    return c1 * c2 - s1 * s2, s1 * c2 + c1 * s2


def angle_difference(first, second):
    """(cos, sin) of first − second, both given as (cos, sin) pairs."""
    (c1, s1), (c2, s2) = first, second
    return c1 * c2 + s1 * s2, s1 * c2 - c1 * s2


def angle_of(cs):
    """The angle (rad, in (−π, π]) of a (cos, sin) pair: one atan2, for the kernels that output
    angles (the others use the pair)."""
    c, s = cs
    return ca.atan2(s, c)


def rot(angle):
    """2x2 rotation matrix of ``angle`` (rad, or its (cos, sin) pair)."""
    c, s = cos_sin(angle)
    return ca.vertcat(ca.horzcat(c, -s), ca.horzcat(s, c))


def compose(a, b, cs=None, angle=None):
    """Pose a ∘ b: frame b given in frame a, returned in a's parent frame (``cs``: the
    (cos, sin) of a's angle where the caller has them; ``angle``: the result's angle where the
    caller has it, e.g. when b carries its orientation as a (cos, sin) pair, not b[2])."""
    p = a[0:2] + rot(a[2] if cs is None else cs) @ b[0:2]
    return ca.vertcat(p, a[2] + b[2] if angle is None else angle)


def inverse(a):
    """Pose a⁻¹ such that a ∘ a⁻¹ is the identity."""
    p = -(rot(a[2]).T @ a[0:2])
    return ca.vertcat(p, -a[2])


def wrap(angle):
    """Angle wrapped to (-π, π] (rad): angle − 2π⌈(angle − π)/2π⌉, no trigonometry; an angle
    already in (−π, π] comes back unchanged (atan2(sin, cos) would round it)."""
    return angle - 2 * ca.pi * ca.ceil((angle - ca.pi) / (2 * ca.pi))


def cross2(r):
    """Column that maps ω to the velocity ω × r of a point at r (2-vector)."""
    return ca.vertcat(-r[1], r[0])
