"""pycoop/robots/ur5.urdf: mesh-free, equal to example-robot-data's UR5, and what its comment claims.

References: example-robot-data 6.0.0's robots/ur_description/urdf/ur5_robot.urdf read by Pinocchio
(forward kinematics of tool0, CRBA mass matrix, gravity torques at 50 random q); Universal Robots'
published UR5 DH table (d1 = 0.089159, a2 = −0.425, a3 = −0.39225, d4 = 0.10915, d5 = 0.09465,
d6 = 0.0823 m; α = π/2, 0, 0, π/2, −π/2, 0) for tool0 in the `base` frame; ur_description's
cylinder_inertial macro for the inertia values.

The two files differ only in π/2 (1.57079632679 there, 1.5707963267948966 here), so they agree to
about 1e-11, well inside the 1e-9 asked for.
"""
import xml.etree.ElementTree as ET

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

import dual_ur5  # noqa: E402
from conftest import rel_err  # noqa: E402

UR5 = dual_ur5.PYCOOP_UR5
JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
          "wrist_3_joint"]


rel = rel_err   # max |a − b| / max |b| (tests/conftest.py)


@pytest.fixture(scope="module")
def erd_model():
    try:
        return pin.buildModelFromUrdf(str(dual_ur5.example_robot_data_ur5()))
    except FileNotFoundError as exc:
        pytest.skip(str(exc))


def test_file_is_mesh_free_with_six_revolute_joints_and_tool0():
    root = ET.parse(UR5).getroot()
    assert root.find(".//mesh") is None and root.find(".//visual") is None and root.find(".//collision") is None
    moving = [j for j in root.findall("joint") if j.get("type") != "fixed"]
    assert [j.get("name") for j in moving] == JOINTS
    assert all(j.get("type") == "revolute" for j in moving)
    links = {link.get("name"): link for link in root.findall("link")}
    assert {"base_link", "tool0"} <= set(links)
    for j in moving:
        inertial = links[j.find("child").get("link")].find("inertial")
        assert inertial is not None and float(inertial.find("mass").get("value")) > 0
    model = pin.buildModelFromUrdf(str(UR5))
    assert model.nq == model.nv == 6 and model.existFrame("tool0")
    assert "published DH table" in UR5.read_text() and "ur_description" in UR5.read_text()


def test_loads_in_yourdfpy_without_meshes():
    yourdfpy = pytest.importorskip("yourdfpy")
    urdf = yourdfpy.URDF.load(str(UR5), load_meshes=False, build_scene_graph=False)
    assert [j.name for j in urdf.robot.joints if j.type != "fixed"] == JOINTS


def test_equals_example_robot_data_ur5(erd_model):
    # Expected: example-robot-data's UR5 in Pinocchio, same q; 1e-9 norm-wise relative.
    ours = pin.buildModelFromUrdf(str(UR5))
    da, db = ours.createData(), erd_model.createData()
    fa, fb = ours.getFrameId("tool0"), erd_model.getFrameId("tool0")
    rng = np.random.default_rng(5)
    worst = dict(fk=0.0, M=0.0, G=0.0)
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 6)
        pin.framesForwardKinematics(ours, da, q)
        pin.framesForwardKinematics(erd_model, db, q)
        worst["fk"] = max(worst["fk"], rel(da.oMf[fa].homogeneous, db.oMf[fb].homogeneous))
        worst["M"] = max(worst["M"], rel(pin.crba(ours, da, q), pin.crba(erd_model, db, q)))
        worst["G"] = max(worst["G"], rel(pin.computeGeneralizedGravity(ours, da, q),
                                         pin.computeGeneralizedGravity(erd_model, db, q)))
    assert max(worst.values()) < 1e-9, worst


def _dh(theta, d, a, alpha):
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct],
                     [st, ct * ca, -ct * sa, a * st],
                     [0.0, sa, ca, d],
                     [0.0, 0.0, 0.0, 1.0]])


def test_tool0_in_base_frame_is_the_published_dh_kinematics():
    # Expected: Universal Robots' UR5 DH table, standard DH (Rz(θ) Tz(d) Tx(a) Rx(α)), θ_i = q_i,
    # giving tool0 in the controller's `base` frame.
    d = [0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823]
    a = [0.0, -0.425, -0.39225, 0.0, 0.0, 0.0]
    alpha = [np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0]
    model = pin.buildModelFromUrdf(str(UR5))
    data = model.createData()
    base, tool0 = model.getFrameId("base"), model.getFrameId("tool0")
    rng = np.random.default_rng(6)
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 6)
        pin.framesForwardKinematics(model, data, q)
        T = np.eye(4)
        for k in range(6):
            T = T @ _dh(q[k], d[k], a[k], alpha[k])
        np.testing.assert_allclose((data.oMf[base].inverse() * data.oMf[tool0]).homogeneous, T, atol=1e-14)


