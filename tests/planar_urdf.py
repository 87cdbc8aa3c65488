"""A planar n-link arm written as URDF: revolute joints about z, links along x.

So that tests can check that a planar mechanism described as URDF gives the planar model's
numbers. The URDF follows docs/conventions.md's planar conventions: joint 1 sits at the base_link origin
(the planar ``base`` is base_link's pose, [x, y, θ] ↔ [x, y, 0, 0, 0, θ]); link k's frame is at
joint k with x along the link; its centre of mass is ``com`` metres along x; ``inertia`` is about
the centre of mass and about z. The end-effector frame ``tool0`` sits at the tip of the last link,
x along it. Units: m, kg, kg m².

The out-of-plane inertia (not seen by planar motion) is that of a thin rod along x:
iyy = izz = inertia, ixx = ``axial_fraction`` · inertia, a valid rigid body (triangle inequality).
"""
from __future__ import annotations

import tomllib
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

__all__ = ["SEED", "seed_links", "planar_base_pose", "planar_arm_urdf", "write_planar_arm_urdf"]

SEED = Path(__file__).resolve().parents[1] / "pycoop" / "scenarios" / "seed.toml"


def seed_links(arm=0, scenario=SEED):
    """Link table (n, 4) of rows [length, mass, com, inertia] and the base [x, y, θ] of one arm.

    Parameters
    ----------
    arm : int, 0 for arm a, 1 for arm b.
    scenario : path of a planar scenario TOML (default: the packaged seed).

    Returns
    -------
    (links (n, 4), base (3,))
    """
    with open(scenario, "rb") as fh:
        data = tomllib.load(fh)
    spec = data["arms"][arm]
    rows = [[lk["length"], lk["mass"], lk["com"], lk["inertia"]] for lk in spec["links"]]
    return np.array(rows, dtype=float), np.array(spec["base"], dtype=float)


def planar_base_pose(base):
    """Spatial pose [x, y, 0, 0, 0, θ] of a planar base [x, y, θ]."""
    x, y, theta = (float(v) for v in base)
    return np.array([x, y, 0.0, 0.0, 0.0, theta])


def _f(v):
    return repr(float(v))


def planar_arm_urdf(links, name="planar_arm", axial_fraction=0.01, limit=2 * np.pi):
    """URDF text of a planar arm.

    Parameters
    ----------
    links : (n, 4) rows [length m, mass kg, com m, inertia kg m²] (inertia about the COM, about z).
    name : robot name.
    axial_fraction : ixx / inertia of each link (out of plane; no effect on planar motion).
    limit : joint limit ±limit [rad] (URDF revolute joints need one; dynamics ignore it).

    Returns
    -------
    str
    """
    links = np.asarray(links, dtype=float)
    if links.ndim != 2 or links.shape[1] != 4 or len(links) < 1:
        raise ValueError(f"links: expected rows [length, mass, com, inertia], got shape {links.shape}")
    if np.any(links[:, 1] <= 0) or np.any(links[:, 3] <= 0):
        raise ValueError("links: every mass and inertia must be positive")
    out = ['<?xml version="1.0" encoding="utf-8"?>',
           "<!-- planar arm written by tests/planar_urdf.py: revolute joints about z, links along x -->",
           f"<robot name={quoteattr(name)}>",
           '  <link name="base_link">',
           '    <inertial><mass value="0.0"/><origin xyz="0 0 0" rpy="0 0 0"/>'
           '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>',
           "  </link>"]
    parent, offset = "base_link", 0.0
    for k, (length, mass, com, inertia) in enumerate(links, start=1):
        out += [f'  <joint name="joint{k}" type="revolute">',
                f'    <parent link="{parent}"/>',
                f'    <child link="link{k}"/>',
                f'    <origin xyz="{_f(offset)} 0 0" rpy="0 0 0"/>',
                '    <axis xyz="0 0 1"/>',
                f'    <limit lower="{_f(-limit)}" upper="{_f(limit)}" effort="100.0" velocity="10.0"/>',
                "  </joint>",
                f'  <link name="link{k}">',
                "    <inertial>",
                f'      <mass value="{_f(mass)}"/>',
                f'      <origin xyz="{_f(com)} 0 0" rpy="0 0 0"/>',
                f'      <inertia ixx="{_f(axial_fraction * inertia)}" ixy="0" ixz="0" iyy="{_f(inertia)}" '
                f'iyz="0" izz="{_f(inertia)}"/>',
                "    </inertial>",
                "  </link>"]
        parent, offset = f"link{k}", length
    out += ['  <joint name="tool0_fixed_joint" type="fixed">',
            f'    <parent link="{parent}"/>',
            '    <child link="tool0"/>',
            f'    <origin xyz="{_f(offset)} 0 0" rpy="0 0 0"/>',
            "  </joint>",
            '  <link name="tool0">',
            '    <inertial><mass value="0.0"/><origin xyz="0 0 0" rpy="0 0 0"/>'
            '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>',
            "  </link>",
            "</robot>", ""]
    return "\n".join(out)


def write_planar_arm_urdf(path, links, **kwargs):
    """Write :func:`planar_arm_urdf` to ``path``; returns the Path."""
    path = Path(path)
    path.write_text(planar_arm_urdf(links, **kwargs), encoding="utf-8")
    return path
