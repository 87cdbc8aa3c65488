"""The closed-chain model of a scenario, evaluated by a model library's compiled C kernels.

As in Pinocchio, a ``Model`` is the constant description (its model library, dimensions,
names, kin and Θ) and a ``Data`` holds the working buffers (``model.create_data()``). The
functions of this module take both: ``terms(model, data, q, dq)``. A Model may be shared
between threads; a Data may not. ``Model``'s methods of the same names are conveniences that
use one Data per thread.

Many states in one call: every kernel function also takes its state arguments with a leading
batch dimension — ``regressor(model, data, Q, DQ, DQR, DDQR)`` with arrays of shape (k, n)
returns W of shape (k, 2n, p) — and evaluates the k states in one C call per kernel
(``pycoop_kernel_eval_batch``), with results equal bit for bit to k single calls on the same
Data (a spatial model's closure is solved state after state, each warm-started from the one
before, as k calls would). A 2-D q is a batch, except the column (n, 1), which stays one state.
Errors name the first failing state (``..., state 17: ...``).
"""
import ctypes
import math
import threading

import numpy as np

from . import _abi, _library, mechanisms
from ._library import VERDICT_INPUT, VERDICT_NONFINITE, VERDICT_OK, VERDICT_UNHEALTHY
from .arrays import as_array
from .errors import NumericalOverflowError, ScenarioError, SingularConfigurationError
from .scenario import load_scenario

__all__ = ["Model", "Data", "dependent", "closure_residual", "terms", "forward_dynamics", "constrained_dynamics",
           "CLOSURE_TOLERANCE",
           "forward_dynamics_full", "regressor", "object_state", "energy", "desired", "frames", "check_start"]

#: How far (m, rad; rad/s relative to the largest rate) a full-coordinate state may be off the
#: closure, or its rates off the closure's derivative, for ``constrained_dynamics``
CLOSURE_TOLERANCE = 1e-9


_NO_DQ = object()
_HEALTH_LABELS = ("arm a's Jacobian", "arm b's Jacobian", "arm b's inverse kinematics (reach)")
_DESIRED_LABELS = ("arm a's Jacobian", "arm a's inverse kinematics (reach)")


def _check_health(model, health, what, labels=_HEALTH_LABELS, unreachable="arm b cannot reach its grasp"):
    values = [float(v) for v in health]
    if not all(math.isfinite(v) for v in values):
        raise SingularConfigurationError(f"{what}: the closure has no solution ({unreachable})")
    for value, label in zip(values, labels):
        if value < model.singular_tolerance:
            raise SingularConfigurationError(
                f"{what}: {label} is singular (measure {value:.3g} < {model.singular_tolerance:g}); "
                "the closed-chain model is not defined here")


def _finite(what, out):
    """``out`` (a dict of kernel outputs) unchanged, or NumericalOverflowError naming the output:
    the inputs were finite and the configuration healthy, so a non-finite result overflowed."""
    for name, value in out.items():
        if not np.all(np.isfinite(value)):
            raise NumericalOverflowError(f"{what}: {name} is not finite (numerical overflow) although the "
                                         "inputs are; use smaller inputs")
    return out


