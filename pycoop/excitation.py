"""A desired path that makes the carried object's parameters identifiable (docs/identify.md).

The spatial path (``[trajectory]``: an ellipse of ``radius`` lifted by ``height``, of ``period``
P, rotations a_i sin(k_i 2πt/P) about the object's x, y, z axes, and a finite Fourier series of
three harmonics of P on each of the six axes, ``fourier``) is searched so that the log of a run
along it shows the object best:

- **objective**: the condition number of Y, the Tᵀ-projected object columns of the regressor
  (what :func:`pycoop.log_fit.fit_object` fits) stacked over the desired motion sampled as the C
  controller forms it (:func:`pycoop.desired_path.sample_path`, every ``OBJECTIVE_STEP`` s over
  ``sim.duration``), each column scaled to unit norm first (the parameters' units differ: kg,
  kg m, kg m²; scaled, the number says how close to dependent the columns are, whatever the units),
  infinite where the unscaled Y is rank deficient as ``fit_object`` judges it (its
  ``EXCITATION_RTOL``: a path whose log that fit would refuse);
- **constraint**: the path passes :func:`pycoop.feasibility.feasibility` (closure, the σ_min
  margin, the URDF position, velocity and effort limits); a candidate it refuses, or whose path
  cannot be followed, is given an objective of ``INFEASIBLE``;
- **search**: ``scipy.optimize.differential_evolution`` (seeded, bounded by ``maxiter``,
  ``popsize`` and ``time_limit``), the scenario's own path in its first population, over one of
  two families (``FAMILIES``): ``"fourier"``, the 36 Fourier coefficients within
  :data:`FOURIER_BOUNDS`, the other keys the scenario's own; ``"keys"``, radius, height, period and
  the three amplitudes within :data:`BOUNDS` and an integer choosing the axes' harmonics among the
  assignments of distinct integers from :data:`HARMONICS`, the Fourier series the scenario's own.
  The search checks feasibility every ``SEARCH_CHECK_STEP`` s, and the best candidate is checked
  again by the full check (its default sample step), the scenario's own path kept where none
  passes better.
"""
from __future__ import annotations

import itertools
import time
from dataclasses import dataclass

import numpy as np

from . import identify, log_fit, mechanisms
from .desired_path import PathFailure, sample_path
from .errors import ScenarioError
from .feasibility import feasibility
from .mechanisms import spatial
from .model import Model

__all__ = ["BOUNDS", "FAMILIES", "FOURIER_BOUNDS", "HARMONICS", "OBJECTIVE_STEP", "Design", "conditioning", "design"]

#: the continuous keys searched and their bounds (m, m, s, rad, rad, rad)
BOUNDS = {"radius": (0.0, 0.08), "height": (-0.05, 0.05), "period": (3.0, 8.0),
          "amplitude_x": (-0.4, 0.4), "amplitude_y": (-0.4, 0.4), "amplitude_z": (-0.4, 0.4)}
#: the bound of each Fourier coefficient: on the position axes (m), on the rotation axes (rad)
FOURIER_BOUNDS = {"position": 0.02, "rotation": 0.1}
#: the path families the search may take (module docstring)
FAMILIES = ("fourier", "keys")
#: the integer harmonics each axis' rotation may take (distinct across the axes)
HARMONICS = (1, 2, 3, 4)
#: time between the samples the objective stacks [s]
OBJECTIVE_STEP = 0.05
#: the objective of a candidate the feasibility check refuses
INFEASIBLE = 1e12
#: the feasibility check's sample step during the search [s] (the final check uses its default)
SEARCH_CHECK_STEP = 0.05


