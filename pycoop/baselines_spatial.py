"""MuJoCo baseline of ``pycoop bench`` for a spatial scenario: the same two URDF arms and object.

The MuJoCo model (:func:`mjcf_from_spatial`)
    Written from the URDF chains that pycoop's own model is built from (``pycoop.urdf.read_chain``:
    joint origins with fixed joints folded in, unit axes, per moving link the inertial parameters
    with the links fixed to it merged in), so both sides see the same numbers:
    per arm a static body ``{a,b}_base`` at the scenario's ``base`` pose, then one body per moving
    link ``{a,b}_link{1..6}`` placed at its joint origin (the joint's zero), with a ``hinge`` or
    ``slide`` joint ``{a,b}_q{1..6}`` about the URDF axis (``ref`` 0, so qpos means what our q
    means), and an ``<inertial>`` with the link's mass, its centre of mass and ``fullinertia``
    (the tensor about the COM in link axes). A site ``{a,b}_ee`` is the tip frame (``tip_link``).
    The object is a body ``object`` with a ``freejoint``, mass and inertia tensor of ``[object]``
    (``fullinertia`` has our order ixx iyy izz ixy ixz iyz), and one site ``{a,b}_grasp`` per
    arm at its ``grasp`` pose. Two ``weld`` equality constraints ``{a,b}_weld`` join ``{a,b}_ee``
    to ``{a,b}_grasp`` (MuJoCo's default soft-constraint solref/solimp, Newton solver). No geoms,
    contacts disabled, armature, damping, stiffness and friction loss 0, joint limits off (our model
    has none), gravity the scenario's, timestep one control period.
    The keyframe ``start`` is the scenario's start: arm a at ``arms[0].start``, arm b at the joints
    closing the chain there (pycoop's Newton closure), the object at the pose our model gives.
    qpos order: arm a's 6 joints, arm b's 6, object position (3), quaternion (w x y z).
"""
import math
import statistics

import numpy as np

__all__ = ["ARM_NAMES", "mjcf_from_spatial", "spatial_start", "mujoco_spatial_model", "reset_start",
           "weld_violation", "mujoco_step_sample", "mujoco_spatial_step_ns", "mujoco_free_fall"]

from .baselines import ARM_NAMES, _f, _v, mjcf_header  # noqa: E402 (the same arms, numbers, header)
from .baselines import mujoco_step_sample, reset_start  # noqa: E402,F401 (shared with the planar baseline)


def _frame(transform):
    """MJCF ``pos`` and ``xyaxes`` attributes of a 4×4 transform (exact: the columns of R)."""
    t = np.asarray(transform, dtype=float)
    return f'pos="{_v(*t[:3, 3])}" xyaxes="{_v(*t[:3, 0], *t[:3, 1])}"'


def _quat(rotation):
    """Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method, w >= 0)."""
    r = np.asarray(rotation, dtype=float)
    tr = np.trace(r)
    if tr > max(r[0, 0], r[1, 1], r[2, 2]):
        w = 0.5 * math.sqrt(1.0 + tr)
        q = [w, (r[2, 1] - r[1, 2]) / (4 * w), (r[0, 2] - r[2, 0]) / (4 * w), (r[1, 0] - r[0, 1]) / (4 * w)]
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 0.5 * math.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        q = [0.0] * 4
        q[0] = (r[k, j] - r[j, k]) / (4 * s)
        q[1 + i], q[1 + j], q[1 + k] = s, (r[j, i] + r[i, j]) / (4 * s), (r[k, i] + r[i, k]) / (4 * s)
    q = np.array(q)
    return (q if q[0] >= 0 else -q) / np.linalg.norm(q)


def _inertia_about_com(link):
    """[ixx, iyy, izz, ixy, ixz, iyz] about the COM in link axes of a ``pycoop.urdf.ChainLink``
    (whose tensor is about the link origin: I_c = I_o − m (cᵀc 1 − c cᵀ))."""
    c = np.asarray(link.com)
    i = np.asarray(link.inertia) - link.mass * (c @ c * np.eye(3) - np.outer(c, c))
    return [i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]


