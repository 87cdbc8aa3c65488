"""Motion-loop gains derived from a mechanism and its control rate.

The seed's gains (γ = 50 N m s/rad, ε = 0.005 rad/s, Λ_p = 10 /s, Γ = 10⁴) suit the seed's arms
only: the sampled-data limit of the velocity feedback scales with the reduced inertia E
(:mod:`pycoop.motion_loop`), which changes by orders of magnitude between mechanisms.
:func:`recommended_gains` derives them instead, each from the analysis of
:mod:`pycoop.motion_loop` along the desired path and at the start (both at the initial
estimates and at the true values the scenario describes):

1. **Velocity feedback** (γ and ε). In the robust term's linear region the feedback is
   K = γTᵀT + Tᵀdiag(δd/ε)T and, with the torque held over h, a loop is stable while
   μ_max(E⁻¹K) h + Λ_p h < 2 (module docstring of :mod:`pycoop.motion_loop`). We put K at
   ``fraction`` = 1/3 of the exact limit (a gain margin of 3, 9.5 dB): the fastest mode then
   has a = μ_max h ≈ 2/3, so it contracts by 1/3 per tick *without changing sign*
   (a > 1 would alternate tick to tick, which reads as torque chatter), and the loop
   stays stable if the true reduced inertia is up to 3× smaller than described or the
   estimates move. Half of the budget goes to γ and half to the robust term (ε =
   δd/(gain share)), since both act alike in the linear region and the robust term adds
   bounded disturbance rejection outside it; with the robust term off (or δd = 0) γ
   takes the whole budget. δd, the disturbance bound, is a property of the environment and
   is kept.
2. **Λ_p**: a quarter of the slowest velocity mode μ_min(E⁻¹K) — the position loop must be
   slower than the velocity loop it rides on, or the feedback Ê Λ_p ė_p at a wrong estimate
   Ê couples them — and at most ``fraction`` of its own sampled limit; clipped to
   [1, 0.05/h] 1/s.
3. **Γ**, scaled to the initial estimates: Γ_j = κ Θ̂₀,j², so every adapted entry moves at the
   same *relative* rate (an entry estimated as 0, such as a product of inertia, takes the scale
   of its body's other entries of the same kind, :func:`entry_scales`). κ puts the fastest quasi-static adaptation rate along the path,
   ν = max eig(Γ W_aᵀT K⁻¹ TᵀW_a), at ``adaptation_rate`` (0.5 /s: a 2 s time constant, six
   of them in a 12 s run, far below μ_min) and at most ``fraction`` of the sampled Γ limit
   (which the start, where W is driven by q̈_r = q̈_d + Λ_p q̇_d, sets).

The force PI (:func:`force_gains`) takes k_p = ``FORCE_KP`` = 0.5, half its limit (condition 33
of the paper: for k_p >= 1 the delayed loop is unstable at any delay), and k_i at ``fraction``
of the largest k_i for which the sampled loop (the scenario's period, its ``force_delay`` in
whole periods) is stable (:func:`pycoop.delay.sampled_data_stable`). TᵀBᵀ = 0 keeps this loop
apart from the motion, so it needs the rate and the delay only, no model.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from . import delay, motion_loop as ml
from .model import Model
from .scenario import AUTO, load_scenario
from .units import theta_kind

__all__ = ["FRACTION", "ADAPTATION_RATE", "FORCE_KP", "recommended_gains", "force_gains", "entry_scales", "SEED_GAINS"]

#: Fraction of each computed sampled-data limit the recommended gains use.
FRACTION = 1.0 / 3.0
#: Target of the fastest relative adaptation rate along the path, 1/s.
ADAPTATION_RATE = 0.5
#: k_p of the force PI: half its limit 1 (condition 33: the delayed loop is unstable for k_p >= 1).
FORCE_KP = 0.5
#: The seed's hand-picked motion gains (the [control] values of ``pycoop/scenarios/seed.toml``).
SEED_GAINS = {"control.gamma": 50.0, "control.boundary_layer": 0.005, "control.lambda_p": 10.0,
              "control.adaptation_gain": 1.0e4}


def _loops(sc, estimates=("initial", "true")):
    """Frozen loops along the path (24 points) and at the start, at each estimate."""
    model = Model(sc)
    path, start = [], []
    times = ml.path_times(sc, 24)
    states = ml.path_states(sc, np.concatenate([times, [0.0]]), model)
    for which in estimates:
        theta_hat = None if which == "true" else ml.estimate_theta(sc, which)
        model_hat = model if theta_hat is None else Model(sc, theta=theta_hat)
        loops = ml.frozen_path(sc, theta_hat=theta_hat, times=times, model=model, model_hat=model_hat, start=True,
                               states=states)
        path += loops[:-1]
        start.append(loops[-1])
    return path, start


def _mu(loops, K_of):
    """(min, max) over loops of the eigenvalues of E⁻¹K."""
    lo, hi = math.inf, 0.0
    for lp in loops:
        mu = np.real(np.linalg.eigvals(np.linalg.solve(lp.E, K_of(lp))))
        lo, hi = min(lo, float(mu.min())), max(hi, float(mu.max()))
    return lo, hi


#: Numbers that stand in for gains left "auto" while the analysis derives them: γ and Γ are
#: replaced, ε only enters as δd/ε·ε, Λ_p = 1 /s barely moves the velocity limit ((μ + λ)h < 2).
_PLACEHOLDERS = {"control.gamma": 1.0, "control.boundary_layer": 1.0, "control.lambda_p": 1.0,
                 "control.adaptation_gain": 1.0}


def _numeric(sc):
    """``sc`` with every gain left "auto" replaced by a placeholder (see ``_PLACEHOLDERS``)."""
    c = sc.sections["control"]
    auto = {k: v for k, v in _PLACEHOLDERS.items() if c[k.split(".")[1]] == AUTO}
    return sc.with_overrides(auto) if auto else sc


def recommended_gains(scenario, overrides=None, *, fraction=FRACTION, adaptation_rate=ADAPTATION_RATE, keep=()):
    """γ, ε, Λ_p and Γ for a scenario's mechanism, rate, disturbance bounds and estimates.

    Parameters
    ----------
    scenario : Scenario, str or path
        Gains set to ``"auto"`` are fine (they are what this derives).
    overrides : dict, optional
        ``{"section.key": value}`` applied first (e.g. a different ``control.rate``).
    fraction : float
        Share of each sampled-data limit to use, in (0, 1).
    adaptation_rate : float
        Target fastest relative adaptation rate [1/s], > 0.
    keep : iterable of str
        Keys among ``control.gamma``, ``control.boundary_layer``, ``control.lambda_p``,
        ``control.adaptation_gain`` whose scenario values are kept (they must be numbers):
        the later steps build on them (Λ_p on the velocity feedback as set, Γ on both).

    Returns
    -------
    dict
        ``{"control.gamma": …, "control.boundary_layer": …, "control.lambda_p": …,
        "control.adaptation_gain": … (one per entry of control.adapt, omitted if nothing is
        adapted), "why": {key: sentence}}``: the values are ready for
        ``Scenario.with_overrides`` / ``simulate(overrides=…)``, ``why`` says how each came.
    """
    if not (0.0 < fraction < 1.0):
        raise ValueError(f"fraction: expected a number in (0, 1), got {fraction!r}")
    if not (adaptation_rate > 0.0 and math.isfinite(adaptation_rate)):
        raise ValueError(f"adaptation_rate: expected a positive number of 1/s, got {adaptation_rate!r}")
    keep = set(keep)
    unknown = keep - set(_PLACEHOLDERS)
    if unknown:
        raise ValueError(f"keep: expected keys among {', '.join(_PLACEHOLDERS)}, got {sorted(unknown)}")
    sc = load_scenario(scenario)
    if overrides:
        sc = sc.with_overrides(dict(overrides))
    given = sc.sections["control"]
    for key in keep:
        if given[key.split(".")[1]] == AUTO:
            raise ValueError(f"keep: {key} is 'auto' in {sc.source}; there is no value to keep")
    if given["lambda_p"] == AUTO:
        # Λ_p enters the velocity limit ((μ + λ)h < 2, and the start's excitation): derive once on
        # the placeholder, then again on the Λ_p that came out
        first = _recommend(_numeric(sc), fraction, adaptation_rate, keep)
        sc = sc.with_overrides({"control.lambda_p": first["control.lambda_p"]})
    return _recommend(_numeric(sc), fraction, adaptation_rate, keep)


def entry_scales(names, initial, true):
    """The scale of each Θ entry: |initial| where non-zero, else the largest |initial| of the
    entries of the same body and kind (a product of inertia estimated as 0 is measured against
    the moments of inertia beside it), else |true|, else 1.

    Parameters
    ----------
    names : sequence of str
        The entries' names (``Model.theta_names``).
    initial, true : array_like
        Their initial estimates and true values.

    Returns
    -------
    numpy.ndarray
        Positive scales, in the entries' units.
    """
    initial, true = np.abs(np.asarray(initial, float)), np.abs(np.asarray(true, float))
    kinds = [theta_kind(nm) for nm in names]
    out = []
    for i, kind in enumerate(kinds):
        peers = max(initial[j] for j in range(len(names)) if kinds[j] == kind)
        out.append(next((v for v in (initial[i], peers, true[i]) if v > 0.0), 1.0))
    return np.array(out)


#: Why a gain is not lowered to a fraction of its limit: there is no stable value to take a fraction of.
_PAST_LIMIT = ("; not lowered to a fraction of its sampled-data limit, since no value is stable: the "
               "velocity feedback as set (control.gamma, control.boundary_layer) is past its own limit")


def _recommend(sc, fraction, adaptation_rate, keep):
    """recommended_gains on a scenario with numbers for every gain."""
    g0 = ml.motion_gains(sc)
    h = g0.period
    n, n_task = g0.lambda_p.size, g0.object_robust_gain.size
    c = sc.sections["control"]
    robust = g0.robust_gain is not None and (np.any(g0.robust_gain) or np.any(g0.object_robust_gain))
    path, start = _loops(sc)
    loops = path + start
    why = {}
    bound = (None if g0.robust_gain is None else g0.robust_gain * c["boundary_layer"],
             g0.object_robust_gain * c["boundary_layer"])                     # δd_t, δd_o [N m, N]

    def feedback(gamma, eps):
        """Velocity-feedback gains γ, δd/ε (no adaptation) on g0's Λ_p."""
        if not robust:
            return replace(g0, gamma=gamma, adapted=(), adaptation_gain=np.zeros(0),
                           robust_gain=None if g0.robust_gain is None else 0.0 * g0.robust_gain,
                           object_robust_gain=np.zeros(n_task))
        return replace(g0, gamma=gamma, adapted=(), adaptation_gain=np.zeros(0),
                       robust_gain=bound[0] / eps, object_robust_gain=bound[1] / eps)

    # 1. velocity feedback: unit structures, then one common scale from the exact limit
    unit = replace(g0, gamma=1.0, robust_gain=None, object_robust_gain=np.zeros(n_task), adapted=(),
                   adaptation_gain=np.zeros(0))
    _, mu_gamma = _mu(path, lambda lp: lp.velocity_feedback(unit))
    if robust:
        unit_r = replace(unit, gamma=0.0, robust_gain=bound[0], object_robust_gain=bound[1])  # δd, ε = 1
        _, mu_delta = _mu(path, lambda lp: lp.velocity_feedback(unit_r))
        gamma, eps = 1.0 / (2.0 * mu_gamma * h), 2.0 * mu_delta * h  # half the tick gain a = 1 each
    else:
        gamma, eps = 1.0 / (mu_gamma * h), c["boundary_layer"]
    scale = ml.largest_stable_scale(loops, feedback(gamma, eps), "velocity")
    k = fraction * scale
    gamma, eps = gamma * k, (eps / k if robust else eps)
    share = "half" if robust else "all"
    why["control.gamma"] = (f"{share} of the velocity feedback at {fraction:.2f} of its sampled-data limit "
                            f"(limit {gamma / fraction:.4g} N m s/rad for this share at h = {h:g} s; "
                            f"E's eigenvalues {min(np.linalg.eigvalsh(lp.E)[0] for lp in path):.3g} to "
                            f"{max(np.linalg.eigvalsh(lp.E)[-1] for lp in path):.3g} kg m^2 along the path)")
    if robust:
        why["control.boundary_layer"] = (f"the other half: δd/ε at {fraction:.2f} of the limit with the "
                                         f"disturbance bounds as set (δd up to "
                                         f"{float(np.max(bound[0])):.3g} N m "
                                         "per arm joint, plus the object's)")
    else:
        why["control.boundary_layer"] = "unused: the robust term is off or its bounds are zero"
    if "control.gamma" in keep:
        gamma, why["control.gamma"] = float(c["gamma"]), "as set in the scenario"
    if "control.boundary_layer" in keep:
        eps, why["control.boundary_layer"] = float(c["boundary_layer"]), "as set in the scenario"
    vel = feedback(gamma, eps)

    # 2. Λ_p: a quarter of the slowest velocity mode, inside its own limit
    mu_min, _ = _mu(path, lambda lp: lp.velocity_feedback(vel))
    if "control.lambda_p" in keep:
        lam = c["lambda_p"]
        why["control.lambda_p"] = "as set in the scenario"
    else:
        lam = float(np.clip(mu_min / 4.0, 1.0, 0.05 / h))
        lam_scale = ml.largest_stable_scale(loops, replace(vel, lambda_p=np.full(n, lam)), "lambda_p")
        lam_note = ""
        if lam_scale == 0.0:
            lam_note = _PAST_LIMIT
        elif lam_scale < 1.0 / fraction:
            lam, lam_note = lam * lam_scale * fraction, f", lowered to {fraction:.2f} of its sampled-data limit"
        why["control.lambda_p"] = (f"a quarter of the slowest velocity mode μ_min(E⁻¹K) = {mu_min:.4g} /s, "
                                   f"clipped to [1, {0.05 / h:g}] /s{lam_note}")
    vel = replace(vel, lambda_p=np.asarray(lam, float) * np.ones(n))
    out = {"control.gamma": gamma, "control.boundary_layer": eps,
           "control.lambda_p": list(lam) if isinstance(lam, tuple) else lam}

    # 3. Γ ∝ Θ̂₀² at a target relative rate, inside its limit
    if g0.adapted and "control.adaptation_gain" in keep:
        gain = c["adaptation_gain"]
        out["control.adaptation_gain"] = list(gain) if isinstance(gain, tuple) else [float(gain)] * len(c["adapt"])
        why["control.adaptation_gain"] = "as set in the scenario"
    elif g0.adapted:
        names = Model(sc).theta_names
        theta0 = ml.estimate_theta(sc, "initial")[list(g0.adapted)]
        true0 = ml.estimate_theta(sc, "true")[list(g0.adapted)]
        rel = entry_scales([names[i] for i in g0.adapted], theta0, true0) ** 2
        nu = 0.0
        for lp in path:
            Mw = lp.regressor(vel.lambda_p)[:, list(g0.adapted)] * np.sqrt(rel)[None, :]
            nu = max(nu, float(np.max(np.linalg.eigvalsh(Mw.T @ np.linalg.solve(lp.velocity_feedback(vel), Mw)))))
        kappa = adaptation_rate / nu if nu > 0 else 1.0
        adapt = replace(vel, adapted=g0.adapted, adaptation_gain=kappa * rel)
        a_scale = ml.largest_stable_scale(loops, adapt, "adaptation")
        a_note = ""
        if a_scale == 0.0:
            a_note = _PAST_LIMIT
        elif a_scale < 1.0 / fraction:
            kappa, a_note = kappa * a_scale * fraction, f"; lowered to {fraction:.2f} of its sampled-data limit"
        order = [names[i] for i in g0.adapted]
        per_name = dict(zip(order, (float(kappa * r) for r in rel)))
        out["control.adaptation_gain"] = [per_name[nm] for nm in c["adapt"]]
        why["control.adaptation_gain"] = (f"Γ_j = κ s_j², s_j = |Θ̂₀,j| or, where that is 0, the largest of its body and kind (initial estimates {', '.join(f'{n} = {v:g}' for n, v in zip(order, theta0))}) "
                                          f"with κ = {kappa:.3g} for a fastest relative adaptation rate of "
                                          f"{adaptation_rate:g} /s along the path{a_note}")
    out["why"] = why
    return out