@dataclass(frozen=True)
class Design:
    """A designed ``[trajectory]`` and how it compares with the scenario's own.

    Attributes
    ----------
    trajectory : dict  the ``[trajectory]`` keys (radius m, height m, period s, amplitude rad (3),
        harmonics (3), fourier (36; m and rad))
    condition : float  the objective (module docstring) along the designed path
    default_condition : float  the same along the scenario's own path
    base_condition, default_base_condition : float  the condition number of the whole chain's base
        regressor (:mod:`pycoop.identify`, columns scaled alike) stacked over the same samples
    feasibility : FeasibilityReport  of the designed path (the full check)
    evaluations : int  objective evaluations made
    seconds : float  wall time of the search
    """

    trajectory: dict
    condition: float
    default_condition: float
    base_condition: float
    default_base_condition: float
    feasibility: object
    evaluations: int
    seconds: float

    def overrides(self):
        """``{"trajectory.key": value}`` for ``Scenario.with_overrides``."""
        return {f"trajectory.{k}": v for k, v in self.trajectory.items()}

    def toml(self):
        """The ``[trajectory]`` TOML fragment a scenario takes."""
        vec = lambda v: "[" + ", ".join(repr(float(x)) for x in v) + "]"
        tr = self.trajectory
        return ("[trajectory]\n"
                f"# designed by pycoop identify --design: condition number {self.condition:.4g} of the projected\n"
                f"# object regressor (the scenario's own path: {self.default_condition:.4g})\n"
                f"radius = {tr['radius']!r}\nheight = {tr['height']!r}\nperiod = {tr['period']!r}\n"
                f"amplitude = {vec(tr['amplitude'])}\nharmonics = {vec(tr['harmonics'])}\n"
                "# per axis x, y, z (m), rx, ry, rz (rad): a_1 b_1 a_2 b_2 a_3 b_3 of a_k sin(k s) + b_k (cos(k s) - 1)\n"
                "fourier = [\n" + "".join(f"    {vec(tr['fourier'][i:i + 6])[1:-1]},\n"
                                          for i in range(0, len(tr['fourier']), 6)) + "]\n")


def _scaled_condition(A, rtol=0.0):
    """The condition number of A with its columns scaled to unit norm; inf where A's own singular
    values (unscaled) fall below ``rtol`` × the largest (a column round-off only, scaled up, would
    look well conditioned)."""
    raw = np.linalg.svd(A, compute_uv=False)
    if not raw[-1] > rtol * raw[0]:
        return np.inf
    s = np.linalg.svd(A / np.linalg.norm(A, axis=0), compute_uv=False)
    return float(s[0] / s[-1])


def _samples(model, step):
    duration = float(model.scenario.sections["sim"]["duration"])
    return sample_path(model, np.arange(0.0, duration + 0.5 * step, step))


def conditioning(model, step=OBJECTIVE_STEP, base=None):
    """(object condition, base condition) along ``model``'s scenario's path (module docstring).

    ``base``: the model's :class:`pycoop.identify.BaseParameters` for the second number (None: it is
    not computed, nan). Raises :class:`pycoop.desired_path.PathFailure` where the path cannot be
    followed."""
    path = _samples(model, step)
    A = log_fit.object_regressor(model, path.q_a, path.dq_a, path.ddq_a)
    cond = _scaled_condition(A, log_fit.EXCITATION_RTOL)
    if base is None:
        return cond, float("nan")
    W = model.regressor(path.q_a, path.dq_a, path.dq_a, path.ddq_a)
    return cond, _scaled_condition(base.regressor(W).reshape(-1, base.rank))


def _trajectory(x, harmonics, fourier):
    return {"radius": float(x[0]), "height": float(x[1]), "period": float(x[2]),
            "amplitude": [float(v) for v in x[3:6]], "harmonics": [float(k) for k in harmonics],
            "fourier": [float(v) for v in fourier]}


def _vector(trajectory):
    return np.array([trajectory["radius"], trajectory["height"], trajectory["period"], *trajectory["amplitude"]])


def _fourier_bounds():
    per_axis = 2 * spatial.FOURIER_HARMONICS
    return [(-FOURIER_BOUNDS[kind], FOURIER_BOUNDS[kind]) for kind in ("position", "rotation")
            for _ in range(3 * per_axis)]


