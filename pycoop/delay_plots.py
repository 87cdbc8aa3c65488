"""Figures for the delay analysis of the internal-force PI loop (:mod:`pycoop.delay`).

Every function takes an optional ``path`` (the figure is saved there) and
returns the :class:`matplotlib.figure.Figure`.  pyplot is imported inside the
functions, so importing this module never selects a backend; for files only,
call ``matplotlib.use("Agg")`` first.
"""
from __future__ import annotations

import math

import numpy as np

from . import delay as _delay

__all__ = ["bode_figure", "nyquist_figure", "bode_nyquist_figure", "stability_map"]


def _default_delay(kp, ki, delay):
    if delay is not None:
        return _delay._nonnegative("delay", delay)
    dtmax = _delay.delay_margin(kp, ki)
    return 0.5 * dtmax if dtmax > 0 else 0.1 / ki


def _omega_range(kp, ki, omega):
    if omega is not None:
        w = np.asarray(omega, dtype=float)
        if w.ndim != 1 or w.size < 2 or np.any(w <= 0):
            raise ValueError("omega: expected a 1-D array of at least 2 positive frequencies [rad/s]")
        return w
    m = _delay.margins(kp, ki)
    wc = m.crossover_frequency or ki
    return np.geomspace(wc / 100.0, wc * 30.0, 800)


def _inputs(kp, ki, delay, omega):
    """Checked gains, the delay to draw (default half the margin) and the frequency grid."""
    kp, ki = _delay._gains(kp, ki)
    delay = _default_delay(kp, ki, delay)
    return kp, ki, delay, _omega_range(kp, ki, omega)


def _save(fig, path, dpi):
    """Lay ``fig`` out, save it to ``path`` (when given) and return it."""
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=dpi, bbox_inches="tight")
    return fig


def _draw_bode(ax_mag, ax_ph, kp, ki, delay, omega):
    m = _delay.margins(kp, ki)
    G1 = _delay.loop_transfer_function(kp, ki)
    g1 = np.asarray(G1(1j * omega), dtype=complex)
    mag_db = 20.0 * np.log10(np.abs(g1))
    ph1 = np.degrees(np.unwrap(np.angle(g1)))
    ph = ph1 - np.degrees(omega * delay)
    ax_mag.semilogx(omega, mag_db, color="C0", label=r"$|G_1| = |G|$")
    ax_mag.axhline(0.0, color="0.5", lw=0.8, ls="--")
    ax_mag.set_ylabel("magnitude [dB]")
    ax_ph.semilogx(omega, ph1, color="C0", label=r"$\angle G_1$")
    ax_ph.semilogx(omega, ph, color="C1", label=rf"$\angle G_1 e^{{-j\omega\Delta t}}$, $\Delta t$ = {delay:.4g} s")
    ax_ph.axhline(-180.0, color="0.5", lw=0.8, ls="--")
    ax_ph.set_ylim(max(-540.0, float(np.min(ph)) - 10.0), 10.0)
    ax_ph.set_xlabel(r"frequency $\omega$ [rad/s]")
    ax_ph.set_ylabel("phase [deg]")
    if m.crossover_frequency is not None:
        wg, pm = m.crossover_frequency, m.phase_margin_deg
        for ax in (ax_mag, ax_ph):
            ax.axvline(wg, color="C2", lw=0.8, ls=":")
        ax_mag.plot([wg], [0.0], "o", color="C2", label=rf"$\omega_g$ = {wg:.4g} rad/s")
        ax_ph.annotate("", xy=(wg, -180.0 + pm), xytext=(wg, -180.0),
                       arrowprops=dict(arrowstyle="<->", color="C2"))
        ax_ph.text(wg * 1.15, -180.0 + 0.5 * pm, f"PM = {pm:.4g}°\n" + rf"$\Delta t_{{max}}$ = {m.delay_margin:.4g} s",
                   color="C2", va="center", fontsize=8)
        left = pm - math.degrees(wg * delay)
        ax_ph.plot([wg], [-180.0 + left], "s", color="C1", ms=4,
                   label=f"margin left with the delay: {left:.4g}°")
    else:
        ax_mag.set_title(f"kp = {kp:g} >= 1: no gain crossover, delay margin 0", fontsize=9)
    ax_mag.legend(fontsize=8, loc="upper right")
    ax_ph.legend(fontsize=8, loc="lower left")
    ax_mag.grid(True, which="both", alpha=0.3)
    ax_ph.grid(True, which="both", alpha=0.3)


