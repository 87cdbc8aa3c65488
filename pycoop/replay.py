"""What a replay of a run draws, frame by frame: a run folder read back and turned into world geometry.

A run folder (``pycoop simulate … --out DIR``) holds ``trajectory.npz``, ``summary.json`` and
``scenario.toml`` (the scenario as run). :func:`load_run` reads them; :func:`scene_frames`
computes, at evenly spread instants, everything the viewer (:mod:`pycoop.viewer`) shows, from the
run's own model: the arms' joint origins (the ``frames`` kernel of a spatial model; a planar arm's
links from its lengths and relative angles, in the plane z = 0), the object's actual and desired
pose (``object_state`` at q and q_d), the grasp points, the wrench each arm applies at its grasp
(``forward_dynamics`` at the recorded state and torque, world axes), the internal wrench measured
and desired (recorded in the object frame, turned into world axes), each arm's joint errors and the
force errors. Nothing here needs a browser library; the module loads numpy and the model only.
"""
import json
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from .animation import box_geometry, sample_indices
from .defaults import with_starts
from .mechanisms import force_channels
from .model import Model
from .scenario import load_scenario
from .urdf import pose_matrix

__all__ = ["Run", "Frames", "load_run", "scene_frames", "REQUIRED_FILES", "PLOT_SAMPLES"]

#: The files :func:`load_run` reads from a run folder.
REQUIRED_FILES = ("trajectory.npz", "summary.json", "scenario.toml")
#: Samples of each plotted curve (spread evenly over the run).
PLOT_SAMPLES = 600
_ARRAYS = ("t", "q", "dq", "q_d", "e_p", "f", "f_d", "tau")


@dataclass(frozen=True)
class Run:
    """A run folder read back: its ``folder``, ``scenario`` (from scenario.toml), ``name`` (the
    scenario's name in summary.json), the ``summary`` dict and ``data`` (trajectory.npz's arrays)."""

    folder: Path
    scenario: object
    name: str
    summary: dict
    data: dict


@dataclass(frozen=True)
class Frames:
    """World geometry of a run at ``t`` (k,, s); lengths in m, wrenches in N and N m, world axes.

    ``joints`` (arms, k, n): each arm's joints (rad); ``points`` (arms, k, m, 3): each arm's base,
    joint origins and tip; ``position``/``rotation`` (k, 3)/(k, 3, 3): the object's COM and axes,
    ``desired_position``/``desired_rotation`` the same at q_d; ``grasps`` (arms, k, 3): the grasp
    points; ``wrenches`` (arms, k, 6): (force, moment) each arm applies to the object there;
    ``internal``/``internal_desired`` (k, 6): the internal wrench f and f_d in world axes (at the
    COM; with more than two arms arm b's channel f_b, docs/redundancy.md); ``bases`` (arms, 4,
    4): each arm's base pose; ``gravity`` (3,), m/s²; ``box``: (centre
    (3,), axes (3×3, columns), half-extents (3,)) in the object frame; ``path_t``, ``actual_path``,
    ``desired_path``: the COM's paths at :data:`PLOT_SAMPLES` instants; ``joint_errors`` (arms,
    samples, n), rad: q_d − q of each arm (arm b's q_d from the closure at arm a's q_d);
    ``force_errors`` (samples, channels): f_d − f, with ``force_labels`` naming channel and unit.
    """

    name: str
    kind: str
    t: np.ndarray
    joints: np.ndarray
    points: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    desired_position: np.ndarray
    desired_rotation: np.ndarray
    grasps: np.ndarray
    wrenches: np.ndarray
    internal: np.ndarray
    internal_desired: np.ndarray
    bases: np.ndarray
    gravity: np.ndarray
    box: tuple
    path_t: np.ndarray
    actual_path: np.ndarray
    desired_path: np.ndarray
    joint_errors: np.ndarray
    force_errors: np.ndarray
    force_labels: tuple


def load_run(folder, scenario=None):
    """Read the run folder ``folder``; ``scenario`` (a path or built-in name) replaces its
    scenario.toml (for a folder without one).

    Raises
    ------
    ValueError
        Naming the folder and the file when a file is missing, unreadable or does not fit the
        scenario (arrays of the wrong width, no samples).
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"RUN_DIR {str(folder)!r}: not a folder; expected the --out folder of pycoop simulate")
    needed = REQUIRED_FILES if scenario is None else REQUIRED_FILES[:2]
    missing = [name for name in needed if not (folder / name).is_file()]
    if missing:
        hint = (" (pycoop simulate writes it; pass --scenario SCENARIO for a folder without it)"
                if "scenario.toml" in missing else "")
        raise ValueError(f"RUN_DIR {str(folder)!r}: no {', '.join(missing)}{hint}; expected the --out folder "
                         "of pycoop simulate")
    try:
        with np.load(folder / "trajectory.npz") as npz:
            data = {key: np.asarray(npz[key], dtype=float) for key in _ARRAYS}
    except KeyError as exc:
        raise ValueError(f"{folder / 'trajectory.npz'}: no array {exc}; expected {', '.join(_ARRAYS)}") from None
    except (OSError, ValueError) as exc:
        raise ValueError(f"{folder / 'trajectory.npz'}: not a readable trajectory ({exc})") from None
    try:
        summary = json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError) as exc:
        raise ValueError(f"{folder / 'summary.json'}: not readable JSON ({exc})") from None
    scenario = with_starts(load_scenario(folder / "scenario.toml" if scenario is None else scenario))
    name = summary.get("scenario") if isinstance(summary, dict) else None
    run = Run(folder, scenario, str(name or scenario.name), summary if isinstance(summary, dict) else {}, data)
    _check_shapes(run)
    return run


def _check_shapes(run):
    n, n_t = run.scenario.mechanism.sizes(run.scenario)
    k = run.data["t"].shape[0] if run.data["t"].ndim == 1 else -1
    where = run.folder / "trajectory.npz"
    if k < 1:
        raise ValueError(f"{where}: t has shape {run.data['t'].shape}; expected at least one sample")
    widths = {"q": n_t, "dq": n, "q_d": n, "e_p": n, "tau": n_t}
    for key, width in widths.items():
        if run.data[key].shape != (k, width):
            raise ValueError(f"{where}: {key} has shape {run.data[key].shape}; expected ({k}, {width}) for the "
                             f"scenario's two arms of {n} joints (is scenario.toml this run's?)")


def _poses(model, q):
    """(positions (k, 3), rotations (k, 3, 3)) of the object at arm a's joints q (k × n)."""
    return model.mechanism.object_poses_3d(model.object_state(q, np.zeros_like(q))[0])


