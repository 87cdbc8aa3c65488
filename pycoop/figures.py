"""Figures like the paper's Figs. 3–5 from a SimResult (matplotlib, any backend)."""
from pathlib import Path

import numpy as np

__all__ = ["position_errors", "force_errors", "estimates", "save_all"]


def _axes(title, ylabel):
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4), dpi=100)
    ax.set_title(title)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    return fig, ax


def position_errors(result, path=None):
    """Fig. 3: joint position errors e_p = q_d − q of arm a (independent joints), mrad."""
    fig, ax = _axes("Position errors (Fig. 3)", "e_p (mrad)")
    for j in range(result.e_p.shape[1]):
        ax.plot(result.t, 1e3 * result.e_p[:, j], label=f"joint {j + 1}")
    ax.legend()
    return _save(fig, path)


def force_errors(result, path=None):
    """Fig. 4: internal-force errors f_d − f in the object frame (N, N, N m)."""
    fig, ax = _axes("Internal-force errors (Fig. 4)", "f_d − f (N; N m for m_z)")
    for j, label in enumerate(("f_x (N)", "f_y (N)", "m_z (N m)")):
        ax.plot(result.t, result.e_f[:, j], label=label)
    ax.legend()
    return _save(fig, path)


def estimates(result, path=None):
    """Fig. 5: estimated mass (kg) and inertia (kg m²) of the object against the true values.

    With the object's orientation held constant its inertia never enters the motion, so
    its estimate cannot converge (set trajectory.orientation_amplitude to excite it)."""
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 1, figsize=(7, 5), dpi=100, sharex=True)
    for ax, name, label in zip(axes, ("object.m", "object.I"), ("mass (kg)", "inertia (kg m²)")):
        i = list(result.theta_names).index(name)
        ax.plot(result.t, result.theta_hat[:, i], label="estimate")
        ax.axhline(result.theta_true[i], color="k", ls="--", label="true value")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend()
    axes[0].set_title("Estimated object parameters (Fig. 5)")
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