def test_inertias_are_ur_descriptions_cylinders():
    # Expected: the cylinder_inertial macro, ixx = iyy = 0.0833333 m (3 r² + h²), izz = m r²/2, with
    # the (m, r, h) the file's comment names — including the wrist radius 0.6 m (a tenfold typo
    # upstream, kept so that the file equals example-robot-data's).
    cylinders = {"base_link": (4.0, 0.06, 0.05), "shoulder_link": (3.7, 0.06, 0.15),
                 "upper_arm_link": (8.393, 0.06, 0.56), "forearm_link": (2.275, 0.06, 0.5),
                 "wrist_1_link": (1.219, 0.6, 0.12), "wrist_2_link": (1.219, 0.6, 0.12),
                 "wrist_3_link": (0.1879, 0.6, 0.12)}
    root = ET.parse(UR5).getroot()
    for link in root.findall("link"):
        inertial = link.find("inertial")
        m = float(inertial.find("mass").get("value"))
        if link.get("name") not in cylinders:
            assert m == 0.0, link.get("name")
            continue
        mass, r, h = cylinders[link.get("name")]
        tensor = inertial.find("inertia")
        got = [float(tensor.get(k)) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")]
        side = 0.0833333 * mass * (3 * r * r + h * h)
        np.testing.assert_allclose(got, [side, side, 0.5 * mass * r * r, 0, 0, 0], rtol=1e-9,
                                   err_msg=link.get("name"))
        assert m == mass


def test_closed_chain_of_packaged_ur5s_equals_example_robot_datas(erd_model):
    # Expected: the reference built on example-robot-data's URDF, same states; 1e-9 relative.
    from reference_spatial import random_states

    ref_erd = dual_ur5.make_reference()
    ref_ours = dual_ur5.make_reference(UR5)
    states = random_states(ref_erd, *dual_ur5.nominal(ref_erd), count=20, seed=3, sigma_min=0.1)
    for s in states:
        q_b = ref_ours.close(s.q_a, s.q_b)
        assert np.max(np.abs(q_b - s.q_b)) < 1e-9
        a = ref_ours.forward_dynamics(s.q_a, q_b, s.dq_a, s.tau, s.d_t, s.d_o)
        b = ref_erd.forward_dynamics(s.q_a, s.q_b, s.dq_a, s.tau, s.d_t, s.d_o)
        assert max(rel(x, y) for x, y in zip(a, b)) < 1e-9


# ---- pycoop/robots/panda.urdf ------------------------------------------------------------------

PANDA = UR5.parent / "panda.urdf"
PANDA_FRAMES = ("panda_link8", "panda_hand", "panda_hand_tcp", "panda_leftfinger", "panda_rightfinger")


def test_panda_file_is_mesh_free_with_seven_revolute_joints_and_two_fingers():
    root = ET.parse(PANDA).getroot()
    assert root.find(".//mesh") is None and root.find(".//visual") is None and root.find(".//collision") is None
    moving = [j for j in root.findall("joint") if j.get("type") != "fixed"]
    assert [j.get("name") for j in moving] == [f"panda_joint{k}" for k in range(1, 8)] + [
        "panda_finger_joint1", "panda_finger_joint2"]
    assert [j.get("type") for j in moving] == ["revolute"] * 7 + ["prismatic"] * 2
    assert "franka_description" in PANDA.read_text() and "Apache License 2.0" in PANDA.read_text()


def test_panda_equals_example_robot_datas():
    # Expected: example-robot-data 6.0.0's panda.urdf in Pinocchio (fingers included), same q: the
    # file claims equal kinematics, limits and inertials; 1e-12 relative (the same numbers).
    from arm_pairs import robots_folder
    source = robots_folder() / "panda_description" / "urdf" / "panda.urdf"
    if not source.is_file():
        pytest.skip(f"{source} is missing")
    ours, theirs = pin.buildModelFromUrdf(str(PANDA)), pin.buildModelFromUrdf(str(source))
    assert ours.nq == theirs.nq == 9
    for key in ("lowerPositionLimit", "upperPositionLimit", "velocityLimit", "effortLimit"):
        np.testing.assert_array_equal(getattr(ours, key), getattr(theirs, key))
    for a, b in zip(ours.inertias, theirs.inertias):
        np.testing.assert_array_equal(a.toDynamicParameters(), b.toDynamicParameters())
    da, db = ours.createData(), theirs.createData()
    rng = np.random.default_rng(7)
    for _ in range(20):
        q = pin.randomConfiguration(ours)
        pin.framesForwardKinematics(ours, da, q)
        pin.framesForwardKinematics(theirs, db, q)
        for name in PANDA_FRAMES:
            assert rel(da.oMf[ours.getFrameId(name)].homogeneous,
                       db.oMf[theirs.getFrameId(name)].homogeneous) < 1e-12, name
        assert rel(pin.crba(ours, da, q), pin.crba(theirs, db, q)) < 1e-12
        v = rng.normal(size=9)
        assert rel(pin.rnea(ours, da, q, v, 0 * v), pin.rnea(theirs, db, q, v, 0 * v)) < 1e-12
