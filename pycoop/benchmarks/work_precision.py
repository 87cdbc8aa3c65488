"""Work–precision of the closed chain: each integrator's error beside its cost, on the same motion.

A step time says nothing without its error. This module runs one motion of the closed chain in
our plant (the rigid closed-chain model, RK4, arm b closed at every evaluation) and in MuJoCo's
model of the same arms and object (:func:`pycoop.benchmarks.mujoco_planar.mjcf_from_scenario`: two ``weld``
equalities), and measures, against a tight reference, the error of arm a's joints, the error of
the closure, and the wall time per simulated second.

Motions (:func:`motions`), from the scenario's start at rest
    ``free_fall``: zero torque under gravity (the planar seed has none: it falls under
    (0, −9.81) m/s², its plane vertical); ``torque``: a smooth, seed-like torque profile,
    τ_i(t) = hold_i + amplitude ⊙ sin(2πt / period) on both arms, ``hold`` the closed chain's
    gravity torque G at the start (zero in the seed). Durations are chosen so that the chain
    stays away from singular configurations (the smallest health measure of the closure kernel,
    |det J| of each arm, along the reference is reported as ``min_health``).
Reference
    Our plant at :data:`REFERENCE_STEP`; ``reference_halving_rad`` is its difference from the same
    run at half that step (arm a's joints): the reference's own error.
Errors (max over checkpoints every :data:`CHECKPOINT` s, a multiple of every step)
    ``joint_error_rad``: max |q_a − q_a,ref|; ``closure_error_m`` / ``closure_error_rad``: ours,
    the larger of the closure residual at the arm-b joints the plant carried (a spatial plant
    integrates them with the state and corrects them only where they are off by more than the
    Newton tolerance) and after arm b's Newton correction (position and rotation parts); MuJoCo's,
    the welds' violation (distance and angle between each weld's two sites, the angle by atan2 of
    the relative rotation's axis part and trace, exact down to round-off).
Cost (``cost_s_per_s``: wall seconds per simulated second, median over repeats, interleaved)
    Ours: ``pycoop_plant_advance`` over the whole run, at most :data:`pycoop._abi.MAX_SUBSTEPS`
    RK4 steps a call (one ctypes call for up to 1000 steps); the torque profile reaches the plant
    through its disturbance channel (M q̈ + … + d = τ, so d(t) = −amplitude ⊙ sin(2πt / period),
    evaluated by the C plant at every RK4 stage). MuJoCo: free fall ``mj_step(m, d, nstep)``; the
    torque profile ``mujoco.rollout.rollout`` (mj_step in a C++ loop, ``qfrc_applied`` set from a
    control array each step, τ sampled at the middle of each step). Both loop in C: no Python per
    step.
MuJoCo's welds (:func:`weld_settings`)
    ``default``: MuJoCo's solref (0.02, 1), solimp (0.9, 0.95, 0.001, 0.5, 2); ``stiff``: solref
    (2 Δt, 1) — a time constant of two steps, the stiffest MuJoCo accepts by default (it clamps
    shorter ones) — and solimp (0.9999, 0.9999, 0.001, 0.5, 2).
"""
import ctypes
import math
import statistics
import time
from dataclasses import dataclass

import numpy as np

from .. import _abi
from ..defaults import resolve
from .._pack import closure_start, initial_state, pack
from ..limits import every_arm
from ..mjcf import ARM_NAMES, reset_start, weld_violation
from ..model import Model
from ..scenario import load_scenario
from .mujoco_planar import mjcf_from_scenario
from .scenarios import PLANAR, spatial_scenario

__all__ = ["Motion", "motions", "free_fall", "plant_run", "plant_cost", "weld_settings", "mujoco_model",
           "mujoco_run", "mujoco_cost", "work_precision", "bench_section", "OUR_STEPS", "MUJOCO_STEPS",
           "MUJOCO_INTEGRATORS", "REFERENCE_STEP", "CHECKPOINT", "DEFAULT_WELD", "STIFF_SOLIMP"]

