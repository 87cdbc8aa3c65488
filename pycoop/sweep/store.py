"""A sweep's directory: ``results.csv`` (one row per point, appended as points finish) and
``summary.json``, and resuming a sweep from them.

Reals are written with ``repr`` (an exact round trip). On reading, every row is validated in
full — a line without its newline (a killed run, torn anywhere, even inside its last cell),
undecodable or NUL bytes, a cell that does not parse, an index out of range or swept values
other than the point's — and a row that fails is dropped, so its point is computed again. A
directory holding another sweep (another fingerprint or other columns) is refused, naming the
file. Temporary files carry the writer's pid, so two processes never share one.
"""
from __future__ import annotations

import csv
import hashlib
import io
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


def _complete_text(path):
    """The text of ``path`` up to its last newline (a torn last line cut off), bad bytes replaced."""
    data = path.read_bytes()
    data = data[:data.rfind(b"\n") + 1]
    return data.decode("utf-8", "replace").replace("\0", "\ufffd")


def read_rows(path, columns, integer_axes=(), valid=None):
    """Complete, well-formed rows of a results.csv, and its header.

    A row is kept when its line is complete (ends in a newline), it has as many cells as the
    header, every cell parses (:func:`parse_cell`) and ``valid(row)`` (if given) is true; any
    other row is dropped (its point is computed again).
    """
    rows = {}
    if not path.exists():
        return rows, None
    try:
        reader = csv.reader(io.StringIO(_complete_text(path), newline=""))
        header = next(reader, None)
    except (OSError, csv.Error) as exc:
        raise ValueError(f"{path}: cannot be read as a sweep table: {exc}") from None
    if header is None:
        return rows, None
    while True:
        try:
            rec = next(reader)
        except StopIteration:
            break
        except csv.Error:
            continue
        if len(rec) != len(header):
            continue
        try:
            row = {c: parse_cell(c, t, integer_axes) for c, t in zip(header, rec)}
        except (ValueError, KeyError):
            continue
        if valid is not None and not valid(row):
            continue
        rows[row["index"]] = row
    return rows, header


def write_rows(path, columns, rows):
    """Write ``rows`` ({index: row}) sorted by index to ``path`` atomically (a temporary file, then a rename)."""
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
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
        except (ValueError, OSError, AttributeError):   # torn, garbage or not an object: no fingerprint
            old_fp = None
        if csv_path.exists() and old_fp not in (None, fp):
            raise ValueError(f"out {str(out_dir)!r}: holds a different sweep (fingerprint {old_fp}, this one "
                             f"{fp}); use another directory or delete it")
    def valid(row):   # a point of this sweep with its own swept values; else computed again
        i = row["index"]
        return 0 <= i < total and all(row.get(k) == v for k, v in values_of(i).items())
    rows, header = read_rows(csv_path, columns, integer_axes, valid)
    if header is not None and tuple(header) != columns:
        raise ValueError(f"{csv_path}: has columns {_short(header)}, this sweep {list(columns)}; use another "
                         "directory or delete it")
    write_rows(csv_path, columns, rows)  # drop torn or invalid lines before appending
    return rows


def _short(header, limit=200):
    text = repr(list(header))
    return text if len(text) <= limit else text[:limit] + f"... ({len(header)} columns)"


def write_summary(out_dir, summary):
    """Write ``summary`` (a dict) to ``out_dir/summary.json`` atomically; returns it."""
    tmp = out_dir / f"summary.json.{os.getpid()}.tmp"
    tmp.write_text(json.dumps(summary, indent=2, default=repr) + "\n")
    os.replace(tmp, out_dir / "summary.json")
    return summary
