"""The object's inertial parameters from a run's log, the arms' known (docs/identify.md).

The closed chain's equation τ = W(q, q̇, q̇, q̈) Θ + Bᵀf holds at every instant; projected by Tᵀ
(TᵀBᵀ = 0) it needs no force measurement: Tᵀ(τ − W_arms Θ_arms) = TᵀW_o Θ_o, n equations per
sample, linear in the object's 10 parameters Θ_o (m, m·c, the inertia about the object frame).
The arms' parameters are the model's (their URDF). From a log:

1. **Filtering** (zero phase): a 4th-order Butterworth low-pass at ``cutoff`` Hz run forward and
   backward (``scipy.signal.filtfilt``) on q and τ alike, so both keep the same attenuation and no
   delay; the held torque τ_k acts over [t_k, t_k + h), so its samples are moved to the midpoints
   first (½(τ_{k−1} + τ_k) at t_k).
2. **Differentiation**: q̇ and q̈ by central differences of the filtered q (``numpy.gradient``).
3. **Decimation**: every ``step``-th sample, after a margin of 3/cutoff s at both ends (the
   filter's start and end transients) is dropped.
4. **Least squares**, weighted per joint: an ordinary fit, then each equation row divided by its
   joint's residual RMS and fitted again (two-step weighted least squares). The residual is not
   white: the filter passes the noise's band below the cut-off and leaves a bias of its own, both
   correlated over about 1/cutoff s. σ of each estimate is therefore the Newey–West estimate
   (Bartlett weights) of the covariance, (AᵀA)⁻¹ S (AᵀA)⁻¹ with
   S = Σ_|l|≤L (1 − |l|/(L+1)) Σ_k g_k g_{k+l}ᵀ, g_k = A_kᵀ r_k the score of sample k (its n
   weighted rows) and L the samples kept in one period of the cut-off (``correlation_lags``). The
   fit is refused (``ValueError``) where TᵀW_o
   stacked over the log has fewer than 10 singular values above ``EXCITATION_RTOL`` × the largest:
   the motion does not show every parameter.
5. **Physically consistent estimate** beside it: the same weighted least squares over the
   log-Cholesky parametrisation of the object's pseudo-inertia (Rucker and Wensing, "Smooth
   parameterization of rigid-body inertia", IEEE RA-L 2022): J = UUᵀ with U upper triangular,
   J = [[½tr(I)·1 − I, m c], [m cᵀ, m]], so every estimate is a realisable body (m > 0, I about the
   COM positive with the triangle inequalities), by ``scipy.optimize.least_squares`` from the
   unconstrained estimate moved into that set.

The planar kind's object has two parameters, m and I (about its COM, which is its frame's
origin): the same projection and weighted fit give them, and the consistent estimate is the fit
with each raised to at least 1e-9 × the larger (a planar body is one with m > 0 and I > 0);
``ObjectFit.physical`` is the spatial object's (its ``theta`` is the planar one's m and I).

``validate`` measures a fit on a part of the log it did not see: the projected torques' residual RMS
per equation against their own RMS.
"""
from dataclasses import dataclass

import numpy as np

__all__ = ["CUTOFF_HZ", "EXCITATION_RTOL", "OBJECT_NAMES", "PLANAR_OBJECT_NAMES", "ObjectFit", "object_columns",
           "object_regressor", "prepare", "fit_object", "validate", "projected_torques", "load_trajectory",
           "sample_period", "lowpass", "kept", "correlation_lags", "newey_west", "weighted_least_squares",
           "from_log_cholesky", "log_cholesky_jacobian", "to_log_cholesky"]

#: default low-pass cut-off (Hz): above the built-in paths' motion (harmonics of 1/6 Hz up to
#: the 3rd, with their ramp) and well below the control rate
CUTOFF_HZ = 10.0
#: a direction of Θ_o (SI units) that moves the projected torques less than this × the best-excited
#: one is not shown by the log (a log at rest: 4e-10, from the filter's round-off; the default
#: dual-ur5 path: 1e-2)
EXCITATION_RTOL = 1e-6
#: the object's Θ entries (after "object."), in order
OBJECT_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
#: the planar object's Θ entries (after "object."): mass (kg), inertia about its COM (kg m²)
PLANAR_OBJECT_NAMES = ("m", "I")


