"""The C controller (``pycoop_controller_*``) as a Python object, for testing embeddings and
driving a real robot from Python. It is the same code that ``simulate`` runs."""
import ctypes

import numpy as np

from . import _cstructs, layout
from .checks import as_array
from .errors import SingularConfigurationError

__all__ = ["Controller", "ControllerError"]


class ControllerError(RuntimeError):
    """A non-zero status from the C controller; ``status`` holds the code."""

    def __init__(self, status, message):
        super().__init__(message)
        self.status = status


def _raise(lib, status, what):
    if status:
        text = lib.pycoop_status_message(status).decode()
        if status == 3:
            raise SingularConfigurationError(f"{what}: {text} (status {status})")
        raise ControllerError(status, f"{what}: {text} (status {status})")


class Controller:
    """Adaptive motion + PI internal-force controller of a scenario.

    ``step(t, q, dq, f)`` takes time (s), both arms' joints q (2n, rad; arm a's are the
    independent coordinates), rates dq (2n, rad/s) and the measured internal force f (n,
    object frame) and returns the 2n joint torques (N m). Owns its C state; not thread-safe
    (one Controller per thread is; instances are independent)."""

    def __init__(self, scenario):
        from .scenario import load_scenario
        from .simulation import build_params
        self.scenario = load_scenario(scenario)
        self._lib = _cstructs.runtime()
        self.params, _ = build_params(self.scenario)
        self._c = _cstructs.Controller()
        self._tau = np.zeros(6)
        _raise(self._lib, self._lib.pycoop_controller_init(ctypes.byref(self._c), ctypes.byref(self.params)),
               "Controller")

    def reset(self):
        _raise(self._lib, self._lib.pycoop_controller_reset(ctypes.byref(self._c)), "reset")

    def step(self, t, q, dq, f):
        t = float(as_array("t", np.ravel([t]) if np.ndim(t) == 0 else t, (1,))[0])
        q, dq, f = as_array("q", q, (6,)), as_array("dq", dq, (6,)), as_array("f", f, (3,))
        p = _cstructs.as_pointer
        status = self._lib.pycoop_controller_step_checked(ctypes.byref(self._c), t, p(q), 6, p(dq), 6, p(f), 3,
                                                          p(self._tau), 6)
        _raise(self._lib, status, f"step at t = {t:g} s")
        return self._tau.copy()

    def estimates(self):
        """Θ̂ (named by ``theta_names``)."""
        out = np.zeros(len(layout.theta_names()))
        self._lib.pycoop_controller_estimates(ctypes.byref(self._c), _cstructs.as_pointer(out))
        return out

    @property
    def theta_names(self):
        return layout.theta_names()

    def errors(self):
        """(e_p, e_v, e_f) of the last step: rad, rad/s, N."""
        e = [np.zeros(3) for _ in range(3)]
        self._lib.pycoop_controller_errors(ctypes.byref(self._c), *[_cstructs.as_pointer(a) for a in e])
        return tuple(e)
