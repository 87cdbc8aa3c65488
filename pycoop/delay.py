"""Delay analysis of the internal-force PI loop (section 4 of the paper).

Each internal-force channel is a scalar loop.  With the delayed control law
(docs/corrections.md, item 7)

    f_c(t) = f_d(t) + k_p e_f(t - Δt) + k_i ∫ e_f(τ - Δt) dτ,      f_c - f = α,

the force error obeys ``e_f(t) + k_p e_f(t-Δt) + k_i ∫ e_f(τ-Δt) dτ = α``,
i.e. the loop transfer function is

    G(s) = G1(s) e^{-Δt s},      G1(s) = (k_p s + k_i) / s,

and the characteristic equation is the quasi-polynomial

    s + (k_p s + k_i) e^{-s Δt} = 0.

Closed form (derived in docs/delay.md): for ``0 <= kp < 1``

    |G1(jω)| = 1   at   ω_g = k_i / sqrt(1 - k_p²)               [rad/s]
    ∠G1(jω_g) = -90° + atan(k_p ω_g / k_i) = -90° + asin(k_p)
    PM = 180° + ∠G1(jω_g) = 90° + asin(k_p)
    Δt_max = PM[rad] / ω_g = (π/2 + asin k_p) sqrt(1 - k_p²) / k_i   [s]

and the loop is stable exactly for ``0 <= Δt < Δt_max`` (condition 33 of
the paper with ω_g Δt in radians).  For ``kp >= 1`` the delay margin is 0:
every positive delay destabilises (for ``kp > 1`` the high-frequency loop gain
exceeds one and a chain of roots tends to Re s = ln(k_p)/Δt > 0; at ``kp = 1``
there is no gain crossover but the neutral chain has Re s > 0, tending to 0).

The sampled-data loop as the simulation implements it (controller period
``h``, measurement delay ``d`` whole periods) has the characteristic
polynomial

    z^{d+2} - z^{d+1} + (k_p + k_i h) z - k_p = 0,

see :func:`sampled_data_polynomial`.

References
----------
.. [1] The paper, section 4, eqs. (30)-(33); docs/corrections.md, items 7 and 8.
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Optional

import numpy as np

__all__ = [
    "DelayMargins",
    "ChannelMargins",
    "SampledDataMargin",
    "loop_transfer_function",
    "delayed_frequency_response",
    "delay_margin",
    "margins",
    "margins_per_channel",
    "rightmost_root",
    "growth_rate",
    "neutral_chain_asymptote",
    "sampled_data_polynomial",
    "sampled_data_loop",
    "sampled_data_closed_loop",
    "sampled_data_spectral_radius",
    "sampled_data_stable",
    "sampled_data_delay_margin",
    "sampled_data_margin",
]

METHODS = ("closed_form", "stability_margins", "frequency_response")


# ---------------------------------------------------------------------------
# argument checks
# ---------------------------------------------------------------------------
def _real(name, value):
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{name}: expected a real number, got {value!r}") from None
        if arr.ndim != 0:
            raise ValueError(f"{name}: expected a scalar, got an array of shape {arr.shape}")
        value = float(arr)
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name}: expected a finite number, got {value!r}")
    return value


def _nonnegative(name, value):
    v = _real(name, value)
    if v < 0:
        raise ValueError(f"{name}: expected a non-negative number, got {v!r}")
    return v


def _positive(name, value):
    v = _real(name, value)
    if v <= 0:
        raise ValueError(f"{name}: expected a positive number, got {v!r}")
    return v


def _periods(name, value):
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        if isinstance(value, numbers.Real) and float(value).is_integer():
            value = int(value)
        else:
            raise ValueError(f"{name}: expected a non-negative integer number of periods, got {value!r}")
    value = int(value)
    if value < 0:
        raise ValueError(f"{name}: expected a non-negative integer number of periods, got {value!r}")
    return value


def _gains(kp, ki):
    return _nonnegative("kp", kp), _positive("ki", ki)


# ---------------------------------------------------------------------------
# result objects
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class SampledDataMargin:
    """Delay margin of the sampled-data force loop.

    Attributes
    ----------
    period : float
        Controller period h [s].
    delay_periods : int
        Largest stable measurement delay d_max [periods]; -1 when the loop is
        unstable even with d = 0 (e.g. ``kp >= 1`` or ``kp + ki h / 2 >= 1``).
    delay_seconds : float or None
        d_max h [s]: the largest stable ``force_delay`` setting; None if d_max = -1.
    loop_delay_seconds : float
        (d_max + 1) h [s]: the largest stable *total* loop delay, which
        includes the one period between measurement and actuation that the
        digital loop always has.  This is the quantity that converges to the
        continuous Δt_max as h → 0 (error below h + O(h)); 0 if d_max = -1.
    fractional_periods : float or None
        PM_d / θ_g - 1 [periods], the non-integer delay at which a root of the
        sampled loop would reach the unit circle (None without a crossover).
    """

    period: float
    delay_periods: int
    delay_seconds: Optional[float]
    loop_delay_seconds: float
    fractional_periods: Optional[float]


@dataclass(frozen=True)
class DelayMargins:
    """Margins of one internal-force channel.

    Attributes
    ----------
    kp, ki : float
        Gains (kp dimensionless, ki [1/s]).
    crossover_frequency : float or None
        Gain crossover ω_g of G1 [rad/s]; None for ``kp >= 1`` (no crossover).
    phase_margin_deg : float or None
        Phase margin of G1 at ω_g [deg]; None for ``kp >= 1``.
    delay_margin : float
        Δt_max [s]; the loop is stable for 0 <= Δt < Δt_max.  0 for ``kp >= 1``.
    delay : float or None
        The delay Δt that was analysed [s], if one was given.
    stable : bool or None
        Whether the continuous loop with ``delay`` is asymptotically stable:
        ``delay < delay_margin``, or ``delay == 0`` (stable for every kp >= 0).
    growth_rate : float or None
        Real part of the rightmost root of s + (kp s + ki) e^{-sΔt} = 0 [1/s].
    period : float or None
        Controller period h [s], if one was given.
    sampled : SampledDataMargin or None
        Sampled-data margin for ``period``.
    sampled_stable : bool or None
        Stability of the sampled loop with d = delay / period (both given).
    sampled_spectral_radius : float or None
        Spectral radius of that sampled loop.
    """

    kp: float
    ki: float
    crossover_frequency: Optional[float]
    phase_margin_deg: Optional[float]
    delay_margin: float
    delay: Optional[float] = None
    stable: Optional[bool] = None
    growth_rate: Optional[float] = None
    period: Optional[float] = None
    sampled: Optional[SampledDataMargin] = None
    sampled_stable: Optional[bool] = None
    sampled_spectral_radius: Optional[float] = None

    def as_dict(self):
        """Plain-dict (JSON-ready) view; the sampled-data fields are flattened."""
        out = {
            "kp": self.kp,
            "ki": self.ki,
            "crossover_frequency": self.crossover_frequency,
            "phase_margin_deg": self.phase_margin_deg,
            "delay_margin": self.delay_margin,
        }
        if self.delay is not None:
            out.update(delay=self.delay, stable=self.stable, growth_rate=self.growth_rate)
        if self.period is not None:
            s = self.sampled
            out.update(
                period=self.period,
                sampled_delay_margin_periods=s.delay_periods,
                sampled_delay_margin_seconds=s.delay_seconds,
                sampled_loop_delay_margin_seconds=s.loop_delay_seconds,
            )
            if self.sampled_stable is not None:
                out.update(
                    sampled_delay_periods=int(round(self.delay / self.period)),
                    sampled_stable=self.sampled_stable,
                    sampled_spectral_radius=self.sampled_spectral_radius,
                )
        return out


@dataclass(frozen=True)
class ChannelMargins:
    """Margins of several independent force channels.

    Attributes
    ----------
    channels : tuple of DelayMargins
        One result per channel, in input order.
    binding_channel : int
        Index of the channel with the smallest delay margin (the first one on ties).
    delay_margin : float
        The smallest delay margin [s] = ``channels[binding_channel].delay_margin``.
    stable : bool or None
        All channels stable with the given delay (None if no delay was given).
    """

    channels: tuple
    binding_channel: int
    delay_margin: float
    stable: Optional[bool] = None


# ---------------------------------------------------------------------------
# continuous loop
# ---------------------------------------------------------------------------
def loop_transfer_function(kp, ki):
    """The delay-free loop G1(s) = (kp s + ki)/s as a python-control TransferFunction.

    Parameters
    ----------
    kp : float
        Proportional gain (dimensionless), >= 0.
    ki : float
        Integral gain [1/s], > 0.

    Returns
    -------
    control.TransferFunction
    """
    import control

    kp, ki = _gains(kp, ki)
    return control.tf([kp, ki], [1.0, 0.0])


def delayed_frequency_response(kp, ki, delay, omega):
    """Exact G(jω) = G1(jω) e^{-jωΔt}.

    Parameters
    ----------
    kp, ki : float
        Gains (ki in 1/s).
    delay : float
        Δt [s], >= 0.
    omega : array_like
        Frequencies [rad/s], > 0.

    Returns
    -------
    numpy.ndarray of complex
    """
    delay = _nonnegative("delay", delay)
    G1 = loop_transfer_function(kp, ki)
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    return np.asarray(G1(1j * w), dtype=complex).reshape(w.shape) * np.exp(-1j * w * delay)


def _closed_form(kp, ki):
    """(ω_g, PM [rad], Δt_max) in closed form; (None, None, 0) for kp >= 1."""
    if kp >= 1.0:
        return None, None, 0.0
    root = math.sqrt((1.0 - kp) * (1.0 + kp))
    wg = ki / root
    pm = 0.5 * math.pi + math.asin(kp)
    return wg, pm, pm / wg


def _by_stability_margins(kp, ki):
    import control

    if kp >= 1.0:
        return None, None, 0.0
    _, pm_deg, _, _, wgc, _ = control.stability_margins(loop_transfer_function(kp, ki))
    wgc, pm_deg = float(wgc), float(pm_deg)
    if not (math.isfinite(wgc) and math.isfinite(pm_deg)):  # pragma: no cover - defensive
        raise RuntimeError(f"control.stability_margins found no crossover for kp={kp}, ki={ki}")
    pm = math.radians(pm_deg)
    return wgc, pm, pm / wgc


def _by_frequency_response(kp, ki):
    """Gain crossover by brentq on |G1(jω)| = 1 (G1 evaluated by python-control),
    then the first delay at which G1(jω_g) e^{-jω_g Δt} reaches -1, by brentq on
    Im G(jω_g) = 0 over Δt in [0, π/ω_g]."""
    from scipy.optimize import brentq

    if kp >= 1.0:
        return None, None, 0.0
    G1 = loop_transfer_function(kp, ki)

    def logmag(w):
        return math.log(abs(complex(G1(1j * w))))

    lo, hi = 0.5 * ki, 2.0 * ki  # |G1(j ki/2)| > 1 always
    while logmag(hi) > 0.0:
        lo, hi = hi, 2.0 * hi
    wg = brentq(logmag, lo, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)
    g1 = complex(G1(1j * wg))

    def im_delayed(tau):
        return (g1 * np.exp(-1j * wg * tau)).imag

    dt = brentq(im_delayed, 0.0, math.pi / wg, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)
    # at the root G(jω_g) = -|G1| = -1: the phase margin is ω_g Δt
    return wg, wg * dt, dt


_IMPL = {
    "closed_form": _closed_form,
    "stability_margins": _by_stability_margins,
    "frequency_response": _by_frequency_response,
}


def delay_margin(kp, ki, method="closed_form"):
    """Delay margin Δt_max of one channel.

    Parameters
    ----------
    kp : float
        Proportional gain (dimensionless), >= 0.
    ki : float
        Integral gain [1/s], > 0.
    method : {"closed_form", "stability_margins", "frequency_response"}
        ``"closed_form"``: (π/2 + asin kp) sqrt(1 - kp²)/ki.
        ``"stability_margins"``: python-control's ``stability_margins`` on G1,
        Δt = PM[rad]/ω_g.
        ``"frequency_response"``: brentq root-finds on the exact delayed
        frequency response G1(jω) e^{-jωΔt} (crossover, then the delay at
        which the Nyquist point reaches -1).
        The three agree to about 1e-13 relative (tests check <= 1e-6).

    Returns
    -------
    float
        Δt_max [s]; the loop is stable for 0 <= Δt < Δt_max.  0.0 (never inf)
        for ``kp >= 1``.
    """
    kp, ki = _gains(kp, ki)
    if method not in _IMPL:
        raise ValueError(f"method: expected one of {METHODS}, got {method!r}")
    return float(_IMPL[method](kp, ki)[2])


def neutral_chain_asymptote(kp, delay):
    """Limit of Re s along the neutral root chain, ln(kp)/Δt [1/s].

    For kp > 0 and Δt > 0 the roots of s + (kp s + ki) e^{-sΔt} = 0 with
    |Im s| → ∞ satisfy e^{sΔt} → -kp, so Re s → ln(kp)/Δt.  Along the chain
    Re s Δt = ln|kp + ki/s| approaches this limit from above, so for kp >= 1
    it is a lower bound of the growth rate (0 at kp = 1).

    Parameters
    ----------
    kp : float
        Proportional gain, >= 0 (kp = 0 gives -inf: a retarded equation).
    delay : float
        Δt [s], > 0.

    Returns
    -------
    float
    """
    kp = _nonnegative("kp", kp)
    delay = _positive("delay", delay)
    return -math.inf if kp == 0.0 else math.log(kp) / delay


def _newton(s, kp, ki, T, maxiter=80):
    """Newton on g(s) = s e^{sT} + kp s + ki (the equation times e^{sT})."""
    for _ in range(maxiter):
        if (s * T).real > 700.0:  # far in the right half plane: e^{sT} overflows
            return None
        e = np.exp(s * T)
        g = s * e + kp * s + ki
        dg = e * (1.0 + s * T) + kp
        if dg == 0:
            return None
        step = g / dg
        s = s - step
        if not np.isfinite(s):
            return None
        if abs(step) <= 1e-14 * max(1.0, abs(s)):
            e = np.exp(s * T)
            scale = abs(s * e) + kp * abs(s) + ki
            if abs(s * e + kp * s + ki) <= 1e-10 * scale:
                return complex(s)
            return None
    return None


def _roots(kp, ki, T, pade_order=10, branches=20):
    """Converged roots (Im >= 0) of s + (kp s + ki) e^{-sT} = 0 from many seeds."""
    import control

    seeds = []
    # 1. Padé seeds: s den(s) + (kp s + ki) num(s) = 0
    num, den = control.pade(T, pade_order)
    char = np.polyadd(np.polymul([1.0, 0.0], den), np.polymul([kp, ki], num))
    seeds.extend(np.roots(char))
    # 2. branch seeds: s T = Log(kp + ki/s) + jπ(2m+1), a few fixed-point sweeps
    for m in range(branches):
        s = 1j * (2 * m + 1) * math.pi / T
        for _ in range(4):
            s = (np.log(kp + ki / s + 0j) + 1j * (2 * m + 1) * math.pi) / T
        seeds.append(s)
    # 3. seeds in the neighbourhood of the imaginary axis and on the real axis
    wmax = (2 * branches + 1) * math.pi / T
    for w in np.linspace(0.0, wmax, 4 * branches + 1):
        seeds.extend([1j * w + 1e-3 / T, 1j * w - 1.0 / T])
    seeds.extend([-ki / (1.0 + kp), -1.0 / T])
    out = []
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for s0 in seeds:
            s0 = complex(s0)
            if s0.imag < 0:
                s0 = s0.conjugate()
            r = _newton(s0, kp, ki, T)
            if r is not None:
                out.append(complex(r.real, abs(r.imag)))
    return out


def rightmost_root(kp, ki, delay, *, pade_order=10, branches=20):
    """Rightmost root of s + (kp s + ki) e^{-sΔt} = 0 (the one with Im >= 0).

    Seeds are the roots of the Padé-approximated characteristic polynomial
    (``control.pade(Δt, pade_order)``), one seed per root branch
    s Δt = Log(kp + ki/s) + jπ(2m+1), m = 0 .. branches-1, and a comb of
    points along (just either side of) the imaginary axis up to
    (2 branches + 1)π/Δt.  Every seed is refined by complex Newton on the exact
    transcendental equation (written as s e^{sΔt} + kp s + ki = 0); the step
    tolerance is 1e-14 max(1, |s|) and a root is accepted only if its residual
    is below 1e-10 of the size of its terms, so the returned root is accurate
    to about 1e-12 max(1, |s|) absolutely (Newton converges quadratically on
    these simple roots).

    The rightmost root is on the m = 0 branch or on the real axis: along a
    branch Re s Δt = ln|kp + ki/s| decreases as |s| grows.

    Parameters
    ----------
    kp, ki : float
        Gains (kp >= 0 dimensionless, ki > 0 in 1/s).
    delay : float
        Δt [s], >= 0.  Δt = 0 gives the single root -ki/(1+kp) exactly.
    pade_order : int
        Order of the Padé seed.
    branches : int
        Number of root branches seeded.

    Returns
    -------
    complex
        The root [1/s].
    """
    kp, ki = _gains(kp, ki)
    T = _nonnegative("delay", delay)
    if T == 0.0:
        return complex(-ki / (1.0 + kp), 0.0)
    roots = _roots(kp, ki, T, pade_order=pade_order, branches=branches)
    if not roots:  # pragma: no cover - defensive
        raise RuntimeError(f"no root converged for kp={kp}, ki={ki}, delay={T}")
    return max(roots, key=lambda r: (r.real, -abs(r.imag)))


def growth_rate(kp, ki, delay, **kwargs):
    """Spectral abscissa of the delayed loop: Re of the rightmost root [1/s].

    Negative: the force error decays like e^{rate t}; positive: it grows.  For
    kp >= 1 and Δt > 0 the result is floored by the neutral-chain asymptote
    ln(kp)/Δt >= 0 (:func:`neutral_chain_asymptote`), which every root of the
    chain exceeds; the numerically found rightmost root is returned when it is
    larger, as it is for every kp >= 1 tried (the chain approaches the
    asymptote from the right), so the result is > 0 for kp >= 1.

    Parameters
    ----------
    kp, ki, delay : float
        As in :func:`rightmost_root`; ``kwargs`` are passed on to it.

    Returns
    -------
    float
    """
    kp, ki = _gains(kp, ki)
    T = _nonnegative("delay", delay)
    rate = rightmost_root(kp, ki, T, **kwargs).real
    if kp >= 1.0 and T > 0.0:
        rate = max(rate, neutral_chain_asymptote(kp, T))
    return float(rate)


def margins(kp, ki, delay=None, period=None):
    """Margins of one internal-force channel.

    Parameters
    ----------
    kp : float
        Proportional gain (dimensionless), >= 0.
    ki : float
        Integral gain [1/s], > 0.
    delay : float, optional
        A force-feedback delay Δt [s] >= 0 to assess: fills ``stable`` and
        ``growth_rate`` (and, with ``period``, the sampled-data verdict for
        d = delay/period, which must then be a whole number).
    period : float, optional
        Controller period h [s] > 0: fills the sampled-data margin.

    Returns
    -------
    DelayMargins
    """
    kp, ki = _gains(kp, ki)
    if delay is not None:
        delay = _nonnegative("delay", delay)
    if period is not None:
        period = _positive("period", period)
    wg, pm, dtmax = _closed_form(kp, ki)
    fields = dict(
        kp=kp,
        ki=ki,
        crossover_frequency=wg,
        phase_margin_deg=None if pm is None else math.degrees(pm),
        delay_margin=dtmax,
    )
    if delay is not None:
        fields.update(
            delay=delay,
            stable=bool(delay < dtmax or delay == 0.0),  # Δt = 0: root -ki/(1+kp)
            growth_rate=growth_rate(kp, ki, delay),
        )
    if period is not None:
        fields.update(period=period, sampled=sampled_data_margin(kp, ki, period))
        if delay is not None:
            d = _delay_periods_from_seconds(delay, period)
            rho = sampled_data_spectral_radius(kp, ki, period, d)
            fields.update(sampled_stable=bool(rho < 1.0), sampled_spectral_radius=rho)
    return DelayMargins(**fields)


def _delay_periods_from_seconds(delay, period):
    ratio = delay / period
    d = int(round(ratio))
    if abs(ratio - d) > 1e-9 * max(1.0, ratio):
        raise ValueError(
            f"delay: expected a whole number of periods ({period!r} s), got {delay!r} s = {ratio!r} periods"
        )
    return d


def margins_per_channel(kp, ki, delay=None, period=None):
    """Margins for a vector of channels (diagonal K_p, K_i).

    Parameters
    ----------
    kp, ki : float or sequence of float
        Gains per channel; a scalar is broadcast to the other's length.
    delay, period : float, optional
        As in :func:`margins` (shared by all channels).

    Returns
    -------
    ChannelMargins
    """
    kpv = np.atleast_1d(np.asarray(kp, dtype=float))
    kiv = np.atleast_1d(np.asarray(ki, dtype=float))
    if kpv.ndim != 1 or kiv.ndim != 1:
        raise ValueError("kp, ki: expected scalars or 1-D sequences")
    if kpv.size == 1 and kiv.size > 1:
        kpv = np.full(kiv.shape, kpv[0])
    if kiv.size == 1 and kpv.size > 1:
        kiv = np.full(kpv.shape, kiv[0])
    if kpv.size != kiv.size:
        raise ValueError(f"ki: expected {kpv.size} values (one per kp channel), got {kiv.size}")
    res = []
    for i, (a, b) in enumerate(zip(kpv, kiv)):
        try:
            res.append(margins(a, b, delay=delay, period=period))
        except ValueError as exc:
            name, _, rest = str(exc).partition(":")
            if name in ("kp", "ki"):
                raise ValueError(f"{name}[{i}]:{rest}") from None
            raise
    dms = [r.delay_margin for r in res]
    j = int(np.argmin(dms))
    stable = None if delay is None else all(r.stable for r in res)
    return ChannelMargins(channels=tuple(res), binding_channel=j, delay_margin=dms[j], stable=stable)


# ---------------------------------------------------------------------------
# sampled-data loop
# ---------------------------------------------------------------------------
def sampled_data_polynomial(kp, ki, period, delay_periods):
    """Characteristic polynomial of the sampled-data force loop.

    The controller ticks at t_k = k h.  At tick k it receives y_k = f(t_{k-d}^-),
    forms ε_k = f_d(t_{k-d}) - y_k, S_k = S_{k-1} + h ε_k and commands
    f_c,k = f_d(t_k) + kp ε_k + ki S_k; the plant answers f(t_{k+1}^-) = f_c,k - α.
    With e_j = f_d(t_j) - f(t_j^-):  e_{k+1} = -kp e_{k-d} - ki S_k + w_k with
    w_k = f_d(t_{k+1}) - f_d(t_k) + α, and S(z) = h z^{1-d}/(z-1) E(z), so

        [z^{d+2} - z^{d+1} + (kp + ki h) z - kp] E(z) = z^d (z - 1) W(z).

    With ki = 0 the polynomial factors as (z - 1)(z^{d+1} + kp) and the factor
    z - 1 cancels against the numerator (not used here: ki > 0 is required).

    Parameters
    ----------
    kp : float
        Proportional gain, >= 0.
    ki : float
        Integral gain [1/s], > 0.
    period : float
        h [s], > 0.
    delay_periods : int
        d >= 0 (d = 0: the newest sample f(t_k^-)).

    Returns
    -------
    numpy.ndarray
        Coefficients, highest power first (length d + 3).
    """
    kp, ki = _gains(kp, ki)
    h = _positive("period", period)
    d = _periods("delay_periods", delay_periods)
    c = np.zeros(d + 3)
    c[0] = 1.0
    c[1] -= 1.0
    c[-2] += kp + ki * h  # the same coefficient as c[1] when d = 0
    c[-1] -= kp
    return c


def sampled_data_loop(kp, ki, period, delay_periods):
    """Open loop L(z) = z^{-(d+1)} C(z), C(z) = kp + ki h z/(z-1), as a python-control TF.

    Parameters
    ----------
    kp, ki, period, delay_periods
        As in :func:`sampled_data_polynomial`.

    Returns
    -------
    control.TransferFunction
        Discrete-time with ``dt = period``; 1 + L(z) = 0 is the characteristic
        equation of :func:`sampled_data_polynomial`.
    """
    import control

    kp, ki = _gains(kp, ki)
    h = _positive("period", period)
    d = _periods("delay_periods", delay_periods)
    C = control.tf([kp + ki * h, -kp], [1.0, -1.0], dt=h)
    Z = control.tf([1.0], [1.0] + [0.0] * (d + 1), dt=h)
    return Z * C


def sampled_data_closed_loop(kp, ki, period, delay_periods):
    """Closed loop from the disturbance w to the error e, built with python-control.

    The blocks are discrete transfer functions (``control.tf(num, den, dt=h)``):
    the controller C(z) = kp + ki h z/(z-1) and the loop delay z^{-(d+1)}
    (d periods of measurement delay plus the one period from command to force).
    Each block is realised as a state space (the delay becomes a shift register)
    and the loop is closed with ``control.feedback(1, L)``.

    Poles are computed from this state space rather than from the closed-loop
    transfer function: python-control 0.10.2's ``TransferFunction.poles()``
    rebuilds the common denominator from its roots and loses accuracy above
    degree ~60 (it reports |z| > 1 for stable loops with d >= 65 at h = 1 ms).

    Parameters
    ----------
    kp, ki, period, delay_periods
        As in :func:`sampled_data_polynomial`.

    Returns
    -------
    control.StateSpace
        Discrete-time, ``dt = period``, d + 2 states; its poles are the roots
        of :func:`sampled_data_polynomial`.
    """
    import control

    kp, ki = _gains(kp, ki)
    h = _positive("period", period)
    d = _periods("delay_periods", delay_periods)
    C = control.ss(control.tf([kp + ki * h, -kp], [1.0, -1.0], dt=h))
    Z = control.ss(control.tf([1.0], [1.0] + [0.0] * (d + 1), dt=h))
    return control.feedback(control.ss([], [], [], [[1.0]], dt=h), Z * C)


def sampled_data_spectral_radius(kp, ki, period, delay_periods):
    """Largest pole modulus of :func:`sampled_data_closed_loop`.

    Returns
    -------
    float
        < 1: asymptotically stable; the error contracts by this factor per period.
    """
    poles = sampled_data_closed_loop(kp, ki, period, delay_periods).poles()
    return float(np.max(np.abs(poles)))


def sampled_data_stable(kp, ki, period, delay_periods):
    """Whether the sampled-data loop with d = ``delay_periods`` is asymptotically stable.

    Returns
    -------
    bool
        spectral radius < 1 (poles from python-control).
    """
    return bool(sampled_data_spectral_radius(kp, ki, period, delay_periods) < 1.0)


def _sampled_crossover(kp, ki, h):
    """(θ_g [rad/sample], PM_d [rad]) of C(e^{jθ}) = kp + ki h e^{jθ}/(e^{jθ}-1), or None.

    On the unit circle C = σ - j (ki h/2) cot(θ/2) with σ = kp + ki h/2, so
    |C| = 1 at θ_g = 2 atan((ki h/2)/sqrt(1-σ²)) (needs σ < 1) and
    ∠C(e^{jθ_g}) = -acos(σ), PM_d = π - acos(σ).  Stable iff (d+1) θ_g < PM_d.
    """
    sigma = kp + 0.5 * ki * h
    if sigma >= 1.0:
        return None
    theta = 2.0 * math.atan2(0.5 * ki * h, math.sqrt((1.0 - sigma) * (1.0 + sigma)))
    return theta, math.pi - math.acos(sigma)


def sampled_data_delay_margin(kp, ki, period, *, verify=True):
    """Largest measurement delay d (whole periods) for which the sampled loop is stable.

    A candidate comes from the discrete Nyquist condition (d+1) θ_g < PM_d
    (see :func:`sampled_data_margin`); it is then confirmed with the poles of
    the python-control closed loop at d and d+1, and searched for by poles if
    the confirmation fails.

    Parameters
    ----------
    kp : float
        Proportional gain, >= 0.
    ki : float
        Integral gain [1/s], > 0.
    period : float
        h [s], > 0.
    verify : bool
        Confirm the candidate with the poles at d_max and d_max + 1 (default).
        Each check is an eigenvalue problem of size d + 2, so the cost grows
        like (Δt_max/h)³: about 0.07 s at d ~ 180, 1 s at d ~ 600, 10 s at d ~ 1800.

    Returns
    -------
    int
        d_max >= 0, or -1 if even d = 0 is unstable.  For kp >= 1 it is always
        -1: the product of the d+2 roots has modulus kp >= 1.
    """
    return sampled_data_margin(kp, ki, period, verify=verify).delay_periods


def sampled_data_margin(kp, ki, period, *, verify=True):
    """Sampled-data delay margin in periods and seconds.

    Parameters
    ----------
    kp, ki, period : float
        As in :func:`sampled_data_delay_margin`.
    verify : bool
        As in :func:`sampled_data_delay_margin`.

    Returns
    -------
    SampledDataMargin
        ``loop_delay_seconds = (d_max + 1) h`` is the total loop delay
        comparable with the continuous Δt_max; it converges to it as h → 0.
    """
    kp, ki = _gains(kp, ki)
    h = _positive("period", period)
    cross = None if kp >= 1.0 else _sampled_crossover(kp, ki, h)
    if cross is None:
        candidate, frac = -1, None
    else:
        theta, pm = cross
        frac = pm / theta - 1.0
        candidate = int(math.ceil(pm / theta)) - 2

    def stable(d):
        return sampled_data_stable(kp, ki, h, d)

    if kp >= 1.0:
        dmax = -1
    elif not verify:
        dmax = candidate
    elif (candidate < 0 or stable(candidate)) and not stable(candidate + 1):
        dmax = candidate
    else:  # pragma: no cover - the Nyquist candidate has always been confirmed
        dmax = -1
        while stable(dmax + 1):
            dmax += 1
    return SampledDataMargin(
        period=h,
        delay_periods=dmax,
        delay_seconds=None if dmax < 0 else dmax * h,
        loop_delay_seconds=(dmax + 1) * h,
        fractional_periods=frac,
    )