@dataclass(frozen=True)
class ObjectFit:
    """The object's parameters identified from a log.

    Attributes
    ----------
    theta : ndarray (10,)  weighted least squares: m (kg), m·c (kg m), inertia about the object
        frame's origin (kg m², Ixx, Ixy, Iyy, Ixz, Iyz, Izz)
    sigma : ndarray (10,)  standard deviation of each entry of ``theta``
    covariance : ndarray (10, 10)  of ``theta`` (the Newey–West estimate, module docstring step 4)
    consistent : ndarray (10,)  the physically consistent estimate (module docstring, step 5)
    residual_rms : ndarray (n,)  the weighted fit's residual RMS per equation (arm a's joints'
        projected torques, N m)
    samples : int  how many samples entered the fit
    """

    theta: np.ndarray
    sigma: np.ndarray
    covariance: np.ndarray
    consistent: np.ndarray
    residual_rms: np.ndarray
    samples: int

    def physical(self, which="theta"):
        """(mass (kg), com (3, m, object frame), inertia about the COM [ixx, iyy, izz, ixy, ixz, iyz]
        (kg m², object axes), the scenario's order) of ``theta`` or ``consistent`` (spatial)."""
        self._spatial("physical")
        return _physical(getattr(self, which))

    def _spatial(self, what):
        if len(self.theta) != len(OBJECT_NAMES):
            raise ValueError(f"{what}: the spatial object's mass, COM and inertia; this fit's theta is the "
                             f"planar object's ({', '.join(PLANAR_OBJECT_NAMES)}) itself")

    def physical_sigma(self):
        """σ of ``physical()``'s mass, com and inertia: the covariance propagated through the map
        Θ_o → (m, c = m·c / m, I_c = I_O − m(cᵀc·1 − ccᵀ)) by its Jacobian (central differences)."""
        self._spatial("physical_sigma")
        flat = lambda theta: np.concatenate([[_physical(theta)[0]], _physical(theta)[1], _physical(theta)[2]])
        steps = 1e-6 * np.maximum(np.abs(self.theta), 1e-6 * np.max(np.abs(self.theta)))
        jac = np.column_stack([(flat(self.theta + e) - flat(self.theta - e)) / (2 * e[k])
                               for k, e in enumerate(np.diag(steps))])
        sigma = np.sqrt(np.maximum(np.diag(jac @ self.covariance @ jac.T), 0.0))
        return float(sigma[0]), sigma[1:4], sigma[4:10]


def _physical(theta):
    m, h = theta[0], np.asarray(theta[1:4])
    c = h / m
    ixx, ixy, iyy, ixz, iyz, izz = theta[4:10]
    about_origin = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    i = about_origin - m * (c @ c * np.eye(3) - np.outer(c, c))
    return float(m), c, np.array([i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]])


def object_columns(model):
    """Indices of the object's entries in the model's Θ: ``OBJECT_NAMES`` (spatial) or
    ``PLANAR_OBJECT_NAMES`` (planar), in that order."""
    names = list(model.theta_names)
    for block in (OBJECT_NAMES, PLANAR_OBJECT_NAMES):
        if all(f"object.{k}" in names for k in block):
            return np.array([names.index(f"object.{k}") for k in block])
    raise ValueError(f"{model.scenario.source}: the model's Θ has neither the spatial object's 10 entries "
                     f"({', '.join(OBJECT_NAMES)}) nor the planar object's m and I")


def load_trajectory(path):
    """(t, q, τ) of a ``trajectory.npz`` as ``pycoop simulate`` writes it (q: arm a's joints)."""
    with np.load(path) as data:
        missing = [k for k in ("t", "q", "tau") if k not in data.files]
        if missing:
            raise ValueError(f"{path}: expected the arrays t, q and tau, missing {', '.join(missing)}")
        t, q, tau = (np.asarray(data[k], dtype=float) for k in ("t", "q", "tau"))
    n = tau.shape[1] // 2
    return t, q[:, :n], tau


def prepare(t, q, tau, cutoff=CUTOFF_HZ, step=10):
    """(q, q̇, q̈, τ) filtered, differentiated and decimated (module docstring, steps 1–3).

    Parameters
    ----------
    t : (k,) s, uniformly sampled;  q : (k, n) rad;  tau : (k, 2n) N m, held over each period
    cutoff : Hz, below half the sample rate;  step : keep every step-th sample

    Raises
    ------
    ValueError
        naming the argument: a non-uniform or too short ``t``, shapes that do not match, a cut-off
        at or above the Nyquist frequency.
    """
    t, q, tau = (np.asarray(v, dtype=float) for v in (t, q, tau))
    if t.ndim != 1 or len(t) < 20 or q.shape[0] != len(t) or tau.shape[0] != len(t):
        raise ValueError(f"t, q, tau: expected ≥ 20 samples of each with one row per instant, got shapes "
                         f"{t.shape}, {q.shape}, {tau.shape}")
    h = sample_period(t, cutoff)
    held = np.vstack([tau[:1], 0.5 * (tau[:-1] + tau[1:])])
    qf, tauf = lowpass(h, cutoff, q), lowpass(h, cutoff, held)
    dq = np.gradient(qf, h, axis=0)
    ddq = np.gradient(dq, h, axis=0)
    keep = kept(len(t), h, cutoff, step)
    return qf[keep], dq[keep], ddq[keep], tauf[keep]


