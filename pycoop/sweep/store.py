"""A sweep's directory: ``results.csv`` (one row per point, appended as points finish) and
``summary.json``, and resuming a sweep from them.

Reals are written with ``repr`` (an exact round trip); a truncated last line (a killed run) is
dropped on reading.  A directory holding another sweep (another fingerprint, other columns or
other point values) is refused.
"""
from __future__ import annotations

import csv
import hashlib
import json
import math
import os

import numpy as np

__all__ = ["format_cell", "parse_cell", "read_rows", "write_rows", "fingerprint", "resume", "write_summary"]


def format_cell(v):
    """One CSV cell: booleans as true/false, floats by ``repr`` (exact round trip), NaN as empty."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (float, np.floating)):
        v = float(v)
        return "" if math.isnan(v) else repr(v)
    return str(v)


def parse_cell(column, text, integer_axes):
    """The value of one CSV cell of ``column`` (the inverse of :func:`format_cell`)."""
    if column == "index" or column in integer_axes:
        return int(text)
    if column == "diverged":
        if text not in ("true", "false"):
            raise ValueError(text)
        return text == "true"
    if column in ("cause", "error"):
        return text
    return float("nan") if text == "" else float(text)


def read_rows(path, columns, integer_axes=()):
    """Complete, well-formed rows of a results.csv (a truncated last line is dropped)."""
    rows = {}
    if not path.exists():
        return rows, None
    with open(path, newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if header is None:
            return rows, None
        for rec in reader:
            if len(rec) != len(header):
                continue
            try:
                row = {c: parse_cell(c, t, integer_axes) for c, t in zip(header, rec)}
            except (ValueError, KeyError):
                continue
            rows[row["index"]] = row
    return rows, header


def write_rows(path, columns, rows):
    """Write ``rows`` ({index: row}) sorted by index to ``path`` atomically (a temporary file, then a rename)."""
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for i in sorted(rows):
            w.writerow([format_cell(rows[i][c]) for c in columns])
    os.replace(tmp, path)


def fingerprint(scenario, axes, samples, seed, overrides):
    """16 hex digits that identify a sweep: scenario values, overrides, axes, samples and seed."""
    spec = {"scenario": scenario.name, "scenario_values": repr(scenario._raw()),
            "overrides": {k: repr(v) for k, v in sorted((overrides or {}).items())},
            "axes": [a.as_dict() for a in axes], "samples": int(samples), "seed": int(seed)}
    return hashlib.sha256(json.dumps(spec, sort_keys=True, default=repr).encode()).hexdigest()[:16]


def resume(out_dir, columns, integer_axes, fp, total, values_of):
    """Prepare ``out_dir`` for the sweep ``fp`` and return its finished rows {index: row}.

    Parameters
    ----------
    out_dir : pathlib.Path
        The sweep directory (created if missing).
    columns : tuple of str
        This sweep's table columns.
    integer_axes : set of str
        Axis columns that hold integers.
    fp : str
        This sweep's :func:`fingerprint`.
    total : int
        Number of points of this sweep.
    values_of : callable
        ``values_of(i)``: the swept values {key: value} of point ``i``.

    Returns
    -------
    dict
        {index: row} of the points already finished; results.csv is rewritten with them
        (without a truncated last line), ready to be appended to.

    Raises
    ------
    ValueError
        When ``out_dir`` holds a different sweep, naming the directory.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = out_dir / "results.csv"
    old_summary = out_dir / "summary.json"
    if old_summary.exists():
        try:
            old_fp = json.loads(old_summary.read_text()).get("fingerprint")
        except (json.JSONDecodeError, OSError):
            old_fp = None
        if csv_path.exists() and old_fp not in (None, fp):
            raise ValueError(f"out {str(out_dir)!r}: holds a different sweep (fingerprint {old_fp}, this one "
                             f"{fp}); use another directory or delete it")
    rows, header = read_rows(csv_path, columns, integer_axes)
    if header is not None and tuple(header) != columns:
        raise ValueError(f"out {str(out_dir)!r}: results.csv has columns {header}, this sweep {list(columns)}")
    for i, row in list(rows.items()):
        if not 0 <= i < total:
            raise ValueError(f"out {str(out_dir)!r}: results.csv has point {i}, this sweep has {total}")
        want = values_of(i)
        if any(row[k] != v for k, v in want.items()):
            raise ValueError(f"out {str(out_dir)!r}: results.csv point {i} has other values than this sweep")
    write_rows(csv_path, columns, rows)  # drop a truncated last line before appending
    return rows


def write_summary(out_dir, summary):
    """Write ``summary`` (a dict) to ``out_dir/summary.json`` atomically; returns it."""
    tmp = out_dir / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2, default=repr) + "\n")
    os.replace(tmp, out_dir / "summary.json")
    return summary
