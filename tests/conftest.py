"""Shared fixtures: the seed model and seeded random states away from singularities."""
from pathlib import Path

import numpy as np
import pytest

import pycoop

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def seed_model():
    return pycoop.Model("seed")


def random_states(model, count, seed=0, speed=0.4):
    """(q, dq) pairs: the object placed around the seed ellipse (±0.12 m, ±0.3 rad),
    arm a by inverse kinematics, rates ~N(0, speed) rad/s. All at least 0.2 from the
    singular measures (sin q2 of both arms)."""
    rng = np.random.default_rng(seed)
    states = []
    while len(states) < count:
        pose = np.array([0.0, 0.5, 0.0]) + rng.uniform([-0.12, -0.12, -0.3], [0.12, 0.12, 0.3])
        q = model.desired(pose, np.zeros(3), np.zeros(3))[0]
        qc = model.dependent(q)
        if min(abs(np.sin(q[1])), abs(np.sin(qc[1]))) < 0.2:
            continue
        states.append((q, rng.normal(0.0, speed, 3)))
    return states


def rk4_step(rhs, x, dt):
    """One classical RK4 step of dx/dt = rhs(x) (autonomous), for the tests' reference integrations."""
    k1 = rhs(x)
    k2 = rhs(x + 0.5 * dt * k1)
    k3 = rhs(x + 0.5 * dt * k2)
    k4 = rhs(x + dt * k3)
    return x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def rel_err(a, b):
    """max |a − b| / max(|b|, tiny): a norm-wise relative error."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def write_dual_ur5(folder, urdf=None, extra=""):
    """A spatial scenario file: the two UR5s of tests/dual_ur5.py (the built-in dual-ur5's bases,
    grasps and box, full inertia tensor), arm a at the nominal pose's joints, arm b's seed its
    closure there. ``urdf``:
    default example-robot-data's UR5; ``extra``: TOML appended (experiment sections)."""
    import dual_ur5
    from reference_spatial import pose_se3  # noqa: F401 (the reference module must import)
    ref = dual_ur5.make_reference(urdf)
    q_a0, q_b0 = dual_ur5.nominal(ref)
    urdf = Path(urdf or dual_ur5.example_robot_data_ur5())
    vec = lambda v: "[" + ", ".join(repr(float(x)) for x in v) + "]"
    text = f"""[world]
gravity = {vec(dual_ur5.GRAVITY)}

[[arms]]
urdf = "{urdf.as_posix()}"
base = {vec(dual_ur5.BASE_A)}
grasp = {vec(dual_ur5.GRASP_A)}
start = {vec(q_a0)}

[[arms]]
urdf = "{urdf.as_posix()}"
base = {vec(dual_ur5.BASE_B)}
grasp = {vec(dual_ur5.GRASP_B)}
start = {vec(q_b0)}

[object]
mass = {dual_ur5.OBJECT_MASS!r}
inertia = {vec(dual_ur5.OBJECT_INERTIA)}
{extra}"""
    path = Path(folder) / "dual_ur5.toml"
    path.write_text(text)
    return path, ref, q_a0, q_b0


@pytest.fixture(scope="session")
def spatial_cache(tmp_path_factory):
    """One model cache for the session ($PYCOOP_CACHE): the two-UR5 model is generated once.

    ``PYCOOP_TEST_CACHE=DIR`` keeps that cache in DIR across sessions (a developer's repeated
    runs skip generation; CI leaves it unset and generates every model afresh)."""
    import os
    pytest.importorskip("casadi")
    pytest.importorskip("pinocchio")
    keep = os.environ.get("PYCOOP_TEST_CACHE")
    if keep:
        Path(keep).mkdir(parents=True, exist_ok=True)
    folder = Path(keep) if keep else tmp_path_factory.mktemp("pycoop-cache")
    old = os.environ.get("PYCOOP_CACHE")
    os.environ["PYCOOP_CACHE"] = str(folder)
    yield folder
    if old is None:
        os.environ.pop("PYCOOP_CACHE", None)
    else:
        os.environ["PYCOOP_CACHE"] = old


@pytest.fixture(scope="session")
def dual_ur5_scenario(spatial_cache, tmp_path_factory):
    """(scenario path, Pinocchio SpatialReference, q_a0, q_b0) of the two UR5s."""
    return write_dual_ur5(tmp_path_factory.mktemp("dual_ur5"))


@pytest.fixture(scope="session")
def spatial_model(dual_ur5_scenario):
    return pycoop.Model(str(dual_ur5_scenario[0]))