def _keys_search(own, harmonics):
    """(bounds, integrality, x0, trajectory of x) of the ``"keys"`` family."""
    orders = list(itertools.permutations(harmonics, 3))
    bounds = list(BOUNDS.values()) + [(0, len(orders) - 1)]
    own_order = tuple(int(k) for k in own["harmonics"])
    x0 = np.append(_vector(own), orders.index(own_order) if own_order in orders else 0)
    return (bounds, [False] * 6 + [True], x0,
            lambda x: _trajectory(x, orders[int(round(x[6]))], own["fourier"]))


def _fourier_search(own):
    """(bounds, integrality, x0, trajectory of x) of the ``"fourier"`` family."""
    bounds = _fourier_bounds()
    return bounds, [False] * len(bounds), np.array(own["fourier"]), lambda x: dict(own, fourier=[float(v) for v in x])


def design(scenario, model=None, maxiter=4, popsize=4, seed=0, harmonics=HARMONICS, time_limit=120.0,
           family="keys"):
    """Search the scenario's ``[trajectory]`` for the best-conditioned feasible path (module docstring).

    Parameters
    ----------
    scenario : Scenario  a spatial scenario (its arms, object, ``[desired_force]``, ``sim.duration``)
    model : pycoop.Model, optional  its model (built if not given)
    maxiter, popsize : int  differential evolution's generations and population (× the searched
        variables: 36 for ``"fourier"``, 7 for ``"keys"``)
    seed : int  the search's seed
    harmonics : sequence of int  ``"keys"``: the harmonics the axes may take (at least three distinct)
    time_limit : float  s; the search stops after this (the best found so far is kept)
    family : str  the keys searched, one of ``FAMILIES`` (module docstring)

    Returns
    -------
    Design

    Raises
    ------
    ScenarioError  where no candidate searched, the scenario's own path included, passes the check.
    """
    from scipy.optimize import differential_evolution
    if family not in FAMILIES:
        raise ValueError(f"family: expected one of {', '.join(FAMILIES)}, got {family!r}")
    harmonics = sorted({int(k) for k in harmonics})
    if len(harmonics) < 3 or harmonics[0] < 1:
        raise ValueError(f"harmonics: expected at least three distinct positive integers, got {harmonics!r}")
    mechanisms.require(scenario, "sampled_path", "pycoop identify --design")
    model = model or Model(scenario)
    base = identify.base_parameters(model)
    own = dict(scenario.sections["trajectory"])
    own = _trajectory(_vector(own), own["harmonics"], own["fourier"])
    try:
        default_cond, default_base = conditioning(model, base=base)
    except PathFailure:
        default_cond = default_base = np.inf
    start = time.monotonic()
    count = [0]

    def candidate(traj):
        return scenario.with_overrides({f"trajectory.{k}": v for k, v in traj.items()})

    bounds, integrality, x0, trajectory = (_fourier_search(own) if family == "fourier"
                                           else _keys_search(own, harmonics))

    def objective(x):
        count[0] += 1
        if time.monotonic() - start > time_limit:
            return INFEASIBLE
        try:
            sc = candidate(trajectory(x))
            m = Model(sc, library=model.library)
            if not feasibility(sc, m, step=SEARCH_CHECK_STEP).ok:
                return INFEASIBLE
            return min(conditioning(m)[0], INFEASIBLE)
        except (PathFailure, ScenarioError):
            return INFEASIBLE

    x0 = np.clip(x0, [b[0] for b in bounds], [b[1] for b in bounds])
    result = differential_evolution(objective, bounds, maxiter=maxiter, popsize=popsize, seed=seed, x0=x0,
                                    integrality=integrality, polish=False, tol=0, init="sobol")
    found = [(float(result.fun), trajectory(result.x)), (default_cond, own)]
    for value, traj in sorted(found, key=lambda f: f[0]):
        if value >= INFEASIBLE:
            break
        sc = candidate(traj)
        m = Model(sc, library=model.library)
        report = feasibility(sc, m)
        if report.ok:
            cond, base_cond = conditioning(m, base=base)
            return Design(traj, cond, default_cond, base_cond, default_base, report, count[0],
                          time.monotonic() - start)
    raise ScenarioError(f"{scenario.source}: no path searched passes the feasibility check (the scenario's own "
                        "included); widen the bounds or move the arms' bases")
