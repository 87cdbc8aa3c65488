"""The desired object motion of the spatial experiment, in SE(3), as a generated kernel.

``path(t, path) -> position (3), rotation (3×3), twist (6), dtwist (6)``, world axes, with the
velocities and accelerations by automatic differentiation (exact; no finite differences). The
51 path parameters (``PATH_NAMES``):

- ``start_x, start_y, start_z`` (m) and ``roll, pitch, yaw`` (rad): the object's pose at t = 0;
- ``radius`` r (m), ``height`` h (m), ``period`` P (s): the COM leaves the start along the closed
  curve d(s) = (√2 r (1 − cos s), r sin s, h sin 2s), s = 2πt/P — an ellipse x²/2 + y² = r²
  through the start, lifted into 3-D by h;
- ``amplitude_x, amplitude_y, amplitude_z`` (rad) and ``harmonic_x, harmonic_y, harmonic_z``
  (k, positive; integers keep the motion periodic in P): the object turns about its own x, y, z
  axes, R(t) = R_0 Rz(a_z ρ sin k_z s) Ry(a_y ρ sin k_y s) Rx(a_x ρ sin k_x s). Distinct harmonics
  make the body angular velocity sweep all three directions, which identifying the full inertia
  tensor needs (with one common sin s, ω stays along one body axis and only I·n of it shows);
- ``fourier_<axis>_sin<k>, fourier_<axis>_cos<k>`` (m for the axes x, y, z; rad for rx, ry, rz),
  axis by axis (x, y, z, rx, ry, rz), then k = 1 … ``FOURIER_HARMONICS``, sin before cos: a
  finite Fourier series f(s) = Σ_k a_k sin(k s) + b_k (cos(k s) − 1) (zero at t = 0) added to
  the COM's offset d and to the rotation angles about the object's x, y, z axes. With every
  coefficient zero the path is the one above, to the bit (each added term is an exact 0).

All are multiplied by the ramp ρ(t) = 1 − exp(−(t/τ)²), τ = P/6, so the motion starts from rest
(zero velocity at t = 0) and is periodic once ρ ≈ 1 (ρ > 0.9999 after 3τ = P/2).
"""
import casadi as ca

__all__ = ["FOURIER_AXES", "FOURIER_HARMONICS", "PATH_NAMES", "path_function_parts"]

#: the Fourier series' axes: the COM's offset (m), the rotation about the object's axes (rad)
FOURIER_AXES = ("x", "y", "z", "rx", "ry", "rz")
#: its harmonics k = 1 … FOURIER_HARMONICS of the path's period
FOURIER_HARMONICS = 3
PATH_NAMES = ("start_x", "start_y", "start_z", "roll", "pitch", "yaw", "radius", "height", "period",
              "amplitude_x", "amplitude_y", "amplitude_z", "harmonic_x", "harmonic_y", "harmonic_z") + tuple(
    f"fourier_{axis}_{term}{k}" for axis in FOURIER_AXES for k in range(1, FOURIER_HARMONICS + 1)
    for term in ("sin", "cos"))


def _rx(a):
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))


def _ry(a):
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))


def _rz(a):
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def _vee(skew):
    return ca.vertcat(skew[2, 1], skew[0, 2], skew[1, 0])


def _fourier(coefficients, s):
    """Per axis Σ_k a_k sin(k s) + b_k (cos(k s) − 1): a vector of len(FOURIER_AXES)."""
    c = ca.reshape(coefficients, 2 * FOURIER_HARMONICS, len(FOURIER_AXES))
    terms = []
    for axis in range(len(FOURIER_AXES)):
        total = 0
        for k in range(1, FOURIER_HARMONICS + 1):
            a, b = c[2 * k - 2, axis], c[2 * k - 1, axis]
            total = total + a * ca.sin(k * s) + b * (ca.cos(k * s) - 1)
        terms.append(total)
    return ca.vertcat(*terms)


def path_function_parts():
    """(inputs, outputs) of the ``path`` kernel: [(name, SX)], [(name, SX)]."""
    t, p = ca.SX.sym("t"), ca.SX.sym("path", len(PATH_NAMES))
    start, rpy = p[0:3], p[3:6]
    radius, height, period, amplitude, harmonic = p[6], p[7], p[8], p[9:12], p[12:15]
    fourier_start = PATH_NAMES.index("fourier_x_sin1")
    s = 2 * ca.pi * t / period
    ramp = 1 - ca.exp(-(t / (period / 6)) ** 2)
    d = ca.vertcat(ca.sqrt(2) * radius * (1 - ca.cos(s)), radius * ca.sin(s), height * ca.sin(2 * s))
    f = _fourier(p[fourier_start:], s)
    # the series is added last, so with zero coefficients each sum adds an exact 0
    position = start + ramp * d + ramp * f[0:3]
    angles = ramp * amplitude * ca.sin(harmonic * s) + ramp * f[3:6]
    r0 = _rz(rpy[2]) @ _ry(rpy[1]) @ _rx(rpy[0])
    rotation = r0 @ _rz(angles[2]) @ _ry(angles[1]) @ _rx(angles[0])
    dposition, drotation = ca.jacobian(position, t), ca.reshape(ca.jacobian(ca.vec(rotation), t), 3, 3)
    omega = _vee(drotation @ rotation.T)
    twist = ca.vertcat(dposition, omega)
    dtwist = ca.jacobian(twist, t)
    return [("t", t), ("path", p)], [("position", position), ("rotation", rotation), ("twist", twist),
                                     ("dtwist", dtwist)]