def sample_period(t, cutoff):
    """The sample period h (s) of a uniformly sampled ``t``, with ``cutoff`` (Hz) below its Nyquist
    frequency; ``ValueError`` naming ``t`` or ``cutoff`` otherwise."""
    h = float(np.median(np.diff(t)))
    if not h > 0 or np.max(np.abs(np.diff(t) - h)) > 1e-6 * h:
        raise ValueError("t: expected uniform sampling (a fixed control period)")
    if not 0 < cutoff < 0.5 / h:
        raise ValueError(f"cutoff: expected between 0 and the Nyquist frequency {0.5 / h:g} Hz, got {cutoff!r}")
    return h


def lowpass(h, cutoff, x):
    """x (k, …) low-passed along its first axis at ``cutoff`` Hz, zero phase (step 1)."""
    from scipy.signal import butter, filtfilt
    b, a = butter(4, cutoff * 2 * h)
    return filtfilt(b, a, x, axis=0)


def kept(k, h, cutoff, step):
    """The indices of the samples kept (step 3) of a log of k samples at period h."""
    margin = int(np.ceil(3.0 / (cutoff * h)))
    keep = np.arange(margin, k - margin, int(step))
    if len(keep) < 2:
        raise ValueError(f"t: {k} samples leave none after the filter's margins of {margin} at both ends")
    return keep



def _projected(model, q, dq, ddq, tau, chunk=500):
    """(A, y, joint): TᵀW_o, Tᵀ(τ − W_arms Θ_arms) stacked, and each row's equation index."""
    cols = object_columns(model)
    theta = model.theta()
    arms = np.setdiff1d(np.arange(len(theta)), cols)
    rows_a, rows_y = [], []
    for s in range(0, len(q), chunk):
        sl = slice(s, s + chunk)
        W = model.regressor(q[sl], dq[sl], dq[sl], ddq[sl])
        T = model.terms(q[sl], dq[sl])["T"]
        Tt = np.transpose(T, (0, 2, 1))
        rows_a.append(Tt @ W[:, :, cols])
        rows_y.append(np.einsum("kij,kj->ki", Tt, tau[sl] - W[:, :, arms] @ theta[arms]))
    A, y = np.concatenate(rows_a), np.concatenate(rows_y)
    n = A.shape[1]
    return A.reshape(-1, len(cols)), y.reshape(-1), np.tile(np.arange(n), len(A))


def object_regressor(model, q, dq, ddq):
    """TᵀW_o (k n, 10): the projected object columns at arm a's (q, q̇, q̈) (k, n), stacked."""
    return _projected(model, q, dq, ddq, np.zeros((len(q), 2 * model.n)))[0]


def correlation_lags(h, cutoff, step):
    """L, the kept samples (every ``step``-th of period h s) in one period 1/``cutoff`` of the
    low-pass: the lags over which the fit's residual is taken as correlated (step 4)."""
    return max(int(np.ceil(1.0 / (cutoff * h * step))), 1)


def newey_west(Aw, rw, rows_per_sample, lags):
    """(AwᵀAw)⁻¹ S (AwᵀAw)⁻¹: the covariance of the least-squares solution of Aw x = yw with the
    residual rw correlated over ``lags`` samples (Bartlett weights; module docstring, step 4). The
    rows are sample-major, ``rows_per_sample`` consecutive rows per sample.

    S is formed as CᵀC / (L+1), C_t the sum of the scores over the window of L+1 samples ending at
    t (the log padded with L zero scores at both ends): Σ_t C_t C_tᵀ = Σ_l (L+1−|l|) Σ_k g_k g_{k+l}ᵀ,
    the Bartlett sum, and the product (AwᵀAw)⁻¹Cᵀ squared keeps the covariance positive
    semidefinite to round-off (no negative variance on a poorly conditioned fit)."""
    scores = (Aw * rw[:, None]).reshape(-1, rows_per_sample, Aw.shape[1]).sum(axis=1)
    lags = max(int(lags), 0)
    padded = np.concatenate([np.zeros((lags, scores.shape[1])), scores, np.zeros((lags, scores.shape[1]))])
    running = np.concatenate([np.zeros((1, scores.shape[1])), np.cumsum(padded, axis=0)])
    window = (running[lags + 1:] - running[:-(lags + 1)]) / np.sqrt(lags + 1.0)
    half = np.linalg.inv(Aw.T @ Aw) @ window.T
    return half @ half.T


