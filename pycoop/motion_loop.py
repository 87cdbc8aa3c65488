"""Sampled-data stability of the motion loop, as an eigenvalue problem.

The force loop has its delay analysis (:mod:`pycoop.delay`); this module does the same for
the adaptive motion loop as ``cbuild/src/controller.c`` and ``simulate.c`` run it: the
controller ticks at t_k = k h, its torque is held over [t_k, t_k+1] and the plant evolves
continuously in between.

One analysis serves planar (n = 3) and spatial (n = 6) models: everything below is written in
n, the model's terms and regressor come from its kernels, and only the desired path differs
(:func:`path_states`: the planar closed form, or a spatial model's SE(3) path sampled as the C
controller follows it, with arm b's closure on the branch it follows from its ``start``).

Derivation
----------
Plant (independent coordinates q ∈ ℝⁿ; TᵀBᵀ = 0 removes the internal force):

    E q̈ + TᵀN q̇ + TᵀG = Tᵀ(τ − d),            E = TᵀH.

Controller at tick k, with e_p = q_d − q, ė_p = q̇_d − q̇ (measured), e_v = ė_p + Λ_p e_p:

    q̇_r = q̇_d + Λ_p e_p,   q̈_r = q̈_d + Λ_p ė_p,   s = T e_v,
    τ_k = W Θ̂_k + γ s + δd ⊙ sat(s/ε) + Bᵀf_c,   Θ̂_k+1 = Θ̂_k + σ h Γ Wᵀ s,

with W Θ̂ = Ĥ q̈_r + N̂ q̇_r + Ĝ (Ĥ, N̂, Ĝ: the model at the estimate). In the robust term's
linear region (|s_i| < ε) sat(s/ε) = s/ε, so the velocity feedback is the symmetric matrix

    K = γ TᵀT + Tᵀ diag(δd/ε) T,       δd_i = δd_t,i + Σ_j |A_ji| δd_o,j   (as the C code forms it).

Linearising about the desired path with the coefficients frozen at a path point (E, TᵀN, T,
A, W at q_d, q̇_d; Ê, TᵀN̂ at the estimate) and writing Θ̃ = Θ̂ − Θ for the adapted entries,
the held input u_k = Tᵀ(τ_k − τ*) (τ*: the torque that keeps the plant on the path) is

    u_k = F x_k + TᵀW_a Θ̃_k,    F = [TᵀN̂ Λ_p + K Λ_p,  Ê Λ_p + K],    x = (e_p, ė_p),

and between ticks  ẋ = A_c x + B_c u_k,  A_c = [[0, I], [0, −E⁻¹TᵀN]],  B_c = [[0], [−E⁻¹]].
The zero-order hold is exact: expm([[A_c, B_c], [0, 0]] h) = [[Φ, Γ_h], [0, I]], so

    x_k+1 = (Φ + Γ_h F) x_k + Γ_h TᵀW_a Θ̃_k,
    Θ̃_k+1 = Θ̃_k + σ h Γ W_aᵀ T [Λ_p, I] x_k.

Directions of Θ̃ that the frozen W does not excite (the null space of TᵀW_a Γ^½, e.g. the
object's inertia when its orientation is held) are constant and decoupled: they are removed
(in the coordinates ξ = Γ^-½ Θ̃, on an orthonormal basis of the range of (TᵀW_a Γ^½)ᵀ), and
counted in ``unexcited_directions``. So are directions excited so weakly that they would move
the eigenvalue 1 by less than round-off (a rate h σ² / ‖K‖ < 1e-12 per tick, σ their singular
value: a time constant of years), which would otherwise read as ρ = 1 + 1e-16. The loop is
stable at a path point when the spectral radius ρ of the resulting (2n + r)-square map is
below 1.

Closed form (check): with Λ_p = λ I, TᵀN = 0 and no adaptation, the map decouples along the
generalised eigenvectors of (K, E) into scalar loops with a = μ h (μ an eigenvalue of E⁻¹K)
and b = λ h, whose characteristic polynomial z² − (2 − a − b − ab/2) z + 1 − a − b + ab/2 is
Schur-stable (Jury) exactly when

    (μ_max(E⁻¹K) + λ) h < 2,

i.e. (γ + δd/ε) h / λ_min(E) ≲ 2 when TᵀT ≈ I: γ = 50 N m s/rad, h = 1 ms on a mechanism with
λ_min(E) = 0.020 kg m² (``tests/scenarios/vertical_light.toml``) gives 2.5, past it.

What is approximated
--------------------
- Frozen coefficients: E, TᵀN, T, A, W (and Ê, TᵀN̂) are held at each path point; their
  dependence on the error (∂E/∂q q̈, ∂(N q̇)/∂q̇, the gravity stiffness ∂(TᵀG)/∂q over one
  tick) is dropped. These terms are O(h) or O(|q̇_d|) relative to the ones kept; the path
  is slow against the tick (a period of seconds against milliseconds).
- The robust term is taken in its linear region: the largest gain it can apply. Outside it
  the saturation lowers the gain, so an unstable linear region shows as a bounded limit
  cycle of amplitude ~δd (torque chatter) rather than divergence.
- The estimate error Θ̃ is a perturbation: bilinear terms (error × Θ̃) are dropped. The
  feedback terms Ê Λ_p ė_p and TᵀN̂ Λ_p e_p use the model at a given estimate (the initial
  one from ``[estimates]`` and the true one are both analysed by default).
- Disturbances and the internal-force loop do not enter: TᵀBᵀ = 0 decouples the force loop
  from the motion, and d is an exogenous input.
- The start: a run begins at rest (q̇ = 0) on the path's first point while q̇_d(0) ≠ 0, so
  the first ticks see W driven by q̈_r = q̈_d + Λ_p q̇_d, far more than on the path. That
  state is analysed as one more point (``start=True``); it binds Γ's limit. Its excitation
  decays within milliseconds, so Γ's limit is conservative (seed, Γ on m_o only: predicted
  1.5e3 × 10⁴, simulated switch between 2e3 and 3e3 × 10⁴); γ's and δd/ε's limits match
  simulation to within ±5 % (tests/test_motion_loop.py; spatial pairs of different arms:
  stable at 0.95× the γ limit, diverging or chattering at 1.05×, tests/test_spatial_tuning.py).
- Θ̂ is held at the estimates analysed. Under disturbances an adapted estimate can wander
  outside [initial, true] (light mechanism, Λ_p = 30 /s: the mass estimate swings from 10
  to −0.5 to 21.7 kg and the run fails at 5.2 s although every frozen point is stable):
  that slow drift is the adaptation's, not a sampled-data limit, and is not predicted.

References
----------
.. [1] The paper, section 3 (motion controller, eqs. 17-27); docs/corrections.md, items 5 and 6.
.. [2] E. I. Jury, *Theory and Application of the z-Transform Method*, 1964 (the stability
       test used in the closed form).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Optional

import numpy as np

from . import model as _model
from .desired_path import sample_path
from .errors import ScenarioError
from .limits import every_arm
from .model import Model, pack_theta
from .scenario import AUTO, load_scenario

__all__ = [
    "MotionGains",
    "FrozenLoop",
    "MotionLoopAnalysis",
    "motion_gains",
    "estimate_theta",
    "path_times",
    "path_state",
    "path_states",
    "frozen_loop",
    "frozen_path",
    "tick_map",
    "spectral_radius",
    "worst_spectral_radius",
    "largest_stable_scale",
    "analyse",
]

_RANK_TOL = 1e-9
#: per-tick adaptation rate h σ² / ‖K‖ below which an excited direction counts as unexcited
_NEUTRAL_RATE = 1e-12


@dataclass(frozen=True, eq=False)
class MotionGains:
    """The motion controller's gains, as the C controller uses them.

    Attributes
    ----------
    period : float
        Control period h [s].
    gamma : float
        γ [N m s/rad].
    lambda_p : numpy.ndarray
        Λ_p per joint of arm a (n,) [1/s].
    robust_gain : numpy.ndarray or None
        None when the robust term is off; else δd_t / ε per joint of every arm (n_joints, arm
        order) [N m s/rad]
        (the object part |Aᵀ| δd_o / ε is added per path point).
    object_robust_gain : numpy.ndarray
        δd_o / ε (n,) [N s/m, N s/m, N m s/rad]; zero when the robust term is off.
    adapted : tuple of int
        Indices of the adapted entries of Θ.
    adaptation_gain : numpy.ndarray
        Γ for those entries [units of Θ² per (N m s)].
    adaptation_sign : int
        σ = +1 (Θ̂' = +ΓWᵀTe_v) or −1 (the paper's sign).
    """

    period: float
    gamma: float
    lambda_p: np.ndarray
    robust_gain: Optional[np.ndarray]
    object_robust_gain: np.ndarray
    adapted: tuple
    adaptation_gain: np.ndarray
    adaptation_sign: int = 1

    def scaled(self, velocity=1.0, lambda_p=1.0, adaptation=1.0):
        """These gains with γ and δd/ε times ``velocity``, Λ_p times ``lambda_p`` and Γ
        times ``adaptation``."""
        return replace(
            self,
            gamma=self.gamma * velocity,
            lambda_p=self.lambda_p * lambda_p,
            robust_gain=None if self.robust_gain is None else self.robust_gain * velocity,
            object_robust_gain=self.object_robust_gain * velocity,
            adaptation_gain=self.adaptation_gain * adaptation,
        )


def _per_channel(value, n):
    return np.asarray(value, dtype=float) if isinstance(value, tuple) else np.full(n, float(value))


def motion_gains(scenario):
    """The motion gains of a (validated) scenario, as ``pack`` hands them to C.

    Parameters
    ----------
    scenario : Scenario, str or path
        With numbers for its gains (``pycoop.defaults.resolve`` derives those left "auto").

    Returns
    -------
    MotionGains

    Raises
    ------
    ScenarioError
        For a gain it uses left "auto" (ε with the robust term on, Γ with entries adapted).
    """
    sc = load_scenario(scenario)
    c = sc.sections["control"]
    used = ("gamma", "lambda_p") + (("boundary_layer",) if c["robust"] == "saturation" else ()) + \
        (("adaptation_gain",) if c["adapt"] else ())
    auto = [f"control.{key}" for key in used if c[key] == AUTO]
    if auto:
        raise ScenarioError(f"{sc.source}: {', '.join(auto)} = \"auto\": derive them first "
                            "(pycoop.defaults.resolve)")
    model = Model(sc)
    names = model.theta_names
    gains = c["adaptation_gain"]
    gains = gains if isinstance(gains, tuple) else (gains,) * len(c["adapt"])
    per_entry = dict(zip(c["adapt"], gains))
    adapted = tuple(i for i, nm in enumerate(names) if per_entry.get(nm, 0.0) > 0.0)
    robust = c["robust"] == "saturation"
    eps = c["boundary_layer"]
    return MotionGains(
        period=1.0 / c["rate"],
        gamma=float(c["gamma"]),
        lambda_p=_per_channel(c["lambda_p"], model.n_coordinates),
        robust_gain=(np.asarray(every_arm(c["arm_disturbance_bound"], model.n_joints_per_arm), float) / eps
                     if robust else None),
        object_robust_gain=(np.asarray(c["object_disturbance_bound"], float) / eps if robust
                            else np.zeros(model.n_task)),
        adapted=adapted,
        adaptation_gain=np.array([per_entry[names[i]] for i in adapted], dtype=float),
        adaptation_sign=int(c["adaptation_sign"]),
    )


def estimate_theta(scenario, which="initial"):
    """Θ̂ to analyse with: the initial estimate of ``[estimates]`` or the true Θ.

    The initial estimate is the Θ̂₀ the controller starts from (``pycoop.model.pack_theta``
    with the object's estimated mass and inertia and the arms' ``arm_scale``).

    Parameters
    ----------
    scenario : Scenario, str or path
    which : {"initial", "true"}

    Returns
    -------
    numpy.ndarray
        Θ (p,), named by ``Model.theta_names``.
    """
    sc = load_scenario(scenario)
    if which not in ("initial", "true"):
        raise ValueError(f"which: expected 'initial' or 'true', got {which!r}")
    model = Model(sc)
    if which == "true":
        return model.theta()
    est = sc.sections["estimates"]
    return pack_theta(sc, est["object_mass"], est["object_inertia"], est["arm_scale"], model.library,
                      est.get("object_com"))


def path_times(scenario, points=24):
    """``points`` times evenly spread over one period of the desired trajectory [s]."""
    sc = load_scenario(scenario)
    if isinstance(points, bool) or not isinstance(points, int) or points < 1:
        raise ValueError(f"points: expected a positive integer, got {points!r}")
    return np.arange(points) * (sc.sections["trajectory"]["period"] / points)


def path_states(scenario, times, model=None):
    """The desired joints at each of ``times`` as the C controller forms them.

    Planar: the closed-form inverse kinematics of the ellipse (``Model.desired``). Spatial:
    :func:`pycoop.desired_path.sample_path` (arm a's Newton along the SE(3) path, arm b's
    closure followed from its ``start``), walked once through the sorted times.

    Parameters
    ----------
    scenario : Scenario, str or path
    times : array_like
        Times [s], >= 0, any order.
    model : Model, optional
        A Model of ``scenario`` to reuse.

    Returns
    -------
    list of (q_d, dq_d, ddq_d, q_b)
        Arm a's q_d [rad], q̇_d [rad/s], q̈_d [rad/s²] (each (n,)) and arm b's joints closing
        the chain there (spatial; None for a planar model, whose kernels close it themselves).
    """
    sc = load_scenario(scenario)
    model = model or Model(sc)
    times = _times(times)
    if model.mechanism.has("closed_form_desired"):
        return [model.desired(*model.mechanism.desired_pose(sc, t)) + (None,) for t in times]
    order = np.argsort(times, kind="stable")
    samples = sample_path(model, times[order])
    out = [None] * len(times)
    for k, i in enumerate(order):
        out[i] = (samples.q_a[k], samples.dq_a[k], samples.ddq_a[k], samples.q_b[k])
    return out


def path_state(scenario, t, model=None):
    """Arm a's q_d, q̇_d, q̈_d at time ``t`` of the desired trajectory (the C reference).

    Parameters
    ----------
    scenario : Scenario, str or path
    t : float
        Time [s].
    model : Model, optional
        A Model of ``scenario`` to reuse.

    Returns
    -------
    (q_d, dq_d, ddq_d) : three (n,) arrays, rad, rad/s, rad/s²
    """
    return path_states(scenario, [t], model)[0][:3]


@dataclass(frozen=True, eq=False)
class FrozenLoop:
    """The motion loop's coefficients frozen at one point of the path.

    Attributes
    ----------
    t : float
        Path time [s].
    E, TN : (n, n) numpy.ndarray
        E = TᵀH [kg m²] and TᵀN [kg m²/s] of the plant (true Θ).
    E_hat, TN_hat : (n, n) numpy.ndarray
        The same at the estimate Θ̂ (the controller's model).
    TT : (n, n) numpy.ndarray
        TᵀT (dimensionless).
    T : (2n, n) numpy.ndarray
    absA : (n, 2n) numpy.ndarray
        |A| elementwise (the robust term's object part).
    TW : (n, p) numpy.ndarray
        TᵀW at q̇_r = q̇_d, q̈_r = q̈_d (the part of TᵀW that does not depend on Λ_p).
    TW_lambda : (n, n, p) numpy.ndarray
        TᵀW's change per unit of Λ_p,j: W is linear in q̈_r = q̈_d + Λ_p (q̇_d − q̇), so
        TᵀW(Λ_p) = TW + Σ_j λ_j TW_lambda[j]; zero on the path (q̇ = q̇_d), not at the start.
    at_rest : bool
        True for the run's first tick: the arms at rest (q̇ = 0) at the path's first point.
    """

    t: float
    E: np.ndarray
    TN: np.ndarray
    E_hat: np.ndarray
    TN_hat: np.ndarray
    TT: np.ndarray
    T: np.ndarray
    absA: np.ndarray
    TW: np.ndarray
    TW_lambda: np.ndarray
    at_rest: bool = False
    _hold: dict = field(default_factory=dict, repr=False, compare=False)

    def hold(self, period):
        """(Φ, Γ_h): the exact zero-order-hold discretisation over ``period`` [s]."""
        from scipy.linalg import expm   # scipy: slow to import, and only the analysis needs it
        if period not in self._hold:
            n = self.E.shape[0]
            Einv = np.linalg.inv(self.E)
            big = np.zeros((3 * n, 3 * n))
            big[:n, n:2 * n] = np.eye(n)
            big[n:2 * n, n:2 * n] = -Einv @ self.TN
            big[n:2 * n, 2 * n:] = -Einv
            ex = expm(big * period)
            self._hold[period] = (ex[:2 * n, :2 * n], ex[:2 * n, 2 * n:])
        return self._hold[period]

    def regressor(self, lambda_p):
        """TᵀW [n × p] as the controller forms it with this Λ_p (n,) [1/s]."""
        return self.TW + np.tensordot(np.asarray(lambda_p, float), self.TW_lambda, axes=1)

    def velocity_feedback(self, gains):
        """K = γTᵀT + Tᵀ diag(δd/ε) T [N m s/rad] (the robust term in its linear region)."""
        K = gains.gamma * self.TT
        if gains.robust_gain is not None:
            dd = gains.robust_gain + self.absA.T @ gains.object_robust_gain
            K = K + self.T.T @ (dd[:, None] * self.T)
        elif np.any(gains.object_robust_gain):
            raise ValueError("gains: object_robust_gain must be zero when robust_gain is None")
        return K


def frozen_loop(scenario, t, theta_hat=None, model=None, model_hat=None, at_rest=False, state=None):
    """Freeze the motion loop's coefficients at time ``t`` of the desired path.

    Parameters
    ----------
    scenario : Scenario, str or path
    t : float
        Path time [s].
    at_rest : bool
        Freeze at the arms' state of the run's first tick instead: q = q_d(t), q̇ = 0 (the
        run starts at rest on the path's first point while q̇_d(0) is not zero), so E, TᵀN
        and W are those the controller meets at t = 0.
    theta_hat : array_like, optional
        The controller's estimate Θ̂ (default: the true Θ).
    model, model_hat : Model, optional
        Models at Θ and at Θ̂ to reuse.
    state : tuple, optional
        (q_d, q̇_d, q̈_d, q_b) at ``t`` from :func:`path_states`, to reuse.

    Returns
    -------
    FrozenLoop
    """
    sc = load_scenario(scenario)
    model = model or Model(sc)
    if model_hat is None:
        model_hat = model if theta_hat is None else Model(sc, theta=theta_hat)
    qd, dqd, ddqd, qb = state if state is not None else path_states(sc, [t], model)[0]
    dq = np.zeros_like(dqd) if at_rest else dqd

    def data_of(m):
        data = m.create_data()
        if qb is not None:               # spatial: arm b's closure on the branch the path follows
            data.qc = np.array(qb, dtype=float)
        return data

    data = data_of(model)
    tr = _model.terms(model, data, qd, dq)
    th = tr if model_hat is model else _model.terms(model_hat, data_of(model_hat), qd, dq)
    T = tr["T"]
    W = _model.regressor(model, data, qd, dq, dqd, ddqd)
    zero = np.zeros_like(dqd)
    base = _model.regressor(model, data, qd, dq, zero, zero)
    W_lambda = np.array([T.T @ (_model.regressor(model, data, qd, dq, zero, np.eye(len(dq))[j] * (dqd[j] - dq[j]))
                                - base) for j in range(len(dq))])
    return FrozenLoop(t=float(t), E=tr["E"], TN=T.T @ tr["N"], E_hat=th["E"], TN_hat=T.T @ th["N"],
                      TT=T.T @ T, T=T, absA=np.abs(tr["A"]), TW=T.T @ W, TW_lambda=W_lambda,
                      at_rest=bool(at_rest))


def frozen_path(scenario, points=24, theta_hat=None, times=None, *, model=None, model_hat=None, start=False,
                states=None):
    """:func:`frozen_loop` at each of ``times`` [s] (default: :func:`path_times`, ``points`` of them).

    ``model``, ``model_hat``: Models at Θ and Θ̂ to reuse; ``start``: also the run's first tick
    (``at_rest=True`` at t = 0), appended last; ``states``: :func:`path_states` at those times
    (and at 0 last, with ``start``), to reuse.
    """
    sc = load_scenario(scenario)
    model = model or Model(sc)
    if model_hat is None:
        model_hat = model if theta_hat is None else Model(sc, theta=theta_hat)
    times = path_times(sc, points) if times is None else _times(times)
    if states is None:
        states = path_states(sc, np.concatenate([times, [0.0]]) if start else times, model)
    loops = [frozen_loop(sc, t, theta_hat, model, model_hat, state=st) for t, st in zip(times, states)]
    if start:
        loops.append(frozen_loop(sc, 0.0, theta_hat, model, model_hat, at_rest=True, state=states[-1]))
    return loops


def _times(times):
    arr = np.atleast_1d(np.asarray(times, dtype=float))
    if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ValueError(f"times: expected a non-empty 1-D sequence of finite times >= 0 s, got {times!r}")
    return arr


def tick_map(loop, gains):
    """The per-tick map of the linearised sampled-data motion loop at one path point.

    Parameters
    ----------
    loop : FrozenLoop
    gains : MotionGains

    Returns
    -------
    M : numpy.ndarray, (2n + r) square
        X_k+1 = M X_k with X = (e_p, ė_p, z), z the excited adaptation directions.
    r : int
        Number of excited adaptation directions (0 without adaptation).
    unexcited : int
        Adapted directions the frozen W leaves constant (eigenvalue 1, decoupled, removed).
    """
    n = loop.E.shape[0]
    h = gains.period
    Phi, Gam = loop.hold(h)
    Lam = np.diag(gains.lambda_p)
    K = loop.velocity_feedback(gains)
    F = np.hstack([(loop.TN_hat + K) @ Lam, loop.E_hat @ Lam + K])
    closed = Phi + Gam @ F
    if not gains.adapted:
        return closed, 0, 0
    Mw = loop.regressor(gains.lambda_p)[:, list(gains.adapted)] * np.sqrt(gains.adaptation_gain)[None, :]
    U, sv, Vt = np.linalg.svd(Mw, full_matrices=True)
    r = int(np.sum((sv > _RANK_TOL * max(1.0, sv[0] if sv.size else 0.0))
                   & (h * sv ** 2 > _NEUTRAL_RATE * np.linalg.norm(K, 2))))
    if r == 0:
        return closed, 0, len(gains.adapted)
    basis = Vt[:r].T                      # orthonormal basis of range(Mwᵀ)
    C = Mw @ basis                        # n × r coupling into u
    out = np.zeros((2 * n + r, 2 * n + r))
    out[:2 * n, :2 * n] = closed
    out[:2 * n, 2 * n:] = Gam @ C
    out[2 * n:, :2 * n] = gains.adaptation_sign * h * C.T @ np.hstack([Lam, np.eye(n)])
    out[2 * n:, 2 * n:] = np.eye(r)
    return out, r, len(gains.adapted) - r


def spectral_radius(loop, gains):
    """Largest eigenvalue modulus of :func:`tick_map` (< 1: stable at this path point)."""
    M, _, _ = tick_map(loop, gains)
    return float(np.max(np.abs(np.linalg.eigvals(M))))


def worst_spectral_radius(loops, gains):
    """max over ``loops`` of :func:`spectral_radius`."""
    return max(spectral_radius(lp, gains) for lp in loops)


def _gamma_base(gains):
    return gains.gamma if gains.gamma > 0 else 1.0


def largest_stable_scale(loops, gains, which, *, rtol=1e-3, lo=1e-6, hi=1e6):
    """Largest factor on one gain for which every path point stays stable (bisection on ρ).

    Parameters
    ----------
    loops : sequence of FrozenLoop
    gains : MotionGains
    which : {"velocity", "gamma", "lambda_p", "adaptation"}
        Scale γ and δd/ε together, γ alone (from 1 N m s/rad if γ = 0), Λ_p, or Γ.
    rtol : float
        Relative width of the final bracket.
    lo, hi : float
        Search range of the factor.

    Returns
    -------
    float
        The factor c at which the worst ρ reaches 1 (starting from the given gains: the
        upper edge of the stable interval that contains c = 1, or, if c = 1 is unstable,
        the largest stable c below it); 0.0 if none down to ``lo`` is stable; ``inf``
        if all up to ``hi`` are (e.g. Γ without any excited direction).
    """
    if which not in ("velocity", "gamma", "lambda_p", "adaptation"):
        raise ValueError(f"which: expected 'velocity', 'gamma', 'lambda_p' or 'adaptation', got {which!r}")

    def scaled(c):
        return replace(gains, gamma=_gamma_base(gains) * c) if which == "gamma" else gains.scaled(**{which: c})

    def stable(c):
        return worst_spectral_radius(loops, scaled(c)) < 1.0

    if stable(1.0):
        a, b = 1.0, 2.0
        while stable(b):
            a, b = b, 2.0 * b
            if b > hi:
                return math.inf
    else:
        a, b = 0.5, 1.0
        while not stable(a):
            a, b = 0.5 * a, a
            if a < lo:
                return 0.0
    while b - a > rtol * a:
        m = 0.5 * (a + b)
        a, b = (m, b) if stable(m) else (a, m)
    return a


@dataclass(frozen=True, eq=False)
class MotionLoopAnalysis:
    """Sampled-data stability of a scenario's motion loop along its desired path.

    Attributes
    ----------
    period : float
        h [s].
    times : numpy.ndarray
        Path times analysed [s].
    spectral_radius : numpy.ndarray
        ρ per path time, the worst over the estimates analysed.
    start_spectral_radius : float or None
        ρ at the run's first tick (arms at rest), if analysed.
    worst_spectral_radius : float
        The largest of these.
    worst_time : float
        Where the worst ρ on the path occurs [s].
    estimates : tuple of str
        The estimates analysed ("initial", "true").
    velocity_scale, lambda_p_scale, adaptation_scale : float
        Largest stable factor on γ + δd/ε (together), on Λ_p, on Γ (``inf``: no limit found).
    gamma_limit : float
        Largest stable γ with the robust term as set [N m s/rad] (0.0 if none).
    velocity_gain : float
        The largest per-channel linear-region gain γ + δd_i/ε at the worst point [N m s/rad].
    velocity_gain_limit : float
        velocity_scale × velocity_gain.
    lambda_min_E : float
        Smallest eigenvalue of E along the path [kg m²].
    tick_gain : float
        max over the path of μ_max(E⁻¹K) h + max Λ_p h: the closed-form index, < 2 is stable
        in the decoupled case (see the module docstring).
    excited_directions, unexcited_directions : int
        Adaptation directions the frozen W excites / leaves constant (the worst point's).
    stable : bool
        worst_spectral_radius < 1.
    """

    period: float
    times: np.ndarray
    spectral_radius: np.ndarray
    start_spectral_radius: Optional[float]
    worst_spectral_radius: float
    worst_time: float
    estimates: tuple
    velocity_scale: float
    lambda_p_scale: float
    adaptation_scale: float
    gamma_limit: float
    velocity_gain: float
    velocity_gain_limit: float
    lambda_min_E: float
    tick_gain: float
    excited_directions: int
    unexcited_directions: int
    stable: bool

    def as_dict(self):
        """Plain-dict (JSON-ready) view; infinities become None."""
        def num(x):
            return None if isinstance(x, float) and not math.isfinite(x) else x
        return {
            "period_s": self.period,
            "times_s": [float(t) for t in self.times],
            "spectral_radius": [float(r) for r in self.spectral_radius],
            "start_spectral_radius": self.start_spectral_radius,
            "worst_spectral_radius": self.worst_spectral_radius,
            "worst_time_s": self.worst_time,
            "estimates": list(self.estimates),
            "velocity_scale": num(self.velocity_scale),
            "lambda_p_scale": num(self.lambda_p_scale),
            "adaptation_scale": num(self.adaptation_scale),
            "gamma_limit": num(self.gamma_limit),
            "velocity_gain": self.velocity_gain,
            "velocity_gain_limit": num(self.velocity_gain_limit),
            "lambda_min_E": self.lambda_min_E,
            "tick_gain": self.tick_gain,
            "excited_directions": self.excited_directions,
            "unexcited_directions": self.unexcited_directions,
            "stable": self.stable,
        }


def analyse(scenario, overrides=None, *, points=24, times=None, estimates=("initial", "true"), start=True):
    """Sampled-data stability and margins of the motion loop of ``scenario``.

    Parameters
    ----------
    scenario : Scenario, str or path
    overrides : dict, optional
        ``{"section.key": value}`` applied with ``Scenario.with_overrides`` first.
    points : int
        Path points over one trajectory period.
    times : array_like, optional
        Path times to analyse instead [s] (e.g. those a short run visits).
    estimates : sequence of {"initial", "true"}
        The estimates Θ̂ at which the controller's model (Ê, TᵀN̂) is taken; every
        figure is the worst over them (the estimates move from the initial towards the true).
    start : bool
        Also analyse the run's first tick (arms at rest on the path's first point, see
        :func:`frozen_loop`): there W, driven by q̈_r = q̈_d + Λ_p q̇_d, excites the
        adaptation more than anywhere on the path.

    Returns
    -------
    MotionLoopAnalysis
    """
    sc = load_scenario(scenario)
    if overrides:
        sc = sc.with_overrides(dict(overrides))
    estimates = tuple(estimates)
    if not estimates or any(e not in ("initial", "true") for e in estimates):
        raise ValueError(f"estimates: expected a non-empty subset of ('initial', 'true'), got {estimates!r}")
    gains = motion_gains(sc)
    times = path_times(sc, points) if times is None else _times(times)
    model = Model(sc)
    paths, starts = [], []
    states = path_states(sc, np.concatenate([times, [0.0]]) if start else times, model)
    for which in estimates:
        theta_hat = None if which == "true" else estimate_theta(sc, which)
        model_hat = model if theta_hat is None else Model(sc, theta=theta_hat)
        loops = frozen_path(sc, theta_hat=theta_hat, times=times, model=model, model_hat=model_hat, start=start,
                            states=states)
        paths.append(loops[:len(times)])
        starts += loops[len(times):]
    rho = np.max([[spectral_radius(lp, gains) for lp in path] for path in paths], axis=0)
    rho_start = max((spectral_radius(lp, gains) for lp in starts), default=None)
    flat = [lp for path in paths for lp in path] + starts
    j = int(np.argmax(rho))
    h = gains.period
    worst = paths[0][j]
    chan = gains.gamma + (0.0 if gains.robust_gain is None else
                          float(np.max(gains.robust_gain + worst.absA.T @ gains.object_robust_gain)))
    tick = max(float(np.max(np.real(np.linalg.eigvals(np.linalg.solve(lp.E, lp.velocity_feedback(gains))))))
               for lp in paths[0]) * h + float(np.max(gains.lambda_p)) * h
    _, r, un = tick_map(worst, gains)
    vscale = largest_stable_scale(flat, gains, "velocity")
    worst_rho = max(float(rho[j]), rho_start if rho_start is not None else -1.0)
    return MotionLoopAnalysis(
        period=h,
        times=times,
        spectral_radius=rho,
        start_spectral_radius=rho_start,
        worst_spectral_radius=worst_rho,
        worst_time=float(times[j]),
        estimates=estimates,
        velocity_scale=vscale,
        lambda_p_scale=largest_stable_scale(flat, gains, "lambda_p"),
        adaptation_scale=largest_stable_scale(flat, gains, "adaptation") if gains.adapted else math.inf,
        gamma_limit=largest_stable_scale(flat, gains, "gamma") * _gamma_base(gains),
        velocity_gain=chan,
        velocity_gain_limit=vscale * chan,
        lambda_min_E=min(float(np.linalg.eigvalsh(lp.E)[0]) for lp in paths[0]),
        tick_gain=tick,
        excited_directions=r,
        unexcited_directions=un,
        stable=bool(worst_rho < 1.0),
    )
