"""A spatial scenario as an MJCF model: the same two URDF arms and object for MuJoCo.

MuJoCo reads it as the plant of ``simulate(..., plant="mujoco")`` (:mod:`pycoop.mujoco_plant`)
and as the baseline of ``pycoop bench`` (:mod:`pycoop.benchmarks`). Text only: building the string
needs no MuJoCo; :func:`mujoco_spatial_model`, :func:`reset_start` and :func:`weld_violation`
import it where they are called.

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
    The keyframe ``start`` is the scenario's start: the arms at their starts with the joints that
    close the chain solved there (pycoop's Newton closure), the object at the pose our model gives.
    qpos order: every arm's joints in arm order, object position (3), quaternion (w x y z).
"""
import math

import numpy as np

from . import mechanisms
from .model import Model, dependent
from .scenario import load_scenario
from .urdf import TAGS, pose_matrix

__all__ = ["ARM_NAMES", "number_text", "numbers_text", "mjcf_header", "mjcf_from_spatial", "spatial_start", "arm_names",
           "require_spatial", "mujoco_spatial_model", "reset_start", "weld_violation"]

#: the arms' names in MJCF names (``{a,b}_q1``, ``{a,b}_ee``, ``{a,b}_weld``, ...), in the scenario's order
ARM_NAMES = ("a", "b")


def arm_names(scenario):
    """The MJCF names of a scenario's arms: a, b, … (``pycoop.urdf.TAGS``), in its order."""
    return TAGS[:len(scenario.arms)]


def number_text(x):
    """An MJCF attribute's text of the number x (repr: every digit, read back to the same double)."""
    return repr(float(x))


def numbers_text(*xs):
    """An MJCF attribute's text of the numbers xs, space-separated."""
    return " ".join(number_text(x) for x in xs)


def mjcf_header(name, timestep, gravity, compiler=""):
    """The opening lines of an MJCF model, up to ``<worldbody>``: radians, Euler at ``timestep``
    (s), ``gravity`` (3, m/s²), no contacts, joints without armature, damping, springs, friction
    or limits; ``compiler``: extra attributes of ``<compiler>``."""
    extra = f" {compiler}" if compiler else ""
    return [f'<mujoco model="pycoop_{name}">',
            f'  <compiler angle="radian" autolimits="true"{extra}/>',
            f'  <option timestep="{number_text(timestep)}" gravity="{numbers_text(*gravity)}" integrator="Euler">',
            '    <flag contact="disable"/>',
            '  </option>',
            '  <default>',
            '    <joint armature="0" damping="0" stiffness="0" frictionloss="0" limited="false"/>',
            '  </default>',
            '  <worldbody>']


def _frame(transform):
    """MJCF ``pos`` and ``xyaxes`` attributes of a 4×4 transform (exact: the columns of R)."""
    t = np.asarray(transform, dtype=float)
    return f'pos="{numbers_text(*t[:3, 3])}" xyaxes="{numbers_text(*t[:3, 0], *t[:3, 1])}"'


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
    """(every arm's joints at the start (a list, arm order), object position (3), object rotation
    (3×3)): the independent coordinates at the arms' starts, the carried ones closing the chain
    (Newton from their starts), the object's pose from arm a (``pycoop.model.object_state``)."""
    scenario = load_scenario(scenario)
    require_spatial(scenario)
    model = model or Model(scenario)
    q = model.mechanism.start_q(scenario, model)
    qc = dependent(model, model.create_data(), q)  # fresh Data: warm start the arms' starts
    (position, rotation), _ = model.object_state(q, np.zeros(model.n_coordinates))
    joints = model.arm_order(q, qc)
    offsets = np.cumsum((0,) + model.n_joints_per_arm)
    arms = [joints[offsets[i]:offsets[i + 1]] for i in range(model.n_arms)]
    return arms, np.asarray(position, float), np.asarray(rotation, float)


def require_spatial(scenario):
    """ValueError naming the scenario's file unless its kind can be written as MJCF here."""
    mechanisms.require(scenario, "mujoco_plant", "the MJCF model")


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
    scenario = load_scenario(scenario)
    arm_joints, position, rotation = spatial_start(scenario, model)
    names = arm_names(scenario)
    rate = scenario.sections["control"]["rate"]
    lines = mjcf_header(scenario.name, 1.0 / rate, scenario.gravity, 'inertiafromgeom="false"')
    for name, arm, chain in zip(names, scenario.arms, scenario.chains):
        lines.append(f'    <body name="{name}_base" {_frame(pose_matrix(arm.base, "base"))}>')
        indent = "      "
        for k, (joint, link) in enumerate(zip(chain.joints, chain.links)):
            kind = "hinge" if joint.type == "revolute" else "slide"
            lines.append(f'{indent}<body name="{name}_link{k + 1}" {_frame(joint.origin)}>')
            lines.append(f'{indent}  <joint name="{name}_q{k + 1}" type="{kind}" axis="{numbers_text(*joint.axis)}"/>')
            lines.append(f'{indent}  <inertial pos="{numbers_text(*link.com)}" mass="{number_text(link.mass)}" '
                         f'fullinertia="{numbers_text(*_inertia_about_com(link))}"/>')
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
    lines.append(f'      <inertial pos="{numbers_text(*scenario.object_com)}" mass="{number_text(scenario.object_mass)}" '
                 f'fullinertia="{numbers_text(*scenario.object_inertia)}"/>')
    for name, arm in zip(names, scenario.arms):
        lines.append(f'      <site name="{name}_grasp" {_frame(pose_matrix(arm.grasp, "grasp"))}/>')
    lines += ['    </body>', '  </worldbody>', '  <equality>']
    solref = "" if weld_solref is None else f' solref="{numbers_text(*weld_solref)}"'
    lines += [f'    <weld name="{name}_weld" site1="{name}_ee" site2="{name}_grasp"{solref}/>' for name in names]
    qpos = np.concatenate(arm_joints + [position, _quat(rotation)])
    lines += ['  </equality>', '  <keyframe>', f'    <key name="start" qpos="{numbers_text(*qpos)}"/>', '  </keyframe>',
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


def reset_start(m, d):
    """Reset ``d`` to the keyframe ``start`` of ``m``."""
    import mujoco
    mujoco.mj_resetDataKeyframe(m, d, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "start"))


def weld_violation(m, d):
    """Per arm: (distance between the sites ``{a,b}_ee`` and ``{a,b}_grasp``, m; angle between the
    two site frames, rad) at d's positions (calls ``mj_kinematics`` on d)."""
    import mujoco
    mujoco.mj_kinematics(m, d)
    out = {}
    for name in ARM_NAMES:
        i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{name}_ee")
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{name}_grasp")
        dist = float(np.linalg.norm(d.site_xpos[i] - d.site_xpos[j]))
        R = d.site_xmat[i].reshape(3, 3).T @ d.site_xmat[j].reshape(3, 3)
        # atan2(|vee(R − Rᵀ)|/2, (tr R − 1)/2): resolves small angles, where acos of the trace cannot
        axis = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
        angle = float(math.atan2(np.linalg.norm(axis), 0.5 * (np.trace(R) - 1.0)))
        out[name] = (dist, angle)
    return out
