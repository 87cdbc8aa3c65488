"""The whole closed chain's parameters from a run's log: both arms and the object, with optional
joint friction (docs/identify.md, "The whole chain from a log").

The closed chain's equation τ = W(q, q̇, q̇, q̈) Θ + τ_f + Bᵀf projected by Tᵀ (TᵀBᵀ = 0) needs no
force measurement: Tᵀτ = TᵀW Θ + Tᵀτ_f, n equations per sample, linear in all of Θ (p entries) and
in the friction coefficients. Friction per joint (both arms, 2n joints) is viscous plus Coulomb,
τ_f,j = F_v,j q̇_j + F_c,j tanh(q̇_j / ``SIGN_WIDTH``) (a smooth sign: within 1 % of ±1 beyond
2.6 × the width).

1. The log is filtered, differentiated and decimated as ``pycoop.log_fit.prepare`` does (both arms'
   q, so that arm b's q̇ is there for its friction).
2. **Base of what is stacked**: the projected regressor A = [TᵀW, Tᵀ diag(q̇), Tᵀ diag(tanh)] over
   the log, its columns scaled to unit norm, is factored by QR with column pivoting; its rank r
   (|R_kk| > ``LOG_RANK_RTOL`` |R_00|) and regrouping β = Θ_i + K Θ_d are the log's own. They are
   at most those of ``pycoop.identify.base_parameters`` (the dynamics over every state): Tᵀ
   removes the n directions of the grasp wrench and one trajectory shows what it excites.
3. **Two-step weighted least squares** on β (per-equation weights, as ``log_fit``), σ of each β
   from the Newey–West covariance (``log_fit``'s step 4: the residual is correlated in time).
4. **Physically consistent estimate** of the full Θ: every body's 10 parameters (each link of
   both arms and the object) through the log-Cholesky map of its pseudo-inertia
   (``log_fit.from_log_cholesky``), friction free, fitted to the same weighted equations plus a
   prior term ρ (Θ − Θ_prior) with Θ_prior the model's (the URDFs' and the scenario's object) and
   ρ = ``PRIOR_WEIGHT`` × the largest singular value of the weighted A: a direction of Θ the log
   determines (singular value ≫ ρ) comes from the log, one outside the log's base (singular value
   0) stays at the prior.
"""
import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import identify, log_fit
from .log_fit import CUTOFF_HZ

__all__ = ["SIGN_WIDTH", "LOG_RANK_RTOL", "PRIOR_WEIGHT", "CONSISTENT_FTOL",
           "CONSISTENT_ITERATIONS", "Log", "ChainFit", "load_log", "smooth_sign",
           "friction_names", "save_csv", "projected_regressor", "fit_chain", "validate_chain"]

#: width of the smooth sign of the Coulomb friction, rad/s
SIGN_WIDTH = 0.01
#: the log's numerical rank: a column-normalised pivot |R_kk| above this × |R_00|
LOG_RANK_RTOL = 1e-6
#: the consistent fit's prior weight, relative to the largest singular value of the weighted regressor
PRIOR_WEIGHT = 1e-4
#: the consistent fit stops when a step lowers its cost (½χ² of the weighted rows, which have unit
#: variance: about half their number) by less than this fraction of it
CONSISTENT_FTOL = 1e-6
#: and after at most this many steps
CONSISTENT_ITERATIONS = 300


@dataclass(frozen=True)
class Log:
    """A run's log.

    Attributes
    ----------
    t : ndarray (k,)  s;  q : ndarray (k, 2n)  both arms' joints, arm a first (rad or m)
    tau : ndarray (k, 2n)  joint torques (N m or N);  dq : ndarray or None  the logged joint rates
        (arm a's in a ``trajectory.npz``, both arms' in a CSV; the fit differentiates q)
    wrench : ndarray (k, m) or None  the logged grasp wrenches (the model's force channels; with
        them ``fit_chain`` uses the full joint-torque equation)
    source : str  the file read
    """

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    dq: object = None
    wrench: object = None
    source: str = ""


