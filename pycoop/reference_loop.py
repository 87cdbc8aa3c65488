"""The closed loop in plain Python on the same generated kernels: the tests' reference for
the C loop (``pycoop_simulate``), and a readable statement of what it does. Slow."""
import math
import time

import numpy as np

from ._library import Kernel
from .model import SINGULAR_TOLERANCE
from .simulation import _allocate, _finish, build_params, initial_state, resolve_overrides
from .scenario import load_scenario

__all__ = ["simulate_reference"]


def _reference(r, t):
    w, c, s = 2 * np.pi / r.period, np.cos(2 * np.pi / r.period * t), np.sin(2 * np.pi / r.period * t)
    a, b, e = np.sqrt(2.0) * r.radius, r.radius, r.orientation_amplitude
    pose = np.array([r.center[0] - a * c, r.center[1] + b * s, r.orientation + e * s])
    dpose = np.array([a * w * s, b * w * c, e * w * c])
    ddpose = np.array([a * w * w * c, -b * w * w * s, -e * w * w * s])
    fd = np.array(r.force_offset) + np.array(r.force_amplitude) * np.sin(2 * np.pi / r.force_period * t)
    return pose, dpose, ddpose, fd


def _wrap(angles):
    """Angles wrapped to [−π, π] exactly as the C runtime does (IEEE remainder by 2π)."""
    return np.array([math.remainder(a, 2 * math.pi) for a in angles])


def _disturbance(d, t):
    s = np.sin(2 * np.pi / d.period * t)
    arm = np.array(d.arm_offset) + np.array(d.arm_amplitude) * s
    return np.concatenate([arm, arm]), np.array(d.object_offset) + np.array(d.object_amplitude) * s


def simulate_reference(scenario, overrides=None, **kw):
    """Same arguments and result as ``simulate(..., on_diverge="flag")``, in Python."""
    scenario = load_scenario(scenario)
    changes = dict(overrides or {})
    changes.update(resolve_overrides(kw))
    if changes:
        scenario = scenario.with_overrides(changes)
    cp, pp = build_params(scenario)
    kin, theta = np.array(cp.kin), np.array(pp.theta)
    k_desired, k_terms = Kernel("desired"), Kernel("control_terms")
    k_fd, k_closure = Kernel("forward_dynamics"), Kernel("closure")
    h, d = cp.period, cp.delay_periods
    lam, kp, ki = np.array(cp.lambda_p), np.array(cp.kp), np.array(cp.ki)
    gain = np.array(cp.adaptation_gain)
    dt_bound, do_bound = np.array(cp.arm_disturbance_bound), np.array(cp.object_disturbance_bound)
    steps = int(round(scenario.sections["sim"]["duration"] * scenario.sections["control"]["rate"]))
    arrays = _allocate(steps)

    def plant(t, x, tau):
        d_t, d_o = _disturbance(pp.disturbance, t)
        out = k_fd(x[:3], x[3:], tau, d_t, d_o, kin, theta)
        hl = out["health"]
        if not (np.all(np.isfinite(hl)) and abs(hl[0]) >= SINGULAR_TOLERANCE and
                abs(hl[1]) >= SINGULAR_TOLERANCE and hl[2] >= SINGULAR_TOLERANCE):
            raise _Stop(3)
        return out

    x = initial_state(scenario)
    tau = np.zeros(6)
    theta_hat = np.array(cp.theta0)
    integral = np.zeros(3)
    f_hist, fd_hist = [], []
    status, done = 0, 0
    start = time.perf_counter()
    try:
        for k in range(steps + 1):
            t = k * h
            done = k
            arrays["t"][k] = t
            m = plant(t, x, tau)
            f = m["f"]
            arrays["q"][k] = np.concatenate([x[:3], _wrap(m["qc"])])
            arrays["dq"][k] = x[3:]
            arrays["f"][k] = f
            arrays["theta_hat"][k] = theta_hat
            arrays["closure"][k] = np.max(np.abs(k_closure(x[:3], kin)["residual"]))
            if max(np.max(np.abs(x[3:])), np.max(np.abs(m["dqc"]))) > pp.max_speed or \
                    np.max(np.abs(f)) > pp.max_force:
                raise _Stop(4)
            # controller
            pose, dpose, ddpose, fd = _reference(cp.reference, t)
            des = k_desired(pose, dpose, ddpose, kin)
            if not (abs(des["health"][0]) >= SINGULAR_TOLERANCE and des["health"][1] >= SINGULAR_TOLERANCE):
                raise _Stop(3)
            q, dq = x[:3], x[3:]
            e_p = _wrap(des["qd"] - q)
            dqr = des["dqd"] + lam * e_p
            ddqr = des["ddqd"] + lam * (des["dqd"] - dq)
            e_v = dqr - dq
            terms = k_terms(q, dq, dqr, ddqr, kin)
            s = terms["T"] @ e_v
            tau = terms["W"] @ theta_hat + cp.gamma * s
            if cp.boundary_layer > 0:
                bound = np.tile(dt_bound, 2) + np.abs(terms["A"]).T @ do_bound
                tau = tau + bound * np.clip(s / cp.boundary_layer, -1.0, 1.0)
            f_hist.append(f.copy()); fd_hist.append(fd)
            eps = np.zeros(3)
            if k >= d:
                eps = fd_hist[k - d] - f_hist[k - d]
                integral = integral + h * eps
            f_c = fd + kp * eps + ki * integral
            tau = tau + terms["Bt"] @ f_c
            theta_hat = theta_hat + h * cp.adaptation_sign * gain * (terms["W"].T @ s)
            arrays["q_d"][k], arrays["dq_d"][k], arrays["f_d"][k], arrays["tau"][k] = q + e_p, des["dqd"], fd, tau
            if k == steps:
                break
            # RK4, torque held
            dt = h / pp.substeps
            for j in range(pp.substeps):
                ts = t + j * dt
                deriv = lambda tt, y: np.concatenate([y[3:], plant(tt, y, tau)["ddq"]])
                k1 = deriv(ts, x)
                k2 = deriv(ts + 0.5 * dt, x + 0.5 * dt * k1)
                k3 = deriv(ts + 0.5 * dt, x + 0.5 * dt * k2)
                k4 = deriv(ts + dt, x + dt * k3)
                x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            if not np.all(np.isfinite(x)):
                raise _Stop(2)
        done = steps
    except _Stop as stop:
        status = stop.status
    return _finish(arrays, done, status, scenario, time.perf_counter() - start, "flag")


class _Stop(Exception):
    def __init__(self, status):
        super().__init__(status)
        self.status = status