def _draw_nyquist(ax, kp, ki, delay, omega, radius=3.0):
    w = np.geomspace(omega[0] / 100.0, omega[-1], 6000)
    g = _delay.delayed_frequency_response(kp, ki, delay, w)
    keep = np.abs(g) <= 5.0 * radius  # the integrator pole at 0 sends G to infinity
    g = np.where(keep, g, np.nan)
    ax.plot(g.real, g.imag, color="C1", lw=1.0, label=r"$G(j\omega)$, $\omega > 0$")
    ax.plot(g.real, -g.imag, color="C1", lw=0.8, ls="--", label=r"$\omega < 0$")
    t = np.linspace(0.0, 2.0 * math.pi, 400)
    ax.plot(np.cos(t), np.sin(t), color="0.6", lw=0.7, ls=":", label="unit circle")
    ax.plot([-1.0], [0.0], "x", color="red", ms=8, mew=2, label="critical point -1")
    m = _delay.margins(kp, ki)
    if m.crossover_frequency is not None:
        gg = complex(_delay.delayed_frequency_response(kp, ki, delay, [m.crossover_frequency])[0])
        ax.plot([gg.real], [gg.imag], "o", color="C2", ms=5, label=r"$G(j\omega_g)$")
    ax.set_xlim(-radius, radius)
    ax.set_ylim(-radius, radius)
    ax.set_aspect("equal")
    ax.axhline(0.0, color="0.8", lw=0.6)
    ax.axvline(0.0, color="0.8", lw=0.6)
    ax.set_xlabel(r"Re $G(j\omega)$ [-]")
    ax.set_ylabel(r"Im $G(j\omega)$ [-]")
    stable = delay < m.delay_margin
    ax.set_title(f"Nyquist, Δt = {delay:.4g} s ({'stable' if stable else 'unstable'})", fontsize=9)
    ax.legend(fontsize=7, loc="lower right")


def bode_figure(kp, ki, delay=None, path=None, *, omega=None, dpi=100):
    """Bode diagram of G1(jω) and of G1(jω) e^{-jωΔt} (the paper's Fig. 2).

    The gain crossover ω_g and the phase margin are marked, with the phase
    that is left once the delay's lag ω_g Δt is subtracted.

    Parameters
    ----------
    kp : float
        Proportional gain (dimensionless), >= 0.
    ki : float
        Integral gain [1/s], > 0.
    delay : float, optional
        Δt [s]; default half the delay margin.
    path : str or path-like, optional
        Where to save the figure.
    omega : array_like, optional
        Frequencies [rad/s]; default ω_g/100 .. 30 ω_g.
    dpi : int
        Resolution of the saved file.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    kp, ki, delay, w = _inputs(kp, ki, delay, omega)
    fig, (ax_mag, ax_ph) = plt.subplots(2, 1, sharex=True, figsize=(6.0, 5.0))
    _draw_bode(ax_mag, ax_ph, kp, ki, delay, w)
    ax_mag.set_title(f"force loop, kp = {kp:g}, ki = {ki:g} 1/s", fontsize=9)
    return _save(fig, path, dpi)


def nyquist_figure(kp, ki, delay=None, path=None, *, omega=None, radius=3.0, dpi=100):
    """Nyquist diagram of G(jω) = G1(jω) e^{-jωΔt} with the critical point -1.

    Parameters
    ----------
    kp, ki, delay, path, omega, dpi
        As in :func:`bode_figure`.
    radius : float
        Half-width of the square view (the curve starts at infinity because
        of the integrator).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    kp, ki, delay, w = _inputs(kp, ki, delay, omega)
    fig, ax = plt.subplots(figsize=(5.0, 5.0))
    _draw_nyquist(ax, kp, ki, delay, w, radius=radius)
    return _save(fig, path, dpi)