def force_gains(scenario, overrides=None, *, fraction=FRACTION, keep=()):
    """k_p and k_i of the force PI for a scenario's rate and force delay (module docstring).

    Parameters
    ----------
    scenario : Scenario, str or path
    overrides : dict, optional
        ``{"section.key": value}`` applied first.
    fraction : float
        Share of the sampled k_i limit to use, in (0, 1).
    keep : iterable of str
        ``control.kp`` to keep the scenario's k_p (one number for every channel; k_i then
        builds on it), ``control.ki`` to keep its k_i.

    Returns
    -------
    dict
        ``{"control.kp": …, "control.ki": … [1/s], "why": {key: sentence}}`` (one number each,
        for every channel).
    """
    if not (0.0 < fraction < 1.0):
        raise ValueError(f"fraction: expected a number in (0, 1), got {fraction!r}")
    sc = load_scenario(scenario)
    if overrides:
        sc = sc.with_overrides(dict(overrides))
    c = sc.sections["control"]
    h = 1.0 / c["rate"]
    d = int(round(c["force_delay"] / h))
    keep = set(keep)
    why = {}
    if "control.kp" in keep:
        kp = c["kp"]
        if isinstance(kp, tuple):
            raise ValueError(f"keep: control.kp of {sc.source} has one value per channel; the derived k_i "
                             "needs one k_p")
        why["control.kp"] = "as set in the scenario"
    else:
        kp = FORCE_KP
        why["control.kp"] = (f"{FORCE_KP:g}, half its limit 1 (the delayed PI loop is unstable for k_p >= 1 "
                             "at any delay)")
    if "control.ki" in keep:
        return {"control.kp": float(kp), "control.ki": c["ki"], "why": {**why, "control.ki": "as set in the scenario"}}
    # stable needs σ = k_p + k_i h/2 < 1 (pycoop.delay); bisect below that bound
    lo, hi = 0.0, 2.0 * (1.0 - kp) / h
    if hi <= 0.0:
        raise ValueError(f"control.kp: {kp:g} in {sc.source} leaves no stable k_i (k_p must be below 1)")
    def stable(ki):
        """The sampled loop's characteristic roots inside the unit circle (its closed loop's poles)."""
        return bool(np.max(np.abs(np.roots(delay.sampled_data_polynomial(kp, ki, h, d)))) < 1.0)

    while hi - lo > 1e-4 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    if not delay.sampled_data_stable(kp, lo, h, d):      # the same verdict from python-control's poles
        raise RuntimeError(f"force_gains: k_i = {lo:g} 1/s is not stable by the closed loop's poles")
    ki = fraction * lo
    why["control.ki"] = (f"{fraction:.2f} of its sampled-data limit {lo:.4g} 1/s at k_p = {kp:g}, h = {h:g} s and "
                         f"a force delay of {d} periods")
    return {"control.kp": float(kp), "control.ki": ki, "why": why}
