"""Angles whose cosines and sines are carried as symbols, with the chain rule built in.

Arm b's link angles come from the closed-form inverse kinematics, which gives their cosines
and sines algebraically (unit vectors); building arm b on symbols c_k, s_k and substituting
those at the end removes three atan2 and three sincos from every generated kernel.
``Plain`` is the same interface over ordinary CasADi derivatives (arm a).
"""
import casadi as ca

__all__ = ["Plain", "AngleTrig", "PLAIN"]


class Plain:
    """Derivatives of expressions whose angles enter through ca.cos/ca.sin as usual."""

    def cos_sin(self, k, angle):
        return ca.cos(angle), ca.sin(angle)

    def jtimes(self, f, x, dx):
        return ca.jtimes(f, x, dx)

    def jacobian(self, f, x):
        return ca.jacobian(f, x)

    def gradient(self, f, x):
        return ca.gradient(f, x)


PLAIN = Plain()


class AngleTrig(Plain):
    """Angles a (SX expressions of some symbols) with cos a, sin a held as symbols c, s.

    Derivatives use dc = −s da, ds = c da, so every expression built on (c, s) differentiates
    exactly as if ca.cos(a), ca.sin(a) had been used; ``values(c, s)`` substitutes at the end.
    """

    def __init__(self, angles, name):
        self.angles = angles
        n = angles.numel()
        self.c, self.s = ca.SX.sym(f"c_{name}", n), ca.SX.sym(f"s_{name}", n)
        self.symbols = ca.vertcat(self.c, self.s)

    def cos_sin(self, k, angle):
        return self.c[k], self.s[k]

    def _rates(self, rate):
        return ca.vertcat(-self.s * rate, self.c * rate)

    def jtimes(self, f, x, dx):
        rate = ca.jtimes(self.angles, x, dx)
        return ca.jtimes(f, x, dx) + ca.jtimes(f, self.symbols, self._rates(rate))

    def jacobian(self, f, x):
        da_dx = ca.jacobian(self.angles, x)
        d_symbols = ca.vertcat(-ca.diag(self.s) @ da_dx, ca.diag(self.c) @ da_dx)
        return ca.jacobian(f, x) + ca.jacobian(f, self.symbols) @ d_symbols

    def gradient(self, f, x):
        return self.jacobian(f, x).T