class Model:
    """Closed-chain model of N arms and one object (docs/model-layout.md): ``n_coordinates``
    independent coordinates q, ``n_carried`` carried ones qc closing the chain, ``n_joints`` joints
    of all arms in arm order (τ, d), ``n_force`` internal-wrench channels f and an
    ``n_task``-dimensional object motion and wrench.

    Parameters
    ----------
    scenario : Scenario or str
        A scenario or the path/built-in name of one.
    theta : array_like, optional
        Θ to evaluate with (defaults to the scenario's true values, ``theta()``).
    library : ModelLibrary, optional
        The compiled model to evaluate with (default: the built-in planar model for a planar
        scenario; for a spatial one its library from the cache, generated there on first use).

    Raises
    ------
    ScenarioError
        When the scenario's starting grasp is unreachable or singular (``check_start``).
    """

    def __init__(self, scenario, theta=None, library=None):
        self.scenario = load_scenario(scenario)
        self.mechanism = mechanisms.of(self.scenario)
        unresolved = self.mechanism.unresolved(self.scenario)
        if unresolved:
            raise ScenarioError(f"{self.scenario.source}: {', '.join(unresolved)} = \"auto\": choose it first "
                                "(pycoop.defaults.with_starts or resolve; simulate, Controller and the CLI do)")
        self.library = library or library_for(self.scenario)
        m = self.library.manifest
        #: the dimensions of the model table (docs/model-layout.md)
        self.n_coordinates, self.n_carried = int(m["n_coordinates"]), int(m["n_carried"])
        self.n_joints, self.n_arms = int(m["n_joints"]), int(m["n_arms"])
        self.n_joints_per_arm = tuple(int(k) for k in m["arm_joints"])
        self.coordinate_joint = tuple(int(j) for j in m["coordinate_joint"])
        self.n_force, self.n_task = int(m["n_force"]), int(m["n_task"])
        #: the independent coordinates (for the modules still written for two equal arms, where
        #: it is the joints of one arm)
        self.n = self.n_coordinates
        self.singular_tolerance = float(m["singular_tolerance"])
        #: how arm b's joints are found: the kernels' closed form or Newton from a warm start
        self.closure = NEWTON if self.mechanism.has("newton_closure") else CLOSED_FORM
        self.kin_names = tuple(m["kin_names"])
        self.theta_names = tuple(m["theta_names"])
        self.kin = pack_kin(self.scenario, self.library)
        self.kin.setflags(write=False)
        self._theta = pack_theta(self.scenario, library=self.library) if theta is None else \
            as_array("theta", theta, (len(self.theta_names),))
        self._theta.setflags(write=False)
        self._zeros = {size: np.zeros(size) for size in {self.n_coordinates, self.n_carried, self.n_joints,
                                                           self.n_task}}
        for zeros in self._zeros.values():
            zeros.setflags(write=False)
        self._local = threading.local()
        check_start(self.scenario, self)

    def create_data(self):
        """A new ``Data`` (working buffers) for this model."""
        return Data(self)

    def theta(self):
        """Θ of this model (true scenario values unless given), named by ``theta_names``."""
        return self._theta.copy()

    def _data(self):
        data = getattr(self._local, "data", None)
        if data is None:
            data = self._local.data = Data(self)
        return data

    def dependent(self, q):
        """q_c = Ω(q): arm b's joints (rad) closing the chain (closed-form, elbow branch)."""
        return dependent(self, self._data(), q)

    def closure_residual(self, q):
        """Arm b's end-effector pose minus the grasp pose the object asks for (m, m, rad)."""
        return closure_residual(self, self._data(), q)

    def terms(self, q, dq):
        """Closed-chain terms at (q, q̇); see ``pycoop.model.terms``."""
        return terms(self, self._data(), q, dq)

    def forward_dynamics(self, q, dq, tau, d=None, d_o=None):
        """(q̈, F); see ``pycoop.model.forward_dynamics``."""
        return forward_dynamics(self, self._data(), q, dq, tau, d, d_o)

    def forward_dynamics_full(self, q, dq, tau, d=None, d_o=None):
        """dict with ddq, f, F, qc; see ``pycoop.model.forward_dynamics_full``."""
        return forward_dynamics_full(self, self._data(), q, dq, tau, d, d_o)

    def constrained_dynamics(self, q, dq, tau, tolerance=CLOSURE_TOLERANCE):
        """Every arm's q̈ and the grasp wrenches F (n_arms, 6) at a full-coordinate state; see
        ``pycoop.model.constrained_dynamics``."""
        return constrained_dynamics(self, self._data(), q, dq, tau, tolerance)

    def regressor(self, q, dq, dqr, ddqr):
        """W (2n×p); see ``pycoop.model.regressor``."""
        return regressor(self, self._data(), q, dq, dqr, ddqr)

    def object_state(self, q, dq):
        """Object pose and velocity; see ``pycoop.model.object_state``."""
        return object_state(self, self._data(), q, dq)

    def energy(self, q, dq):
        """(kinetic, potential) energy, J; see ``pycoop.model.energy``."""
        return energy(self, self._data(), q, dq)

    def desired(self, pose, dpose, ddpose):
        """Arm a's q_d, q̇_d, q̈_d; see ``pycoop.model.desired``."""
        return desired(self, self._data(), pose, dpose, ddpose)

    def split_joints(self, joints):
        """(q, qc): the independent and carried coordinates of every arm's joints ``joints`` (…,
        n_joints, arm order), by ``coordinate_joint`` (docs/redundancy.md)."""
        joints = np.asarray(joints)
        if joints.shape[-1:] != (self.n_joints,):
            raise ValueError(f"joints: expected every arm's {self.n_joints} joints in the last axis (arm order), "
                             f"got shape {joints.shape}")
        order = list(self.coordinate_joint)
        return joints[..., order[:self.n_coordinates]], joints[..., order[self.n_coordinates:]]

    def arm_order(self, q, qc):
        """Every arm's joints in arm order (…, n_joints) from the independent coordinates q (…,
        n_coordinates) and the carried ones qc (…, n_carried): ``split_joints`` undone."""
        q, qc = np.asarray(q, dtype=float), np.asarray(qc, dtype=float)
        joints = np.empty(q.shape[:-1] + (self.n_joints,))
        joints[..., list(self.coordinate_joint)] = np.concatenate([q, qc], axis=-1)
        return joints

    def frames(self, q, qc=None):
        """World origins of every arm's frames (3 × Σ(n_i + 2), m); see ``pycoop.model.frames``."""
        return frames(self, self._data(), q, qc)


