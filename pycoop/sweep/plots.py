"""Figures of a sweep: the stability map of a 2-axis grid with the sampled-data boundary of
the delay analysis drawn over it, and the error distribution under parameter perturbations.

Each function takes a :class:`pycoop.sweep.SweepResult` (or a sweep directory / its
results.csv), writes ``path`` and returns the matplotlib Figure.  The Agg backend is used
(no display needed); the pyplot state is not touched.
"""
from __future__ import annotations

import numpy as np

from .. import mechanisms
from ..delay import margins, sampled_data_delay_margin
from .result import SweepResult

__all__ = ["stability_map", "error_distribution", "sampled_boundary", "axis_label"]

# display scale and unit for the keys people sweep; others fall back to the schema's doc
_UNITS = {
    "control.kp": (1.0, "k_p (dimensionless)"),
    "control.ki": (1.0, "k_i (1/s)"),
    "control.force_delay": (1e3, "force-measurement delay (ms)"),
    "control.rate": (1.0, "control rate (Hz)"),
    "control.gamma": (1.0, "γ (N m s/rad)"),
    "control.lambda_p": (1.0, "Λ_p (1/s)"),
    "control.adaptation_gain": (1.0, "Γ (adaptation gain)"),
    "object.mass": (1.0, "object mass (kg)"),
    "object.inertia": (1.0, "object inertia (kg m²)"),
    "estimates.object_mass": (1.0, "initial mass estimate (kg)"),
    "estimates.object_inertia": (1.0, "initial inertia estimate (kg m²)"),
    "sim.duration": (1.0, "simulated time (s)"),
}


def axis_label(key):
    """(scale, label) for a swept key: a unit for every key (from SCHEMA's doc otherwise)."""
    if key in _UNITS:
        return _UNITS[key]
    section, _, name = key.partition(".")
    doc = next((kind.schema[section][name]["doc"] for kind in mechanisms.KINDS.values()
                if name in kind.schema.get(section, {})), "")
    return 1.0, f"{key} ({doc})" if doc else key


def _figure(*args, **kw):
    from matplotlib.figure import Figure
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    fig = Figure(*args, **kw)
    FigureCanvasAgg(fig)
    return fig


def _result(result):
    if isinstance(result, SweepResult):
        return result
    return SweepResult.load(result)


def _edges(values):
    v = np.asarray(values, float)
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def sampled_boundary(kp, ki, period):
    """Largest stable ``force_delay`` (s) of the sampled-data loop for each kp (NaN: none).

    From ``pycoop.delay.sampled_data_delay_margin`` (-1 periods where no delay is stable).
    """
    out = []
    for k in np.atleast_1d(kp):
        d = sampled_data_delay_margin(float(k), float(ki), float(period))
        out.append(np.nan if d < 0 else d * period)
    return np.array(out)