def _csv_columns(names, prefix, n, path, required=True):
    wanted = [f"{arm}.{prefix}{j}" for arm in "ab" for j in range(1, n + 1)]
    missing = [w for w in wanted if w not in names]
    if missing and (required or len(missing) < len(wanted)):
        raise ValueError(f"{path}: missing column{'s' if len(missing) > 1 else ''} {', '.join(missing)} "
                         f"(expected t, a.q1..a.q{n}, b.q1..b.q{n}, a.tau1.., b.tau1..)")
    return None if missing else [names.index(w) for w in wanted]


def load_log(path):
    """A ``Log`` from a ``trajectory.npz`` (as ``pycoop simulate`` writes it: t, q, tau; dq and f
    used when present) or a CSV file with a header row naming its columns: t, a.q1..a.qn,
    b.q1..b.qn, a.tau1..a.taun, b.tau1..b.taun, optionally a.dq1.., b.dq1.. and f1.. (grasp
    wrenches).

    Raises
    ------
    ValueError
        naming the file and the missing array or column, or a non-numeric or non-finite entry.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such log file")
    if path.suffix.lower() == ".npz":
        with np.load(path) as data:
            missing = [k for k in ("t", "q", "tau") if k not in data.files]
            if missing:
                raise ValueError(f"{path}: expected the arrays t, q and tau, missing {', '.join(missing)}")
            arrays = {k: np.asarray(data[k], dtype=float) for k in ("t", "q", "tau", "dq", "f") if k in data.files}
        if arrays["q"].shape != arrays["tau"].shape:
            raise ValueError(f"{path}: q {arrays['q'].shape} and tau {arrays['tau'].shape}: expected both arms' "
                             "joints in each")
        return _checked(Log(arrays["t"], arrays["q"], arrays["tau"], arrays.get("dq"), arrays.get("f"), str(path)))
    with open(path, newline="") as handle:
        rows = list(csv.reader(handle))
    if not rows:
        raise ValueError(f"{path}: empty CSV log (expected a header row naming the columns)")
    names = [name.strip() for name in rows[0]]
    if "t" not in names:
        raise ValueError(f"{path}: missing column t (expected t, a.q1.., b.q1.., a.tau1.., b.tau1..)")
    n = sum(1 for name in names if name.startswith("a.q") and name[3:].isdigit())
    if n == 0:
        raise ValueError(f"{path}: missing columns a.q1.. (expected t, a.q1.., b.q1.., a.tau1.., b.tau1..)")
    try:
        data = np.array([[float(x) for x in row] for row in rows[1:] if row], dtype=float)
    except ValueError as exc:
        raise ValueError(f"{path}: a non-numeric entry ({exc})") from None
    if data.ndim != 2 or data.shape[1] != len(names):
        raise ValueError(f"{path}: expected {len(names)} entries on every row")
    q, tau = _csv_columns(names, "q", n, path), _csv_columns(names, "tau", n, path)
    dq = _csv_columns(names, "dq", n, path, required=False)
    wrench = [i for i, name in enumerate(names) if name.startswith("f") and name[1:].isdigit()]
    return _checked(Log(data[:, names.index("t")], data[:, q], data[:, tau],
                        None if dq is None else data[:, dq], data[:, wrench] if wrench else None, str(path)))


def _checked(log):
    for name in ("t", "q", "tau", "dq", "wrench"):
        value = getattr(log, name)
        if value is not None and not np.all(np.isfinite(value)):
            raise ValueError(f"{log.source}: {name} has non-finite entries")
    return log


def save_csv(log, path):
    """Write ``log`` as a CSV that ``load_log`` reads (t, q, tau, and dq if present)."""
    n = log.q.shape[1] // 2
    header, blocks = ["t"], [log.t[:, None]]
    for prefix, value in (("q", log.q), ("tau", log.tau), ("dq", log.dq)):
        if value is not None:
            header += [f"{arm}.{prefix}{j}" for arm in "ab" for j in range(1, n + 1)]
            blocks.append(value)
    np.savetxt(path, np.hstack(blocks), delimiter=",", header=",".join(header), comments="", fmt="%.17g")


def smooth_sign(dq):
    """tanh(q̇ / ``SIGN_WIDTH``): the Coulomb friction's sign, smooth near q̇ = 0."""
    return np.tanh(np.asarray(dq) / SIGN_WIDTH)