class Data:
    """Working buffers of one ``Model``: one kernel (with its input, output and work arrays)
    per generated function, made on first use, and — in a spatial model — ``qc``, the warm start
    of the closure (arm b's ``start``, then the last solution; ``start_qc``, the start, is the
    retry where Newton fails from ``qc``). Not thread-safe: one Data per
    thread."""

    def __init__(self, model):
        self.model = model
        self._kernels = {}
        self.qc = model.mechanism.warm_start(model.scenario, model.n_carried)
        self.start_qc = self.qc.copy()
        self.start_qc.setflags(write=False)

    def kernel(self, name):
        kernel = self._kernels.get(name)
        if kernel is None:
            kernel = self._kernels[name] = self.model.library.kernel(name)
        return kernel


def _q(model, q, dq=_NO_DQ):
    # a sentinel, not None: terms(q, None) must be refused as a bad dq, not mis-unpacked
    q = as_array("q", q, (model.n_coordinates,))
    return q if dq is _NO_DQ else (q, as_array("dq", dq, (model.n_coordinates,)))


def library_for(scenario):
    """The compiled model of a scenario (its kind's: the built-in planar one, or a spatial
    scenario's from the cache)."""
    return mechanisms.of(scenario).library_for(scenario)


def pack_kin(scenario, library=None):
    """The kin vector of a scenario (its kind's ``pack_kin``)."""
    return mechanisms.of(scenario).pack_kin(scenario, library)


def pack_theta(scenario, object_mass=None, object_inertia=None, arm_scale=1.0, library=None, object_com=None):
    """Θ of a scenario (true values unless overridden; its kind's ``pack_theta``; ``object_com``
    where the kind's object has a centre of mass off its frame)."""
    return mechanisms.of(scenario).pack_theta(scenario, object_mass, object_inertia, arm_scale, library, object_com)


def _no_qc(model):
    """The qc input of the planar kernels, which compute q_c = Ω(q) in closed form themselves."""
    return model._zeros[model.n_carried]


def _evaluate(model, data, name, what, inputs, names, labels=_HEALTH_LABELS,
              unreachable="arm b cannot reach its grasp", finite=True, outputs=True):
    """The outputs (dict, without health; None where not ``outputs``) of kernel ``name`` at one
    state, judged: health checked (raising SingularConfigurationError with ``labels``), then — if
    ``finite`` — every other output finite (NumericalOverflowError).

    ``inputs`` are in the kernel's order; ``names`` names the user's arguments among them (None
    for the model's own: qc, kin, Θ). They go to C as they are when they are finite float64
    arrays of the right size (the binding checks that in C); otherwise each is converted and
    checked by ``as_array``, which raises naming it and the shape expected."""
    kernel = data.kernel(name)
    verdict, out = kernel.checked(inputs, outputs)
    if verdict == VERDICT_OK:   # the common case, kept short: this is the per-call overhead
        return out
    if verdict == VERDICT_INPUT:
        names = tuple(names) + (None,) * (len(inputs) - len(names))
        inputs = tuple(value if nm is None else as_array(nm, value, (shape[0],))
                       for nm, value, shape in zip(names, inputs, kernel.input_shapes))
        verdict, out = kernel.checked(inputs, outputs)
        if verdict == VERDICT_INPUT:
            raise ValueError(f"{what}: input {kernel.input_names[out]} is not usable (expected "
                             f"{kernel.input_shapes[out][0]} finite real numbers)")
    if verdict == VERDICT_UNHEALTHY:
        _check_health(model, out["health"], what, labels, unreachable)
    if verdict == VERDICT_NONFINITE and finite:
        _finite(what, {key: value for key, value in out.items() if key != "health"})
    if verdict != VERDICT_OK:
        out.pop("health", None)
        if not outputs:
            return None
    return out


def _newton(model, q, warm, name):
    """(status, qc, residual) of the runtime's Newton on the closure at arm a's q from the warm
    start ``warm`` (not changed): ``name`` pycoop_closure_follow or pycoop_closure_solve."""
    qc, residual = warm.copy(), np.zeros(model.n_carried)
    solve = _library.closure_solver(name)
    if solve is not None:   # the same runtime function, called from C (a fraction of ctypes' cost)
        status = solve(model.library.table, model.kin, q, qc, residual)[0]
    else:
        p = _abi.as_pointer
        status = getattr(_abi.runtime(), name)(model.library.table, p(model.kin), p(q), p(qc), p(residual),
                                               ctypes.byref(ctypes.c_int()))
    return status, qc, residual


