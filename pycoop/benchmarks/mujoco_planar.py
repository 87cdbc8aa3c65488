"""MuJoCo baseline of ``pycoop bench`` for a planar scenario: the same two-arm model, and its step timed.

:func:`mjcf_from_scenario` gives the MJCF of any scenario: a planar one's is written here, a
spatial one's by :func:`pycoop.mjcf.mjcf_from_spatial`.

The planar MuJoCo model (:func:`mjcf_from_planar`)
    Two 3-link planar arms with hinge joints about z, each link a body with its mass at
    ``com`` along the link and diagonal inertia (I/2, I/2, I) about the centre of mass
    (I = the scenario's planar inertia; the lamina values I/2 satisfy MuJoCo's triangle
    inequality A + B >= C, which "small" xx/yy would not; only zz enters planar motion).
    The object is a body with three planar joints (slide x, slide y, hinge z; not a free
    joint: our model is planar and these keep MuJoCo's state 9-dimensional too), held by
    two ``weld`` equality constraints between a site at the tip of each arm's link 3 and a
    site on the object at the grasp pose. No geoms, contacts disabled, armature, damping,
    stiffness and friction loss 0, gravity (gx, gy, 0), timestep 1e-3 s, MuJoCo's default
    solver otherwise (Newton, soft constraints with the default solref/solimp).
    The scenario's starting configuration is the joints' ``ref`` (so ``qpos0`` is the
    start and ``mj_resetData`` lands on it) and the keyframe ``start``; joint values
    mean the same as ours (relative joint angles; object x, y, φ in the world).
"""
import math
import statistics
import time

import numpy as np

from ..mjcf import (ARM_NAMES, mjcf_from_spatial, mjcf_header, number_text, numbers_text, reset_start,
                    weld_violation)
from ..scenario import load_scenario
from .scenarios import planar_start

__all__ = ["mjcf_from_scenario", "mjcf_from_planar", "mujoco_model", "mujoco_step_ns", "TIMESTEP"]

#: the planar model's time step, s
TIMESTEP = 1e-3


def _diaginertia(izz):
    return numbers_text(0.5 * izz, 0.5 * izz, izz)


def mjcf_from_scenario(scenario):
    """An MJCF model (str) of the scenario's two arms and object at its start: a planar scenario's
    by :func:`mjcf_from_planar`, a spatial one's (arms from URDF) by
    :func:`pycoop.mjcf.mjcf_from_spatial`."""
    scenario = load_scenario(scenario)
    return mjcf_from_spatial(scenario) if scenario.mechanism.has("mujoco_plant") else mjcf_from_planar(scenario)