def weighted_least_squares(A, y, joint, lags=0):
    """Two-step weighted least squares; (θ, its covariance, residual RMS per equation, row weights).

    The rows are sample-major (``joint`` = 0..n−1 repeated); ``lags``: the samples over which the
    residual is correlated (``correlation_lags``; 0: uncorrelated), for the Newey–West covariance."""
    theta = np.linalg.lstsq(A, y, rcond=None)[0]
    r = A @ theta - y
    n = joint.max() + 1
    if len(y) % n or np.any(joint != np.tile(np.arange(n), len(y) // n)):
        raise ValueError(f"joint: expected the equations 0..{n - 1} of every sample in turn")
    rms = np.array([np.sqrt(np.mean(r[joint == j] ** 2)) for j in range(n)])
    weight = 1.0 / np.maximum(rms, 1e-12 * max(rms.max(), 1e-300))[joint]
    Aw, yw = A * weight[:, None], y * weight
    theta = np.linalg.lstsq(Aw, yw, rcond=None)[0]
    r = A @ theta - y
    covariance = newey_west(Aw, r * weight, n, lags)
    rms = np.array([np.sqrt(np.mean(r[joint == j] ** 2)) for j in range(n)])
    return theta, covariance, rms, weight


def _log_cholesky_factor(phi):
    """(α, Ũ): U = αŨ of φ (``from_log_cholesky``), the exponents clipped to ±40 (e⁴⁰ ≈ 2e17) so
    that a search step far out of range stays finite."""
    alpha, d1, d2, d3, s12, s23, s13, t1, t2, t3 = phi
    alpha, d1, d2, d3 = np.exp(np.clip([alpha, d1, d2, d3], -40.0, 40.0))
    return alpha, np.array([[d1, s12, s13, t1], [0.0, d2, s23, t2], [0.0, 0.0, d3, t3], [0.0, 0.0, 0.0, 1.0]])


def _theta_of_pseudo_inertia(J):
    """Θ_o (10) of a pseudo-inertia J (4×4, symmetric): m, m·c, the inertia about the frame."""
    sigma = J[:3, :3]
    inertia = np.trace(sigma) * np.eye(3) - sigma
    return np.array([J[3, 3], *J[:3, 3], inertia[0, 0], inertia[0, 1], inertia[1, 1], inertia[0, 2],
                     inertia[1, 2], inertia[2, 2]])


#: the entry of Ũ each of φ's entries 1..9 moves (d₁, d₂, d₃, s₁₂, s₂₃, s₁₃, t₁, t₂, t₃)
_FACTOR_ENTRIES = ((0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3))


def from_log_cholesky(phi):
    """Θ_o (10) of φ = (α, d₁, d₂, d₃, s₁₂, s₂₃, s₁₃, t₁, t₂, t₃): J = UUᵀ, U = e^α Ũ with Ũ upper
    triangular, diagonal (e^d₁, e^d₂, e^d₃, 1) and the s, t above it (module docstring)."""
    alpha, U = _log_cholesky_factor(phi)
    return _theta_of_pseudo_inertia(alpha ** 2 * U @ U.T)


def log_cholesky_jacobian(phi):
    """dΘ_o/dφ (10 × 10) of ``from_log_cholesky`` at φ, exact: J = e^{2α} ŨŨᵀ, so dJ/dα = 2J and
    dJ/dφ_k = e^{2α}(dŨ Ũᵀ + Ũ dŨᵀ), Θ_o linear in J."""
    alpha, U = _log_cholesky_factor(phi)
    out = np.empty((10, 10))
    out[:, 0] = _theta_of_pseudo_inertia(2 * alpha ** 2 * U @ U.T)
    for k, (i, j) in enumerate(_FACTOR_ENTRIES, start=1):
        dU = np.zeros((4, 4))
        dU[i, j] = U[i, j] if k <= 3 else 1.0
        dJ = dU @ U.T
        out[:, k] = _theta_of_pseudo_inertia(alpha ** 2 * (dJ + dJ.T))
    return out


def to_log_cholesky(theta, floor=1e-9):
    """φ of the body nearest Θ_o with a pseudo-inertia ⪰ floor·1 (eigenvalues raised to the floor)."""
    m, h = theta[0], theta[1:4]
    ixx, ixy, iyy, ixz, iyz, izz = theta[4:10]
    inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    J = np.zeros((4, 4))
    J[:3, :3] = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    J[:3, 3] = J[3, :3] = h
    J[3, 3] = m
    w, V = np.linalg.eigh(J)
    scale = max(abs(w).max(), 1e-300)
    J = V @ np.diag(np.maximum(w, floor * scale)) @ V.T
    # J = UUᵀ with U upper triangular: the Cholesky factor of J with rows and columns reversed
    flip = np.eye(4)[::-1]
    U = flip @ np.linalg.cholesky(flip @ J @ flip) @ flip
    alpha = np.log(U[3, 3])
    U = U / U[3, 3]
    return np.array([alpha, np.log(U[0, 0]), np.log(U[1, 1]), np.log(U[2, 2]), U[0, 1], U[1, 2], U[0, 2],
                     U[0, 3], U[1, 3], U[2, 3]])


def fit_object(model, t, q, tau, cutoff=CUTOFF_HZ, step=10):
    """The object's parameters (``object_columns``) from a log of arm a's joints q and both arms'
    torques τ (module docstring), the arms' parameters the model's.

    Returns
    -------
    ObjectFit

    Raises
    ------
    ValueError
        as ``prepare``, or where the log does not show all the object's parameters (rank of TᵀW_o).
    """
    from scipy.optimize import least_squares
    qs, dqs, ddqs, taus = prepare(t, q, tau, cutoff, step)
    A, y, joint = _projected(model, qs, dqs, ddqs, taus)
    singular = np.linalg.svd(A, compute_uv=False)
    rank = int(np.sum(singular > EXCITATION_RTOL * singular[0]))
    if rank < A.shape[1]:
        raise ValueError(f"{model.scenario.source}: the log shows {rank} of the object's {A.shape[1]} parameters "
                         "(its motion does not excite them all)")
    lags = correlation_lags(sample_period(t, cutoff), cutoff, step)
    theta, covariance, rms, weight = weighted_least_squares(A, y, joint, lags)
    if len(theta) == len(OBJECT_NAMES):
        Aw, yw = A * weight[:, None], y * weight
        solution = least_squares(lambda phi: Aw @ from_log_cholesky(phi) - yw, to_log_cholesky(theta),
                                 method="lm", xtol=1e-14, ftol=1e-14)
        consistent = from_log_cholesky(solution.x)
    else:
        consistent = np.maximum(theta, 1e-9 * np.max(np.abs(theta)))
    return ObjectFit(theta, np.sqrt(np.diag(covariance)), covariance, consistent, rms, len(qs))


def _object_theta(model, theta):
    theta = np.asarray(theta, dtype=float)
    count = len(object_columns(model))
    if theta.shape != (count,) or not np.all(np.isfinite(theta)):
        raise ValueError(f"theta: expected the object's {count} finite parameters, got shape {theta.shape}")
    return theta


def validate(model, theta, t, q, tau, cutoff=CUTOFF_HZ, step=10):
    """(residual RMS, RMS) per equation (n each, N m) of the projected torques Tᵀ(τ − W_arms Θ_arms)
    predicted by the object's ``theta`` (``object_columns``) on a log (t, q, τ) prepared as ``fit_object``'s."""
    theta = _object_theta(model, theta)
    A, y, joint = _projected(model, *prepare(t, q, tau, cutoff, step))
    r = A @ theta - y
    n = joint.max() + 1
    return (np.array([np.sqrt(np.mean(r[joint == j] ** 2)) for j in range(n)]),
            np.array([np.sqrt(np.mean(y[joint == j] ** 2)) for j in range(n)]))


def projected_torques(model, theta, t, q, tau, cutoff=CUTOFF_HZ, step=10):
    """(t (k,) s, measured (k, n), predicted (k, n), N m): the projected torques Tᵀ(τ − W_arms Θ_arms)
    of a log prepared as ``fit_object``'s and TᵀW_o θ of the object's ``theta``, at the kept
    samples' times."""
    theta = _object_theta(model, theta)
    A, y, joint = _projected(model, *prepare(t, q, tau, cutoff, step))
    n = joint.max() + 1
    times = np.asarray(t, dtype=float)[kept(len(t), float(np.median(np.diff(t))), cutoff, step)]
    return times, y.reshape(-1, n), (A @ theta).reshape(-1, n)
