"""Base parameters of a closed chain: the combinations of Θ (arms and object) its dynamics can show
(docs/identify.md).

W Θ = H q̈_r + N q̇_r + G is linear in Θ, but not every entry of Θ changes the motion: a link
whose frame never moves (a first joint about gravity) leaves most of its entries out, and entries
that always enter together (a link's mass and the next link's, through a joint offset) are only
seen as their sum. The identifiable part is the column space of W over every consistent state.

Numerically (Gautier's method): W is stacked over random consistent states (q near the
scenario's start, arm b closing the chain; q̇_r = q̇ and q̈_r = q̈ random), Y = [W(x_1); …; W(x_K)],
and factored by QR with column pivoting, Y P = Q [R11 R12; 0 R22]. The numerical rank r is the
number of |R_kk| above ``RANK_RTOL`` × |R_00|; the pivoted columns 1…r are the independent
parameters Θ_i, the others Θ_d, and W Θ = W_i β with β = Θ_i + K Θ_d, K = R11⁻¹ R12 (entries
below ``DROP_ATOL`` dropped). Two sets of states with different seeds and counts must agree on r
and β (``check_rank``): the structural zero columns and the fixed linear relations among columns
hold at every state, so a generic set shows them all, and a second set that finds the same r and
the same K shows that the first was generic (a coincidence of random states would not repeat).

β is the dynamics' (W at q̇_r = q̇): the adaptive controller's W(q, q̇, q̇_r, q̈_r) at q̇_r ≠ q̇ holds
the Coriolis factorisation C(q, q̇) q̇_r, which is not unique and may separate more of Θ.
"""
from dataclasses import dataclass

import numpy as np

from ._pack import initial_state
from .errors import SingularConfigurationError

__all__ = ["RANK_RTOL", "DROP_ATOL", "BaseParameters", "random_states", "stacked_regressor",
           "base_parameters", "check_rank", "regroup", "regrouped_names"]

#: numerical rank: |R_kk| of the pivoted QR above this × |R_00| (W's entries are O(1)–O(100) in
#: these units; the dependent columns' |R_kk| are round-off, ≤ 1e-13 × |R_00| on the built-in models)
RANK_RTOL = 1e-9
#: entries of K below this (in the units of the ratio of two parameters) are round-off and dropped
DROP_ATOL = 1e-9
#: the significant digits of the coefficients in ``BaseParameters.names``
DIGITS = 6


@dataclass(frozen=True)
class BaseParameters:
    """The base parameters β = Θ_i + K Θ_d of a model (module docstring).

    Attributes
    ----------
    theta_names : tuple of str  every Θ entry's name (``Model.theta_names``)
    independent : ndarray of int (r,)  indices of Θ_i in Θ, ascending
    dependent : ndarray of int (p − r,)  indices of Θ_d (the columns regrouped onto Θ_i), ascending
    K : ndarray (r, p − r)  β = Θ[independent] + K Θ[dependent]
    diagonal : ndarray (p,)  |R_kk| of the pivoted QR, in pivot order (the rank's evidence)
    states : int  how many states were stacked
    """

    theta_names: tuple
    independent: np.ndarray
    dependent: np.ndarray
    K: np.ndarray
    diagonal: np.ndarray
    states: int

    @property
    def rank(self):
        """r, the number of base parameters."""
        return len(self.independent)

    @property
    def n_parameters(self):
        """p, the length of Θ."""
        return len(self.theta_names)

    @property
    def gap(self):
        """(smallest kept, largest dropped) |R_kk| / |R_00|."""
        d = self.diagonal / self.diagonal[0]
        return float(d[self.rank - 1]), float(d[self.rank]) if self.rank < len(d) else 0.0

    def values(self, theta):
        """β (r,) of a Θ (p,)."""
        theta = np.asarray(theta, dtype=float)
        return theta[self.independent] + self.K @ theta[self.dependent]

    def regressor(self, W):
        """W_base = W[..., independent] (W_base β = W Θ)."""
        return np.asarray(W)[..., self.independent]

    @property
    def names(self):
        """Each β as readable text, e.g. ``a.link2.mcx + 0.425 a.link3.m`` (coefficients to
        ``DIGITS`` significant digits)."""
        return regrouped_names(self.theta_names, self.independent, self.dependent, self.K)

    def as_dict(self, theta=None):
        """JSON-ready: rank, parameters, the base parameters (name, index, the terms regrouped
        onto it; and its value at ``theta`` if given) and the QR's evidence."""
        values = None if theta is None else self.values(theta)
        base = []
        for i, (k, name) in enumerate(zip(self.independent, self.names)):
            terms = {self.theta_names[j]: float(c) for c, j in zip(self.K[i], self.dependent) if c != 0.0}
            entry = {"name": name, "parameter": self.theta_names[k], "regrouped": terms}
            if values is not None:
                entry["value"] = float(values[i])
            base.append(entry)
        kept, dropped = self.gap
        return {"rank": self.rank, "parameters": self.n_parameters, "states": self.states,
                "rank_rtol": RANK_RTOL, "smallest_kept": kept, "largest_dropped": dropped,
                "unidentifiable": [self.theta_names[j] for i, j in enumerate(self.dependent)
                                   if not np.any(self.K[:, i])],
                "base_parameters": base}


def regrouped_names(names, independent, dependent, K):
    """Each β = x[independent] + K x[dependent] as text over the columns' ``names`` (coefficients to
    ``DIGITS`` significant digits, a coefficient 1 left out)."""
    out = []
    for row, k in zip(K, independent):
        text = names[k]
        for coefficient, j in zip(row, dependent):
            if coefficient == 0.0:
                continue
            value = float(f"{abs(coefficient):.{DIGITS}g}")
            sign = "+" if coefficient > 0 else "-"
            text += f" {sign} {'' if value == 1.0 else f'{value:g} '}{names[j]}"
        out.append(text)
    return tuple(out)


