"""Figures like the paper's Figs. 3–5 from a SimResult (matplotlib, any backend).

Every figure names its scenario in the title; a diverged run's figures mark the divergence
(a red vertical line at the failure time, with its cause). Fig. 3 shows arm a's joints (the
independent coordinates), Fig. 4 the internal-force error per channel with its unit, on a
linear panel (the start transient) above a log-magnitude panel where the steady state is
visible. A spatial run adds Fig. 6: the object's pose error (mm, degrees) and the closure
residual.
"""
from pathlib import Path

import numpy as np

from .mechanisms import force_channels
from .model import Model
from .object_pose import pose_errors

__all__ = ["position_errors", "force_errors", "estimates", "object_pose_errors", "save_all"]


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
    """Fig. 5: estimated mass (kg) and inertia (kg m²) of the object against the true values
    (a spatial object: the tensor's diagonal, then its products of inertia, about the COM in
    object axes).

    With the object's orientation held constant its inertia never enters the motion, so
    its estimate cannot converge (set trajectory.orientation_amplitude to excite it)."""
    import matplotlib.pyplot as plt
    names = list(result.theta_names)
    groups = [(["object.m"], "object mass (kg)")]
    for group, label in ((("object.I", "object.Ixx", "object.Iyy", "object.Izz"), "object inertia (kg m²)"),
                         (("object.Ixy", "object.Ixz", "object.Iyz"), "products of inertia (kg m²)")):
        present = [n for n in group if n in names]
        if present:
            groups.append((present, label))
    fig, axes = plt.subplots(len(groups), 1, figsize=(7, 2.5 * len(groups)), dpi=100, sharex=True)
    for ax, (group, label) in zip(axes, groups):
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
    axes[-1].set_xlabel("time t (s)")
    return _save(fig, path)


def object_pose_errors(result, path=None, model=None, samples=2000):
    """Fig. 6 (spatial runs): the object's position error (mm) and orientation error (degrees)
    against the desired pose, and the closure residual (log; m and rad), over the run.

    The poses are ``pycoop.object_pose.pose_errors`` at ``samples`` evenly spaced ticks."""
    import matplotlib.pyplot as plt
    model = model or Model(result.scenario)
    count = int(np.argmin(np.all(np.isfinite(result.q), axis=1).tolist() + [False]))
    rows = np.unique(np.append(np.arange(0, count, max(1, count // samples)), max(count - 1, 0)))
    position, angle = pose_errors(model, model.create_data(), model.split_joints(result.q[rows])[0],
                                  result.q_d[rows])
    fig, (top, middle, bottom) = plt.subplots(3, 1, figsize=(7, 6.5), dpi=100, sharex=True)
    top.plot(result.t[rows], 1e3 * position, color="C0")
    top.set_ylabel("object position\nerror (mm)")
    middle.plot(result.t[rows], np.degrees(angle), color="C1")
    middle.set_ylabel("object orientation\nerror (degrees)")
    bottom.semilogy(result.t, np.maximum(result.closure, 1e-18), color="C2")
    bottom.set_ylabel("closure residual\n(m, rad), log")
    bottom.set_xlabel("time t (s)")
    for ax in (top, middle, bottom):
        ax.grid(True, alpha=0.3, which="both")
    top.set_title(_title(result, "Object pose errors and closure (Fig. 6)"))
    _mark_divergence(result, [top, middle, bottom])
    return _save(fig, path)


def _save(fig, path):
    if path is not None:
        fig.tight_layout()
        fig.savefig(path)
        import matplotlib.pyplot as plt
        plt.close(fig)
    return fig


def save_all(result, out_dir):
    """Write fig3_position_errors.png, fig4_force_errors.png, fig5_estimates.png (and, for a
    spatial run, fig6_object_pose.png); return their paths."""
    out_dir = Path(out_dir)
    figures = [(position_errors, "fig3_position_errors.png"), (force_errors, "fig4_force_errors.png"),
               (estimates, "fig5_estimates.png")]
    if result.scenario is not None and result.scenario.mechanism.has("frames_3d"):
        figures.append((object_pose_errors, "fig6_object_pose.png"))
    paths = []
    for fn, name in figures:
        fn(result, out_dir / name)
        paths.append(out_dir / name)
    return paths