def _solve_closure(model, data, q, what):
    """Arm b's joints at arm a's q: the runtime's Newton following the branch of the last solution
    ``data.qc`` (pycoop_closure_follow: refused where it would jump farther than
    PYCOOP_CLOSURE_MAX_CORRECTION) and, where that fails, Newton from arm b's ``start``
    (pycoop_closure_solve). So a call near the last one continues its branch, and any other
    answers as on a fresh Model. (qc, residual); SingularConfigurationError where both fail."""
    status, qc, residual = _newton(model, q, data.qc, "pycoop_closure_follow")
    start = data.start_qc
    if status:
        status, qc, residual = _newton(model, q, start, "pycoop_closure_solve")
    if status:
        name = _abi.Status(status).name
        # which arm: the health (|det J_a|, |det J_b|) where the Newton stopped
        health = data.kernel("closure")(q, qc if np.all(np.isfinite(qc)) else data.qc, model.kin)["health"]
        low = [label for label, value in zip(_HEALTH_LABELS, health) if not value >= model.singular_tolerance]
        if status == _abi.Status.ERR_HALF_TURN:
            why = "arm b's tip is turned by 180° from its grasp: another root of the closure"
        elif low:
            why = f"{', '.join(low)} singular (|det J| below {model.singular_tolerance:g})"
        else:
            why = "the grasp is out of arm b's reach from this branch"
        tried = "" if np.array_equal(data.qc, start) else f" and from arm b's start {np.round(start, 4).tolist()}"
        raise SingularConfigurationError(
            f"{what}: arm b's closure failed from the warm start {np.round(data.qc, 4).tolist()}{tried} "
            f"({_abi.status_message(status)}, {name}): {why}")
    data.qc = qc
    return qc, residual


def dependent(model, data, q):
    """q_c = Ω(q): arm b's joints closing the chain (rad; m for prismatic joints). Planar: the
    closed form (elbow branch); spatial: Newton from the last solution (first: arm b's start).
    With q of shape (k, n): (k, n)."""
    if _batched(model, q):
        (q,) = _states(None, ("q", q, model.n_coordinates))
        return model.closure.dependent_batch(model, data, q)
    return model.closure.dependent(model, data, _q(model, q))


def closure_residual(model, data, q):
    """Arm b's end-effector pose minus the grasp pose the object asks for (m, rad), at q_c =
    ``dependent(q)`` (spatial: position error, then rotation error, world axes).

    Raises SingularConfigurationError where arm b cannot reach (the closure has no solution).
    With q of shape (k, n): (k, n_task)."""
    if _batched(model, q):
        (q,) = _states(None, ("q", q, model.n_coordinates))
        return model.closure.residual_batch(model, data, q)
    return model.closure.residual(model, data, _q(model, q))


def terms(model, data, q, dq):
    """Closed-chain terms at (q, q̇): H, N (2n×n), G (2n), B (n_task×2n), T (2n×n), E = TᵀH,
    Tdot, A, and q_c. Raises SingularConfigurationError near a singularity.

    With q, dq of shape (k, n): each output with a leading dimension k (module docstring)."""
    if model.closure.kernels_close and type(q) is np.ndarray and q.ndim == 1:   # one state: the short path
        verdict, out = data.kernel("terms").checked((q, model._zeros[model.n_carried], dq, model.kin, model._theta))
        if verdict == VERDICT_OK:
            out["qc"] = out.pop("omega")
            return out
    if _batched(model, q):
        return _terms_batch(model, data, q, dq)
    q, dq = model.closure.state(model, q, dq)
    qc = model.closure.qc(model, data, q, "terms(q, dq)")
    out = _evaluate(model, data, "terms", "terms(q, dq)", (q, qc, dq, model.kin, model._theta), ("q", None, "dq"))
    out["qc"] = out.pop("omega") if "omega" in out else qc.copy()
    return out


def forward_dynamics(model, data, q, dq, tau, d=None, d_o=None):
    """Closed-chain forward dynamics of the plant.

    Parameters
    ----------
    q, dq : (n,) independent joints (rad) and rates (rad/s).
    tau : (2n,) joint torques of arm a then arm b, N m.
    d : (2n,) joint disturbances d_t, N m (default 0).
    d_o : (n_task,) disturbance wrench on the object (default 0).

    Returns
    -------
    ddq : (n,) rad/s²
    F : (2, n_task) wrench each arm applies to the object at its grasp, world axes.
    """
    out = forward_dynamics_full(model, data, q, dq, tau, d, d_o)
    return out["ddq"], out["F"]


def forward_dynamics_full(model, data, q, dq, tau, d=None, d_o=None):
    """As ``forward_dynamics`` but returns a dict with ddq, f (internal force), F, qc.

    With q, dq of shape (k, n), tau (and d, d_o where given) of shape (k, 2n) and (k, n_task):
    each output with a leading dimension k (module docstring)."""
    if _batched(model, q):
        return _forward_dynamics_batch(model, data, q, dq, tau, d, d_o)
    d = model._zeros[model.n_joints] if d is None else d
    d_o = model._zeros[model.n_task] if d_o is None else d_o
    q, dq = model.closure.state(model, q, dq)
    qc = model.closure.qc(model, data, q, "forward_dynamics")
    out = _evaluate(model, data, "forward_dynamics", "forward_dynamics",
                    (q, qc, dq, tau, d, d_o, model.kin, model._theta), ("q", None, "dq", "tau", "d", "d_o"))
    out["F"] = out["F"].reshape(model.n_arms, model.n_task)
    out["qc"] = _wrap(out.pop("omega")) if "omega" in out else qc.copy()
    return out


