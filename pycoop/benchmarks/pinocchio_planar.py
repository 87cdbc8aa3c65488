"""Pinocchio baseline of ``pycoop bench`` for a planar scenario: the per-arm terms our kernels compute.

Each planar arm as a Pinocchio model (:func:`pinocchio_arm_models`: three revolute-z joints, links
as in the MuJoCo baseline), its terms timed from Python (:func:`pinocchio_terms_ns`) and checked
against the independent dynamics of :mod:`pycoop.benchmarks.independent_dynamics`
(:func:`pinocchio_check`). Pinocchio is an optional extra (``pip install ".[bench]"``), imported
inside the functions.
"""
import statistics
import time

import numpy as np

from ..mjcf import ARM_NAMES
from ..scenario import load_scenario
from .independent_dynamics import arm_terms
from .scenarios import planar_start

__all__ = ["pinocchio_arm_models", "pinocchio_terms", "pinocchio_check", "pinocchio_terms_ns"]


def _link_rows(arm):
    return np.array([[l.length, l.mass, l.com, l.inertia] for l in arm.links])


def pinocchio_arm_models(scenario):
    """Per arm, (pinocchio.Model, end-effector frame id): 3 revolute-Z joints from the base
    pose, links as in the MJCF (mass at com, inertia diag(I/2, I/2, I) about it), frame
    ``ee`` at the tip of link 3, gravity (gx, gy, 0)."""
    import pinocchio as pin
    scenario = load_scenario(scenario)
    gx, gy = scenario.gravity
    out = []
    for name, arm in zip(ARM_NAMES, scenario.arms):
        model = pin.Model()
        model.name = f"arm_{name}"
        x, y, th = arm.base
        parent = 0
        placement = pin.SE3(pin.utils.rotate("z", th), np.array([x, y, 0.0]))
        for k, link in enumerate(arm.links):
            jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"{name}_q{k + 1}")
            inertia = pin.Inertia(link.mass, np.array([link.com, 0.0, 0.0]),
                                  np.diag([0.5 * link.inertia, 0.5 * link.inertia, link.inertia]))
            model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
            parent = jid
            placement = pin.SE3(np.eye(3), np.array([link.length, 0.0, 0.0]))
        fid = model.addFrame(pin.Frame(f"{name}_ee", parent, 0, placement, pin.FrameType.OP_FRAME))
        model.gravity = pin.Motion(np.array([gx, gy, 0.0]), np.zeros(3))
        out.append((model, fid))
    return out