def mjcf_from_planar(scenario):
    """An MJCF model (str) of a planar scenario's two arms and object, at its start (module doc).

    Names: joints ``{a,b}_q{1,2,3}``, ``obj_x``, ``obj_y``, ``obj_phi``; bodies
    ``{a,b}_link{1,2,3}``, ``object``; sites ``{a,b}_ee`` (tip of link 3) and
    ``{a,b}_grasp`` (on the object); equalities ``{a,b}_weld``; keyframe ``start``.
    qpos order: arm a's 3 joints, arm b's 3, object x, y, φ.
    """
    scenario = load_scenario(scenario)
    q_a, q_b, pose = planar_start(scenario)
    gx, gy = scenario.gravity
    lines = mjcf_header(scenario.name, TIMESTEP, (gx, gy, 0.0))
    for name, arm, q0 in zip(ARM_NAMES, scenario.arms, (q_a, q_b)):
        x, y, th = arm.base
        indent = "    "
        for k, link in enumerate(arm.links):
            pos = numbers_text(x, y, 0.0) if k == 0 else numbers_text(arm.links[k - 1].length, 0.0, 0.0)
            angle = (th if k == 0 else 0.0) + q0[k]
            euler = numbers_text(0.0, 0.0, angle)
            lines.append(f'{indent}<body name="{name}_link{k + 1}" pos="{pos}" euler="{euler}">')
            lines.append(f'{indent}  <joint name="{name}_q{k + 1}" type="hinge" axis="0 0 1" '
                         f'ref="{number_text(q0[k])}"/>')
            lines.append(f'{indent}  <inertial pos="{numbers_text(link.com, 0.0, 0.0)}" '
                         f'mass="{number_text(link.mass)}" diaginertia="{_diaginertia(link.inertia)}"/>')
            indent += "  "
        lines.append(f'{indent}<site name="{name}_ee" pos="{numbers_text(arm.links[-1].length, 0.0, 0.0)}"/>')
        for k in range(len(arm.links)):
            indent = indent[:-2]
            lines.append(f"{indent}</body>")
    # object: the slide axes are in the body frame (rotated by φ0), so give them as R(φ0)ᵀ e_x, R(φ0)ᵀ e_y
    ox, oy, phi = pose
    c, s = math.cos(phi), math.sin(phi)
    lines.append(f'    <body name="object" pos="{numbers_text(ox, oy, 0.0)}" '
                 f'euler="{numbers_text(0.0, 0.0, phi)}">')
    lines.append(f'      <joint name="obj_x" type="slide" axis="{numbers_text(c, -s, 0.0)}" '
                 f'ref="{number_text(ox)}"/>')
    lines.append(f'      <joint name="obj_y" type="slide" axis="{numbers_text(s, c, 0.0)}" '
                 f'ref="{number_text(oy)}"/>')
    lines.append(f'      <joint name="obj_phi" type="hinge" axis="0 0 1" ref="{number_text(phi)}"/>')
    lines.append(f'      <inertial pos="0 0 0" mass="{number_text(scenario.object_mass)}" '
                 f'diaginertia="{_diaginertia(scenario.object_inertia)}"/>')
    for name, arm in zip(ARM_NAMES, scenario.arms):
        gxp, gyp, gang = arm.grasp
        lines.append(f'      <site name="{name}_grasp" pos="{numbers_text(gxp, gyp, 0.0)}" '
                     f'euler="{numbers_text(0.0, 0.0, gang)}"/>')
    lines.append('    </body>')
    lines.append('  </worldbody>')
    lines.append('  <equality>')
    for name in ARM_NAMES:
        lines.append(f'    <weld name="{name}_weld" site1="{name}_ee" site2="{name}_grasp"/>')
    lines.append('  </equality>')
    qpos = np.concatenate([q_a, q_b, pose])
    lines.append('  <keyframe>')
    lines.append(f'    <key name="start" qpos="{numbers_text(*qpos)}"/>')
    lines.append('  </keyframe>')
    lines.append('</mujoco>')
    return "\n".join(lines) + "\n"


def mujoco_model(scenario, integrator="Euler"):
    """The compiled ``mujoco.MjModel`` of :func:`mjcf_from_scenario` with ``integrator``
    ("Euler" or "RK4")."""
    import mujoco
    m = mujoco.MjModel.from_xml_string(mjcf_from_scenario(scenario))
    try:
        m.opt.integrator = {"euler": mujoco.mjtIntegrator.mjINT_EULER,
                            "rk4": mujoco.mjtIntegrator.mjINT_RK4}[integrator.lower()]
    except KeyError:
        raise ValueError(f"integrator: expected 'Euler' or 'RK4', got {integrator!r}") from None
    return m