def constrained_dynamics(model, data, q, dq, tau, tolerance=CLOSURE_TOLERANCE):
    """The closed chain's forward dynamics in full coordinates (docs/full-coordinates.md).

    Parameters
    ----------
    q, dq, tau : (n_joints,)
        Every arm's joints (rad, m), rates and torques (N m, N), concatenated in arm order (arm
        a's first; ``Model.n_joints_per_arm`` says how many each). q must close the chain and dq
        satisfy the closure's derivative, each within ``tolerance``.

    Returns
    -------
    ddq : (n_joints,)
        Every arm's joint accelerations, arm order.
    F : (n_arms, 6)
        F[i]: the wrench arm i applies to the object at its grasp point, world axes (force N,
        moment N m).

    Raises
    ------
    ValueError
        naming the residual, where q is off the closure or dq off its derivative.
    SingularConfigurationError
        at a singular configuration of the model's coordinates.
    """
    mechanisms.require(model, "newton_closure", "constrained_dynamics (every arm's joints given)")
    nt, nq = model.n_joints, model.n_coordinates
    q, dq, tau = (as_array(name, v, (nt,)) for name, v in (("q", q), ("dq", dq), ("tau", tau)))
    order = np.asarray(model.coordinate_joint)
    qi, qc, dqi = q[order[:nq]], q[order[nq:]], dq[order[:nq]]
    what = "constrained_dynamics"
    residual = _evaluate(model, data, "closure", what, (qi, qc, model.kin), ("q", None))["residual"]
    worst = float(np.max(np.abs(residual)))
    if not worst <= tolerance:
        k = int(np.argmax(np.abs(residual)))
        raise ValueError(f"{what}: q does not close the chain: the closure residual is {worst:.3g} (m or rad; "
                         f"arms[{1 + k // model.n_task}]'s tip off its grasp, entry {k}) > the tolerance {tolerance:g}")
    t = _evaluate(model, data, "terms", what, (qi, qc, dqi, model.kin, model._theta), ("q", None, "dq"))
    rates = t["T"] @ dqi
    off = float(np.max(np.abs(dq - rates)))
    if not off <= tolerance * max(1.0, float(np.max(np.abs(dq)))):
        j = int(np.argmax(np.abs(dq - rates)))
        raise ValueError(f"{what}: dq does not satisfy the closure's derivative: joint {j} (arm order) is off "
                         f"the rate the other joints give it by {off:.3g} > the tolerance {tolerance:g} (relative "
                         "to the largest rate)")
    zeros_t, zeros_o = model._zeros[nt], model._zeros[model.n_task]
    out = _evaluate(model, data, "forward_dynamics", what,
                    (qi, qc, dqi, tau, zeros_t, zeros_o, model.kin, model._theta), ("q", None, "dq", "tau"))
    return t["T"] @ out["ddq"] + t["Tdot"] @ dqi, out["F"].reshape(model.n_arms, 6)


def regressor(model, data, q, dq, dqr, ddqr):
    """W (2n×p) with W Θ = H q̈_r + N q̇_r + G; columns named by ``theta_names``.

    With every argument of shape (k, n): W of shape (k, 2n, p) (module docstring)."""
    if model.closure.kernels_close and type(q) is np.ndarray and q.ndim == 1:   # one state: the short path
        zeros, kin = model._zeros[model.n_carried], model.kin
        if data.kernel("closure").checked((q, zeros, kin), False)[0] == VERDICT_OK:
            verdict, out = data.kernel("regressor").checked((q, zeros, dq, dqr, ddqr, kin))
            if verdict == VERDICT_OK:
                return out["W"]
    if _batched(model, q):
        return _regressor_batch(model, data, q, dq, dqr, ddqr)
    q = model.closure.state(model, q)
    qc = model.closure.qc_reachable(model, data, q, "regressor")
    return _evaluate(model, data, "regressor", "regressor", (q, qc, dq, dqr, ddqr, model.kin),
                     ("q", None, "dq", "dqr", "ddqr"))["W"]


def object_state(model, data, q, dq):
    """Object pose and velocity from arm a's joints: planar ((x, y, φ), its rate); spatial
    ((position (3), rotation (3×3)), twist (v, ω; world axes)) of the object frame (its origin, not
    the COM where ``[object] com`` is not 0); with q, dq of shape (k, n), each with a leading
    dimension k."""
    if _batched(model, q):
        return _object_state_batch(model, data, q, dq)
    q, dq = _q(model, q, dq)
    out = data.kernel("object_state")(q, dq, model.kin)   # arm a's kinematics: defined at its singularities
    if not all(np.all(np.isfinite(v)) for v in out.values()):
        model.closure.qc_reachable(model, data, q, "object_state")
    return model.mechanism.object_state(_finite("object_state", out))