def pinocchio_terms(pin, model, data, fid, q, v):
    """The per-arm term set our generated code computes: M, C q̇ + G, J_ee and J̇_ee."""
    M = pin.crba(model, data, q)
    b = pin.nonLinearEffects(model, data, q, v)
    pin.computeJointJacobiansTimeVariation(model, data, q, v)
    pin.updateFramePlacements(model, data)
    J = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    dJ = pin.getFrameJacobianTimeVariation(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return M, b, J, dJ


def pinocchio_check(scenario, q=None, dq=None):
    """Pinocchio's per-arm terms against :func:`pycoop.benchmarks.independent_dynamics.arm_terms`.

    At (q, dq) per arm (default: the scenario's start, and dq = (0.7, -1.1, 1.9) rad/s).
    Returns {"a": {...}, "b": {...}} of max abs differences for M, nle (= c + G), J (rows
    vx, vy, ω) and J̇q̇.
    """
    import pinocchio as pin
    scenario = load_scenario(scenario)
    if q is None:
        q_a, q_b, _ = planar_start(scenario)
        q = (q_a, q_b)
    if dq is None:
        dq = (np.array([0.7, -1.1, 1.9]),) * 2
    out = {}
    for i, ((model, fid), arm) in enumerate(zip(pinocchio_arm_models(scenario), scenario.arms)):
        data = model.createData()
        qi, vi = np.asarray(q[i], float), np.asarray(dq[i], float)
        M, b, J, dJ = pinocchio_terms(pin, model, data, fid, qi, vi)
        M = np.triu(M) + np.triu(M, 1).T
        ref = arm_terms(qi, vi, arm.base, _link_rows(arm), scenario.gravity)
        rows = [0, 1, 5]
        out[ARM_NAMES[i]] = {
            "M": float(np.max(np.abs(M - ref.M))),
            "nle": float(np.max(np.abs(b - (ref.c + ref.G)))),
            "J": float(np.max(np.abs(J[rows] - ref.J))),
            "Jdot_dq": float(np.max(np.abs((dJ @ vi)[rows] - ref.Jdot_dq))),
        }
    return out


def pinocchio_terms_ns(scenario, repeats=7, number=2000, check_gravity=(0.7, -9.81)):
    """Median ns, timed from Python, for Pinocchio to compute the per-arm terms our generated
    code computes, for both arms: crba (M), nonLinearEffects (C q̇ + G),
    computeJointJacobiansTimeVariation + updateFramePlacements + getFrameJacobian +
    getFrameJacobianTimeVariation (J_ee, J̇_ee; LOCAL_WORLD_ALIGNED), at the scenario's start
    with a nonzero q̇.

    Returns a dict with
      ``both_arms_ns`` (median ns for the whole set, both arms), ``per_arm_ns`` (half of it),
      ``per_call_ns`` {"crba", "nle", "jacobians"} (median ns per call, one arm, the last
      being the four Jacobian calls together), ``repeats``, ``number`` (calls per sample),
      ``check`` (see :func:`pinocchio_check`),
      ``check_gravity`` and ``check_gravity_max_abs``: the same check with gravity replaced
      by ``check_gravity`` (the seed's is zero, which would leave G unchecked),
      ``check_max_abs`` (max over arms of the M and nle differences),
      ``pinocchio_version``.
    """
    import pinocchio as pin
    scenario = load_scenario(scenario)
    q_a, q_b, _ = planar_start(scenario)
    v = np.array([0.7, -1.1, 1.9])
    arms = [(model, model.createData(), fid, q, v.copy())
            for (model, fid), q in zip(pinocchio_arm_models(scenario), (q_a, q_b))]
    repeats, number = int(repeats), int(number)
    if repeats < 1 or number < 1:
        raise ValueError("repeats and number must be positive")

    crba, nle = pin.crba, pin.nonLinearEffects
    cjt, ufp = pin.computeJointJacobiansTimeVariation, pin.updateFramePlacements
    gfj, gfjt = pin.getFrameJacobian, pin.getFrameJacobianTimeVariation
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def both():
        for model, data, fid, q, vi in arms:
            crba(model, data, q)
            nle(model, data, q, vi)
            cjt(model, data, q, vi)
            ufp(model, data)
            gfj(model, data, fid, lwa)
            gfjt(model, data, fid, lwa)

    model, data, fid, q, vi = arms[0]
    singles = {
        "crba": lambda: crba(model, data, q),
        "nle": lambda: nle(model, data, q, vi),
        "jacobians": lambda: (cjt(model, data, q, vi), ufp(model, data),
                              gfj(model, data, fid, lwa), gfjt(model, data, fid, lwa)),
    }

    def median_ns(fn, n):
        for _ in range(min(n, 50)):
            fn()
        samples = []
        for _ in range(repeats):
            t0 = time.perf_counter_ns()
            for _ in range(n):
                fn()
            samples.append((time.perf_counter_ns() - t0) / n)
        return float(statistics.median(samples))

    both_ns = median_ns(both, max(1, number // 2))
    per_call = {k: median_ns(fn, number) for k, fn in singles.items()}
    check = pinocchio_check(scenario)
    check_g = None if check_gravity is None else pinocchio_check(
        scenario.with_overrides({"world.gravity": [float(x) for x in check_gravity]}))

    def worst(c):
        return None if c is None else max(max(v["M"], v["nle"]) for v in c.values())

    return {
        "both_arms_ns": both_ns, "per_arm_ns": 0.5 * both_ns, "per_call_ns": per_call,
        "repeats": repeats, "number": number, "check": check,
        "check_max_abs": worst(check),
        "check_gravity": None if check_gravity is None else [float(x) for x in check_gravity],
        "check_gravity_max_abs": worst(check_g),
        "pinocchio_version": pin.__version__,
    }