#: our RK4 steps of the table, s
OUR_STEPS = (5e-4, 1e-3, 2e-3, 5e-3)
#: MuJoCo's time steps of the table, s
MUJOCO_STEPS = (1e-4, 1e-3)
#: MuJoCo's integrators of the table (``mjtIntegrator`` names without ``mjINT_``, any case)
MUJOCO_INTEGRATORS = ("Euler", "implicitfast", "RK4")
#: the reference's RK4 step, s (checked by halving it once more)
REFERENCE_STEP = 5e-5
#: errors are sampled every CHECKPOINT seconds (a multiple of every step above)
CHECKPOINT = 1e-2
#: MuJoCo's default weld settings: solref (time constant s, damping ratio), solimp
DEFAULT_WELD = {"solref": (0.02, 1.0), "solimp": (0.9, 0.95, 0.001, 0.5, 2.0)}
#: the stiff welds' solimp (d0, d_width, width m, midpoint, power); their solref is (2 Δt, 1)
STIFF_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)

#: the motions of each kind of mechanism: seconds, torque amplitude (N m per joint), period (s)
_MOTIONS = {"planar": {"free_fall": 0.2, "torque": 0.5, "amplitude": (20.0, 10.0, 5.0), "period": 0.5},
            "spatial": {"free_fall": 0.2, "torque": 0.5, "amplitude": (10.0, 10.0, 5.0, 1.0, 1.0, 1.0),
                        "period": 0.5}}
#: gravity of the free fall of a mechanism whose scenario has none, m/s² (plane vertical)
_FALL_GRAVITY = {"planar": (0.0, -9.81), "spatial": (0.0, 0.0, -9.81)}


@dataclass(frozen=True)
class Motion:
    """One motion of the closed chain from the scenario's start, at rest.

    Attributes
    ----------
    name : str
        ``"free_fall"`` or ``"torque"``.
    seconds : float
        Duration, s.
    gravity : tuple of float or None
        World gravity of the run (2 planar or 3 spatial numbers, m/s²); None: the scenario's.
    hold : tuple of float
        Torque held over the run (2n: arm a then arm b), N m.
    amplitude : tuple of float
        Per joint (n), N m: both arms' joint k get ``amplitude[k] sin(2π t / period)`` on top of
        ``hold``.
    period : float
        Period of the sinusoid, s.
    """

    name: str
    seconds: float
    gravity: tuple = None
    hold: tuple = ()
    amplitude: tuple = ()
    period: float = 1.0

    def torque(self, t):
        """Joint torques (len(t), 2n; N m) at times ``t`` (s)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        wave = np.outer(np.sin(2.0 * math.pi / self.period * t), self.amplitude)
        return np.asarray(self.hold, dtype=float) + np.hstack([wave, wave])

    def scenario(self, scenario):
        """``scenario`` with this motion's gravity."""
        if self.gravity is None:
            return scenario
        return scenario.with_overrides({"world.gravity": [float(g) for g in self.gravity]})


def _n_joints(scenario):
    return scenario.mechanism.joints(scenario)


def motions(scenario, free_fall_seconds=None, torque_seconds=None):
    """The two motions of the work–precision table for ``scenario`` (module doc), by name.

    Parameters
    ----------
    scenario : Scenario
        A planar or spatial scenario (the seed, the two UR5s of :mod:`pycoop.benchmarks.scenarios`).
    free_fall_seconds, torque_seconds : float, optional
        Durations, s (default: 0.2 s of free fall, 0.5 s of torque profile, where the seed's and
        the two UR5s' chains stay away from singular configurations).
    """
    kind = scenario.kind
    spec = _MOTIONS[kind]
    n = _n_joints(scenario)
    gravity = None if any(scenario.gravity) else _FALL_GRAVITY[kind]
    model = Model(scenario)
    q0 = _start(scenario)[0][:n]
    hold = tuple(float(g) for g in model.terms(q0, np.zeros(n))["G"])
    fall = spec["free_fall"] if free_fall_seconds is None else float(free_fall_seconds)
    torque = spec["torque"] if torque_seconds is None else float(torque_seconds)
    return {"free_fall": Motion("free_fall", fall, gravity, (0.0,) * (2 * n), (0.0,) * n),
            "torque": Motion("torque", torque, None, hold, tuple(spec["amplitude"]), spec["period"])}