def frames(model, data, q, qc=None):
    """World origins (m, 3 × 2(n + 2)) of arm a's base, joint 1..n frames and tip, then arm b's,
    from the model's own forward kinematics (the generated ``frames`` kernel of a spatial model).

    Parameters
    ----------
    q : array_like (n,)
        Arm a's joints (rad; m for prismatic joints).
    qc : array_like (n,), optional
        Arm b's joints; default: solved by the closure's Newton from ``data.qc``.

    With q (and qc) of shape (k, n): (k, 3, 2(n + 2)).

    Raises
    ------
    ValueError
        When the model has no frames kernel (the planar model leaves that slot empty).
    """
    if "frames" not in model.library.functions:
        raise ValueError(f"model {model.library.name!r} has no frames kernel (only spatial models "
                         "generate one); its arms cannot be drawn in 3-D")
    if _batched(model, q):
        return _frames_batch(model, data, q, qc)
    q = _q(model, q)
    qc = model.closure.qc_reachable(model, data, q, "frames") if qc is None else as_array("qc", qc, (model.n_carried,))
    return _finite("frames", data.kernel("frames")(q, qc, model.kin))["points"]


def energy(model, data, q, dq):
    """(kinetic, potential) energy of arms and object, J; with q, dq of shape (k, n), two arrays
    of shape (k,)."""
    if _batched(model, q):
        return _energy_batch(model, data, q, dq)
    q = model.closure.state(model, q)
    qc = model.closure.qc_reachable(model, data, q, "energy")
    out = _evaluate(model, data, "energy", "energy", (q, qc, dq, model.kin, model._theta), ("q", None, "dq"))
    return float(out["kinetic"][0]), float(out["potential"][0])


def desired(model, data, pose, dpose, ddpose):
    """Arm a's q_d, q̇_d, q̈_d that move the object along (pose, velocity, acceleration) — the
    planar model's closed form; a spatial model's controller solves it by Newton in C. With
    pose, dpose, ddpose of shape (k, 3): each of shape (k, n)."""
    mechanisms.require(model, "closed_form_desired", "desired(pose, ...)")
    if _batched(model, pose, 3):
        return _desired_batch(model, data, pose, dpose, ddpose)
    args = [as_array(nm, v, (3,)) for nm, v in (("pose", pose), ("dpose", dpose), ("ddpose", ddpose))]
    out = data.kernel("desired")(*args, _no_qc(model), model.kin)
    _check_health(model, out.pop("health"), "desired(pose)", _DESIRED_LABELS)
    _finite("desired(pose)", out)
    return _wrap(out["qd"]), out["dqd"], out["ddqd"]


# ---- many states in one call: the batched forms of the functions above ----

def _batched(model, q, size=None):
    """Whether ``q`` holds many states: 2-D, other than the column (size, 1) (size: default n)."""
    try:
        shape = q.shape if type(q) is np.ndarray else np.shape(q)
    except ValueError:   # ragged: as_array refuses it, naming the argument
        return False
    return len(shape) == 2 and shape != ((size or model.n_coordinates), 1)


def _states(k, *args):
    """Each (name, value, size) as a checked (k, size) float64 array; k from the first if None."""
    if k is None:
        name, value, size = args[0]
        k = np.shape(value)[0]
    return [as_array(name, value, (k, size)) for name, value, size in args]


def _solve_closure_batch(model, data, q, what):
    """``_solve_closure`` at every row of q in one C call (``pycoop_closure_solve_batch``, which
    follows: state j warm-started from state j − 1, the first from ``data.qc``); (qc (k, n),
    residual (k, n_task)). A state where it fails is solved as one call would
    (``_solve_closure``: from arm b's start, or raising), and the batch goes on from it."""
    k = len(q)
    qc, residual, done = np.empty((k, model.n_carried)), np.empty((k, model.n_carried)), ctypes.c_long()
    first = 0
    while first < k:
        status = _abi.runtime().pycoop_closure_solve_batch(
            model.library.table, _abi.as_pointer(model.kin), k - first, _abi.as_pointer(q[first:]),
            _abi.as_pointer(data.qc), _abi.as_pointer(qc[first:]), _abi.as_pointer(residual[first:]),
            ctypes.byref(done))
        j = first + done.value
        if j > first:
            data.qc = qc[j - 1].copy()
        if not status:
            break
        qc[j], residual[j] = _solve_closure(model, data, q[j], f"{what}, state {j}")
        first = j + 1
    return qc, residual


def _check_health_batch(model, health, what, labels=_HEALTH_LABELS, unreachable="arm b cannot reach its grasp"):
    """``_check_health`` of every row of health (k, m), raising for the first bad state."""
    if (health >= model.singular_tolerance).all() and np.isfinite(health).all():
        return
    bad = ~np.all((health >= model.singular_tolerance) & np.isfinite(health), axis=1)
    if bad.any():
        j = int(np.argmax(bad))
        _check_health(model, health[j], f"{what}, state {j}", labels, unreachable)


def _rows_finite(value):
    """(k,) bools: whether every entry of each state's value is finite."""
    return np.isfinite(value).all(axis=tuple(range(1, value.ndim)))


def _finite_batch(what, out):
    """``_finite`` of batched outputs, naming the first state with a non-finite value."""
    for name, value in out.items():
        if np.isfinite(value).all():   # the common case, in the array's own memory order
            continue
        bad = ~_rows_finite(value)
        if bad.any():
            j = int(np.argmax(bad))
            _finite(f"{what}, state {j}", {name: value[j]})
    return out


