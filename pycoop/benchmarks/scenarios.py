"""What ``pycoop bench`` measures: its two mechanisms, their start states and the kernels' inputs.

- planar: the built-in ``seed`` as it is;
- spatial: the built-in ``dual-ur5``'s arms and box (``pycoop/scenarios/dual-ur5.toml``, the one
  source of that geometry) under the bench's own loop (:data:`SPATIAL_LOOP`): every experiment
  key at its spatial default except gains fixed by hand rather than derived ("auto"), so that the
  bench runs the same loop whatever the derivation does (1 kHz, a 10 N squeeze, the box's mass
  estimated from 5 kg).
"""
import numpy as np

from .._pack import start_pose
from ..model import Model
from ..scenario import EXPERIMENT, load_scenario

__all__ = ["PLANAR", "SPATIAL", "SPATIAL_LOOP", "spatial_scenario", "planar_start", "planar_inputs",
           "spatial_inputs"]

#: the built-in scenarios measured
PLANAR, SPATIAL = "seed", "dual-ur5"

#: the spatial bench's loop: these keys, every other experiment key at its default
SPATIAL_LOOP = {"control.gamma": 20.0, "control.lambda_p": 10.0, "control.boundary_layer": 0.05,
                "control.adaptation_gain": 100.0, "control.kp": 0.5, "control.ki": 20.0,
                "desired_force.offset": [10.0, 0.0, 0.0, 0.0, 0.0, 0.0], "estimates.object_mass": 5.0}


def spatial_scenario():
    """The built-in dual-ur5 with the loop of :data:`SPATIAL_LOOP` (a validated Scenario)."""
    builtin = load_scenario(SPATIAL)
    defaults = {f"{section}.{key}": spec["default"] for section in EXPERIMENT
                for key, spec in builtin.schema[section].items()}
    return builtin.with_overrides({**defaults, **SPATIAL_LOOP})


def planar_start(scenario):
    """(q_a, q_b, object pose) of a planar scenario's start: arm a on the trajectory's first
    point, arm b closing the chain, the object at ``start_pose``."""
    scenario = load_scenario(scenario)
    model = Model(scenario)
    pose = np.asarray(start_pose(scenario), dtype=float)
    q_a = model.desired(pose, np.zeros(3), np.zeros(3))[0]
    q_b = model.dependent(q_a)
    return np.asarray(q_a, float), np.asarray(q_b, float), pose


def planar_inputs(model):
    """Inputs of every generated function of the planar ``model``, by input name: arm a on the
    object pose (0, 0.5, 0), rates (0.1, −0.2, 0.3) rad/s, accelerations and torques drawn once
    (seed 0), e_v ~0.01 rad/s."""
    q = model.desired([0.0, 0.5, 0.0], np.zeros(3), np.zeros(3))[0]
    dq = np.array([0.1, -0.2, 0.3])
    rng = np.random.default_rng(0)
    return {"q": q, "dq": dq, "dqr": dq + 0.01, "ddqr": rng.normal(size=3), "kin": model.kin,
            "theta": model.theta(), "tau": rng.normal(size=6), "d_t": np.zeros(6), "d_o": np.zeros(3),
            "xo": np.array([0.0, 0.5, 0.0]), "dxo": np.array([0.1, 0.0, 0.0]), "ddxo": np.zeros(3),
            "qc": np.zeros(3), "qguess": np.zeros(3), "e_v": np.array([0.01, -0.02, 0.005])}


def spatial_inputs(model, packed, t=0.1):
    """Inputs of every generated function of a spatial ``model`` at its scenario's start, by input
    name: q (arm a's start), qc (closed), rates and accelerations drawn once (seed 0, ~0.3 rad/s;
    e_v = q̇_r − q̇), torques ~1 N m, the object's pose and twist there, the path kernel's
    parameters (from ``packed``, the scenario's packed structs) and ``t`` (s)."""
    rng = np.random.default_rng(0)
    n, nt = model.n_coordinates, model.n_task
    q = np.array(model.scenario.arms[0].start, dtype=float)
    qc = model.dependent(q)
    dq = rng.normal(0.0, 0.3, n)
    (position, rotation), twist = model.object_state(q, dq)
    return {"q": q, "qc": qc, "dq": dq, "dqr": dq + 0.01, "ddqr": rng.normal(size=n), "kin": model.kin,
            "theta": model.theta(), "tau": rng.normal(size=model.n_joints), "d_t": np.zeros(model.n_joints),
            "d_o": np.zeros(nt),
            "position": position, "rotation": rotation, "twist": twist, "dtwist": np.zeros(nt), "qguess": q,
            "t": np.array([t]), "path": np.array(packed.controller.reference.path[:model.library.manifest["n_path"]]),
            "e_v": np.full(n, 0.01)}
