"""The closed-chain model of a scenario, evaluated by the compiled C kernels.

``Model`` holds a scenario's parameters (kin, Θ) and one buffer set per kernel: a Model
is cheap to call but not thread-safe (make one per thread).
"""
import math

import numpy as np

from . import layout
from ._library import Kernel, manifest
from .checks import as_array
from .errors import ScenarioError, SingularConfigurationError

__all__ = ["Model", "check_start", "SINGULAR_TOLERANCE"]

#: A configuration is singular when det(J_i)/(l1 l2) = sin(q2) of either arm, or
#: 1 − cos²(q2) of arm b's inverse kinematics, falls below this.
SINGULAR_TOLERANCE = 1e-6
_NO_DQ = object()


def _check_health(health, what):
    labels = ("arm a's Jacobian", "arm b's Jacobian", "arm b's inverse kinematics (reach)")
    values = [float(v) for v in health]
    if not all(math.isfinite(v) for v in values):
        raise SingularConfigurationError(f"{what}: the closure has no solution (arm b cannot reach its grasp)")
    for value, label in zip(values, labels):
        if abs(value) < SINGULAR_TOLERANCE or (label.endswith("(reach)") and value < 0):
            raise SingularConfigurationError(
                f"{what}: {label} is singular (measure {value:.3g} < {SINGULAR_TOLERANCE:g}); "
                "the closed-chain model is not defined here")


class Model:
    """Closed-chain model of two arms (n joints each) and one object.

    Parameters
    ----------
    scenario : Scenario or str
        A scenario or the path/built-in name of one.
    theta : array_like, optional
        Θ to evaluate with (defaults to the scenario's true values, ``theta()``).
    """

    def __init__(self, scenario, theta=None):
        from .scenario import load_scenario
        self.scenario = load_scenario(scenario)
        self.n = int(manifest()["n"])
        self.theta_names = layout.theta_names()
        self.kin = layout.pack_kin(self.scenario)
        self._theta = layout.pack_theta(self.scenario) if theta is None else \
            as_array("theta", theta, (len(self.theta_names),))
        self._kernels = {}

    def _k(self, name):
        if name not in self._kernels:
            self._kernels[name] = Kernel(name)
        return self._kernels[name]

    def theta(self):
        """Θ of this model (true scenario values unless given), named by ``theta_names``."""
        return self._theta.copy()

    def _q(self, q, dq=_NO_DQ):
        # a sentinel, not None: terms(q, None) must be refused as a bad dq, not mis-unpacked
        q = as_array("q", q, (self.n,))
        return q if dq is _NO_DQ else (q, as_array("dq", dq, (self.n,)))

    def dependent(self, q):
        """q_c = Ω(q): arm b's joints (rad) closing the chain (closed-form, elbow branch)."""
        out = self._k("closure")(self._q(q), self.kin)
        _check_health(out["health"], "dependent(q)")
        return out["qc"]

    def closure_residual(self, q):
        """Arm b's end-effector pose minus the grasp pose the object asks for (m, m, rad)."""
        return self._k("closure")(self._q(q), self.kin)["residual"]

    def terms(self, q, dq):
        """Closed-chain terms at (q, q̇): H, N (2n×n), G (2n), B (n×2n), T (2n×n), E = TᵀH,
        Tdot, A, and q_c. Raises SingularConfigurationError near a singularity."""
        q, dq = self._q(q, dq)
        out = self._k("terms")(q, dq, self.kin, self._theta)
        _check_health(out.pop("health"), "terms(q, dq)")
        return out

    def forward_dynamics(self, q, dq, tau, d=None, d_o=None):
        """Closed-chain forward dynamics of the plant.

        Parameters
        ----------
        q, dq : (n,) independent joints (rad) and rates (rad/s).
        tau : (2n,) joint torques of arm a then arm b, N m.
        d : (2n,) joint disturbances d_t, N m (default 0).
        d_o : (n,) disturbance wrench on the object, N, N, N m (default 0).

        Returns
        -------
        ddq : (n,) rad/s²
        F : (2, n) wrench each arm applies to the object at its grasp, world axes.
        """
        out = self.forward_dynamics_full(q, dq, tau, d, d_o)
        return out["ddq"], out["F"]

    def forward_dynamics_full(self, q, dq, tau, d=None, d_o=None):
        """As ``forward_dynamics`` but returns a dict with ddq, f (internal force), F, qc."""
        q, dq = self._q(q, dq)
        tau = as_array("tau", tau, (2 * self.n,))
        d = np.zeros(2 * self.n) if d is None else as_array("d", d, (2 * self.n,))
        d_o = np.zeros(self.n) if d_o is None else as_array("d_o", d_o, (self.n,))
        out = self._k("forward_dynamics")(q, dq, tau, d, d_o, self.kin, self._theta)
        _check_health(out.pop("health"), "forward_dynamics")
        out["F"] = out["F"].reshape(2, self.n)
        out["qc"] = _wrap(out["qc"])
        return out

    def regressor(self, q, dq, dqr, ddqr):
        """W (2n×p) with W Θ = H q̈_r + N q̇_r + G; columns named by ``theta_names``."""
        q, dq = self._q(q, dq)
        dqr = as_array("dqr", dqr, (self.n,))
        ddqr = as_array("ddqr", ddqr, (self.n,))
        return self._k("regressor")(q, dq, dqr, ddqr, self.kin)["W"]

    def object_state(self, q, dq):
        """Object pose (x, y, φ) and velocity from arm a's joints."""
        q, dq = self._q(q, dq)
        out = self._k("object_state")(q, dq, self.kin)
        return out["pose"], out["dpose"]

    def energy(self, q, dq):
        """(kinetic, potential) energy of arms and object, J."""
        q, dq = self._q(q, dq)
        out = self._k("energy")(q, dq, self.kin, self._theta)
        return float(out["kinetic"][0]), float(out["potential"][0])

    def desired(self, pose, dpose, ddpose):
        """Arm a's q_d, q̇_d, q̈_d that move the object along (pose, velocity, acceleration)."""
        args = [as_array(nm, v, (3,)) for nm, v in (("pose", pose), ("dpose", dpose), ("ddpose", ddpose))]
        out = self._k("desired")(*args, self.kin)
        health = out.pop("health")
        _check_health([health[0], 1.0, health[1]], "desired(pose)")
        return _wrap(out["qd"]), out["dqd"], out["ddqd"]


def _wrap(angles):
    """Angles to [−π, π] (the kernels may return any 2π branch where only trig matters)."""
    return np.remainder(np.asarray(angles) + np.pi, 2 * np.pi) - np.pi


def start_pose(scenario):
    """Object pose at the trajectory's first point (t = 0), m, m, rad."""
    tr = scenario.sections["trajectory"]
    return np.array([tr["center"][0] - np.sqrt(2.0) * tr["radius"], tr["center"][1], tr["orientation"]])


def check_start(scenario):
    """Raise ScenarioError if the starting grasp is unreachable or singular."""
    model = Model(scenario)
    pose = start_pose(scenario)
    where = f"{scenario.source}: the starting grasp (arms[].base, arms[].grasp, arms[].links, trajectory.center)"
    out = model._k("desired")(pose, np.zeros(3), np.zeros(3), model.kin)
    out["qd"] = _wrap(out["qd"])
    try:
        _check_health([out["health"][0], 1.0, out["health"][1]], "arm a (arms[0])")
        _check_health(model._k("closure")(out["qd"], model.kin)["health"], "arm b (arms[1])")
    except SingularConfigurationError as exc:
        raise ScenarioError(f"{where}: {exc}") from None
