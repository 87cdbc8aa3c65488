"""Figures like the paper's Figs. 3–5 from a SimResult (matplotlib, any backend).

Every figure names its scenario in the title; a diverged run's figures mark the divergence
(a red vertical line at the failure time, with its cause). Fig. 3 shows arm a's joints (the
independent coordinates), Fig. 4 the internal-force error per channel with its unit, on a
linear panel (the start transient) above a log-magnitude panel where the steady state is
visible.
"""
from pathlib import Path

import numpy as np

from .units import force_channels

__all__ = ["position_errors", "force_errors", "estimates", "save_all"]


def _name(result):
    return getattr(result.scenario, "name", None) or "unnamed scenario"


def _title(result, what):
    return f"{what}: scenario '{_name(result)}'" + (" (DIVERGED)" if result.diverged else "")


def _mark_divergence(result, axes):
    """A red line at the failure time on each axis, labelled with the cause on the first."""
    if not result.diverged or not np.isfinite(result.fail_time):
        return
    for i, ax in enumerate(axes):
        ax.axvline(result.fail_time, color="red", lw=1.5, ls="-",
                   label=f"diverged at {result.fail_time:.3f} s" if i == 0 else None)
    axes[0].annotate(f"diverged at t = {result.fail_time:.3f} s:\n{result.cause}", xy=(result.fail_time, 1.0),
                     xycoords=("data", "axes fraction"), xytext=(-6, -6), textcoords="offset points",
                     ha="right", va="top", fontsize=8, color="red")


def _axes(title, ylabel):
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4), dpi=100)
    ax.set_title(title)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    return fig, ax


def position_errors(result, path=None):
    """Fig. 3: joint position errors e_p = q_d − q of arm a (the independent joints), mrad."""
    fig, ax = _axes(_title(result, "Position errors of arm a (Fig. 3)"), "e_p = q_d − q, arm a (mrad)")
    for j in range(result.e_p.shape[1]):
        ax.plot(result.t, 1e3 * result.e_p[:, j], label=f"arm a, joint {j + 1}")
    _mark_divergence(result, [ax])
    ax.legend(fontsize=8)
    return _save(fig, path)


def force_errors(result, path=None):
    """Fig. 4: internal-force errors f_d − f in the object frame, per channel (N, N, N m).

    Top: the errors themselves (the start transient dominates); bottom: |f_d − f| on a log
    scale, where the steady state is visible."""
    import matplotlib.pyplot as plt
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 5.5), dpi=100, sharex=True)
    channels = force_channels(result.e_f.shape[1])
    for j, ch in enumerate(channels):
        top.plot(result.t, result.e_f[:, j], label=ch.label)
        bottom.semilogy(result.t, np.maximum(np.abs(result.e_f[:, j]), 1e-12), label=ch.label)
    top.set_title(_title(result, "Internal-force errors (Fig. 4)"))
    top.set_ylabel("f_d − f (N; N m for moments)")
    bottom.set_ylabel("|f_d − f| (N; N m), log")
    lo = np.nanmax(np.abs(result.e_f[len(result.t) // 2:])) if len(result.t) > 2 else 1.0
    if np.isfinite(lo) and lo > 0:
        bottom.set_ylim(bottom=max(lo * 1e-4, 1e-12))
    bottom.set_xlabel("time t (s)")
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3, which="both")
    _mark_divergence(result, [top, bottom])
    top.legend(fontsize=8)
    bottom.legend(fontsize=8)
    return _save(fig, path)


def estimates(result, path=None):
    """Fig. 5: estimated mass (kg) and inertia (kg m²) of the object against the true values.

    With the object's orientation held constant its inertia never enters the motion, so
    its estimate cannot converge (set trajectory.orientation_amplitude to excite it)."""
    import matplotlib.pyplot as plt
    names = list(result.theta_names)
    # planar: object.I; spatial: the inertia tensor's diagonal about the COM (object axes)
    inertia = [n for n in ("object.I", "object.Ixx", "object.Iyy", "object.Izz") if n in names]
    fig, axes = plt.subplots(2, 1, figsize=(7, 5), dpi=100, sharex=True)
    for ax, group, label in zip(axes, (["object.m"], inertia), ("object mass (kg)", "object inertia (kg m²)")):
        for k, name in enumerate(group):
            i, color = names.index(name), f"C{k}"
            tag = "" if len(group) == 1 else f" {name.split('.')[1]}"
            ax.plot(result.t, result.theta_hat[:, i], color=color, label="estimate" + tag)
            ax.axhline(result.theta_true[i], color="k" if len(group) == 1 else color, ls="--",
                       label="true value" + tag)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    _mark_divergence(result, list(axes))
    for ax in axes:
        ax.legend(fontsize=8)
    axes[0].set_title(_title(result, "Estimated object parameters (Fig. 5)"))
    axes[1].set_xlabel("time t (s)")
    return _save(fig, path)


def _save(fig, path):
    if path is not None:
        fig.tight_layout()
        fig.savefig(path)
        import matplotlib.pyplot as plt
        plt.close(fig)
    return fig


def save_all(result, out_dir):
    """Write fig3_position_errors.png, fig4_force_errors.png, fig5_estimates.png; return paths."""
    out_dir = Path(out_dir)
    paths = [out_dir / "fig3_position_errors.png", out_dir / "fig4_force_errors.png",
             out_dir / "fig5_estimates.png"]
    for fn, path in zip((position_errors, force_errors, estimates), paths):
        fn(result, path)
    return paths
