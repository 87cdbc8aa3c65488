"""Closed-loop simulation of the adaptive motion + PI internal-force controller.

The whole loop runs in C (``pycoop_simulate``) into arrays owned here; see
``python_loop`` for the plain-Python twin used by the tests.
"""
import ctypes
import math
import sys
import threading
import time
from dataclasses import dataclass, field

import numpy as np

from . import _abi, defaults as _defaults
from ._pack import closure_start, initial_state, pack
from .diagnose import explain
from .errors import SimulationDiverged
from .limits import tick_count
from .mechanisms import force_channels
from .model import pack_theta
from .scenario import load_scenario, resolve_overrides

__all__ = ["simulate", "SimResult", "initial_state", "cause_of", "GROWTH_FLOOR"]

#: A channel's force error (N or N m) below which it is not judged for growth (numerical noise).
GROWTH_FLOOR = 1e-6

_CAUSES = {"ERR_ARGUMENT": "bad argument", "ERR_NONFINITE": "a non-finite value appeared",
           "ERR_SINGULAR": "a singular configuration was reached",
           "ERR_BOUND": "a divergence bound was exceeded", "ERR_KERNEL": "a generated kernel failed"}


def cause_of(status):
    """Words for a failed run's status (the runtime's message where no phrase is ours)."""
    status = _abi.Status(status)
    return _CAUSES.get(status.name, _abi.status_message(status))