def spatial_start(scenario, model=None):
    """(q_a, q_b, object position (3), object rotation (3×3)) at the scenario's start: arm a at
    ``arms[0].start``, arm b closing the chain (Newton from ``arms[1].start``), the object's
    pose from arm a (``pycoop.model.object_state``)."""
    from .model import Model, dependent
    from .scenario import load_scenario
    scenario = load_scenario(scenario)
    _require_spatial(scenario)
    model = model or Model(scenario)
    q_a = np.array(scenario.arms[0].start, dtype=float)
    q_b = dependent(model, model.create_data(), q_a)  # fresh Data: warm start arms[1].start
    (position, rotation), _ = model.object_state(q_a, np.zeros(model.n))
    return q_a, np.asarray(q_b, float), np.asarray(position, float), np.asarray(rotation, float)


def _require_spatial(scenario):
    if scenario.kind != "spatial":
        raise ValueError(f"{scenario.source}: a spatial scenario (arms from URDF) was expected, got a "
                         f"{scenario.kind} one (pycoop.baselines.mjcf_from_scenario builds the planar MJCF)")


def mjcf_from_spatial(scenario, model=None, weld_solref=None):
    """An MJCF model (str) of a spatial scenario's two arms and object, at its start (module doc).

    Parameters
    ----------
    scenario : Scenario or str
        A spatial scenario (arms from URDF) or its path.
    model : pycoop.Model, optional
        Its model (to solve the start's closure; made if not given).
    weld_solref : (float, float), optional
        The welds' ``solref`` (time constant, s; damping ratio); default MuJoCo's (0.02, 1).
        MuJoCo recommends a time constant of at least two time steps.
    """
    from .scenario import load_scenario
    from .urdf import pose_matrix
    scenario = load_scenario(scenario)
    q_a, q_b, position, rotation = spatial_start(scenario, model)
    rate = scenario.sections["control"]["rate"]
    lines = mjcf_header(scenario.name, 1.0 / rate, scenario.gravity, 'inertiafromgeom="false"')
    for name, arm, chain in zip(ARM_NAMES, scenario.arms, scenario.chains):
        lines.append(f'    <body name="{name}_base" {_frame(pose_matrix(arm.base, "base"))}>')
        indent = "      "
        for k, (joint, link) in enumerate(zip(chain.joints, chain.links)):
            kind = "hinge" if joint.type == "revolute" else "slide"
            lines.append(f'{indent}<body name="{name}_link{k + 1}" {_frame(joint.origin)}>')
            lines.append(f'{indent}  <joint name="{name}_q{k + 1}" type="{kind}" axis="{_v(*joint.axis)}"/>')
            lines.append(f'{indent}  <inertial pos="{_v(*link.com)}" mass="{_f(link.mass)}" '
                         f'fullinertia="{_v(*_inertia_about_com(link))}"/>')
            indent += "  "
        lines.append(f'{indent}<site name="{name}_ee" {_frame(chain.tip)}/>')
        for _ in chain.joints:
            indent = indent[:-2]
            lines.append(f"{indent}</body>")
        lines.append("    </body>")
    start = np.eye(4)
    start[:3, :3], start[:3, 3] = rotation, position
    lines.append(f'    <body name="object" {_frame(start)}>')
    lines.append('      <freejoint name="object"/>')
    lines.append(f'      <inertial pos="{_v(*scenario.object_com)}" mass="{_f(scenario.object_mass)}" '
                 f'fullinertia="{_v(*scenario.object_inertia)}"/>')
    for name, arm in zip(ARM_NAMES, scenario.arms):
        lines.append(f'      <site name="{name}_grasp" {_frame(pose_matrix(arm.grasp, "grasp"))}/>')
    lines += ['    </body>', '  </worldbody>', '  <equality>']
    solref = "" if weld_solref is None else f' solref="{_v(*weld_solref)}"'
    lines += [f'    <weld name="{name}_weld" site1="{name}_ee" site2="{name}_grasp"{solref}/>' for name in ARM_NAMES]
    qpos = np.concatenate([q_a, q_b, position, _quat(rotation)])
    lines += ['  </equality>', '  <keyframe>', f'    <key name="start" qpos="{_v(*qpos)}"/>', '  </keyframe>',
              '</mujoco>']
    return "\n".join(lines) + "\n"


