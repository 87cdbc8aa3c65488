"""The C controller (``pycoop_controller_*``) as a Python object, for testing embeddings and
driving a real robot from Python. It is the same code that ``simulate`` runs."""
import ctypes

import numpy as np

from . import _abi
from ._pack import pack
from .arrays import as_array
from .defaults import resolve
from .errors import SingularConfigurationError

__all__ = ["Controller", "ControllerError"]


class ControllerError(RuntimeError):
    """A non-zero status from the C controller; ``status`` holds the code (a ``Status``):
    ``ERR_MEASUREMENT`` for a measurement beyond ``limits.speed``/``force``/``position``/``closure``
    or a time that does not advance by one step (at most ``_abi.MAX_TICK_GAP`` periods),
    ``ERR_OVERFLOW`` for a result that overflowed, ``ERR_NONFINITE`` for a NaN/inf input. A
    refused step changes nothing: the next valid step works."""

    def __init__(self, status, message):
        super().__init__(message)
        self.status = status


def _raise(status, what):
    if status:
        status = _abi.Status(status)
        text = f"{what}: {_abi.status_message(status)} ({status.name}, status {int(status)})"
        if status == _abi.Status.ERR_SINGULAR:
            raise SingularConfigurationError(text)
        raise ControllerError(status, text)


def _implausible(t, q, dq, f, c):
    """Which measurement a PYCOOP_ERR_MEASUREMENT refused, and the limit it passed (the checks of
    pycoop_controller_step, in its order)."""
    params = c.p
    for name, values, limit, unit in (
            ("dq", dq, np.full(dq.size, params.max_speed), " rad/s (limits.speed)"),
            ("f", f, np.full(f.size, params.max_force), " (limits.force)"),
            ("q", q, np.ctypeslib.as_array(params.max_position)[:q.size], " rad or m (limits.position)")):
        bad = np.flatnonzero(np.abs(values) > limit)
        if bad.size:
            return f" ({name}[{bad[0]}] = {values[bad[0]]:g}, beyond {limit[bad[0]]:g}{unit})"
    if c.tick > 0:
        gap = _abi.MAX_TICK_GAP * params.period
        if not (c.t < t <= c.t + gap):
            return (f" (t = {t!r} s: expected after the last step's t = {c.t!r} s by at most {_abi.MAX_TICK_GAP} "
                    f"control periods, {gap:g} s)")
    return f" (arm b's joints q[{q.size // 2}:] off the closure by more than {params.max_closure:g} (limits.closure))"


class Controller:
    """Adaptive motion + PI internal-force controller of a scenario.

    ``step(t, q, dq, f)`` takes time (s), every arm's joints q (``n_joints``, arm order, rad),
    their rates dq (``n_joints``, rad/s) and the measured internal wrenches f (``n_force``, object
    frame) and returns the ``n_joints`` joint torques (N m, arm order); the model's
    coordinate_joint says which joints are the independent coordinates. Owns its C state and memory; not
    thread-safe (one Controller per thread is; instances are independent)."""

    def __init__(self, scenario, library=None):
        self.scenario = resolve(scenario)
        self._lib = _abi.runtime()
        self._packed = pack(self.scenario, library)
        self.params = self._packed.controller
        m = self._packed.library.manifest
        self.n_coordinates, self.n_joints = int(m["n_coordinates"]), int(m["n_joints"])
        self.n_force, self.n_task = int(m["n_force"]), int(m["n_task"])
        self.n = self.n_coordinates   # as Model.n
        self.theta_names = tuple(m["theta_names"])
        self._c = _abi.Controller()
        self._memory = np.zeros(self._lib.pycoop_controller_memory_size(self._packed.library.table))
        self._tau = np.zeros(self.n_joints)
        status, message = _abi.params_message("controller", self.params)
        if status:
            raise ControllerError(_abi.Status(status), f"Controller: {message}")
        _raise(self._lib.pycoop_controller_init(ctypes.byref(self._c), ctypes.byref(self.params),
                                                _abi.as_pointer(self._memory), self._memory.size), "Controller")

    def reset(self):
        _raise(self._lib.pycoop_controller_reset(ctypes.byref(self._c)), "reset")

    def step(self, t, q, dq, f):
        n2 = self.n_joints
        t = float(as_array("t", np.ravel([t]) if np.ndim(t) == 0 else t, (1,))[0])
        q, dq, f = as_array("q", q, (n2,)), as_array("dq", dq, (n2,)), as_array("f", f, (self.n_force,))
        p = _abi.as_pointer
        status = self._lib.pycoop_controller_step_checked(ctypes.byref(self._c), t, p(q), n2, p(dq), n2, p(f),
                                                          self.n_force, p(self._tau), n2)
        what = f"step at t = {t:g} s"
        if status == _abi.Status.ERR_MEASUREMENT:
            what += _implausible(t, q, dq, f, self._c)
        _raise(status, what)
        return self._tau.copy()

    @property
    def saturated(self):
        """Joints (indices 0..n_joints-1, arm order) whose torque the last step saturated to
        ``limits.torque`` (the force integral was held at that step)."""
        mask = int(self._c.saturated)
        return tuple(i for i in range(self.n_joints) if mask >> i & 1)

    @property
    def projected(self):
        """Bodies (indices in Θ's order: arm a's links, arm b's, the object) whose estimates the
        last step projected back to physical consistency (``pycoop_controller.projected``; bodies
        from the 31st share index 30)."""
        mask = int(self._c.projected)
        return tuple(k for k in range(31) if mask >> k & 1)

    @property
    def limits(self):
        """The controller's limits: max_speed (rad/s), max_force, max_torque (n_joints, arm order,
        N m), max_position (n_joints, rad or m), max_closure (m and rad)."""
        p = self.params
        return {"max_speed": p.max_speed, "max_force": p.max_force,
                "max_torque": tuple(p.max_torque[:self.n_joints]), "max_position": tuple(p.max_position[:self.n_joints]),
                "max_closure": p.max_closure}

    def estimates(self):
        """Θ̂ (named by ``theta_names``)."""
        out = np.zeros(len(self.theta_names))
        self._lib.pycoop_controller_estimates(ctypes.byref(self._c), _abi.as_pointer(out))
        return out

    def errors(self):
        """(e_p, e_v, e_f) of the last step: rad, rad/s, and the force channels' units."""
        e = [np.zeros(self.n_coordinates), np.zeros(self.n_coordinates), np.zeros(self.n_force)]
        self._lib.pycoop_controller_errors(ctypes.byref(self._c), *[_abi.as_pointer(a) for a in e])
        return tuple(e)