def friction_names(arm_joints):
    """The friction coefficients' names, viscous then Coulomb, every arm's joints in arm order
    (``arm_joints``: each arm's joint count, ``Model.n_joints_per_arm``)."""
    joints = [f"{arm}.joint{j}" for arm, n in zip("abcd", arm_joints) for j in range(1, n + 1)]
    return tuple(f"{j}.Fv" for j in joints) + tuple(f"{j}.Fc" for j in joints)


def projected_regressor(model, q, dq, ddq, tau, coulomb=None, wrench=None, chunk=500):
    """(A, y, equation): [TᵀW, Tᵀdiag(q̇), Tᵀdiag(coulomb)] (the friction columns where ``coulomb``
    is given) and Tᵀτ stacked over the samples, and each row's equation index (0..n−1); with the
    grasp wrenches ``wrench`` (k, n_task, the model's force channels) the full joint-torque
    equation instead: [W, diag(q̇), diag(coulomb)] and τ − Bᵀf, equations 0..2n−1.

    q, dq : (k, 2n) both arms (W is evaluated at arm a's; friction takes both arms' rates);
    ddq : (k, n) or (k, 2n) (arm a's used);  tau : (k, 2n);  coulomb : (k, 2n) the Coulomb
    friction's sign per joint (``_prepared``)
    """
    n = model.n
    blocks_a, blocks_y = [], []
    for s in range(0, len(q), chunk):
        sl = slice(s, s + chunk)
        qa, dqa, ddqa = q[sl, :n], dq[sl, :n], ddq[sl, :n]
        W = model.regressor(qa, dqa, dqa, ddqa)
        terms = model.terms(qa, dqa)
        if wrench is None:
            P, rhs = np.transpose(terms["T"], (0, 2, 1)), tau[sl]
        elif wrench.shape[1] != terms["B"].shape[1]:
            raise ValueError(f"wrench: expected the model's {terms['B'].shape[1]} force channels per sample, got "
                             f"{wrench.shape[1]}")
        else:
            P = np.broadcast_to(np.eye(model.n_joints), (len(qa), model.n_joints, model.n_joints))
            rhs = tau[sl] - np.einsum("kji,kj->ki", terms["B"], wrench[sl])
        columns = [P @ W]
        if coulomb is not None:
            columns += [P * dq[sl, None, :], P * coulomb[sl, None, :]]
        blocks_a.append(np.concatenate(columns, axis=2))
        blocks_y.append(np.einsum("kij,kj->ki", P, rhs))
    A = np.concatenate(blocks_a)
    return A.reshape(-1, A.shape[2]), np.concatenate(blocks_y).reshape(-1), np.tile(np.arange(A.shape[1]), len(A))