def _terms_batch(model, data, q, dq):
    q, dq = _states(None, ("q", q, model.n_coordinates), ("dq", dq, model.n_coordinates))
    qc = model.closure.qc_batch(model, data, q, "terms(q, dq)", reachable=False)
    out = data.kernel("terms").batch((q, qc, dq, model.kin, model._theta), len(q))
    _check_health_batch(model, out.pop("health"), "terms(q, dq)")
    out["qc"] = out.pop("omega") if "omega" in out else qc.copy()
    return _finite_batch("terms(q, dq)", out)


def _forward_dynamics_batch(model, data, q, dq, tau, d, d_o):
    n2 = model.n_joints
    q, dq, tau = _states(None, ("q", q, model.n_coordinates), ("dq", dq, model.n_coordinates), ("tau", tau, n2))
    d = model._zeros[n2] if d is None else _states(len(q), ("d", d, n2))[0]
    d_o = model._zeros[model.n_task] if d_o is None else _states(len(q), ("d_o", d_o, model.n_task))[0]
    qc = model.closure.qc_batch(model, data, q, "forward_dynamics", reachable=False)
    out = data.kernel("forward_dynamics").batch((q, qc, dq, tau, d, d_o, model.kin, model._theta), len(q))
    _check_health_batch(model, out.pop("health"), "forward_dynamics")
    out["F"] = out["F"].reshape(len(q), model.n_arms, model.n_task)
    out["qc"] = _wrap(out.pop("omega")) if "omega" in out else qc.copy()
    return _finite_batch("forward_dynamics", out)


def _regressor_batch(model, data, q, dq, dqr, ddqr):
    q, dq, dqr, ddqr = _states(None, *((nm, v, model.n_coordinates) for nm, v in
                                       (("q", q), ("dq", dq), ("dqr", dqr), ("ddqr", ddqr))))
    qc = model.closure.qc_batch(model, data, q, "regressor", reachable=True)
    out = data.kernel("regressor").batch((q, qc, dq, dqr, ddqr, model.kin), len(q))
    return _finite_batch("regressor", out)["W"]


def _energy_batch(model, data, q, dq):
    q, dq = _states(None, ("q", q, model.n_coordinates), ("dq", dq, model.n_coordinates))
    qc = model.closure.qc_batch(model, data, q, "energy", reachable=True)
    out = _finite_batch("energy", data.kernel("energy").batch((q, qc, dq, model.kin, model._theta), len(q)))
    return out["kinetic"][:, 0].copy(), out["potential"][:, 0].copy()


def _object_state_batch(model, data, q, dq):
    q, dq = _states(None, ("q", q, model.n_coordinates), ("dq", dq, model.n_coordinates))
    out = data.kernel("object_state").batch((q, dq, model.kin), len(q))
    bad = ~np.all([_rows_finite(v) for v in out.values()], axis=0)
    if bad.any():   # arm a's kinematics are defined everywhere: say whether the chain is singular there
        j = int(np.argmax(bad))
        model.closure.qc_reachable(model, data, q[j], f"object_state, state {j}")
    return model.mechanism.object_state(_finite_batch("object_state", out))


def _frames_batch(model, data, q, qc):
    (q,) = _states(None, ("q", q, model.n_coordinates))
    qc = model.closure.qc_batch(model, data, q, "frames", reachable=True) if qc is None else \
        _states(len(q), ("qc", qc, model.n_carried))[0]
    return _finite_batch("frames", data.kernel("frames").batch((q, qc, model.kin), len(q)))["points"]


def _desired_batch(model, data, pose, dpose, ddpose):
    args = _states(None, ("pose", pose, 3), ("dpose", dpose, 3), ("ddpose", ddpose, 3))
    out = data.kernel("desired").batch((*args, _no_qc(model), model.kin), len(args[0]))
    _check_health_batch(model, out.pop("health"), "desired(pose)", _DESIRED_LABELS)
    _finite_batch("desired(pose)", out)
    return _wrap(out["qd"]), out["dqd"], out["ddqd"]


def _wrap(angles):
    """Angles to [−π, π] (the kernels may return any 2π branch where only trig matters)."""
    return np.remainder(np.asarray(angles) + np.pi, 2 * np.pi) - np.pi


def check_start(scenario, model=None):
    """Raise ScenarioError if the starting grasp is unreachable or singular (``Model`` calls it)."""
    model = model or Model(scenario)
    model.closure.check_start(model, scenario)


# ---- how arm b's joints are found: the two closure strategies a kind's capabilities choose ----