def bode_nyquist_figure(kp, ki, delay=None, path=None, *, omega=None, dpi=100):
    """Bode (magnitude and phase) and Nyquist side by side, as ``pycoop margins --plot`` writes.

    Parameters
    ----------
    kp, ki, delay, path, omega, dpi
        As in :func:`bode_figure`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    kp, ki, delay, w = _inputs(kp, ki, delay, omega)
    fig = plt.figure(figsize=(10.5, 4.8))
    gs = fig.add_gridspec(2, 2, width_ratios=[1.35, 1.0])
    ax_mag = fig.add_subplot(gs[0, 0])
    ax_ph = fig.add_subplot(gs[1, 0], sharex=ax_mag)
    ax_ny = fig.add_subplot(gs[:, 1])
    _draw_bode(ax_mag, ax_ph, kp, ki, delay, w)
    _draw_nyquist(ax_ny, kp, ki, delay, w)
    ax_mag.set_title(f"force loop, kp = {kp:g}, ki = {ki:g} 1/s", fontsize=9)
    return _save(fig, path, dpi)


def _analytic_boundary(kp):
    """ki Δt on the stability boundary: (π/2 + asin kp) sqrt(1 - kp²), 0 for kp >= 1."""
    kp = np.asarray(kp, dtype=float)
    inside = np.clip(kp, 0.0, 1.0)
    return np.where(kp < 1.0, (0.5 * np.pi + np.arcsin(inside)) * np.sqrt(1.0 - inside ** 2), 0.0)


def _sampled_boundary(kp, loop_periods):
    """ki Δt on the boundary of the sampled loop whose total delay is N = d + 1 periods (h = Δt/N).

    Solves N θ_g(ki h) = PM_d(ki h) (see :func:`pycoop.delay.sampled_data_margin`) for ki h.
    """
    from scipy.optimize import brentq

    N = int(loop_periods)
    out = []
    for p in np.atleast_1d(kp):
        if p >= 1.0:
            out.append(0.0)
            continue

        def excess(x, p=p):
            cross = _delay._sampled_crossover(p, x, 1.0)
            if cross is None:
                return 1.0
            theta, pm = cross
            return N * theta - pm

        hi = 2.0 * (1.0 - p) * (1.0 - 1e-12)
        out.append(brentq(excess, 1e-12, hi, xtol=1e-14) * N if excess(hi) > 0 else hi * N)
    return np.asarray(out)


def stability_map(kp_max=1.2, kidt_max=3.0, *, n_kp=25, n_kidt=25, shade=True, sampled_periods=None,
                  path=None, dpi=100):
    """Stability map over (kp, ki·Δt) with the analytic boundary.

    Scaling s' = sΔt turns the characteristic equation into
    s' + (kp s' + ki Δt) e^{-s'} = 0, so stability depends on kp and ki·Δt
    only: stable iff kp < 1 and ki Δt < (π/2 + asin kp) sqrt(1 - kp²).

    Parameters
    ----------
    kp_max : float
        Right end of the kp axis (dimensionless).
    kidt_max : float
        Top of the ki·Δt axis (dimensionless: [1/s]·[s]).
    n_kp, n_kidt : int
        Grid of the shading (one rightmost-root computation per point, ~3 ms each).
    shade : bool
        Colour the plane with Δt times the growth rate (rightmost root's real part).
    sampled_periods : int or sequence of int, optional
        Also draw the boundary of the sampled-data loop whose total loop delay
        Δt is N = d + 1 controller periods (h = Δt/N), for each N given.
    path : str or path-like, optional
        Where to save the figure.
    dpi : int
        Resolution of the saved file.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    kp_max = _delay._positive("kp_max", kp_max)
    kidt_max = _delay._positive("kidt_max", kidt_max)
    fig, ax = plt.subplots(figsize=(6.0, 4.5))
    if shade:
        kps = np.linspace(0.0, kp_max, int(n_kp))
        kis = np.linspace(kidt_max / int(n_kidt), kidt_max, int(n_kidt))
        rate = np.array([[_delay.growth_rate(a, b, 1.0) for a in kps] for b in kis])
        lim = float(np.nanmax(np.abs(rate))) or 1.0
        lim = min(lim, 3.0)
        mesh = ax.pcolormesh(kps, kis, np.clip(rate, -lim, lim), cmap="coolwarm", vmin=-lim, vmax=lim,
                             shading="nearest")
        fig.colorbar(mesh, ax=ax, label=r"growth rate $\times\,\Delta t$ [-]")
    k = np.linspace(0.0, kp_max, 600)
    ax.plot(k, _analytic_boundary(k), color="k", lw=1.8,
            label=r"continuous: $k_i\Delta t = (\pi/2 + \arcsin k_p)\sqrt{1-k_p^2}$")
    if sampled_periods is not None:
        for i, N in enumerate(np.atleast_1d(sampled_periods)):
            N = int(N)
            if N < 1:
                raise ValueError(f"sampled_periods: expected integers >= 1, got {N}")
            kk = np.linspace(0.0, min(kp_max, 0.999), 200)
            ax.plot(kk, _sampled_boundary(kk, N), lw=1.2, ls="--", color=f"C{i + 2}",
                    label=f"sampled, Δt = {N} periods (d = {N - 1})")
    ax.axvline(1.0, color="0.4", lw=0.8, ls=":")
    ax.set_xlim(0.0, kp_max)
    ax.set_ylim(0.0, kidt_max)
    ax.set_xlabel(r"$k_p$ [-]")
    ax.set_ylabel(r"$k_i\,\Delta t$ [-]  ($k_i$ in 1/s, $\Delta t$ in s)")
    ax.set_title("internal-force loop: stable below the curve", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    return _save(fig, path, dpi)
