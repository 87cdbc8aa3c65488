"""The closed loop in plain Python on the same generated kernels: the tests' reference for
the C loop (``pycoop_simulate``), and a readable statement of what it does. Slow.

The controller's terms come from the regressor kernel (W, 2n × p) and the terms kernel (T, Bᵀ, A),
contracted with numpy: independent of the ``control_terms`` kernel the C controller calls (which
gives WΘ̂, s = T e_v and Wᵀs itself), so the comparison checks that kernel too."""
import time

import numpy as np

from . import _abi
from ._pack import initial_state, pack
from .defaults import resolve
from .simulation import _allocate, _finish, resolve_overrides
from .scenario import load_scenario

__all__ = ["simulate_reference"]


def _disturbance(d, t, nj, nw):
    """(d_t, d_o): every joint's disturbance (nj, arm order) and the object's (nw) at time t."""
    s = np.sin(2 * np.pi / d.period * t)
    arm = np.array(d.arm_offset[:nj]) + np.array(d.arm_amplitude[:nj]) * s
    return arm, np.array(d.object_offset[:nw]) + np.array(d.object_amplitude[:nw]) * s


def simulate_reference(scenario, overrides=None, **kw):
    """Same arguments and result as ``simulate(..., on_diverge="flag")``, in Python."""
    scenario = load_scenario(scenario)
    changes = dict(overrides or {})
    changes.update(resolve_overrides(kw, scenario.schema))
    if changes:
        scenario = scenario.with_overrides(changes)
    scenario = resolve(scenario)
    packed = pack(scenario)
    library, cp, pp = packed.library, packed.controller, packed.plant
    m = library.manifest
    n, nj, nt, nw = int(m["n_coordinates"]), int(m["n_joints"]), int(m["n_force"]), int(m["n_task"])
    tol = float(library.manifest["singular_tolerance"])
    kin, theta = packed.arrays["kin"], packed.arrays["theta"]
    k_desired, k_terms, k_regressor = library.kernel("desired"), library.kernel("terms"), library.kernel("regressor")
    k_fd, k_closure = library.kernel("forward_dynamics"), library.kernel("closure")
    no_qc = np.zeros(int(m["n_carried"]))   # the planar kernels compute q_c themselves
    h, d = cp.period, cp.delay_periods
    lam, kp, ki = np.array(cp.lambda_p[:n]), np.array(cp.kp[:nt]), np.array(cp.ki[:nt])
    gain = np.array(packed.arrays["adaptation_gain"])
    dt_bound, do_bound = np.array(cp.arm_disturbance_bound[:nj]), np.array(cp.object_disturbance_bound[:nw])
    steps = int(round(scenario.sections["sim"]["duration"] * scenario.sections["control"]["rate"]))
    arrays = _allocate(steps, library)
    status_of = _abi.Status

    def plant(t, x, tau):
        d_t, d_o = _disturbance(pp.disturbance, t, nj, nw)
        out = k_fd(x[:n], no_qc, x[n:], tau, d_t, d_o, kin, theta)
        if not np.all(out["health"] >= tol):
            raise _Stop(status_of.ERR_SINGULAR)
        return out

    x = initial_state(scenario, library)
    tau = np.zeros(nj)
    theta_hat = np.array(packed.arrays["theta0"])
    integral = np.zeros(nt)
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
            arrays["q"][k] = np.concatenate([x[:n], _abi.wrap_angles(m["omega"])])
            arrays["dq"][k] = x[n:]
            arrays["f"][k] = f
            arrays["theta_hat"][k] = theta_hat
            arrays["closure"][k] = np.max(np.abs(k_closure(x[:n], no_qc, kin)["residual"]))
            if max(np.max(np.abs(x[n:])), np.max(np.abs(m["dqc"]))) > pp.max_speed or \
                    np.max(np.abs(f)) > pp.max_force:
                raise _Stop(status_of.ERR_BOUND)
            # controller
            pose, dpose, ddpose, fd = _abi.reference_at(cp.reference, nt, t)
            q, dq = x[:n], x[n:]
            des = k_desired(pose, dpose, ddpose, q, kin)
            if not np.all(des["health"] >= tol):
                raise _Stop(status_of.ERR_SINGULAR)
            e_p = _abi.wrap_angles(des["qd"] - q)
            dqr = des["dqd"] + lam * e_p
            ddqr = des["ddqd"] + lam * (des["dqd"] - dq)
            e_v = dqr - dq
            terms = k_terms(q, no_qc, dq, kin, theta)   # T, B = (Bᵀ)ᵀ and A depend on q only
            w = k_regressor(q, no_qc, dq, dqr, ddqr, kin)["W"]
            s = terms["T"] @ e_v
            tau = w @ theta_hat + cp.gamma * s
            if cp.boundary_layer > 0:
                bound = dt_bound + np.abs(terms["A"]).T @ do_bound
                tau = tau + bound * np.clip(s / cp.boundary_layer, -1.0, 1.0)
            f_hist.append(f.copy()); fd_hist.append(fd)
            eps = np.zeros(nt)
            if k >= d:
                eps = fd_hist[k - d] - f_hist[k - d]
                integral = integral + h * eps
            f_c = fd + kp * eps + ki * integral
            tau = tau + terms["B"].T @ f_c
            theta_hat = theta_hat + h * cp.adaptation_sign * gain * (w.T @ s)
            arrays["q_d"][k], arrays["dq_d"][k], arrays["f_d"][k], arrays["tau"][k] = q + e_p, des["dqd"], fd, tau
            if k == steps:
                break
            # RK4, torque held
            dt = h / pp.substeps
            for j in range(pp.substeps):
                ts = t + j * dt
                deriv = lambda tt, y: np.concatenate([y[n:], plant(tt, y, tau)["ddq"]])
                k1 = deriv(ts, x)
                k2 = deriv(ts + 0.5 * dt, x + 0.5 * dt * k1)
                k3 = deriv(ts + 0.5 * dt, x + 0.5 * dt * k2)
                k4 = deriv(ts + dt, x + dt * k3)
                x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            if not np.all(np.isfinite(x)):
                raise _Stop(status_of.ERR_NONFINITE)
        done = steps
    except _Stop as stop:
        status = stop.status
    return _finish(arrays, done, status, scenario, time.perf_counter() - start, "flag", library)


class _Stop(Exception):
    def __init__(self, status):
        super().__init__(status)
        self.status = status
