"""What ``pycoop identify LOG`` hands back (docs/identify.md): the result as one JSON-ready dict,
a report folder (plots of the fit and its residuals, a table of the estimates ± σ, the JSON) and
a scenario fragment with the identified object.

The dict's contract: ``{"object": {"mass", "com", "inertia", "sigma": {"mass", "com",
"inertia"}, …}, "arms": …, "base_parameters": [{"name", "value", …}], …}``, the mass in kg, the
COM in the object frame (m), the inertia about the COM in object axes ([ixx, iyy, izz, ixy, ixz,
iyz], kg m²), the base parameters of the closed chain (``pycoop.identify``) at Θ with the object's
block replaced by the identified one. A planar object has no COM entry and one inertia (kg m²).
"""
import csv
import json
from pathlib import Path

import numpy as np

from . import identify, identify_plots, log_fit

__all__ = ["ARMS_FROM_URDF", "REPORT_FILES", "ARMS_REPORT_FILES", "HELD_OUT", "result", "write_report",
           "write_arms_report", "toml_fragment", "write_toml"]

#: the ``"arms"`` entry while the arms' parameters are not identified
ARMS_FROM_URDF = "from their URDFs (not identified)"
#: the files ``write_report`` writes into its folder
REPORT_FILES = ("identify.json", "estimates.md", "estimates.csv", "fit.png", "residuals.png")
#: the files ``write_arms_report`` adds (with ``--arms``)
ARMS_REPORT_FILES = ("arms.md", "arms.csv", "arms_validation.png")
#: the last part of the log held out for the arms' validation plot (a fraction of its duration)
HELD_OUT = 1.0 / 3.0


def result(model, fit, log, cutoff, arms=ARMS_FROM_URDF, base=None):
    """The JSON-ready result of an object fit (module docstring).

    Parameters
    ----------
    model : Model  the scenario's;  fit : log_fit.ObjectFit;  log : the log's path (text)
    cutoff : Hz, the fit's low-pass cut-off;  arms : the ``"arms"`` entry
    base : identify.BaseParameters of ``model``, or None to compute them
    """
    base = identify.base_parameters(model) if base is None else base
    columns = log_fit.object_columns(model)
    theta = model.theta().copy()
    theta[columns] = fit.theta
    chain = base.as_dict(theta)
    obj = _object(fit)
    obj["theta"] = dict(zip((model.theta_names[j] for j in columns), fit.theta.tolist()))
    return {"log": str(log), "scenario": model.scenario.source, "samples": fit.samples, "cutoff_hz": cutoff,
            "object": obj,
            "arms": arms,
            "base_parameters": [{"name": e["name"], "value": e["value"]} for e in chain["base_parameters"]],
            "base_rank": {"rank": chain["rank"], "parameters": chain["parameters"]},
            "residual_rms": fit.residual_rms.tolist()}


def _object(fit):
    """The ``"object"`` entry (without ``"theta"``) of a spatial or a planar fit."""
    if len(fit.theta) == len(log_fit.OBJECT_NAMES):
        (mass, com, inertia), (s_mass, s_com, s_inertia) = fit.physical(), fit.physical_sigma()
        c_mass, c_com, c_inertia = fit.physical("consistent")
        return {"mass": mass, "com": com.tolist(), "inertia": inertia.tolist(),
                "sigma": {"mass": s_mass, "com": s_com.tolist(), "inertia": s_inertia.tolist()},
                "consistent": {"mass": c_mass, "com": c_com.tolist(), "inertia": c_inertia.tolist()}}
    (mass, inertia), (s_mass, s_inertia), (c_mass, c_inertia) = fit.theta, fit.sigma, fit.consistent
    return {"mass": float(mass), "inertia": float(inertia),
            "sigma": {"mass": float(s_mass), "inertia": float(s_inertia)},
            "consistent": {"mass": float(c_mass), "inertia": float(c_inertia)}}