def _wrench_world(rotation, wrench):
    """A (k, channels) wrench in the object frame as (k, 6) world (force, moment); planar (fx, fy, mz)."""
    if wrench.shape[1] == 3:
        wrench = np.column_stack([wrench[:, :2], np.zeros((len(wrench), 3)), wrench[:, 2]])
    return np.concatenate([np.einsum("kij,kj->ki", rotation, wrench[:, :3]),
                           np.einsum("kij,kj->ki", rotation, wrench[:, 3:])], axis=1)


def _wrap(angles):
    return (angles + np.pi) % (2 * np.pi) - np.pi


def _evenly(t, count):
    return sample_indices(t, count)


def scene_frames(run, frames=200, model=None):
    """The :class:`Frames` of ``run`` (:class:`Run`) at up to ``frames`` instants spread evenly over
    it (first and last included); a diverged run up to its last finite sample."""
    scenario, d = run.scenario, run.data
    model = model or Model(scenario)
    if len(set(model.n_joints_per_arm)) != 1:
        raise ValueError(f"{scenario.source}: the replay draws arms of one joint count; these have "
                         f"{list(model.n_joints_per_arm)} (the animation, pycoop simulate's animation.gif, draws any)")
    count = int(np.argmin(np.all(np.isfinite(d["q"]), axis=1).tolist() + [False]))
    if count < 1:
        raise ValueError(f"{run.folder / 'trajectory.npz'}: q has no finite sample to draw")
    t = d["t"][:count]
    rows = _evenly(t, frames)
    offsets = np.cumsum((0,) + model.n_joints_per_arm)
    per_arm = lambda joints: np.stack([joints[:, offsets[i]:offsets[i + 1]] for i in range(model.n_arms)])
    q, qc = model.split_joints(d["q"][rows])
    position, rotation = _poses(model, q)
    desired_position, desired_rotation = _poses(model, d["q_d"][rows])
    points = model.mechanism.arm_points(scenario, model, q, qc)
    base_poses, gravity, grasp_local = model.mechanism.scene(scenario)
    bases = np.array([pose_matrix(pose) for pose in base_poses])
    grasps = np.stack([position + np.einsum("kij,j->ki", rotation, g) for g in grasp_local])
    rates = d["dq"][rows][:, :model.n_coordinates]
    wrench = model.forward_dynamics_full(q, rates, d["tau"][rows])["F"]   # (k, arms, channels)
    identity = np.broadcast_to(np.eye(3), (len(rows), 3, 3))
    wrenches = np.stack([_wrench_world(identity, wrench[:, i]) for i in range(model.n_arms)])
    box = box_geometry(SimpleNamespace(arms=[SimpleNamespace(grasp=g) for g in grasp_local]))

    dense = _evenly(t, PLOT_SAMPLES)
    actual_path = _poses(model, model.split_joints(d["q"][dense])[0])[0]
    desired_path = _poses(model, d["q_d"][dense])[0]
    # every arm's desired joints: the independent ones, the carried ones closing the chain at them
    desired = model.arm_order(d["q_d"][dense], model.dependent(d["q_d"][dense]))
    errors = per_arm(_wrap(desired - d["q"][dense]))
    errors[0] = d["e_p"][dense][:, :model.n_joints_per_arm[0]]   # arm a's: the run's own q_d − q
    joint_errors = errors
    channels = force_channels(d["f"].shape[1])
    return Frames(
        name=run.name, kind=scenario.kind, t=t[rows], joints=per_arm(d["q"][rows]), points=points,
        position=position, rotation=rotation, desired_position=desired_position,
        desired_rotation=desired_rotation, grasps=grasps, wrenches=wrenches,
        internal=_wrench_world(rotation, d["f"][rows][:, :6]),
        internal_desired=_wrench_world(rotation, d["f_d"][rows][:, :6]),
        bases=bases, gravity=gravity, box=box, path_t=t[dense], actual_path=actual_path,
        desired_path=desired_path, joint_errors=joint_errors, force_errors=d["f_d"][dense] - d["f"][dense],
        force_labels=tuple(f"{ch.title} ({ch.unit})" for ch in channels))