def _start(scenario, library=None):
    """(x0, qc0) of our plant: arm a at the start at rest; arm b's joints closing the chain (the
    warm start of a spatial model's Newton; planar: its closed form)."""
    x0 = np.ascontiguousarray(initial_state(scenario, library), dtype=float)
    qc0 = closure_start(scenario, library)
    if qc0 is None:
        qc0 = Model(scenario, library=library).dependent(x0[:len(x0) // 2])
    return x0, np.ascontiguousarray(qc0, dtype=float)


def _steps(what, seconds, step):
    """round(seconds / step), or ValueError naming ``what`` unless it divides to 1e-9."""
    count = seconds / step
    if not step > 0 or abs(count - round(count)) > 1e-9 * max(1.0, count):
        raise ValueError(f"{what}: expected a positive step dividing {seconds:g} s, got {step!r} s")
    return int(round(count))


class _Plant:
    """Our plant for one motion: the packed structs (torque profile in the disturbance), x0, qc0."""

    def __init__(self, scenario, motion):
        scenario = motion.scenario(scenario)
        self.packed = pack(resolve(scenario))
        self.model = Model(scenario, library=self.packed.library)
        d = self.packed.plant.disturbance
        amplitude = every_arm(motion.amplitude, self.model.n_joints_per_arm)   # each arm's joints alike
        for i in range(len(d.arm_offset)):
            d.arm_offset[i] = 0.0
            d.arm_amplitude[i] = -amplitude[i] if i < len(amplitude) else 0.0
        for i in range(len(d.object_offset)):
            d.object_offset[i] = d.object_amplitude[i] = 0.0
        d.period = motion.period
        self.tau = np.ascontiguousarray(motion.hold, dtype=float)
        self.x0, self.qc0 = _start(scenario, self.packed.library)
        self.closure = self.packed.library.kernel("closure")

    def advance(self, x, qc, t, seconds, step):
        """x, qc advanced in place over [t, t + seconds] by RK4 steps of ``step`` s."""
        lib, plant = _abi.runtime(), self.packed.plant
        remaining = _steps("step", seconds, step)
        while remaining:
            count = min(remaining, _abi.MAX_SUBSTEPS)
            plant.substeps = count
            status = lib.pycoop_plant_advance(ctypes.byref(plant), t, count * step, _abi.as_pointer(self.tau),
                                              _abi.as_pointer(x), _abi.as_pointer(qc))
            if status:
                raise RuntimeError(f"work–precision: pycoop_plant_advance at t = {t:g} s: "
                                   f"{_abi.status_message(status)}")
            t, remaining = t + count * step, remaining - count

    def residual(self, x, qc):
        """(|closure residual| (n_task), health, arm b's joints, |carried residual| (n_task)) at x:
        after arm b's Newton correction from qc (planar: its closed form), and at the arm-b joints
        qc the plant carried (RK4 integrates them with the state: its closure invariant)."""
        lib, model = _abi.runtime(), self.model
        probe, residual, it = qc.copy(), np.zeros(model.n_task), ctypes.c_int()
        status = lib.pycoop_closure_solve(model.library.table, _abi.as_pointer(model.kin), _abi.as_pointer(x),
                                          _abi.as_pointer(probe), _abi.as_pointer(residual), ctypes.byref(it))
        if status:
            raise RuntimeError(f"work–precision: pycoop_closure_solve: {_abi.status_message(status)}")
        health = self.closure(x[:model.n], probe, model.kin)["health"]
        carried = np.abs(self.closure(x[:model.n], qc, model.kin)["residual"])
        return np.abs(residual), float(np.min(health)), probe, carried


def _split(residual_abs):
    """(position part, rotation part) of closure residuals (…, n_task): planar (x, y | φ),
    spatial (3 | 3)."""
    rotation = 1 if residual_abs.shape[-1] == 3 else 3
    return residual_abs[..., :-rotation], residual_abs[..., -rotation:]


def plant_run(scenario, motion, step, checkpoint=CHECKPOINT):
    """Our plant along ``motion`` by RK4 steps of ``step`` s, sampled every ``checkpoint`` s.

    Returns a dict: ``t`` (k + 1 checkpoints, s, from 0), ``q_a`` (k + 1, n: arm a's joints),
    ``closure`` (k + 1, n_task: |closure residual| after arm b's Newton correction, m and rad),
    ``carried_closure`` (the same at the arm-b joints the plant carried, uncorrected),
    ``health`` (smallest health measure of the closure kernel over the checkpoints; ``start_health``
    at the start), ``q`` (2n:
    both arms' joints at the end), ``object_position`` (m: spatial 3, planar x, y; at the end).
    """
    plant = _Plant(scenario, motion)
    n, x, qc = plant.model.n, plant.x0.copy(), plant.qc0.copy()
    chunks = _steps("checkpoint", motion.seconds, checkpoint) if motion.seconds > 0 else 0
    _steps("step", checkpoint, step)
    residual, health, closed, carried = plant.residual(x, qc)
    t, q_a, closure, healths, carry = [0.0], [x[:n].copy()], [residual], [health], [carried]
    for k in range(chunks):
        plant.advance(x, qc, k * checkpoint, checkpoint, step)
        residual, health, closed, carried = plant.residual(x, qc)
        t.append((k + 1) * checkpoint)
        q_a.append(x[:n].copy())
        closure.append(residual)
        healths.append(health)
        carry.append(carried)
    state = plant.model.object_state(x[:n], x[n:])
    position = state[0][:2] if plant.model.closure.kernels_close else state[0][0]   # planar (x, y, φ); spatial (p, R)
    return {"t": np.array(t), "q_a": np.array(q_a), "closure": np.array(closure), "carried_closure": np.array(carry),
            "health": float(min(healths)),
            "start_health": float(healths[0]),
            "q": np.concatenate([x[:n], closed]), "object_position": np.array(position, dtype=float)}


def free_fall(scenario, seconds=0.05, substeps=1):
    """Our plant under zero torque from the start for ``seconds`` (RK4, ``substeps`` per period),
    under the scenario's gravity.

    Returns a dict: ``q`` (2n: arm a, arm b), ``object_position`` (m), ``closure_residual``
    (max over the ends of period of |closure residual| after arm b's Newton correction, m or rad:
    at most the Newton tolerance 1e-12), ``carried_closure_residual`` (the same at the arm-b
    joints RK4 carried, never corrected: the plant's closure invariant, kept to RK4's local
    error), ``seconds``.
    """
    h = 1.0 / scenario.sections["control"]["rate"]
    n = _n_joints(scenario)
    run = plant_run(scenario, Motion("free_fall", float(seconds), None, (0.0,) * (2 * n), (0.0,) * n),
                    h / int(substeps), checkpoint=h)
    return {"seconds": float(seconds), "q": run["q"], "object_position": run["object_position"],
            "closure_residual": float(np.max(run["closure"])),
            "carried_closure_residual": float(np.max(run["carried_closure"]))}


def weld_settings(name, timestep):
    """(solref, solimp) of the welds named ``name`` (``"default"`` or ``"stiff"``, module doc) at
    MuJoCo's ``timestep`` (s)."""
    if name == "default":
        return tuple(DEFAULT_WELD["solref"]), tuple(DEFAULT_WELD["solimp"])
    if name == "stiff":
        return (2.0 * timestep, 1.0), STIFF_SOLIMP
    raise ValueError(f"weld: expected 'default' or 'stiff', got {name!r}")


def mujoco_model(scenario, motion, integrator, timestep, weld="default"):
    """MuJoCo's model of the scenario's arms and object (:func:`.mujoco_planar.mjcf_from_scenario`)
    under ``motion``'s gravity, with ``integrator`` (one of :data:`MUJOCO_INTEGRATORS`), time step
    ``timestep`` (s) and the welds of :func:`weld_settings`."""
    import mujoco
    try:
        which = getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
    except AttributeError:
        raise ValueError(f"integrator: expected one of {', '.join(MUJOCO_INTEGRATORS)}, got {integrator!r}") from None
    if not timestep > 0:
        raise ValueError(f"timestep: expected a positive number of seconds, got {timestep!r}")
    solref, solimp = weld_settings(weld, timestep)
    m = mujoco.MjModel.from_xml_string(mjcf_from_scenario(motion.scenario(scenario)))
    m.opt.integrator, m.opt.timestep = which, float(timestep)
    m.eq_solref[:] = solref
    m.eq_solimp[:] = solimp
    return m


class _MujocoRun:
    """One MuJoCo model along one motion: start state, the per-step control (qfrc_applied)."""

    def __init__(self, m, motion):
        import mujoco
        self.m, self.motion = m, motion
        self.d = mujoco.MjData(m)
        reset_start(m, self.d)
        self.spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self.s0 = np.zeros(mujoco.mj_stateSize(m, self.spec))
        mujoco.mj_getState(m, self.d, self.s0, self.spec)
        n = len(motion.amplitude)
        joint = lambda arm, k: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{arm}_q{k + 1}")
        dofs = [int(m.jnt_dofadr[joint(arm, k)]) for arm in ARM_NAMES for k in range(n)]
        self.qpos_a = [int(m.jnt_qposadr[joint(ARM_NAMES[0], k)]) for k in range(n)]
        self.nstep = _steps("timestep", motion.seconds, m.opt.timestep)
        h = m.opt.timestep
        self.control = np.zeros((1, self.nstep, m.nv))
        self.control[0][:, dofs] = motion.torque((np.arange(self.nstep) + 0.5) * h)
        self.state = np.zeros((1, self.nstep, self.s0.size))

    def rollout(self):
        """The whole run (mj_step in C++), states after every step into ``self.state``."""
        import mujoco
        from mujoco import rollout
        rollout.rollout(self.m, self.d, self.s0[None], self.control, control_spec=mujoco.mjtState.mjSTATE_QFRC_APPLIED,
                        nstep=self.nstep, state=self.state)

    def fall(self):
        """The whole run under zero control: ``mj_step(m, d, nstep)`` from the start."""
        import mujoco
        mujoco.mj_setState(self.m, self.d, self.s0, self.spec)
        self.d.qfrc_applied[:] = 0.0
        mujoco.mj_step(self.m, self.d, nstep=self.nstep)

    def timed(self):
        """The run that is timed: :meth:`fall` for a motion without torque, else :meth:`rollout`."""
        return self.fall if not any(self.motion.hold) and not any(self.motion.amplitude) else self.rollout


def mujoco_run(m, motion, checkpoint=CHECKPOINT):
    """MuJoCo along ``motion`` (from the keyframe ``start``), sampled every ``checkpoint`` s.

    Returns a dict: ``t`` (k + 1, s), ``q_a`` (k + 1, n: arm a's joints), ``weld`` (k + 1, 2: the
    larger of the two welds' violations, distance m and angle rad, :func:`pycoop.mjcf.weld_violation`).
    """
    import mujoco
    run = _MujocoRun(m, motion)
    run.rollout()
    stride = _steps("checkpoint", checkpoint, m.opt.timestep)
    states = [run.s0] + list(run.state[0][stride - 1::stride])
    d = mujoco.MjData(m)
    q_a, weld = [], []
    for s in states:
        mujoco.mj_setState(m, d, s, run.spec)
        v = weld_violation(m, d).values()
        q_a.append(d.qpos[run.qpos_a].copy())
        weld.append((max(x[0] for x in v), max(x[1] for x in v)))
    return {"t": checkpoint * np.arange(len(states)), "q_a": np.array(q_a), "weld": np.array(weld)}


def _timed(fn):
    start = time.perf_counter_ns()
    fn()
    return (time.perf_counter_ns() - start) * 1e-9


def plant_cost(scenario, motion, step):
    """A callable that runs our plant along the whole motion once from its start (the figure timed:
    ``pycoop_plant_advance`` calls of up to 1000 RK4 steps)."""
    plant = _Plant(scenario, motion)

    def run():
        x, qc = plant.x0.copy(), plant.qc0.copy()
        plant.advance(x, qc, 0.0, motion.seconds, step)
    return run


def mujoco_cost(m, motion):
    """A callable that runs MuJoCo along the whole motion once from its start (``mj_step(nstep)``
    for free fall, the rollout for a torque profile)."""
    return _MujocoRun(m, motion).timed()


def _row(model_kind, motion, method, integrator, dt, weld, joint_error, closure_m, closure_rad, extra=None):
    row = {"model": model_kind, "motion": motion.name, "method": method, "integrator": integrator, "dt_s": float(dt),
           "weld": weld, "joint_error_rad": float(joint_error), "closure_error_m": float(closure_m),
           "closure_error_rad": float(closure_rad), "cost_s_per_s": None}
    row.update(extra or {})
    return row


def work_precision(scenario, repeats=7, motions_=None, our_steps=OUR_STEPS, mujoco_steps=MUJOCO_STEPS,
                   integrators=MUJOCO_INTEGRATORS, welds=("default", "stiff"), checkpoint=CHECKPOINT,
                   reference_step=REFERENCE_STEP, mujoco=True):
    """The work–precision table of one scenario (a JSON-ready dict; module doc).

    Parameters
    ----------
    scenario : Scenario or str
        Planar (e.g. ``"seed"``) or spatial.
    repeats : int
        Timed runs per row (the median is taken; rows interleaved repeat by repeat).
    motions_ : dict of Motion, optional
        Default :func:`motions`.
    our_steps, mujoco_steps : sequence of float
        Our RK4 steps and MuJoCo's time steps, s (each dividing ``checkpoint``).
    integrators, welds : sequence of str
        MuJoCo's integrators and weld settings.
    checkpoint : float
        Error sampling interval, s.
    reference_step : float
        The reference's RK4 step, s.
    mujoco : bool
        Include MuJoCo's rows (needs ``mujoco``).

    Returns
    -------
    dict
        ``rows`` (one per motion × method × step × weld: ``model``, ``motion``, ``method``,
        ``integrator``, ``dt_s``, ``weld``, ``joint_error_rad``, ``closure_error_m``,
        ``closure_error_rad``, ``cost_s_per_s``; MuJoCo's also ``solref``, ``solimp``), ``motions``
        (per motion: seconds, gravity, hold, amplitude, period, ``min_health`` along the reference and
        ``start_health`` at its start,
        ``reference_halving_rad``, ``joint_travel_rad``: the reference's largest |q_a − q_a(0)|),
        ``reference``, ``timing``, ``checkpoint_s``, ``repeats``, ``mujoco_version``.
    """
    scenario = load_scenario(scenario)
    repeats = int(repeats)
    if repeats < 1:
        raise ValueError(f"repeats: expected a positive integer, got {repeats}")
    motions_ = motions(scenario) if motions_ is None else motions_
    kind = scenario.kind
    out = {"scenario": scenario.name, "model": kind, "checkpoint_s": float(checkpoint), "repeats": repeats,
           "reference": f"our plant, RK4 at {reference_step * 1e3:g} ms (checked against half that step)",
           "timing": "wall time per simulated second, median over repeats, rows interleaved; ours: "
                     "pycoop_plant_advance, up to 1000 RK4 steps a call; MuJoCo: mj_step(nstep) (free fall), "
                     "mujoco.rollout with qfrc_applied per step (torque profile)",
           "motions": {}, "rows": []}
    costs = []
    for motion in motions_.values():
        ref = plant_run(scenario, motion, reference_step, checkpoint)
        half = plant_run(scenario, motion, reference_step / 2, checkpoint)
        out["motions"][motion.name] = {
            "seconds": motion.seconds, "gravity": None if motion.gravity is None else list(motion.gravity),
            "hold": list(motion.hold), "amplitude": list(motion.amplitude), "period": motion.period,
            "min_health": ref["health"], "start_health": ref["start_health"],
            "reference_halving_rad": float(np.max(np.abs(half["q_a"] - ref["q_a"]))),
            "joint_travel_rad": float(np.max(np.abs(ref["q_a"] - ref["q_a"][0])))}
        for dt in our_steps:
            run = plant_run(scenario, motion, dt, checkpoint)
            position, rotation = _split(np.maximum(run["closure"], run["carried_closure"]))
            out["rows"].append(_row(kind, motion, "pycoop RK4", "RK4", dt, "rigid",
                                    np.max(np.abs(run["q_a"] - ref["q_a"])), np.max(position), np.max(rotation)))
            costs.append(plant_cost(scenario, motion, dt))
        if mujoco:
            import mujoco as mj
            out["mujoco_version"] = mj.__version__
            for integrator in integrators:
                for dt in mujoco_steps:
                    for weld in welds:
                        m = mujoco_model(scenario, motion, integrator, dt, weld)
                        run = mujoco_run(m, motion, checkpoint)
                        solref, solimp = weld_settings(weld, dt)
                        out["rows"].append(_row(kind, motion, f"MuJoCo {integrator}", integrator, dt, weld,
                                                np.max(np.abs(run["q_a"] - ref["q_a"])), np.max(run["weld"][:, 0]),
                                                np.max(run["weld"][:, 1]),
                                                {"solref": list(solref), "solimp": list(solimp)}))
                        costs.append(mujoco_cost(m, motion))
    samples = [[] for _ in costs]
    for fn in costs:  # warm up
        fn()
    for _ in range(repeats):
        for i, fn in enumerate(costs):
            samples[i].append(_timed(fn))
    for row, s in zip(out["rows"], samples):
        row["cost_s_per_s"] = float(statistics.median(s)) / out["motions"][row["motion"]]["seconds"]
    return out


def bench_section(repeats=7, spatial=True, mujoco=True):
    """The ``work_precision`` key of ``pycoop bench --json``: :func:`work_precision` of the seed
    (``"planar"``) and, with ``spatial``, of the two UR5s of :func:`.scenarios.spatial_scenario`
    (``"spatial"``; its model must be in the cache or CasADi installed), their rows together
    under ``"rows"`` (each naming its ``model``)."""
    parts = {"planar": work_precision(PLANAR, repeats, mujoco=mujoco)}
    if spatial:
        parts["spatial"] = work_precision(spatial_scenario(), repeats, mujoco=mujoco)
    rows = [row for part in parts.values() for row in part.pop("rows")]
    return {"rows": rows, **parts}