@dataclass
class SimResult:
    """A closed-loop run; rows are control ticks t_k = k h.

    t (s); q, dq (k×n_joints, every arm's joints in arm order, rad); q_d, dq_d, e_p = q_d − q
    (k×n_coordinates, the independent coordinates: q's columns ``coordinate_joint``); f, f_d
    (k×n_force, internal wrenches in the object frame, N, N m); tau (k×n_joints, N m);
    theta_hat (k×p); closure (k, max |closure residual|); diverged, cause, fail_time; wall_time
    (s); coordinate_joint: the model's (the arm-order joint of each coordinate; empty: the first
    n_coordinates).
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    q_d: np.ndarray
    dq_d: np.ndarray
    f: np.ndarray
    f_d: np.ndarray
    tau: np.ndarray
    theta_hat: np.ndarray
    closure: np.ndarray
    theta_names: tuple
    theta_true: np.ndarray
    scenario: object = None
    diverged: bool = False
    cause: str = ""
    fail_time: float = float("nan")
    wall_time: float = 0.0
    extra: dict = field(default_factory=dict)
    coordinate_joint: tuple = ()

    @property
    def e_p(self):
        n = self.q_d.shape[1]
        columns = list(self.coordinate_joint[:n]) if self.coordinate_joint else slice(0, n)
        return self.q_d - self.q[:, columns]

    @property
    def e_f(self):
        return self.f_d - self.f

    def summary(self):
        """Max and final position (rad) and force errors, final estimates by name, times.

        The force error is reported per channel with its unit (``max_force_error_fx_N``, …,
        ``final_force_error_mz_Nm``: N for forces, N m for the moment; "final" is the last
        simulated second); ``max_force_error`` / ``final_force_error`` are the largest over
        the channels (mixed units: one figure for a reader that wants one). ``force_error_growth`` is the largest
        over the channels of max |f_d − f| over the run's second half / over its first half
        (channels below ``GROWTH_FLOOR`` in the second half left out): below 1 the error
        shrank, at or above 1 it grew (the sweeps' stability criterion). ``control`` holds the gains the
        run used, ``derived_gains`` those derived for keys left "auto" (with why), and a
        diverged run has ``divergence`` (:func:`pycoop.diagnose.explain`).
        """
        ep, ef = np.abs(self.e_p), np.abs(self.e_f)
        late = self.t >= self.t[-1] - 1.0
        channels = force_channels(ef.shape[1])
        per_channel = {}
        for j, ch in enumerate(channels):
            per_channel[f"max_force_error_{ch.key}"] = float(ef[:, j].max())
        for j, ch in enumerate(channels):
            per_channel[f"final_force_error_{ch.key}"] = float(ef[late, j].max())
        half = self.t >= 0.5 * self.t[-1]
        growth = 0.0
        for j in range(ef.shape[1]):
            late_max, early_max = float(ef[half, j].max()), float(ef[~half, j].max()) if np.any(~half) else 0.0
            if late_max > GROWTH_FLOOR:
                growth = max(growth, late_max / early_max if early_max > 0 else math.inf)
        per_channel["force_error_growth"] = growth
        out = {
            "scenario": getattr(self.scenario, "name", None),
            "simulated_time_s": float(self.t[-1]),
            "wall_time_s": self.wall_time,
            "diverged": self.diverged, "cause": self.cause,
            "fail_time_s": None if not self.diverged else self.fail_time,
            "max_position_error_rad": float(ep.max()),
            "final_position_error_rad": float(ep[late].max()),
            **per_channel,
            "max_force_error": float(ef.max()),
            "final_force_error": float(ef[late].max()),
            "max_closure_residual": float(np.max(self.closure)),
            "final_estimates": {n: float(v) for n, v in zip(self.theta_names, self.theta_hat[-1])},
            "true_values": {n: float(v) for n, v in zip(self.theta_names, self.theta_true)},
        }
        if self.scenario is not None:
            out["control"] = _control_settings(self.scenario)
        out["derived_gains"] = self.extra.get("derived_gains", {})
        if self.diverged:
            out["divergence"] = explain(self, check=False)
        return out


def _control_settings(scenario):
    """The control section as the run used it (JSON-ready: tuples as lists)."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in scenario.sections["control"].items()}


def _allocate(steps, library):
    m = library.manifest
    n, nj, nf, p = int(m["n_coordinates"]), int(m["n_joints"]), int(m["n_force"]), len(m["theta_names"])
    widths = {"t": 0, "q": nj, "dq": n, "q_d": n, "dq_d": n, "f": nf, "f_d": nf, "tau": nj,
              "theta_hat": p, "closure": 0}
    return {k: np.full((steps + 1,) if w == 0 else (steps + 1, w), np.nan) for k, w in widths.items()}


def _finish(arrays, done, status, scenario, wall, on_diverge, library=None, derived=None):
    if not np.isfinite(arrays["t"][0]):   # refused before tick 0: one row at t = 0, values NaN
        arrays["t"][0] = 0.0
    rows = done + 1
    cut = {k: v[:rows] for k, v in arrays.items()}
    # the failing tick may be partly written: keep only complete rows
    if status and rows > 1 and not np.all(np.isfinite(cut["tau"][-1])):
        cut = {k: v[:-1] for k, v in cut.items()}
    result = SimResult(**cut, theta_names=tuple(library.manifest["theta_names"]),
                       theta_true=pack_theta(scenario, library=library), scenario=scenario, wall_time=wall,
                       coordinate_joint=tuple(library.manifest["coordinate_joint"]))
    if derived is not None and derived.values:
        result.extra["derived_gains"] = derived.as_dict()
    if status:
        result.diverged = True
        result.fail_time = float(arrays["t"][done])
        result.cause = cause_of(status)
        if status == _abi.Status.ERR_BOUND:
            sim = scenario.sections["sim"]
            last = arrays["f"][done]
            result.cause += (f" (|f| > sim.max_force = {sim['max_force']:g})"
                             if np.nanmax(np.abs(last)) > sim["max_force"]
                             else f" (|q̇| > sim.max_speed = {sim['max_speed']:g})")
        message = f"simulation of {scenario.name!r} diverged at t = {result.fail_time:.4f} s: {result.cause}"
        if on_diverge == "raise":
            raise SimulationDiverged(message, result.fail_time, result.cause, result)
    return result


def _report_progress(times, stop):
    """Print percent done to stderr while the C loop fills ``times`` (NaN until written)."""
    start, shown = time.perf_counter(), False
    while not stop.wait(0.5):
        frac = np.count_nonzero(np.isfinite(times)) / len(times)
        elapsed = time.perf_counter() - start
        if frac > 0:
            print(f"\r  {100 * frac:5.1f} % after {elapsed:.1f} s, about {elapsed * (1 / frac - 1):.1f} s left",
                  end="", file=sys.stderr, flush=True)
            shown = True
    if shown:                  # end the progress line, so what follows starts on its own
        print(file=sys.stderr, flush=True)


def simulate(scenario, on_diverge="raise", overrides=None, progress=False, **kw):
    """Run the closed loop of ``scenario`` (a Scenario, path or built-in name) in C.

    Parameters
    ----------
    scenario : Scenario, str or path
    on_diverge : "raise" (default) raises SimulationDiverged (its ``.result`` holds the run up
        to the failure); "flag" returns the partial SimResult with ``diverged=True``.
    overrides : dict of ``"section.key": value``; keyword arguments add more (see
        ``resolve_overrides``), e.g. ``simulate("seed", kp=0.8, force_delay=0.002)``.
    progress : print percent done to stderr every 0.5 s while the run lasts.

    Returns
    -------
    SimResult
    """
    if on_diverge not in ("raise", "flag"):
        raise ValueError(f"on_diverge: expected 'raise' or 'flag', got {on_diverge!r}")
    scenario = load_scenario(scenario)
    changes = dict(overrides or {})
    changes.update(resolve_overrides(kw, scenario.schema))
    if changes:
        scenario = scenario.with_overrides(changes)
    derived = _defaults.derive(scenario)
    scenario = _defaults.resolve(scenario)
    lib = _abi.runtime()
    packed = pack(scenario)
    library = packed.library
    steps = tick_count(scenario)
    x0 = np.ascontiguousarray(initial_state(scenario, library))
    qc0 = closure_start(scenario, library)
    arrays = _allocate(steps, library)
    trace = _abi.Trace(**{k: _abi.as_pointer(v) for k, v in arrays.items()})
    workspace = _abi.Controller()
    memory = np.zeros(lib.pycoop_controller_memory_size(library.table))
    done = ctypes.c_long(0)
    stop = threading.Event()
    if progress:
        threading.Thread(target=_report_progress, args=(arrays["t"], stop), daemon=True).start()
    start = time.perf_counter()
    status = lib.pycoop_simulate(ctypes.byref(packed.controller), ctypes.byref(packed.plant),
                                 ctypes.byref(workspace), _abi.as_pointer(memory), memory.size,
                                 _abi.as_pointer(x0), None if qc0 is None else _abi.as_pointer(qc0), steps,
                                 ctypes.byref(trace), ctypes.byref(done))
    wall = time.perf_counter() - start
    stop.set()
    return _finish(arrays, done.value, status, scenario, wall, on_diverge, library, derived)
