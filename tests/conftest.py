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


def rel_err(a, b):
    """max |a − b| / max(|b|, tiny): a norm-wise relative error."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))
