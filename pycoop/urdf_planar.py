"""Planar arms written as URDF: three revolute joints about z, mapped onto the planar model.

A planar scenario (``[world] gravity`` of 2 numbers) may name each arm's URDF chain instead of
its ``[[arms.links]]``: ``urdf``, ``base_link``, ``tip_link`` (defaults ``base_link``, ``tool0``),
``base = [x, y, θ]`` (the pose of base_link in the plane), ``grasp = [x, y, angle]`` and
``elbow``. The chain must be what docs/conventions.md's planar arm is: three revolute joints about +z;
joint k+1 (and the tip frame) at ``(l_k, 0, 0)`` in link k's frame, without rotation; each link's
centre of mass on its x-axis (any height z). Then link k has length l_k, mass m_k, ``com`` = c_x
and ``inertia`` = I_zz about the centre of mass, and the scenario is the planar model's, so its
numbers are the planar model's (``tests/test_urdf_planar.py``). Joint 1's own origin (a
translation and a turn about z) is composed into ``base``. Anything else is refused naming the
file, the joint or link and what was expected.
"""
import math

import numpy as np

from .errors import ScenarioError
from .urdf import read_chain

__all__ = ["planar_links", "PLANAR_JOINTS"]

PLANAR_JOINTS = 3
_TOL = 1e-12


def _fail(chain, where, what):
    raise ScenarioError(f"{where}: URDF {chain.urdf}: {what}; a planar arm (gravity with 2 numbers) needs three "
                        "revolute joints about +z, each joint and the tip at (length, 0, 0) of the previous link, "
                        "unrotated, with the centres of mass on the links' x-axes")


def _is_identity(rotation):
    return np.max(np.abs(np.asarray(rotation) - np.eye(3))) <= _TOL


def planar_links(path, base_link, tip_link, base, where):
    """(links, base): the planar ``Link`` values of a URDF chain and the arm's planar base pose
    with joint 1's origin composed in.

    Parameters
    ----------
    path : str or Path
        The URDF file.
    base_link, tip_link : str
    base : sequence of 3 float
        Pose of base_link in the plane: x, y (m), θ (rad).
    where : str
        The scenario context for messages.

    Returns
    -------
    list of dict
        Per link ``length`` (m), ``mass`` (kg), ``com`` (m), ``inertia`` (kg m², about the COM).
    tuple
        The base pose of joint 1 (x, y, θ).
    """
    chain = read_chain(path, base_link, tip_link, where, moving_joints=PLANAR_JOINTS)
    joints = chain.joints
    for joint in joints:
        if joint.type != "revolute" or np.max(np.abs(np.asarray(joint.axis) - [0.0, 0.0, 1.0])) > _TOL:
            _fail(chain, where, f"joint {joint.name!r} is {joint.type} about {[float(v) for v in joint.axis]}")
    first = np.asarray(joints[0].origin)
    r = first[:3, :3]
    if abs(first[2, 3]) > _TOL or np.max(np.abs(r[2, :2])) > _TOL or np.max(np.abs(r[:2, 2])) > _TOL or \
            abs(r[2, 2] - 1.0) > _TOL:
        _fail(chain, where, f"joint {joints[0].name!r}'s origin is not a turn about z in the plane of base_link")
    yaw = math.atan2(r[1, 0], r[0, 0])
    c, s = math.cos(base[2]), math.sin(base[2])
    pose = (base[0] + c * first[0, 3] - s * first[1, 3], base[1] + s * first[0, 3] + c * first[1, 3], base[2] + yaw)
    frames = [np.asarray(j.origin) for j in joints[1:]] + [np.asarray(chain.tip)]
    names = [j.name for j in joints[1:]] + [f"tip_link {tip_link!r}"]
    links = []
    for k, (frame, name, link) in enumerate(zip(frames, names, chain.links)):
        if not _is_identity(frame[:3, :3]) or abs(frame[1, 3]) > _TOL or abs(frame[2, 3]) > _TOL or frame[0, 3] <= 0:
            _fail(chain, where, f"{name} is not at (length > 0, 0, 0) unrotated in link {link.name!r}")
        com = np.asarray(link.com)
        if abs(com[1]) > _TOL:
            _fail(chain, where, f"link {link.name!r}'s centre of mass is off its x-axis (y = {com[1]:.6g} m)")
        # Izz about the link origin, moved to the centre of mass (parallel axes)
        izz = float(np.asarray(link.inertia)[2, 2]) - float(link.mass) * float(com[0] ** 2 + com[1] ** 2)
        links.append({"length": float(frame[0, 3]), "mass": float(link.mass), "com": float(com[0]), "inertia": izz})
    return links, pose