@dataclass(frozen=True)
class ChainFit:
    """The closed chain's parameters identified from a log (module docstring).

    Attributes
    ----------
    names : tuple of str  every column's name: Θ's (``Model.theta_names``), then the friction's
    independent : ndarray of int (r,)  the columns of the log's base parameters (indices into names)
    dependent : ndarray of int  the other columns;  K : ndarray (r, len(dependent))  β = x_i + K x_d
    beta : ndarray (r,)  the weighted least-squares base parameters;  sigma : ndarray (r,)  their σ
    covariance : ndarray (r, r)
    consistent : ndarray (len(names),) or None  the physically consistent estimate of Θ and friction
        (None where ``fit_chain`` was asked not to compute it)
    residual_rms : ndarray (n,)  the weighted fit's residual RMS per projected equation (N m)
    samples : int
    friction : bool  whether friction columns were identified
    """

    names: tuple
    independent: np.ndarray
    dependent: np.ndarray
    K: np.ndarray
    beta: np.ndarray
    sigma: np.ndarray
    covariance: np.ndarray
    consistent: np.ndarray
    residual_rms: np.ndarray
    samples: int
    friction: bool

    @property
    def rank(self):
        """r, the number of base parameters the log shows."""
        return len(self.independent)

    def values(self, x):
        """β of a full parameter vector ``x`` (Θ, then friction if fitted)."""
        x = np.asarray(x, dtype=float)
        return x[self.independent] + self.K @ x[self.dependent]

    @property
    def base_names(self):
        """Each β as text, e.g. ``a.link2.mcx + 0.425 a.link3.m``."""
        return identify.regrouped_names(self.names, self.independent, self.dependent, self.K)

    def friction_estimates(self):
        """{joint: {"Fv", "Fc", "sigma_Fv", "sigma_Fc"}} of the joints whose friction coefficients are
        base parameters on their own (nothing regrouped onto them); empty without friction."""
        if not self.friction:
            return {}
        out = {}
        position = {int(k): i for i, k in enumerate(self.independent)}
        for k, name in enumerate(self.names):
            if not name.endswith(".Fv"):
                continue
            joint = name[:-3]
            kc = self.names.index(f"{joint}.Fc")
            if k in position and kc in position and not self.K[position[k]].any() and not self.K[position[kc]].any():
                out[joint] = {"Fv": float(self.beta[position[k]]), "Fc": float(self.beta[position[kc]]),
                              "sigma_Fv": float(self.sigma[position[k]]), "sigma_Fc": float(self.sigma[position[kc]])}
        return out

    def bodies(self):
        """{body: entry} of every body (each link and the object) at the consistent estimate:
        ``"mass"`` (kg), ``"com"`` (m, body frame), ``"inertia"`` (about the COM, [ixx, iyy, izz,
        ixy, ixz, iyz], kg m²), ``"theta"`` (its 10 entries), and what the log shows of them:
        ``"identified"`` {entry: {"value", "sigma"}} of the entries that are base parameters on
        their own (the least-squares value and σ), ``"combinations_only"`` the entries seen only in
        base combinations with others (their split is the prior's), ``"not_shown"`` the entries
        the log does not show at all (the prior's). Empty without the consistent estimate."""
        if self.consistent is None:
            return {}
        position = {int(k): i for i, k in enumerate(self.independent)}
        shown = set(self.independent.tolist()) | {int(self.dependent[j]) for j in np.flatnonzero(self.K.any(axis=0))}
        out = {}
        for k, body in _bodies(self.names):
            theta = self.consistent[k:k + 10]
            mass, com, inertia = log_fit._physical(theta)
            alone = [j for j in range(k, k + 10) if j in position and not self.K[position[j]].any()]
            entry = lambda j: self.names[j].rpartition(".")[2]
            out[body] = {"mass": mass, "com": com.tolist(), "inertia": inertia.tolist(),
                         "theta": dict(zip(log_fit.OBJECT_NAMES, theta.tolist())),
                         "identified": {entry(j): {"value": float(self.beta[position[j]]),
                                                   "sigma": float(self.sigma[position[j]])} for j in alone},
                         "combinations_only": [entry(j) for j in range(k, k + 10) if j in shown and j not in alone],
                         "not_shown": [entry(j) for j in range(k, k + 10) if j not in shown]}
        return out

    def as_dict(self):
        """JSON-ready: rank, the base parameters with σ, the friction per joint, and (where
        computed) the consistent estimate per body (``bodies``)."""
        out = {"rank": self.rank, "parameters": len(self.names), "samples": self.samples,
               "base_parameters": [{"name": name, "value": float(b), "sigma": float(s)}
                                   for name, b, s in zip(self.base_names, self.beta, self.sigma)],
               "friction": self.friction_estimates(),
               "residual_rms": self.residual_rms.tolist()}
        if self.consistent is not None:
            out["consistent"] = {
                "about": "every body realisable (positive mass, inertia within the triangle inequalities); "
                         "an entry under combinations_only or not_shown is not identified by the log: its "
                         "value is the prior's (URDF, scenario) split of the base parameters",
                "bodies": self.bodies(),
                "friction": {name: float(value) for name, value in zip(self.names, self.consistent)
                             if name.endswith((".Fv", ".Fc"))}}
        return out


def _prepared(t, q, tau, cutoff, step, friction, wrench=None):
    """(times, q, q̇, q̈, τ, coulomb, wrench) of the samples kept: ``log_fit.prepare``'s (the
    wrench, if given, prepared as τ is), and where
    ``friction`` the Coulomb sign smooth_sign(q̇) at the full rate low-passed like τ before
    decimation (the logged τ holds the sign's steps filtered; the sign of the filtered q̇ does not)."""
    qs, dqs, ddqs, taus = log_fit.prepare(t, q, tau, cutoff, step)
    h = log_fit.sample_period(t, cutoff)
    keep = log_fit.kept(len(t), h, cutoff, step)
    coulomb = None
    if friction:
        dq = np.gradient(log_fit.lowpass(h, cutoff, q), h, axis=0)
        coulomb = log_fit.lowpass(h, cutoff, smooth_sign(dq))[keep]
    if wrench is not None:
        wrench = log_fit.prepare(t, q, wrench, cutoff, step)[3]
    return np.asarray(t, dtype=float)[keep], qs, dqs, ddqs, taus, coulomb, wrench