def _rows(out):
    """(quantity, unit, estimate, σ, consistent) of the object's physical parameters."""
    obj, sigma, cons = out["object"], out["object"]["sigma"], out["object"]["consistent"]
    rows = [("mass", "kg", obj["mass"], sigma["mass"], cons["mass"])]
    if "com" not in obj:   # planar
        return rows + [("inertia", "kg m^2", obj["inertia"], sigma["inertia"], cons["inertia"])]
    rows += [(f"com.{a}", "m", obj["com"][i], sigma["com"][i], cons["com"][i]) for i, a in enumerate("xyz")]
    rows += [(f"inertia.{a}", "kg m^2", obj["inertia"][i], sigma["inertia"][i], cons["inertia"][i])
             for i, a in enumerate(("ixx", "iyy", "izz", "ixy", "ixz", "iyz"))]
    return rows


def _plots(folder, series):
    """fit.png (measured and predicted projected torques per equation) and residuals.png."""
    from matplotlib.figure import Figure
    t, measured, predicted = series
    n = measured.shape[1]
    fit = Figure(figsize=(8, 1.6 * n), layout="constrained")
    res = Figure(figsize=(8, 1.6 * n), layout="constrained")
    for j, (ax_f, ax_r) in enumerate(zip(fit.subplots(n, 1, sharex=True), res.subplots(n, 1, sharex=True))):
        ax_f.plot(t, measured[:, j], lw=0.8, label="measured")
        ax_f.plot(t, predicted[:, j], lw=0.8, ls="--", label="predicted")
        ax_f.set_ylabel(f"eq. {j + 1}, N m")
        r = measured[:, j] - predicted[:, j]
        ax_r.plot(t, r, lw=0.6)
        ax_r.set_ylabel(f"eq. {j + 1}, N m")
        ax_r.set_title(f"residual RMS {np.sqrt(np.mean(r ** 2)):.3g} N m", fontsize=8, loc="right")
    fit.axes[0].legend(fontsize=8, loc="upper right")
    fit.axes[0].set_title("projected torques Tᵀ(τ − W_arms Θ_arms): measured and T\u1d40W_o θ̂", fontsize=9)
    res.axes[0].set_title("residuals of the projected torques", fontsize=9)
    fit.axes[-1].set_xlabel("t, s")
    res.axes[-1].set_xlabel("t, s")
    fit.savefig(folder / "fit.png", dpi=90)
    res.savefig(folder / "residuals.png", dpi=90)


