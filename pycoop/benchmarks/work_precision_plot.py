"""The work–precision plot: error against cost, log–log (``pycoop bench --plot DIR``).

One row of panels per mechanism and motion of the ``work_precision`` section of ``pycoop bench``
(:func:`pycoop.benchmarks.work_precision.bench_section`); left, the error of arm a's joints (rad), right, the
closure error (ours: closure residual, MuJoCo: weld violation; position part, mm); both against
the wall time per simulated second (ms/s). One colour and marker per method, one line per method
and weld setting over its time steps (solid: our rigid chain and MuJoCo's default welds, dashed:
stiff welds), each point labelled with its step. Drawn on a ``matplotlib.figure.Figure`` (no
pyplot state, any backend).
"""
from pathlib import Path

import numpy as np

__all__ = ["plot_work_precision", "FILENAME"]

#: the file written into the folder given
FILENAME = "work_precision.png"
#: errors below this are drawn at it (log axes); ours are at round-off
_FLOOR = 1e-16
_STYLE = {"pycoop RK4": ("tab:blue", "o"), "MuJoCo Euler": ("tab:orange", "s"),
          "MuJoCo implicitfast": ("tab:green", "^"), "MuJoCo RK4": ("tab:red", "D")}
_MOTION_TITLES = {"free_fall": "free fall (zero torque)", "torque": "torque profile"}


def _lines(rows):
    """{(method, weld): rows sorted by step}."""
    out = {}
    for row in rows:
        out.setdefault((row["method"], row["weld"]), []).append(row)
    return {key: sorted(group, key=lambda r: r["dt_s"]) for key, group in out.items()}


def _panel(ax, rows, key, scale, ylabel):
    for (method, weld), group in _lines(rows).items():
        colour, marker = _STYLE.get(method, ("black", "x"))
        x = np.array([r["cost_s_per_s"] * 1e3 for r in group])
        y = np.maximum(np.array([r[key] * scale for r in group]), _FLOOR)
        label = method if weld == "rigid" else f"{method}, {weld} welds"
        ax.plot(x, y, color=colour, marker=marker, ls="--" if weld == "stiff" else "-", lw=1.2, ms=5, label=label,
                mfc="white" if weld == "stiff" else colour)
        for xi, yi, r in zip(x, y, group):
            ax.annotate(f"{r['dt_s'] * 1e3:g} ms", (xi, yi), xytext=(3, 3), textcoords="offset points", fontsize=6,
                        color=colour)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("cost: wall time per simulated second (ms/s)")
    ax.set_ylabel(ylabel)
    ax.grid(True, which="major", lw=0.4, alpha=0.6)


def plot_work_precision(section, folder):
    """Write the plot of ``section`` (the ``work_precision`` key of ``pycoop bench --json``) to
    ``folder``/:data:`FILENAME`; returns its path.

    Parameters
    ----------
    section : dict
        ``rows`` as :func:`.work_precision.bench_section` returns them (each with ``model``,
        ``motion``, ``method``, ``weld``, ``dt_s``, ``joint_error_rad``, ``closure_error_m``,
        ``cost_s_per_s``), and per model the motions' ``seconds``.
    folder : str or Path
        Created if missing.
    """
    from matplotlib.figure import Figure
    rows = section.get("rows") if isinstance(section, dict) else None
    if not rows:
        raise ValueError("section: expected the work_precision key of pycoop bench (a dict with non-empty 'rows')")
    groups = {}
    for row in rows:
        groups.setdefault((row["model"], row["motion"]), []).append(row)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    fig = Figure(figsize=(12, 3.9 * len(groups)), dpi=110, layout="constrained")
    axes = fig.subplots(len(groups), 2, squeeze=False)
    for (model, motion), (ax_q, ax_c) in zip(groups, axes):
        group = groups[(model, motion)]
        seconds = section.get(model, {}).get("motions", {}).get(motion, {}).get("seconds")
        what = f"{model}: {_MOTION_TITLES.get(motion, motion)}" + (f", {seconds:g} s" if seconds else "")
        _panel(ax_q, group, "joint_error_rad", 1.0, "arm a joints: max |error| (rad)")
        _panel(ax_c, group, "closure_error_m", 1e3, "closure: residual / weld opening (mm)")
        ax_q.set_title(f"{what} — joint error", fontsize=10)
        ax_c.set_title(f"{what} — closure error", fontsize=10)
    axes[0][1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
    reference = next((v["reference"] for v in section.values() if isinstance(v, dict) and "reference" in v),
                     "not given")
    fig.suptitle(f"Work–precision: error against cost (reference: {reference}; errors below {_FLOOR:g} "
                 "drawn at it)", fontsize=11)
    path = folder / FILENAME
    fig.savefig(path)
    return path