def _bodies(names):
    """[(first index, body name)] of the 10-entry blocks of Θ (each link's and the object's)."""
    out = []
    for k, name in enumerate(names):
        body, _, entry = name.rpartition(".")
        if entry == log_fit.OBJECT_NAMES[0] and tuple(n.rpartition(".")[2] for n in names[k:k + 10]) == \
                log_fit.OBJECT_NAMES and all(n.startswith(body + ".") for n in names[k:k + 10]):
            out.append((k, body))
    return out


def fit_chain(model, t, q, tau, friction=False, cutoff=CUTOFF_HZ, step=10, consistent=True, wrench=None):
    """The closed chain's base parameters (and friction) from a log of both arms' q (k, 2n) and τ
    (k, 2n) (module docstring), with the physically consistent full Θ beside them; with the logged
    grasp wrenches ``wrench`` (k, n_task) the full joint-torque equation τ − Bᵀf = WΘ + τ_f instead
    of the projected one (2n equations per sample: more of Θ shown).

    Returns
    -------
    ChainFit

    Raises
    ------
    ValueError
        as ``log_fit.prepare``; q or τ without 2n columns.
    """
    q, tau = np.asarray(q, dtype=float), np.asarray(tau, dtype=float)
    n_t = model.n_joints
    if q.ndim != 2 or q.shape[1] != n_t or tau.ndim != 2 or tau.shape[1] != n_t:
        raise ValueError(f"q, tau: expected every arm's {n_t} joints in each (columns, arm order), got shapes "
                         f"{q.shape}, {tau.shape}")
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(tau))):
        raise ValueError("q, tau: expected finite entries (a log with NaN or inf)")
    if wrench is not None:
        wrench = np.asarray(wrench, dtype=float)
        if wrench.ndim != 2 or wrench.shape[0] != len(q) or not np.all(np.isfinite(wrench)):
            raise ValueError(f"wrench: expected finite grasp wrenches, one row per sample of q, got shape "
                             f"{wrench.shape}")
    _, qs, dqs, ddqs, taus, coulomb, wrench = _prepared(t, q, tau, cutoff, step, friction, wrench)
    A, y, equation = projected_regressor(model, qs, dqs, ddqs, taus, coulomb, wrench)
    names = tuple(model.theta_names) + (friction_names(model.n_joints_per_arm) if friction else ())
    independent, dependent, K, _ = identify.regroup(A, LOG_RANK_RTOL, normalise=True)
    if len(independent) == 0:
        raise ValueError(f"{model.scenario.source}: the log shows none of the chain's parameters")
    lags = log_fit.correlation_lags(log_fit.sample_period(t, cutoff), cutoff, step)
    beta, covariance, rms, weight = log_fit.weighted_least_squares(A[:, independent], y, equation, lags)
    prior = np.concatenate([model.theta(), np.zeros(len(names) - len(model.theta_names))])
    full = _consistent(A * weight[:, None], y * weight, prior, _bodies(names)) if consistent else None
    return ChainFit(names, independent, dependent, K, beta, np.sqrt(np.diag(covariance)), covariance, full,
                    rms, len(qs), bool(friction))


