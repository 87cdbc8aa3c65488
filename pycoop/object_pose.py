"""The object's pose along a spatial run, and its error against the desired pose.

The pose at arm a's joints q is the ``object_state`` kernel's (position of the COM, rotation,
world axes); the desired pose is the same kernel at the run's q_d, which the controller's inverse
kinematics made from the desired path, so both come from one set of kinematics.
"""
import numpy as np

from .model import object_state

__all__ = ["object_poses", "rotation_angle", "pose_errors"]


def object_poses(model, data, q):
    """(positions (k, 3), m; rotations (k, 3, 3)) of the object at arm a's joints ``q`` (k × n)."""
    zeros = np.zeros(model.n)
    out = [object_state(model, data, qi, zeros)[0] for qi in q]
    return np.array([p for p, _ in out]), np.array([r for _, r in out])


def rotation_angle(rotation):
    """The angle (rad) of a rotation matrix, by atan2 of its axis part and its trace (exact for
    small angles, where acos of the trace loses half the digits)."""
    r = np.asarray(rotation)
    axis = 0.5 * np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    return float(np.arctan2(np.linalg.norm(axis), 0.5 * (np.trace(r) - 1.0)))


def pose_errors(model, data, q, q_d):
    """(position error (k,), m; orientation error (k,), rad) of the object at ``q`` against the
    object at ``q_d`` (arm a's joints, k × n each)."""
    p, r = object_poses(model, data, q)
    pd, rd = object_poses(model, data, q_d)
    return (np.linalg.norm(p - pd, axis=1),
            np.array([rotation_angle(a.T @ b) for a, b in zip(rd, r)]))