def mujoco_step_ns(scenario, integrator="Euler", steps=2000, repeats=7, check_seconds=1.0,
                   check_gravity=(0.0, -9.81)):
    """Median ns per ``mj_step`` of the equivalent MuJoCo model, and a weld sanity check.

    Each repeat starts at the ``start`` keyframe and runs ``steps`` steps with zero control,
    looped in Python (``for: mj_step(m, d)``) and in C (``mj_step(m, d, nstep=steps)``);
    the C-looped figure is the one to set beside our C loop.

    Returns a dict with
      ``integrator`` ("Euler" or "RK4"), ``steps``, ``repeats``, ``timestep`` (s),
      ``python_loop_ns`` and ``c_loop_ns`` (median ns per step),
      ``check_seconds`` and ``weld_violation_m`` (max over both arms of the distance between
      the end-effector site and its grasp site after ``check_seconds`` of zero control from
      the start), ``weld_violation_rad`` (the same for the angle between the site frames),
      ``weld_violation_m_t0`` (the same at the start keyframe),
      ``check_gravity`` and ``weld_violation_m_gravity``, ``weld_violation_rad_gravity``:
      the same check with the scenario's gravity replaced by ``check_gravity`` (m/s², in
      the plane), so that the chain moves and loads the welds (with the seed's zero gravity
      and zero control nothing moves and the first check is trivially ~0); None if
      ``check_gravity`` is None (the falling chain passes through folded, near-singular
      configurations, where MuJoCo's soft welds yield most),
      ``c_loop_ns_gravity``: median ns per step (C loop) of that falling run: with the
      seed's zero gravity the timed runs stay at rest and the constraint solver needs 0
      iterations, so this is the figure for a moving state (None with ``check_gravity`` None),
      ``mujoco_version``, ``nq``, ``nv``, ``neq`` and ``nefc`` (constraint rows at the start).
    """
    import mujoco
    scenario = load_scenario(scenario)
    m = mujoco_model(scenario, integrator)
    d = mujoco.MjData(m)
    steps, repeats = int(steps), int(repeats)
    if steps < 1 or repeats < 1:
        raise ValueError("steps and repeats must be positive")

    reset_start(m, d)
    v0 = weld_violation(m, d)
    mujoco.mj_forward(m, d)
    nefc = int(d.nefc)

    def python_loop():
        step = mujoco.mj_step
        for _ in range(steps):
            step(m, d)

    def c_loop():
        mujoco.mj_step(m, d, nstep=steps)

    results = {}
    for key, run in (("python_loop_ns", python_loop), ("c_loop_ns", c_loop)):
        reset_start(m, d)
        mujoco.mj_step(m, d, nstep=min(steps, 100))  # warm up
        samples = []
        for _ in range(repeats):
            reset_start(m, d)
            t0 = time.perf_counter_ns()
            run()
            samples.append((time.perf_counter_ns() - t0) / steps)
        results[key] = float(statistics.median(samples))

    reset_start(m, d)
    mujoco.mj_step(m, d, nstep=int(round(check_seconds / m.opt.timestep)))
    v1 = weld_violation(m, d)
    vg = moving_ns = None
    if check_gravity is not None:
        mg = mujoco_model(scenario.with_overrides({"world.gravity": [float(x) for x in check_gravity]}),
                           integrator)
        dg = mujoco.MjData(mg)
        nstep = int(round(check_seconds / mg.opt.timestep))
        samples = []
        for _ in range(repeats):
            reset_start(mg, dg)
            t0 = time.perf_counter_ns()
            mujoco.mj_step(mg, dg, nstep=nstep)
            samples.append((time.perf_counter_ns() - t0) / nstep)
        moving_ns = float(statistics.median(samples))
        vg = weld_violation(mg, dg)
    return {
        "integrator": "RK4" if integrator.lower() == "rk4" else "Euler",
        "steps": steps, "repeats": repeats, "timestep": float(m.opt.timestep),
        "python_loop_ns": results["python_loop_ns"], "c_loop_ns": results["c_loop_ns"],
        "check_seconds": float(check_seconds),
        "weld_violation_m": max(v[0] for v in v1.values()),
        "weld_violation_rad": max(v[1] for v in v1.values()),
        "weld_violation_m_t0": max(v[0] for v in v0.values()),
        "check_gravity": None if check_gravity is None else [float(x) for x in check_gravity],
        "weld_violation_m_gravity": None if vg is None else max(v[0] for v in vg.values()),
        "weld_violation_rad_gravity": None if vg is None else max(v[1] for v in vg.values()),
        "c_loop_ns_gravity": None if vg is None else moving_ns,
        "mujoco_version": mujoco.__version__,
        "nq": int(m.nq), "nv": int(m.nv), "neq": int(m.neq), "nefc": nefc,
    }