def _consistent(Aw, yw, prior, bodies):
    """Θ (and friction) with every body's pseudo-inertia positive definite, fitted to Aw x = yw with
    the prior term (module docstring, step 4).

    The cost ½‖Aw x − yw‖² + ½ρ²‖x − Θ_prior‖² is quadratic in x with the constant Hessian
    H = AwᵀAw + ρ²·1, formed once (the search never passes over the rows again). It is minimised
    over z (each body's log-Cholesky φ, then the free entries; J = dx/dz exact) by
    Levenberg–Marquardt steps (JᵀHJ + λ·1) δz = −Jᵀ∇, λ adapted to how well the quadratic model
    predicted the last step, from the unconstrained minimiser with each body moved into the
    realisable set, until a step lowers the cost by less than ``CONSISTENT_FTOL`` of it or after
    ``CONSISTENT_ITERATIONS`` steps."""
    G = Aw.T @ Aw
    rho2 = PRIOR_WEIGHT ** 2 * np.linalg.eigvalsh(G)[-1]
    H = G + rho2 * np.eye(len(prior))
    g = Aw.T @ yw + rho2 * prior
    constant = 0.5 * (yw @ yw + rho2 * prior @ prior)
    in_body = np.zeros(len(prior), dtype=bool)
    for k, _ in bodies:
        in_body[k:k + 10] = True
    free = np.flatnonzero(~in_body)
    nb = len(bodies)

    def unpack(z):
        x = prior.copy()
        for i, (k, _) in enumerate(bodies):
            x[k:k + 10] = log_fit.from_log_cholesky(z[10 * i:10 * i + 10])
        x[free] = z[10 * nb:]
        return x

    def dx_dz(z):
        J = np.zeros((len(prior), len(z)))
        for i, (k, _) in enumerate(bodies):
            J[k:k + 10, 10 * i:10 * i + 10] = log_fit.log_cholesky_jacobian(z[10 * i:10 * i + 10])
        J[free, 10 * nb + np.arange(len(free))] = 1.0
        return J

    def cost(x):
        return 0.5 * x @ H @ x - g @ x + constant

    linear = np.linalg.solve(H, g)
    z = np.concatenate([log_fit.to_log_cholesky(linear[k:k + 10]) for k, _ in bodies] + [linear[free]])
    x = unpack(z)
    f, damping = cost(x), None
    for _ in range(CONSISTENT_ITERATIONS):
        J = dx_dz(z)
        gradient, hessian = J.T @ (H @ x - g), J.T @ H @ J
        if damping is None:
            damping = 1e-3 * np.max(np.diag(hessian))
        while True:
            step = np.linalg.solve(hessian + damping * np.eye(len(z)), -gradient)
            x_new = unpack(z + step)
            f_new = cost(x_new)
            if f_new < f:
                break
            damping *= 4.0
            if not np.isfinite(damping) or damping > 1e30:
                return x          # no step lowers the cost: a minimum to round-off
        predicted = -(gradient @ step + 0.5 * step @ hessian @ step)
        ratio = (f - f_new) / predicted if predicted > 0 else 0.0
        damping = damping / 3.0 if ratio > 0.75 else (2.0 * damping if ratio < 0.25 else damping)
        z, x, decrease, f = z + step, x_new, f - f_new, f_new
        if decrease < CONSISTENT_FTOL * f:
            break
    return x


def validate_chain(model, fit, t, q, tau, cutoff=CUTOFF_HZ, step=10, which="beta"):
    """(t, predicted, measured, residual RMS, measured RMS): the projected torques Tᵀτ (k, n) of a
    log (a part ``fit`` did not see) predicted by ``fit``'s base parameters (``which="beta"``) or its
    consistent estimate (``"consistent"``), prepared as ``fit_chain``'s; RMS per equation (n, N m)."""
    if which not in ("beta", "consistent"):
        raise ValueError(f"which: expected 'beta' or 'consistent', got {which!r}")
    if which == "consistent" and fit.consistent is None:
        raise ValueError("which: 'consistent', but the fit has no consistent estimate (fit_chain(consistent=False))")
    q, tau = np.asarray(q, dtype=float), np.asarray(tau, dtype=float)
    times, qs, dqs, ddqs, taus, coulomb, _ = _prepared(t, q, tau, cutoff, step, fit.friction)
    A, y, _ = projected_regressor(model, qs, dqs, ddqs, taus, coulomb)
    if A.shape[1] != len(fit.names):
        raise ValueError(f"fit: {len(fit.names)} columns, the log's regressor {A.shape[1]}: another model")
    predicted = A[:, fit.independent] @ fit.beta if which == "beta" else A @ fit.consistent
    n = model.n
    predicted, measured = predicted.reshape(-1, n), y.reshape(-1, n)
    return (times, predicted, measured, np.sqrt(np.mean((predicted - measured) ** 2, axis=0)),
            np.sqrt(np.mean(measured ** 2, axis=0)))