def write_report(folder, out, series):
    """Write ``REPORT_FILES`` into ``folder`` (made if absent): the JSON ``out`` (from ``result``),
    the estimates ± σ beside the consistent estimate (Markdown and CSV) and the plots of
    ``series`` = (t, measured, predicted) (``log_fit.projected_torques``). Returns the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "identify.json").write_text(json.dumps(out, indent=2) + "\n")
    rows = _rows(out)
    with open(folder / "estimates.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["quantity", "unit", "estimate", "sigma", "consistent"])
        writer.writerows([q, u, repr(e), repr(s), repr(c)] for q, u, e, s, c in rows)
    lines = [f"# The object identified from {out['log']}", "",
             f"Scenario {out['scenario']}; {out['samples']} samples, cut-off {out['cutoff_hz']:g} Hz; "
             f"arms: {out['arms'] if isinstance(out['arms'], str) else 'identified (identify.json)'}. "
             "COM in the object frame, inertia about the COM in object axes.", "",
             "| quantity | unit | estimate | σ | consistent |", "|---|---|---|---|---|"]
    lines += [f"| {q} | {u} | {e:.6g} | {s:.2g} | {c:.6g} |" for q, u, e, s, c in rows]
    lines += ["", "Residual RMS of the projected torques per equation (N m): "
              + ", ".join(f"{r:.3g}" for r in out["residual_rms"]), ""]
    (folder / "estimates.md").write_text("\n".join(lines))
    _plots(folder, series)
    return [folder / name for name in REPORT_FILES]


def write_arms_report(folder, arms, validation):
    """Write ``ARMS_REPORT_FILES`` into ``folder``: the whole chain's base parameters ± σ (and the
    friction) of ``arms`` (``ChainFit.as_dict()``) as Markdown and CSV, and the plot of
    ``validation`` = (t, predicted, measured) (``chain_fit.validate_chain`` of a fit on the log's
    first part, on the held-out rest). Returns the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rows = [(e["name"], e["value"], e["sigma"]) for e in arms["base_parameters"]]
    with open(folder / "arms.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["base parameter", "estimate", "sigma"])
        writer.writerows([name, repr(value), repr(sigma)] for name, value, sigma in rows)
    t, predicted, measured = validation
    rms = np.sqrt(np.mean((predicted - measured) ** 2, axis=0))
    lines = [f"# The whole chain: {arms['rank']} base parameters of {arms['parameters']} shown by the log", "",
             f"{arms['samples']} samples; {arms.get('equation', 'projected (T^T tau)')} equation. SI units "
             "(kg, kg m, kg m^2; friction N m s/rad and N m); σ the Newey–West estimate (residual correlated "
             "in time).", "", "| # | base parameter | estimate | σ |", "|---|---|---|---|"]
    lines += [f"| {i} | `{name}` | {value:.6g} | {sigma:.2g} |" for i, (name, value, sigma) in enumerate(rows, 1)]
    if arms["friction"]:
        lines += ["", "| joint | F_v | σ | F_c | σ |", "|---|---|---|---|---|"]
        lines += [f"| {j} | {f['Fv']:.4g} | {f['sigma_Fv']:.2g} | {f['Fc']:.4g} | {f['sigma_Fc']:.2g} |"
                  for j, f in arms["friction"].items()]
    lines += ["", f"Held out: the last {HELD_OUT:.3g} of the log, predicted by a fit on the rest "
              f"(arms_validation.png); residual RMS per equation (N m): " + ", ".join(f"{r:.3g}" for r in rms), ""]
    (folder / "arms.md").write_text("\n".join(lines))
    identify_plots.validation(t, predicted, measured, folder / "arms_validation.png",
                              title="Held-out third, chain fit")
    return [folder / name for name in ARMS_REPORT_FILES]


def toml_fragment(out, which="consistent"):
    """A scenario fragment: ``[object]`` mass, com, inertia (the identified plant) and
    ``[estimates]`` object_mass, object_inertia, object_com (the controller's start), of ``out``'s
    ``which`` estimate ("consistent", a realisable body, or "theta", the least-squares one)."""
    if which not in ("theta", "consistent"):
        raise ValueError(f"which: expected 'theta' or 'consistent', got {which!r}")
    obj = out["object"] if which == "theta" else out["object"]["consistent"]
    text = lambda v: repr(float(v)) if np.ndim(v) == 0 else "[" + ", ".join(repr(float(x)) for x in v) + "]"
    com = "com" in obj   # a planar object has none
    return "\n".join([
        f"# the object identified by pycoop identify from {out['log']} on {out['scenario']}",
        f"# ({'the physically consistent estimate' if which == 'consistent' else 'the least-squares estimate'})",
        "[object]", f"mass = {text(obj['mass'])}", *([f"com = {text(obj['com'])}"] if com else []),
        f"inertia = {text(obj['inertia'])}",
        "", "[estimates]", f"object_mass = {text(obj['mass'])}", f"object_inertia = {text(obj['inertia'])}",
        *([f"object_com = {text(obj['com'])}"] if com else []), ""])


def write_toml(path, out, which="consistent"):
    """Write ``toml_fragment(out, which)`` to ``path``; returns the path."""
    path = Path(path)
    path.write_text(toml_fragment(out, which))
    return path