class ClosedFormClosure:
    """The kernels close the chain themselves (q_c = Ω(q) in closed form, the elbow branch):
    their qc input is unread zeros, and a kernel's health output judges the configuration."""

    #: the kernels compute q_c themselves (so one state may skip the closure kernel)
    kernels_close = True

    def state(self, model, q, dq=_NO_DQ):
        """The state as given: the kernel binding checks it in C (and names a bad argument)."""
        return q if dq is _NO_DQ else (q, dq)

    def qc(self, model, data, q, what):
        return _no_qc(model)

    def qc_reachable(self, model, data, q, what):
        """The qc input for kernels without a health output of their own, once the closed form's
        health at q is checked (SingularConfigurationError otherwise)."""
        _evaluate(model, data, "closure", what, (q, _no_qc(model), model.kin), ("q", None, None), finite=False,
                  outputs=False)
        return _no_qc(model)

    def qc_batch(self, model, data, q, what, reachable):
        """The unread zeros (n,) shared by every state, after checking the closed form's health at
        every state where ``reachable``."""
        if reachable:
            out = data.kernel("closure").batch((q, _no_qc(model), model.kin), len(q))
            _check_health_batch(model, out["health"], what)
        return _no_qc(model)

    def dependent(self, model, data, q):
        out = data.kernel("closure")(q, _no_qc(model), model.kin)
        _check_health(model, out["health"], "dependent(q)")
        return _finite("dependent(q)", {"omega": out["omega"]})["omega"]

    def dependent_batch(self, model, data, q):
        out = data.kernel("closure").batch((q, _no_qc(model), model.kin), len(q))
        _check_health_batch(model, out["health"], "dependent(q)")
        return _finite_batch("dependent(q)", {"omega": out["omega"]})["omega"]

    def residual(self, model, data, q):
        out = data.kernel("closure")(q, _no_qc(model), model.kin)
        if not np.all(np.isfinite(out["health"])) or not np.all(np.isfinite(out["residual"])):
            raise SingularConfigurationError("closure_residual(q): the closure has no solution (arm b cannot reach "
                                             "its grasp)")
        return _finite("closure_residual(q)", {"residual": out["residual"]})["residual"]

    def residual_batch(self, model, data, q):
        out = data.kernel("closure").batch((q, _no_qc(model), model.kin), len(q))
        bad = ~(np.isfinite(out["health"]).all(axis=1) & np.isfinite(out["residual"]).all(axis=1))
        if bad.any():
            raise SingularConfigurationError(f"closure_residual(q), state {int(np.argmax(bad))}: the closure has no "
                                             "solution (arm b cannot reach its grasp)")
        return out["residual"]

    def check_start(self, model, scenario):
        """Arm a's closed-form inverse kinematics at the path's start, then arm b's closure there."""
        data = model.create_data()
        where = f"{scenario.source}: the starting grasp (arms[].base, arms[].grasp, arms[].links, trajectory.center)"
        out = data.kernel("desired")(model.mechanism.start_pose(scenario), np.zeros(3), np.zeros(3), _no_qc(model),
                                     model.kin)
        try:
            _check_health(model, out["health"], "arm a (arms[0])", _DESIRED_LABELS,
                          unreachable="arm a cannot reach its grasp")
            _check_health(model, data.kernel("closure")(_wrap(out["qd"]), _no_qc(model), model.kin)["health"],
                          "arm b (arms[1])")
        except SingularConfigurationError as exc:
            raise ScenarioError(f"{where}: {exc}{model.mechanism.reach_report(scenario)}") from None


class NewtonClosure:
    """The kernels take arm b's joints as an input: the runtime's Newton finds them from a warm
    start (``Data.qc``, the last solution; ``Data.start_qc`` where that fails)."""

    kernels_close = False

    def state(self, model, q, dq=_NO_DQ):
        """The state checked here: Newton reads q before any kernel does."""
        return _q(model, q, dq)

    def qc(self, model, data, q, what):
        return _solve_closure(model, data, q, what)[0]

    def qc_reachable(self, model, data, q, what):
        """Newton's solution at q (which checks both Jacobians)."""
        return _solve_closure(model, data, q, what)[0]

    def qc_batch(self, model, data, q, what, reachable):
        """Newton's solutions (k, n), state after state."""
        return _solve_closure_batch(model, data, q, what)[0]

    def dependent(self, model, data, q):
        return _solve_closure(model, data, q, "dependent(q)")[0].copy()

    def dependent_batch(self, model, data, q):
        return _solve_closure_batch(model, data, q, "dependent(q)")[0]

    def residual(self, model, data, q):
        return _solve_closure(model, data, q, "closure_residual(q)")[1]

    def residual_batch(self, model, data, q):
        return _solve_closure_batch(model, data, q, "closure_residual(q)")[1]

    def check_start(self, model, scenario):
        """The closure from the other arms' starts at arm a's start."""
        starts = ", ".join(f"arms[{i}].start" for i in range(len(scenario.arms)))
        where = f"{scenario.source}: the start ({starts}, arms[].base, arms[].grasp)"
        what = "arm b (arms[1])" if len(scenario.arms) == 2 else "the arms after arm a (arms[1:])"
        try:
            _solve_closure(model, model.create_data(), model.mechanism.start_q(scenario, model), what)
        except SingularConfigurationError as exc:
            raise ScenarioError(f"{where}: {exc}") from None


CLOSED_FORM, NEWTON = ClosedFormClosure(), NewtonClosure()
