"""The desired motion of a spatial scenario, sampled along its path as the controller forms it.

The C controller takes the object's SE(3) path from the model's ``path`` kernel (parameters:
the object's pose at arm a's ``start``, then ``[trajectory]``) and solves arm a's inverse
kinematics by Newton (the ``desired`` kernel), warm-started from its last solution; arm b's
joints then close the chain (the runtime's ``pycoop_closure_solve``), followed continuously from
arm b's ``start``. :func:`sample_path` does the same offline at any times — what the analyses
before a run need (the motion-loop analysis, the feasibility check): q_d, q̇_d, q̈_d of arm a and
q_b of arm b at each time, with the branch followed from t = 0 in steps of at most ``max_step``.

Where the inverse kinematics or the closure fails (a singular arm, a pose out of reach),
:class:`PathFailure` says at which time and which arm.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _abi, mechanisms, model as _model
from .errors import ScenarioError, SingularConfigurationError
from .mechanisms.spatial import path_parameters

__all__ = ["PathSamples", "PathFailure", "path_parameters_of", "sample_path", "joint_rates"]

#: Newton iterations of the inverse kinematics at one time before it is called failed
MAX_ITERATIONS = 30
#: |Newton step| (rad or m) at which the inverse kinematics has converged
STEP_TOLERANCE = 1e-12


class PathFailure(ScenarioError):
    """The desired path cannot be followed at time ``t`` [s] by ``arm`` ("a" or "b"): ``reason``."""

    def __init__(self, message, t, arm, reason):
        super().__init__(message)
        self.t, self.arm, self.reason = float(t), arm, reason


@dataclass(frozen=True, eq=False)
class PathSamples:
    """The desired motion at ``t`` (k,) [s].

    Attributes
    ----------
    t : (k,) array [s]
    q_a, dq_a, ddq_a : (k, n) arrays
        Arm a's q_d [rad, m], q̇_d [rad/s], q̈_d [rad/s²].
    q_b : (k, n) array
        Arm b's joints closing the chain at q_a, on the branch followed from its ``start``.
    position : (k, 3) array
        The object's desired COM position [m], world axes.
    rotation : (k, 3, 3) array
        Its desired orientation (object axes in world axes).
    twist, dtwist : (k, 6) arrays
        Its desired (v, ω) [m/s, rad/s] and their derivative, world axes.
    """

    t: np.ndarray
    q_a: np.ndarray
    dq_a: np.ndarray
    ddq_a: np.ndarray
    q_b: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    twist: np.ndarray
    dtwist: np.ndarray


def path_parameters_of(model):
    """The path kernel's parameters of ``model``'s scenario (the controller's reference: its
    start is the object's pose at arm a's ``start``)."""
    sc = model.scenario
    start = model.mechanism.start_q(sc, model)
    (position, rotation), _ = _model.object_state(model, model.create_data(), start, np.zeros(model.n))
    return path_parameters(sc, position, rotation)


def _times(times):
    t = np.atleast_1d(np.asarray(times, dtype=float))
    if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)) or np.any(t < 0) or np.any(np.diff(t) < 0):
        raise ValueError(f"times: expected a non-empty 1-D sequence of finite, non-decreasing times >= 0 s, "
                         f"got {times!r}")
    return t


def _solve_ik(model, path_out, guess, desired):
    """(solution, alignment): arm a's (q_d, q̇_d, q̈_d, health) by Newton from ``guess``, or None
    if it does not converge; alignment: cos θ of arm a's tip's turn from its target at the last
    iterate (``_abi.MIN_ALIGNMENT``)."""
    q, alignment = guess.copy(), np.nan
    for _ in range(MAX_ITERATIONS):
        out = desired(*path_out, q, model.kin)
        step, alignment = out["step"], float(out["alignment"][0])
        if not np.all(np.isfinite(step)):
            return None, alignment
        q = q - step
        if np.max(np.abs(step)) <= STEP_TOLERANCE:
            return (q, out["dqd"], out["ddqd"], out["health"]), alignment
    return None, alignment


def sample_path(model, times, max_step=0.005):
    """The desired motion of a spatial ``model``'s scenario at ``times`` [s] (non-decreasing).

    Parameters
    ----------
    model : pycoop.Model
        A spatial model (its scenario's ``[trajectory]`` and arm starts are used).
    times : array_like
        Times [s], from 0 on, non-decreasing.
    max_step : float
        Largest step [s] between the points the branch is followed through (the inverse
        kinematics and the closure are warm-started from the point before).

    Returns
    -------
    PathSamples

    Raises
    ------
    PathFailure
        At the first time where arm a's inverse kinematics or arm b's closure fails or is
        singular (the model's tolerance on |det J|), naming the time and the arm.
    """
    mechanisms.require(model, "sampled_path", "sample_path")
    t_out = _times(times)
    if not (isinstance(max_step, (int, float)) and max_step > 0):
        raise ValueError(f"max_step: expected a positive number of seconds, got {max_step!r}")
    data = model.create_data()
    path, desired = data.kernel("path"), data.kernel("desired")
    params = path_parameters_of(model)
    source = model.scenario.source
    q = model.mechanism.start_q(model.scenario, model)
    dq = ddq = np.zeros(model.n)
    data.qc = model.mechanism.warm_start(model.scenario, model.n_carried)
    rows = {key: [] for key in ("q_a", "dq_a", "ddq_a", "q_b", "position", "rotation", "twist", "dtwist")}
    t_prev, k = 0.0, 0
    # the walk: every requested time, with points in between no more than max_step apart
    grid = [0.0]
    for t in t_out:
        gap = t - grid[-1]
        if gap > 0:
            count = int(np.ceil(gap / max_step))
            grid.extend(grid[-1] + gap * np.arange(1, count + 1) / count)
    wanted = iter(t_out)
    next_t = next(wanted)
    for t in grid:
        h = t - t_prev
        guess = q + h * dq + 0.5 * h * h * ddq
        out = path(np.array([t]), params)
        parts = (out["position"], out["rotation"], out["twist"], out["dtwist"])
        solved, alignment = _solve_ik(model, parts, guess, desired)
        if alignment <= _abi.MIN_ALIGNMENT:
            # converged there, or stuck by it: near a half turn the residual's Jacobian is singular
            raise PathFailure(f"{source}: the desired path at t = {t:.4g} s: arm a's tip is turned by 180° from its "
                              f"desired pose (cos θ = {alignment:.3g}): another root of the inverse kinematics, "
                              f"reached from {np.round(guess, 4).tolist()}", t, "a", "half turn")
        if solved is None:
            raise PathFailure(f"{source}: the desired path at t = {t:.4g} s: arm a's inverse kinematics did not "
                              f"converge from {np.round(guess, 4).tolist()} (the object pose leaves arm a's reach, "
                              "or passes a singularity)", t, "a", "inverse kinematics")
        q, dq, ddq, health = solved
        low = float(health[0]) < model.singular_tolerance
        if low or not np.all(np.isfinite(health)):
            raise PathFailure(f"{source}: the desired path at t = {t:.4g} s: arm a's Jacobian is singular "
                              f"(|det J_a| {float(health[0]):.3g} < {model.singular_tolerance:g})", t, "a", "singular")
        try:
            q_b = _model.dependent(model, data, q)
        except SingularConfigurationError as exc:
            raise PathFailure(f"{source}: the desired path at t = {t:.4g} s: {exc}", t, "b", "closure") from None
        t_prev = t
        while next_t is not None and t >= next_t:
            for key, value in (("q_a", q), ("dq_a", dq), ("ddq_a", ddq), ("q_b", q_b), ("position", parts[0]),
                               ("rotation", parts[1]), ("twist", parts[2]),
                               ("dtwist", parts[3])):
                rows[key].append(np.array(value, dtype=float))
            next_t = next(wanted, None)
            k += 1
    return PathSamples(t=t_out, **{key: np.array(value) for key, value in rows.items()})


def joint_rates(model, path, terms=None):
    """Both arms' joint rates along ``path`` (:class:`PathSamples`), q̇ = T q̇_d (k, 2n) [rad/s or
    m/s]: arm b's follow from arm a's through the closure's T. ``terms``: the ``terms`` kernel's
    batch at the path's states, where the caller has it."""
    if terms is None:
        terms = model.create_data().kernel("terms").batch((path.q_a, path.q_b, path.dq_a, model.kin, model.theta()),
                                                          len(path.t))
    return np.einsum("kij,kj->ki", terms["T"], path.dq_a)