def mujoco_spatial_model(scenario, integrator="Euler", model=None, xml=None, timestep=None):
    """A compiled ``mujoco.MjModel`` of :func:`mjcf_from_spatial` with the given integrator
    ("Euler" or "RK4"); ``xml``: the MJCF text if already built; ``timestep`` (s): default one
    control period."""
    import mujoco
    try:
        which = {"euler": mujoco.mjtIntegrator.mjINT_EULER, "rk4": mujoco.mjtIntegrator.mjINT_RK4}[integrator.lower()]
    except (KeyError, AttributeError):
        raise ValueError(f"integrator: expected 'Euler' or 'RK4', got {integrator!r}") from None
    m = mujoco.MjModel.from_xml_string(xml or mjcf_from_spatial(scenario, model))
    m.opt.integrator = which
    if timestep is not None:
        if not timestep > 0:
            raise ValueError(f"timestep: expected a positive number of seconds, got {timestep!r}")
        m.opt.timestep = float(timestep)
    return m


def weld_violation(m, d):
    """Per arm (distance between ``{a,b}_ee`` and ``{a,b}_grasp``, m; angle between the two site
    frames, rad) at d's positions: the planar baseline's measure, the same site names."""
    from .baselines import mujoco_weld_violation
    return mujoco_weld_violation(m, d)


def mujoco_spatial_step_ns(m, steps=1000, repeats=7):
    """Median ns per ``mj_step`` of ``m`` (from :func:`mujoco_spatial_model`), looped in C.

    Each repeat is a :func:`mujoco_step_sample`: from the keyframe ``start`` with zero control the
    chain falls under gravity, so the welds are loaded and the constraint solver works as in a
    moving run. Returns a dict: ``c_loop_ns`` (median ns per step), ``steps``, ``repeats``,
    ``solver_iterations`` (mean solver iterations per step over the first 200 steps), ``nefc``
    (constraint rows at the start), ``nq``, ``nv``.
    """
    import mujoco
    steps, repeats = int(steps), int(repeats)
    if steps < 1 or repeats < 1:
        raise ValueError(f"steps and repeats must be positive, got steps={steps}, repeats={repeats}")
    d = mujoco.MjData(m)
    reset_start(m, d)
    mujoco.mj_forward(m, d)
    nefc = int(d.nefc)
    iterations = []
    for _ in range(min(steps, 200)):  # also the warm-up
        mujoco.mj_step(m, d)
        iterations.append(int(d.solver_niter[0]))
    samples = [mujoco_step_sample(m, d, steps) for _ in range(repeats)]
    return {"c_loop_ns": float(statistics.median(samples)), "steps": steps, "repeats": repeats,
            "solver_iterations": float(np.mean(iterations)), "nefc": nefc, "nq": int(m.nq), "nv": int(m.nv)}


def mujoco_free_fall(m, seconds=0.05):
    """MuJoCo's state after ``seconds`` of free fall (zero control) from the keyframe ``start``.

    Returns a dict: ``q`` (12: arm a then arm b joints), ``object_position`` (3, m),
    ``weld_violation_m`` and ``weld_violation_rad`` (max over both arms, :func:`weld_violation`),
    the same at the start (``weld_violation_m_t0``, ``weld_violation_rad_t0``), ``seconds``.
    """
    import mujoco
    d = mujoco.MjData(m)
    reset_start(m, d)
    v0 = weld_violation(m, d)
    mujoco.mj_step(m, d, nstep=int(round(seconds / m.opt.timestep)))
    v1 = weld_violation(m, d)
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object")
    return {"seconds": float(seconds), "q": d.qpos[:12].copy(), "object_position": d.xpos[body].copy(),
            "weld_violation_m": max(v[0] for v in v1.values()), "weld_violation_rad": max(v[1] for v in v1.values()),
            "weld_violation_m_t0": max(v[0] for v in v0.values()),
            "weld_violation_rad_t0": max(v[1] for v in v0.values())}
