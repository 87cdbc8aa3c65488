"""Test geometry: the built-in dual-ur5's two UR5s facing each other carrying a box.

The numbers are those of ``pycoop/scenarios/dual-ur5.toml`` (read through ``pycoop.load_scenario``;
that file is their one source): arm a's base_link at (−0.6, 0, 0), arm b's at (0.6, 0, 0) turned
by π about z, so the arms face each other along the world x-axis. The box (0.3 × 0.2 × 0.15 m,
4 kg) is gripped at the centres of its two end faces, x = ∓0.15 m in the object frame, each tool0
z-axis pointing into the box. Its inertia is a solid box's (m/12 (b² + c²), …) with its principal
axes turned by rpy (0.3, −0.2, 0.5) from the object axes, rounded to 1e-4 kg m², so every entry of
the tensor is non-zero and a test exercises the full tensor.

Nominal object pose [0.02, 0.05, 0.30, 0.10, −0.05, 0.15] (m, rad), where the file's arm starts
hold the box (to the 1e-4 rad they are written with): a little off the symmetric pose, so that arm
b's joints differ from arm a's. There both arms are far from singular: σ_min(J) = 0.237 (a) and
0.221 (b), |sin q3| ≥ 0.79 (elbow), |sin q5| ≥ 0.76 (wrist).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

import pycoop

__all__ = [
    "ROOT", "PYCOOP_UR5", "example_robot_data_ur5", "GRAVITY", "BASE_A", "BASE_B", "GRASP_A",
    "GRASP_B", "OBJECT_MASS", "OBJECT_INERTIA", "OBJECT_POSE", "START_A", "START_B",
    "make_reference", "nominal",
]

ROOT = Path(__file__).resolve().parents[1]
PYCOOP_UR5 = ROOT / "pycoop" / "robots" / "ur5.urdf"

_BUILTIN = pycoop.load_scenario("dual-ur5")
GRAVITY = np.array(_BUILTIN.gravity, dtype=float)
BASE_A, BASE_B = (np.array(arm.base, dtype=float) for arm in _BUILTIN.arms)
GRASP_A, GRASP_B = (np.array(arm.grasp, dtype=float) for arm in _BUILTIN.arms)
OBJECT_MASS = float(_BUILTIN.object_mass)
OBJECT_INERTIA = np.array(_BUILTIN.object_inertia, dtype=float)
OBJECT_POSE = np.array([0.02, 0.05, 0.30, 0.10, -0.05, 0.15])
#: seeds of the inverse kinematics of arm a and of the closure of arm b (the branch), rough enough
#: to serve the other arms the tests put in the UR5's place (UR10)
START_A = np.array([-0.3, -1.35, 2.2, -4.0, -1.27, 1.57])
START_B = np.array([-0.3, -1.35, 2.2, -4.0, -1.27, 1.57])


def example_robot_data_ur5():
    """Path of example-robot-data's ur5_robot.urdf (the PyPI package ships data only, no module).

    Raises FileNotFoundError when the package is not installed.
    """
    from arm_pairs import robots_folder
    path = robots_folder() / "ur_description" / "urdf" / "ur5_robot.urdf"
    if not path.is_file():
        raise FileNotFoundError(f"example-robot-data is installed but {path} is missing")
    return path


def make_reference(urdf=None):
    """SpatialReference of the two UR5s and the box (``urdf`` default: example-robot-data's UR5)."""
    from reference_spatial import SpatialReference

    urdf = example_robot_data_ur5() if urdf is None else urdf
    return SpatialReference(urdf, urdf, "base_link", "tool0", BASE_A, BASE_B, GRASP_A, GRASP_B,
                            OBJECT_MASS, OBJECT_INERTIA, GRAVITY)


def nominal(ref):
    """Nominal closed configuration (q_a0, q_b0): arm a by IK to OBJECT_POSE, arm b by the closure."""
    from reference_spatial import pose_se3

    target = pose_se3(OBJECT_POSE) * ref.grasp[0]
    q_a0 = ref.arms[0].inverse_kinematics(target, START_A)
    return q_a0, ref.close(q_a0, START_B)
