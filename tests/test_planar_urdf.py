"""The planar seed arms written as URDF (tests/planar_urdf.py) give the planar formulas' numbers.

Expected values: pycoop/benchmarks/independent_dynamics.py (numpy, first principles: planar RNEA, Jacobian-sum
mass matrix, analytic Jacobian) for the seed's arms a and b (pycoop/scenarios/seed.toml) at
random joint angles; the URDF side is Pinocchio (reference_spatial.ArmModel). Gravity in the
plane, [0, −9.81] m/s², so that G is not zero (the seed itself is horizontal).
"""
import xml.etree.ElementTree as ET

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from pycoop.benchmarks import independent_dynamics as planar  # noqa: E402
from planar_urdf import planar_arm_urdf, planar_base_pose, seed_links, write_planar_arm_urdf  # noqa: E402
from reference_spatial import ArmModel  # noqa: E402

G2 = np.array([0.0, -9.81])
PLANE = [0, 1, 5]  # rows (vx, vy, ωz) of a spatial twist


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def test_seed_links_are_the_scenarios():
    links, base = seed_links(0)
    np.testing.assert_array_equal(links, [[0.4, 1.5, 0.2, 0.02], [0.4, 1.5, 0.2, 0.02], [0.15, 1.0, 0.075, 0.001875]])
    np.testing.assert_array_equal(base, [-0.5, 0.0, 0.0])
    np.testing.assert_array_equal(seed_links(1)[1], [0.5, 0.0, 0.0])


def test_urdf_structure():
    root = ET.fromstring(planar_arm_urdf(seed_links(0)[0]))
    joints = [j for j in root.findall("joint") if j.get("type") == "revolute"]
    assert [j.find("axis").get("xyz") for j in joints] == ["0 0 1"] * 3
    assert [float(j.find("origin").get("xyz").split()[0]) for j in joints] == [0.0, 0.4, 0.4]
    assert root.find(".//mesh") is None
    with pytest.raises(ValueError, match="rows \\[length, mass, com, inertia\\]"):
        planar_arm_urdf([[0.4, 1.5, 0.2]])


@pytest.mark.parametrize("arm", [0, 1])
def test_urdf_arm_equals_planar_formulas(arm, tmp_path):
    links, base = seed_links(arm)
    path = write_planar_arm_urdf(tmp_path / f"planar_{arm}.urdf", links)
    model = ArmModel(path, "base_link", "tool0", planar_base_pose(base), [G2[0], G2[1], 0.0], tag="ab"[arm])
    rng = np.random.default_rng(3 + arm)
    for _ in range(10):
        q, dq = rng.uniform(-np.pi, np.pi, 3), rng.normal(0, 1.0, 3)
        ref = planar.arm_terms(q, dq, base, links, G2)
        t = model.terms(q, dq)
        pose = t["pose"]
        # forward kinematics: (x, y) and the angle of the tool x-axis; the frame stays in the plane
        angle = np.arctan2(pose.rotation[1, 0], pose.rotation[0, 0])
        np.testing.assert_allclose(pose.translation[:2], ref.ee[:2], atol=1e-14)
        assert abs(planar.wrap_angle(angle - ref.ee[2])) < 1e-14
        assert abs(pose.translation[2]) < 1e-15 and abs(pose.rotation[2, 2] - 1.0) < 1e-15
        assert rel(t["M"], ref.M) < 1e-13
        assert rel(t["G"], ref.G) < 1e-13
        assert rel(t["h"] - t["G"], ref.c) < 1e-12
        assert rel(t["J"][PLANE], ref.J) < 1e-13
        assert np.abs(t["J"][[2, 3, 4]]).max() < 1e-15
        assert rel(t["Jdot_dq"][PLANE], ref.Jdot_dq) < 1e-12