def stability_map(result, path, x=None, y=None, color="stability", boundary=True, title=None):
    """Cells of a 2-axis grid coloured by the simulations, the analytic boundary over them.

    Parameters
    ----------
    result : SweepResult, or a sweep directory / results.csv path
    path : output image (PNG, SVG, PDF by suffix)
    x, y : the two grid keys (default: the grid axes in order; with control.kp and
        control.force_delay, kp is x)
    color : "stability" -- stable / unstable (force error growing) / diverged / failed point;
        "force_error" -- the final force error (max over the last simulated second), log scale
    boundary : draw the sampled-data margin (needs x, y = control.kp, control.force_delay and a
        scalar control.ki): the largest stable delay d_max·h for each k_p, as a staircase
        along the cell edges between the last stable and the first unstable delay, and the
        continuous Δt_max − h for reference.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap, LogNorm
    from matplotlib.patches import Patch

    res = _result(result)
    grid = res.grid_axes
    keys = [a["key"] for a in grid]
    if x is None and y is None:
        if len(keys) != 2:
            raise ValueError(f"stability_map: needs a sweep with 2 grid axes (got {keys}); name x and y")
        x, y = keys
        if y == "control.kp" and x == "control.force_delay":
            x, y = y, x
    if x not in keys or y not in keys or x == y:
        raise ValueError(f"stability_map: x and y must be two grid axes of the sweep ({keys}); got {x!r}, {y!r}")
    xv = next(a["values"] for a in grid if a["key"] == x)
    yv = next(a["values"] for a in grid if a["key"] == y)
    xi = {v: i for i, v in enumerate(xv)}
    yi = {v: i for i, v in enumerate(yv)}
    status = np.full((len(yv), len(xv)), np.nan)
    ferr = np.full((len(yv), len(xv)), np.nan)
    # with perturbations or further axes several rows share a cell: the cell shows the worst
    unst = res.unstable()
    for r, u in zip(res.rows, unst):
        i, j = yi[r[y]], xi[r[x]]
        code = 3 if r["error"] else (2 if r["diverged"] else (1 if u else 0))
        status[i, j] = code if np.isnan(status[i, j]) else max(status[i, j], code)
        fe = r["final_force_error_N"]
        if np.isfinite(fe):
            ferr[i, j] = fe if np.isnan(ferr[i, j]) else max(ferr[i, j], fe)
    sx, lx = axis_label(x)
    sy, ly = axis_label(y)
    fig = _figure(figsize=(6.4, 4.6), dpi=100)
    ax = fig.add_subplot(1, 1, 1)
    X, Y = _edges(xv) * sx, _edges(yv) * sy
    handles = []
    if color == "stability":
        colours = ["#8fd18f", "#f5c76a", "#d9534f", "#9e9e9e"]
        names = ["stable", "unstable (force error growing)", "diverged (bound exceeded)", "simulation failed"]
        ax.pcolormesh(X, Y, np.ma.masked_invalid(status), cmap=ListedColormap(colours),
                      norm=BoundaryNorm([-0.5, 0.5, 1.5, 2.5, 3.5], 4), edgecolors="white", linewidth=0.3)
        present = {int(v) for v in status[np.isfinite(status)]}
        handles = [Patch(color=c, label=n) for k, (c, n) in enumerate(zip(colours, names)) if k in present]
    elif color == "force_error":
        good = ferr[np.isfinite(ferr) & (ferr > 0)]
        norm = LogNorm(vmin=good.min(), vmax=good.max()) if good.size else None
        mesh = ax.pcolormesh(X, Y, np.ma.masked_invalid(np.where(ferr > 0, ferr, np.nan)), cmap="viridis",
                             norm=norm, edgecolors="white", linewidth=0.3)
        fig.colorbar(mesh, ax=ax, label="final force error, max over the last second\nand the channels (N; N m for m_z)")
    else:
        raise ValueError(f"color: expected 'stability' or 'force_error', got {color!r}")
    summary = res.summary
    ctrl = summary.get("control", {})
    if boundary and {x, y} == {"control.kp", "control.force_delay"} and not isinstance(ctrl.get("ki"), list) \
            and ctrl.get("ki") is not None:
        ki, h = float(ctrl["ki"]), 1.0 / float(ctrl["rate"])
        kp_axis = np.asarray(xv if x == "control.kp" else yv, float)
        kp = np.linspace(kp_axis.min(), kp_axis.max(), 400)
        dmax = sampled_boundary(kp, ki, h)
        edge = dmax + 0.5 * h  # between the last stable and the first unstable delay cell
        cont = np.array([margins(k, ki).delay_margin for k in kp]) - h
        bx, by = (kp * sx, edge * sy) if x == "control.kp" else (edge * sx, kp * sy)
        cx, cy = (kp * sx, cont * sy) if x == "control.kp" else (cont * sx, kp * sy)
        ax.plot(bx, by, color="black", lw=2.0, drawstyle="steps-mid" if x == "control.kp" else "default",
                label=f"sampled-data boundary: d_max·h + h/2 (k_i = {ki:g} /s, h = {1e3 * h:g} ms)")
        ax.plot(cx, cy, color="black", lw=1.0, ls="--", label="continuous Δt_max − h")
        handles += ax.get_legend_handles_labels()[0]
    ax.set_xlim(X[0], X[-1])
    ax.set_ylim(Y[0], Y[-1])
    ax.set_xlabel(lx)
    ax.set_ylabel(ly)
    sim_t = summary.get("simulated_time_s")
    ax.set_title(title or f"{summary.get('scenario', '')}: {len(res.rows)} closed-loop runs"
                 + (f" of {sim_t:g} s" if sim_t else ""), fontsize=10)
    if handles:
        ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.9)
    fig.tight_layout()
    fig.savefig(path)
    return fig


def error_distribution(result, path, metrics=None, bins=30):
    """Histograms (and a box plot against each perturbed value) of the errors of a perturbed sweep.

    Top row: histograms of the final position error (mrad) and the final force error (N),
    both the max over the last simulated second, over the runs that neither diverged nor
    failed (their counts are in the titles).  Bottom row: the final position error against
    each perturbed parameter's relative deviation, as box plots over quintiles.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.ticker import MaxNLocator

    res = _result(result)
    ok = [r for r in res.rows if not r["error"] and not r["diverged"]]
    n_div = sum(1 for r in res.rows if r["diverged"] and not r["error"])
    n_err = sum(1 for r in res.rows if r["error"])
    metrics = metrics or [("final_position_error_rad", 1e3, "final position error (mrad)"),
                          ("final_force_error_fx_N", 1.0, "final force error f_x (N)"),
                          ("final_force_error_fy_N", 1.0, "final force error f_y (N)"),
                          ("final_force_error_mz_Nm", 1.0, "final moment error m_z (N m)")]
    pert = res.perturb_axes
    rows_n = 2 if pert else 1
    ncols = max(len(metrics), len(pert), 1)
    fig = _figure(figsize=(4.2 * ncols, 3.4 * rows_n), dpi=100)
    for k, (name, scale, label) in enumerate(metrics):
        ax = fig.add_subplot(rows_n, ncols, k + 1)
        v = np.array([r.get(name, np.nan) for r in ok], float) * scale
        v = v[np.isfinite(v)]
        if v.size:
            ax.hist(v, bins=bins, color="#4a7ab5", edgecolor="white")
            ax.axvline(np.median(v), color="black", lw=1, ls="--", label=f"median {np.median(v):.3g}")
            ax.legend(fontsize=7)
        ax.xaxis.set_major_locator(MaxNLocator(5))
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
        ax.set_title(f"{v.size} runs" + (f", {n_div} diverged" if n_div else "")
                     + (f", {n_err} failed" if n_err else ""), fontsize=9)
    for k, a in enumerate(pert):
        ax = fig.add_subplot(rows_n, ncols, ncols + k + 1)
        dev = np.array([100.0 * (r[a["key"]] - a["center"]) / a["center"] if a["center"]
                        else r[a["key"]] - a["center"] for r in ok], float)
        err = np.array([r["final_position_error_rad"] for r in ok], float) * 1e3
        if dev.size:
            edges = np.quantile(dev, np.linspace(0, 1, 6))
            idx = np.clip(np.searchsorted(edges, dev, side="right") - 1, 0, 4)
            groups = [err[idx == g] for g in range(5)]
            centres = [0.5 * (edges[g] + edges[g + 1]) for g in range(5)]
            width = 0.8 * (edges[-1] - edges[0]) / 5 if edges[-1] > edges[0] else 1.0
            ax.boxplot([g for g in groups if g.size], positions=[c for c, g in zip(centres, groups) if g.size],
                       widths=width, manage_ticks=False)
        unit = "%" if a["center"] else axis_label(a["key"])[1]
        ax.set_xlabel(f"{a['key']} deviation ({unit}) from {a['center']:g} [{a['spec']}]")
        ax.set_ylabel("final position error (mrad)")
    fig.suptitle(f"scenario '{res.summary.get('scenario', '')}'", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    return fig