def regroup(Y, rtol=RANK_RTOL, normalise=False):
    """(independent, dependent, K, diagonal) of a stacked regressor Y (rows, p) by QR with column
    pivoting: the rank r from |R_kk| > ``rtol`` |R_00| and β = x[independent] + K x[dependent]
    (both index lists ascending; entries of K below ``DROP_ATOL`` dropped); ``diagonal`` (p,) the
    |R_kk| in pivot order. ``normalise``: factor Y with its columns scaled to unit norm (columns
    of different units), K given back in the columns' own units."""
    from scipy.linalg import qr, solve_triangular
    p = Y.shape[1]
    scale = np.ones(p)
    if normalise:
        scale = np.linalg.norm(Y, axis=0)
        scale[scale == 0] = 1.0
    _, R, pivots = qr(Y / scale if normalise else Y, mode="economic", pivoting=True)
    diagonal = np.abs(np.diag(R))
    if len(diagonal) < p:
        diagonal = np.concatenate([diagonal, np.zeros(p - len(diagonal))])
    rank = int(np.sum(diagonal > rtol * diagonal[0])) if diagonal[0] > 0 else 0
    K = solve_triangular(R[:rank, :rank], R[:rank, rank:]) if rank < p else np.zeros((rank, 0))
    if normalise:
        K = K * scale[pivots[rank:]][None, :] / scale[pivots[:rank]][:, None]
    K[np.abs(K) < DROP_ATOL] = 0.0
    rows, columns = np.argsort(pivots[:rank]), np.argsort(pivots[rank:])     # listed in Θ's order
    return pivots[:rank][rows], pivots[rank:][columns], K[np.ix_(rows, columns)], diagonal


def random_states(model, count, seed=0, spread=0.3, speed=1.0, acceleration=3.0):
    """(q, q̇, q̈) (each (count, n)) at random consistent states of ``model``.

    q = q₀ + U(−spread, spread) per joint (rad or m) around the scenario's start q₀, kept where arm
    b closes the chain there (``Model.dependent``; a state it refuses as singular or out of reach is
    drawn again); q̇ ~ N(0, speed), q̈ ~ N(0, acceleration) (rad/s, rad/s²). Seeded.
    """
    rng = np.random.default_rng(seed)
    n = model.n
    q0 = initial_state(model.scenario, model.library)[:n]
    out, tries = [], 0
    while len(out) < count:
        tries += 1
        if tries > 20 * count + 100:
            raise RuntimeError(f"{model.scenario.source}: only {len(out)} of {count} random states close the "
                               f"chain within ±{spread:g} of the start in {tries - 1} tries; reduce spread")
        q = q0 + rng.uniform(-spread, spread, n)
        try:
            model.dependent(q)
        except SingularConfigurationError:
            continue
        out.append(q)
    q = np.array(out)
    return q, rng.normal(0.0, speed, q.shape), rng.normal(0.0, acceleration, q.shape)


def stacked_regressor(model, states):
    """Y (K·2n, p): W(q, q̇, q̇_r = q̇, q̈_r = q̈) of each state (``random_states``), stacked."""
    q, dq, ddq = states
    W = np.array([model.regressor(q[k], dq[k], dq[k], ddq[k]) for k in range(len(q))])
    return W.reshape(-1, W.shape[-1])


def base_parameters(model, count=None, seed=0):
    """The base parameters of ``model`` (a ``pycoop.Model``) from ``count`` random states
    (default: enough for 4 × p rows of W).

    Returns
    -------
    BaseParameters

    Raises
    ------
    ValueError
        if ``count`` is not a positive integer.
    """
    p = len(model.theta_names)
    count = -(-4 * p // (2 * model.n)) if count is None else count
    if not isinstance(count, (int, np.integer)) or isinstance(count, bool) or count < 1:
        raise ValueError(f"count: expected a positive number of states, got {count!r}")
    Y = stacked_regressor(model, random_states(model, int(count), seed))
    independent, dependent, K, diagonal = regroup(Y)
    return BaseParameters(tuple(model.theta_names), independent, dependent, K, diagonal, int(count))


def check_rank(model, first, seed=1, count=None):
    """The structural check beside ``first`` (a ``BaseParameters``): a second set of states
    (another ``seed``, and 1.5× the count) must give the same rank and the same β (the same
    regrouping, compared as the map Θ → β over the independent columns of ``first``).

    Returns
    -------
    BaseParameters
        the second set's.

    Raises
    ------
    RuntimeError
        naming both ranks, or the largest difference of the two maps.
    """
    second = base_parameters(model, count or -(-3 * first.states // 2), seed)
    if second.rank != first.rank:
        raise RuntimeError(f"{model.scenario.source}: the numerical rank of W is {first.rank} over {first.states} "
                           f"states and {second.rank} over {second.states} (seed {seed}): not a generic set")
    # both maps Θ → β span the same row space when they regroup alike: β₂ = C β₁ for an invertible C
    m1, m2 = _map(first), _map(second)
    C = np.linalg.lstsq(m1.T, m2.T, rcond=None)[0].T
    worst = float(np.max(np.abs(C @ m1 - m2)) / max(np.max(np.abs(m2)), 1e-300))
    if worst > 1e-8:
        raise RuntimeError(f"{model.scenario.source}: two sets of states regroup Θ differently (relative "
                           f"difference {worst:.1e})")
    return second


def _map(base):
    """The r × p matrix of Θ → β."""
    m = np.zeros((base.rank, base.n_parameters))
    m[np.arange(base.rank), base.independent] = 1.0
    m[:, base.dependent] = base.K
    return m
