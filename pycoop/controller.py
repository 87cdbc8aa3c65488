"""The C controller (``pycoop_controller_*``) as a Python object, for testing embeddings and
driving a real robot from Python. It is the same code that ``simulate`` runs."""
import ctypes

import numpy as np

from . import _abi
from .checks import as_array
from .errors import SingularConfigurationError

__all__ = ["Controller", "ControllerError"]


class ControllerError(RuntimeError):
    """A non-zero status from the C controller; ``status`` holds the code (a ``Status``)."""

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


class Controller:
    """Adaptive motion + PI internal-force controller of a scenario.

    ``step(t, q, dq, f)`` takes time (s), both arms' joints q (2n, rad; arm a's are the
    independent coordinates), rates dq (2n, rad/s) and the measured internal force f (n_task,
    object frame) and returns the 2n joint torques (N m). Owns its C state and memory; not
    thread-safe (one Controller per thread is; instances are independent)."""

    def __init__(self, scenario, library=None):
        from ._pack import pack
        from .scenario import load_scenario
        self.scenario = load_scenario(scenario)
        self._lib = _abi.runtime()
        self._packed = pack(self.scenario, library)
        self.params = self._packed.controller
        m = self._packed.library.manifest
        self.n, self.n_task = int(m["n_joints"]), int(m["n_task"])
        self.theta_names = tuple(m["theta_names"])
        self._c = _abi.Controller()
        self._memory = np.zeros(self._lib.pycoop_controller_memory_size(self._packed.library.table))
        self._tau = np.zeros(2 * self.n)
        _raise(self._lib.pycoop_controller_init(ctypes.byref(self._c), ctypes.byref(self.params),
                                                _abi.as_pointer(self._memory), self._memory.size), "Controller")

    def reset(self):
        _raise(self._lib.pycoop_controller_reset(ctypes.byref(self._c)), "reset")

    def step(self, t, q, dq, f):
        n2 = 2 * self.n
        t = float(as_array("t", np.ravel([t]) if np.ndim(t) == 0 else t, (1,))[0])
        q, dq, f = as_array("q", q, (n2,)), as_array("dq", dq, (n2,)), as_array("f", f, (self.n_task,))
        p = _abi.as_pointer
        status = self._lib.pycoop_controller_step_checked(ctypes.byref(self._c), t, p(q), n2, p(dq), n2, p(f),
                                                          self.n_task, p(self._tau), n2)
        _raise(status, f"step at t = {t:g} s")
        return self._tau.copy()

    def estimates(self):
        """Θ̂ (named by ``theta_names``)."""
        out = np.zeros(len(self.theta_names))
        self._lib.pycoop_controller_estimates(ctypes.byref(self._c), _abi.as_pointer(out))
        return out

    def errors(self):
        """(e_p, e_v, e_f) of the last step: rad, rad/s, and the force channels' units."""
        e = [np.zeros(self.n), np.zeros(self.n), np.zeros(self.n_task)]
        self._lib.pycoop_controller_errors(ctypes.byref(self._c), *[_abi.as_pointer(a) for a in e])
        return tuple(e)
