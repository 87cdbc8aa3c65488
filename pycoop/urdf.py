"""URDF arm chains for the spatial model, and the description, kin and Θ vectors built from them.

``read_chain`` reads the serial chain ``base_link`` → ``tip_link`` of a URDF file into a frozen
``Chain``: the moving joints (type, unit axis, origin in the previous moving link's frame with
every fixed joint between them folded in), the tip frame in the last moving link's frame, and per
moving link its inertial parameters with every link attached to it by fixed joints merged in
(Pinocchio's dynamic parameters). ``description``, ``arm_kin``, ``arm_theta``, ``object_theta``,
``kin_names`` and ``theta_names`` lay these out as fixed by ``docs/model-layout.md`` (the contract
with ``symbolic/``); ``pose_matrix`` turns a scenario pose ``[x, y, z, roll, pitch, yaw]`` into a
4×4 transform with URDF's fixed-axis convention R = Rz(yaw) Ry(pitch) Rx(roll).

Why yourdfpy
------------
URDF is parsed with yourdfpy (https://github.com/clemense/yourdfpy): it is maintained, pure
Python over lxml, gives the joints, links and inertials as plain dataclasses with numpy origins,
and parses without touching meshes. urdfpy is unmaintained (last release 2019, pins old networkx
and numpy); Pinocchio's parser would make the compiled Pinocchio a run-time dependency of the numpy
runtime (it is the independent *reference* in the tests instead). yourdfpy is called as::

    yourdfpy.URDF.load(io.BytesIO(data), build_scene_graph=False,
                       build_collision_scene_graph=False, load_meshes=False,
                       load_collision_meshes=False, filename_handler=filename_handler_null)

so no trimesh scene is built and no mesh file is ever opened or even resolved: a URDF whose
meshes are missing loads. The bytes are first parsed strictly with lxml (yourdfpy would otherwise
fall back to a recovering parser and accept broken XML), and that tree is also used for the two
things yourdfpy hides: an ``<inertia>`` or ``<mass>`` element with missing attributes (yourdfpy
fills in 1.0 or 0.0 silently).

Inertial rule
-------------
A link without ``<inertial>`` is a massless frame (``tool0``, ``ee_link``) and merges as zero, as
does an ``<inertial>`` with mass 0 and a zero inertia tensor. An ``<inertial>`` must otherwise be
complete (``<mass value>`` and all six ``<inertia>`` attributes), with mass > 0 where it carries
inertia, and a physical inertia about its centre of mass: symmetric positive semi-definite with
principal moments satisfying the triangle inequality. Each moving link, with the links fixed to it,
must carry a positive mass. So a mesh-only link is fine as a fixed frame; a mesh-only *moving*
link with nothing massive fixed to it is refused for its missing mass (never for its mesh). The
base link and the links fixed to it do not move and are not modelled. Links hanging off a moving
link of the chain behind a moving joint that is not the chain's (a gripper's fingers) are locked
at joint value 0 and merged into that link, as Pinocchio's ``buildReducedModel`` does at its
neutral configuration; ``ChainLink.locked`` names those joints.
"""
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import ScenarioError
from .limits import MAX_ARM_JOINTS, MAX_URDF_BYTES

__all__ = ["Chain", "ChainJoint", "ChainLink", "TASK_DIM", "read_chain", "description", "arm_kin",
           "arm_theta", "object_theta", "pose_matrix", "kin_names", "theta_names"]

TASK_DIM = 6
"""The task (wrench) dimension of the spatial model: the fewest moving joints an arm may have."""

_MOVING = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic"}
_FRAME_FIELDS = ("x", "y", "z", "R00", "R01", "R02", "R10", "R11", "R12", "R20", "R21", "R22")
_LINK_FIELDS = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
_INERTIA_ATTRS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
_TAGS = ("a", "b")
_PHYSICAL_RTOL = 1e-9   # slack of the semi-definite and triangle tests, relative to the largest moment


def _frozen(a):
    a = np.array(a, dtype=np.float64)
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class ChainJoint:
    """One moving joint of a chain.

    Attributes
    ----------
    name : str
        URDF joint name.
    type : str
        ``"revolute"`` (URDF revolute or continuous) or ``"prismatic"``.
    axis : ndarray, shape (3,)
        Unit joint axis in the joint frame (the child link's frame).
    origin : ndarray, shape (4, 4)
        The joint frame at zero joint value in the frame of the previous moving link (the base
        link for the first joint), fixed joints in between folded in; translation in m.
    link : str
        The child link (moving link) of the joint.
    lower, upper : float
        Position limits from the URDF's ``<limit>`` [rad or m]; −inf / +inf for a continuous
        joint or where the URDF gives none.
    velocity, effort : float
        |q̇| and |τ| limits from ``<limit velocity effort>`` [rad/s or m/s, N m or N]; +inf where
        the URDF gives none (or gives 0, which URDF readers take as "not given").
    """
    name: str
    type: str
    axis: np.ndarray
    origin: np.ndarray
    link: str
    lower: float = -math.inf
    upper: float = math.inf
    velocity: float = math.inf
    effort: float = math.inf


@dataclass(frozen=True, eq=False)
class ChainLink:
    """The inertial parameters of one moving link, links fixed to it merged in.

    Attributes
    ----------
    name : str
        URDF name of the moving link.
    mass : float
        kg.
    com : ndarray, shape (3,)
        Centre of mass in the link frame, m.
    inertia : ndarray, shape (3, 3)
        Inertia about the link frame's origin in link axes, kg m².
    merged : tuple of str
        Links attached to this one whose inertials were merged in (massless frames included): by
        fixed joints, or hanging off it behind moving joints that are not the chain's.
    locked : tuple of str
        Those moving joints, locked at 0 (a gripper's finger joints).
    """
    name: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    merged: tuple
    locked: tuple = ()

    def dynamic_parameters(self):
        """Pinocchio's order: m, m·c (3), Ixx, Ixy, Iyy, Ixz, Iyz, Izz about the link origin.

        Returns
        -------
        ndarray, shape (10,)
        """
        i = self.inertia
        return np.array([self.mass, *(self.mass * self.com),
                         i[0, 0], i[0, 1], i[1, 1], i[0, 2], i[1, 2], i[2, 2]])


@dataclass(frozen=True, eq=False)
class Chain:
    """The serial chain ``base_link`` → ``tip_link`` of a URDF file.

    Attributes
    ----------
    urdf : pathlib.Path
        The file it was read from.
    base_link, tip_link : str
        URDF link names of the chain's ends.
    joints : tuple of ChainJoint
        The moving joints from base to tip.
    links : tuple of ChainLink
        The moving links (``links[k]`` is the child of ``joints[k]``), fixed links merged in.
    tip : ndarray, shape (4, 4)
        The ``tip_link`` frame in the frame of the last moving link (fixed joints folded in), m.
    """
    urdf: Path
    base_link: str
    tip_link: str
    joints: tuple
    links: tuple
    tip: np.ndarray

    @property
    def link_names(self):
        """Names of the moving links, base to tip."""
        return tuple(link.name for link in self.links)

    def joint_limits(self):
        """The URDF limits of the moving joints, base to tip: a dict of four (n,) arrays,
        ``lower``, ``upper`` [rad or m], ``velocity`` [rad/s or m/s], ``effort`` [N m or N]
        (±inf where the URDF gives none)."""
        return {key: np.array([getattr(j, key) for j in self.joints], dtype=float)
                for key in ("lower", "upper", "velocity", "effort")}


class _Reader:
    """One URDF file, parsed, with messages that name the scenario context and the file."""

    def __init__(self, path, where):
        self.path, self.where = Path(path), where
        data = self._read()
        self.xml_links = self._strict_xml(data)
        self.robot = self._parse(data)
        self.link_map = self._unique("link", self.robot.links)
        self.joint_map = self._unique("joint", self.robot.joints)
        self.parent_joint, self.child_joints = {}, {}
        for joint in self.robot.joints:
            if joint.child in self.parent_joint:
                self.fail(f"link {joint.child!r} is the child of two joints, "
                          f"{self.parent_joint[joint.child].name!r} and {joint.name!r}; expected a tree")
            self.parent_joint[joint.child] = joint
            self.child_joints.setdefault(joint.parent, []).append(joint)

    def fail(self, what):
        raise ScenarioError(f"{self.where}: URDF {self.path}: {what}")

    def _read(self):
        if self.path.is_dir():
            self.fail("is a folder, not a file; expected a URDF file (relative to the scenario file, or absolute)")
        if not self.path.is_file():
            what = "not a regular file" if self.path.exists() else "no such file"
            self.fail(f"{what}; expected a URDF file (relative to the scenario file, or absolute)")
        try:
            if self.path.stat().st_size > MAX_URDF_BYTES:   # before it is read (a regular file)
                self.fail(f"more than the {MAX_URDF_BYTES} bytes a URDF file may have")
            data = self.path.read_bytes()
        except OSError as exc:
            self.fail(f"cannot be read ({exc.strerror or exc})")
        if len(data) > MAX_URDF_BYTES:   # it grew meanwhile
            self.fail(f"more than the {MAX_URDF_BYTES} bytes a URDF file may have")
        return data

    def _strict_xml(self, data):
        from lxml import etree
        parser = etree.XMLParser(resolve_entities=False, no_network=True, remove_comments=True)
        try:
            root = etree.fromstring(data, parser=parser)
        except etree.XMLSyntaxError as exc:
            self.fail(f"not XML: {exc}; expected a URDF <robot> document")
        if root.tag != "robot":
            self.fail(f"root element <{root.tag}>; expected <robot>")
        return {el.get("name"): el for el in root.findall("link")}

    def _parse(self, data):
        try:
            import yourdfpy
        except ImportError:  # pragma: no cover - yourdfpy is a dependency
            self.fail('reading URDF needs yourdfpy: pip install yourdfpy')
        try:
            return yourdfpy.URDF.load(io.BytesIO(data), build_scene_graph=False,
                                      build_collision_scene_graph=False, load_meshes=False,
                                      load_collision_meshes=False,
                                      filename_handler=yourdfpy.filename_handler_null).robot
        except (KeyError, AttributeError, ValueError, TypeError, IndexError) as exc:
            self.fail(f"not a valid URDF ({type(exc).__name__}: {exc}); expected every <link> and "
                      "<joint> with a name, every joint with <parent link> and <child link>")

    def _unique(self, kind, items):
        found = {}
        for item in items:
            if item.name in found:
                self.fail(f"two <{kind}> elements named {item.name!r}; expected unique names")
            found[item.name] = item
        return found

    def require_link(self, role, name):
        if name not in self.link_map:
            known = sorted(self.link_map)
            shown = ", ".join(known[:12]) + (", ..." if len(known) > 12 else "")
            self.fail(f"{role} {name!r} is not a link of this file; expected one of: {shown}")

    def path_joints(self, base_link, tip_link):
        """Joints from base_link down to tip_link, in order."""
        joints, link, seen = [], tip_link, {tip_link}
        while link != base_link:
            joint = self.parent_joint.get(link)
            if joint is None:
                self.fail(f"tip_link {tip_link!r} is not a descendant of base_link {base_link!r}: going up "
                          f"from it ends at the root link {link!r}; expected a chain from base_link to tip_link")
            if joint.parent not in self.link_map:
                self.fail(f"joint {joint.name!r} has parent link {joint.parent!r}, which has no <link>")
            link = joint.parent
            if link in seen:
                self.fail(f"the joints above {tip_link!r} form a cycle through link {link!r}; expected a tree")
            seen.add(link)
            joints.append(joint)
        return joints[::-1]

    def check_joint(self, joint):
        kind = joint.type
        if kind in ("floating", "planar"):
            self.fail(f"joint {joint.name!r} is {kind}; expected revolute, continuous, prismatic or "
                      "fixed joints between base_link and tip_link")
        if kind != "fixed" and kind not in _MOVING:
            self.fail(f"joint {joint.name!r} has type {kind!r}; expected revolute, continuous, "
                      "prismatic or fixed")
        if kind != "fixed" and joint.mimic is not None:
            self.fail(f"joint {joint.name!r} is a mimic joint (of {joint.mimic.joint!r}); expected "
                      "independent joints only")
        origin = self.origin(joint)
        if kind == "fixed":
            return origin, None
        axis = np.asarray(joint.axis, dtype=np.float64)
        norm = float(np.linalg.norm(axis)) if axis.shape == (3,) else float("nan")
        if not (math.isfinite(norm) and norm > 1e-12):
            self.fail(f"joint {joint.name!r} has axis {joint.axis}; expected 3 finite numbers, not all zero")
        return origin, axis / norm

    def limits(self, joint):
        """(lower, upper, velocity, effort) of a moving joint (see ``ChainJoint``)."""
        limit = joint.limit
        lower, upper, velocity, effort = -math.inf, math.inf, math.inf, math.inf
        if limit is not None:
            def value(name, attr):
                v = getattr(limit, attr, None)
                if v is None:
                    return None
                v = float(v)
                if not math.isfinite(v):
                    self.fail(f"joint {joint.name!r} has <limit {name}={v}>; expected a finite number")
                return v
            lo, up = value("lower", "lower"), value("upper", "upper")
            vel, eff = value("velocity", "velocity"), value("effort", "effort")
            if joint.type != "continuous" and lo is not None and up is not None and (lo, up) != (0.0, 0.0):
                if lo > up:
                    self.fail(f"joint {joint.name!r} has <limit lower={lo:g} upper={up:g}>; expected lower <= upper")
                lower, upper = lo, up
            if vel is not None and vel > 0:
                velocity = vel
            if eff is not None and eff > 0:
                effort = eff
        return lower, upper, velocity, effort

    def origin(self, joint):
        origin = np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=np.float64)
        if not np.all(np.isfinite(origin)):
            self.fail(f"joint {joint.name!r} has a non-finite <origin>; expected finite xyz and rpy")
        return origin

    def inertial(self, name):
        """(mass, com, inertia about the COM in the link frame) of one link; None if massless."""
        inertial = self.link_map[name].inertial
        if inertial is None:
            return None
        element = self.xml_links[name].find("inertial")
        mass_el, inertia_el = element.find("mass"), element.find("inertia")
        if mass_el is None or mass_el.get("value") is None:
            self.fail(f"link {name!r} has an <inertial> without <mass value=...>; expected a mass in kg "
                      "(or no <inertial> at all for a massless frame)")
        missing = [a for a in _INERTIA_ATTRS if inertia_el is None or inertia_el.get(a) is None]
        if missing:
            self.fail(f"link {name!r} has an <inertial> without <inertia {' '.join(missing)}>; expected "
                      f"all of {', '.join(_INERTIA_ATTRS)} (kg m^2)")
        mass, inertia = float(inertial.mass), np.asarray(inertial.inertia, dtype=np.float64)
        origin = np.eye(4) if inertial.origin is None else np.asarray(inertial.origin, dtype=np.float64)
        if not (math.isfinite(mass) and np.all(np.isfinite(inertia)) and np.all(np.isfinite(origin))):
            self.fail(f"link {name!r} has non-finite inertial data; expected finite numbers")
        if mass < 0 or (mass == 0 and np.any(inertia != 0)):
            self.fail(f"link {name!r} has mass {mass:g} kg; expected a mass > 0 (a link with mass 0 must "
                      "have a zero inertia, or no <inertial>)")
        problem = _unphysical(inertia)
        if problem:
            self.fail(f"link {name!r} has an inertia that is not physical ({problem}); expected a "
                      "symmetric positive semi-definite tensor about the centre of mass whose principal "
                      "moments satisfy the triangle inequality")
        if mass == 0:
            return None
        rotation = origin[:3, :3]
        return mass, origin[:3, 3], rotation @ inertia @ rotation.T

    def merged_link(self, name, joint_name, chain_joints=frozenset()):
        """The moving link ``name`` with every link attached to it merged in: links on fixed joints,
        and links hanging off it behind moving joints that are not the chain's (a gripper's
        fingers), those joints locked at their neutral position 0 (rad or m), as Pinocchio's
        ``buildReducedModel`` locks them. ``chain_joints`` names the chain's moving joints: the
        one below this link leads to the rest of the chain, which is not merged."""
        mass, first, second, merged, locked = 0.0, np.zeros(3), np.zeros((3, 3)), [], []
        stack, seen = [(name, np.eye(4))], {name}
        while stack:
            link, pose = stack.pop()
            part = self.inertial(link)
            if part is not None:
                m, c_local, i_local = part
                rotation = pose[:3, :3]
                c = pose[:3, :3] @ c_local + pose[:3, 3]
                mass += m
                first += m * c
                second += rotation @ i_local @ rotation.T + m * (c @ c * np.eye(3) - np.outer(c, c))
            for joint in self.child_joints.get(link, ()):
                if joint.name in chain_joints:
                    continue
                if joint.type != "fixed":
                    if joint.type not in _MOVING:
                        self.fail(f"joint {joint.name!r} hangs off the chain at link {link!r} and is "
                                  f"{joint.type}; expected revolute, continuous, prismatic or fixed joints "
                                  "there (they are locked at 0 and their links merged)")
                    locked.append(joint.name)
                if joint.child not in self.link_map:
                    self.fail(f"joint {joint.name!r} has child link {joint.child!r}, which has no <link>")
                if joint.child in seen:
                    self.fail(f"the joints below {name!r} reach link {joint.child!r} twice; expected a tree")
                seen.add(joint.child)
                merged.append(joint.child)
                # at joint value 0 a moving joint's frame is its origin
                stack.append((joint.child, pose @ self.origin(joint)))
        if not mass > 0:
            carriers = ", ".join(repr(x) for x in [name, *merged])
            self.fail(f"moving link {name!r} (child of joint {joint_name!r}) carries no mass: no <inertial> "
                      f"with mass > 0 on {carriers}; expected a mass > 0 on it or on a link fixed to it")
        second = 0.5 * (second + second.T)
        return ChainLink(name=name, mass=mass, com=_frozen(first / mass), inertia=_frozen(second),
                         merged=tuple(sorted(merged)), locked=tuple(sorted(locked)))


def _unphysical(inertia):
    """Why a symmetric 3×3 inertia about the COM is not physical, or '' if it is."""
    moments = np.linalg.eigvalsh(inertia)
    tol = _PHYSICAL_RTOL * max(np.abs(moments).max(), 1e-300)
    if moments[0] < -tol:
        return f"principal moments {moments.tolist()}, one negative"
    a, b, c = moments                      # ascending: a + b >= c is the binding triangle inequality
    if a + b < c - tol:
        return f"principal moments {moments.tolist()}: {a:g} + {b:g} < {c:g}"
    return ""


def read_chain(path, base_link, tip_link, where, moving_joints=None):
    """Read the serial chain from ``base_link`` to ``tip_link`` of a URDF file.

    Parameters
    ----------
    path : str or os.PathLike
        The URDF file. Meshes it references are never opened.
    base_link, tip_link : str
        Link names; ``tip_link`` must be a descendant of ``base_link``.
    where : str
        The scenario context for messages, e.g. ``"mine.toml: arms[0]"``.

    Returns
    -------
    Chain

    Raises
    ------
    pycoop.errors.ScenarioError
        The file is missing, unreadable or not URDF; a link is not in it; the chain does not
        connect the links; a floating, planar or mimic joint is in the chain; the chain has
        other than ``moving_joints`` moving joints (None: from ``TASK_DIM`` to ``MAX_ARM_JOINTS``);
        inertial data are missing, massless where a mass is needed, or not physical. The message
        names the file, the joint or link and what was expected.
    """
    reader = _Reader(path, where)
    reader.require_link("base_link", base_link)
    reader.require_link("tip_link", tip_link)
    path_joints = reader.path_joints(base_link, tip_link)
    checked = [(joint, *reader.check_joint(joint)) for joint in path_joints]
    moving = [joint.name for joint, _, axis in checked if axis is not None]
    if moving_joints is None:
        allowed = TASK_DIM <= len(moving) <= MAX_ARM_JOINTS
        expected = f"from {TASK_DIM} (the task dimension) to {MAX_ARM_JOINTS}"
    else:
        allowed, expected = len(moving) == moving_joints, f"{moving_joints}"
    if not allowed:
        listed = f" ({', '.join(moving)})" if moving else ""
        reader.fail(f"{len(moving)} moving joints between base_link {base_link!r} and tip_link "
                    f"{tip_link!r}{listed}; expected {expected}")
    joints, links, folded = [], [], np.eye(4)
    for joint, origin, axis in checked:
        folded = folded @ origin
        if axis is None:
            continue
        lower, upper, velocity, effort = reader.limits(joint)
        joints.append(ChainJoint(name=joint.name, type=_MOVING[joint.type], axis=_frozen(axis),
                                 origin=_frozen(folded), link=joint.child, lower=lower, upper=upper,
                                 velocity=velocity, effort=effort))
        links.append(reader.merged_link(joint.child, joint.name, frozenset(moving)))
        folded = np.eye(4)
    return Chain(urdf=reader.path, base_link=base_link, tip_link=tip_link, joints=tuple(joints),
                 links=tuple(links), tip=_frozen(folded))


def description(chains):
    """The structure of the spatial model (docs/model-layout.md), JSON-serialisable.

    Parameters
    ----------
    chains : sequence of two Chain
        Arm a, then arm b.

    Returns
    -------
    dict
        ``{"kind": "spatial", "task_dim": 6, "arms": [...]}``; no numbers but the joint axes.
    """
    chains = tuple(chains)
    if len(chains) != len(_TAGS):
        raise ValueError(f"chains: expected {len(_TAGS)} chains (arm a, arm b), got {len(chains)}")
    arms = []
    for tag, chain in zip(_TAGS, chains):
        arms.append({"tag": tag, "urdf": chain.urdf.name,
                     "joints": [{"name": j.name, "type": j.type, "axis": [float(x) for x in j.axis],
                                 "link": j.link} for j in chain.joints]})
    return {"kind": "spatial", "task_dim": TASK_DIM, "arms": arms}


def pose_matrix(pose, where="pose"):
    """A 4×4 homogeneous transform from ``[x, y, z, roll, pitch, yaw]``.

    Parameters
    ----------
    pose : sequence of 6 float
        Translation (m) and URDF fixed-axis angles (rad): R = Rz(yaw) Ry(pitch) Rx(roll).
    where : str
        Name of the argument for messages.

    Returns
    -------
    ndarray, shape (4, 4)
    """
    p = np.asarray(pose, dtype=np.float64)
    if p.shape != (6,) or not np.all(np.isfinite(p)):
        raise ValueError(f"{where}: expected 6 finite numbers [x, y, z, roll, pitch, yaw], got {pose!r}")
    cr, sr = math.cos(p[3]), math.sin(p[3])
    cp, sp = math.cos(p[4]), math.sin(p[4])
    cy, sy = math.cos(p[5]), math.sin(p[5])
    out = np.eye(4)
    out[:3, :3] = [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                   [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                   [-sp, cp * sr, cp * cr]]
    out[:3, 3] = p[:3]
    return out


def _frame_values(transform):
    return [*transform[:3, 3], *transform[:3, :3].ravel()]


def arm_kin(chain, base_pose, grasp_pose):
    """One arm's block of kin: base, joint1..6, tip and grasp frames, 12 values each.

    Parameters
    ----------
    chain : Chain
    base_pose : sequence of 6 float
        Pose of ``base_link`` in the world, ``[x, y, z, roll, pitch, yaw]`` (m, rad).
    grasp_pose : sequence of 6 float
        Pose of the tip frame in the object frame, same convention.

    Returns
    -------
    ndarray, shape (108,)
        9 frames × (x, y, z, R00, R01, ..., R22), rotations row-major, in the order of
        ``kin_names()`` for one arm (``kin_names()[3:111]`` for arm a).
    """
    frames = [pose_matrix(base_pose, "base"), *(j.origin for j in chain.joints), chain.tip,
              pose_matrix(grasp_pose, "grasp")]
    return np.array([v for frame in frames for v in _frame_values(frame)])


def arm_theta(chain):
    """One arm's block of Θ: per moving link Pinocchio's 10 dynamic parameters.

    Returns
    -------
    ndarray, shape (60,)
        ``link1.{m, mcx, mcy, mcz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz}``, ... ``link6``; kg, kg m, kg m².
    """
    return np.concatenate([link.dynamic_parameters() for link in chain.links])


def object_theta(mass, inertia, where="object", com=(0.0, 0.0, 0.0)):
    """The object's block of Θ from the scenario's values: Pinocchio's 10 dynamic parameters about
    the object frame's origin, as a link's (``ChainLink.dynamic_parameters``).

    Parameters
    ----------
    mass : float
        kg, > 0.
    inertia : sequence of 6 float
        About the centre of mass in object axes, the scenario's order
        ``[ixx, iyy, izz, ixy, ixz, iyz]``, kg m².
    where : str
        The scenario context for messages.
    com : sequence of 3 float
        The centre of mass c in the object frame, m.

    Returns
    -------
    ndarray, shape (10,)
        ``m, mcx, mcy, mcz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz``, the inertia moved to the frame's origin
        by the parallel-axis theorem, I_O = I_c + m(cᵀc·1 − ccᵀ).
    """
    m = float(mass)
    if not (math.isfinite(m) and m > 0):
        raise ScenarioError(f"{where}: mass {mass!r}; expected a finite mass > 0 kg")
    i = np.asarray(inertia, dtype=np.float64)
    if i.shape != (6,) or not np.all(np.isfinite(i)):
        raise ScenarioError(f"{where}: inertia {inertia!r}; expected 6 finite numbers "
                            "[ixx, iyy, izz, ixy, ixz, iyz] in kg m^2")
    c = np.asarray(com, dtype=np.float64)
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise ScenarioError(f"{where}: com {com!r}; expected 3 finite numbers [x, y, z] in m (the centre "
                            "of mass in the object frame)")
    ixx, iyy, izz, ixy, ixz, iyz = i
    about_com = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    problem = _unphysical(about_com)
    if problem:
        raise ScenarioError(f"{where}: inertia {i.tolist()} is not physical ({problem}); expected a "
                            "positive semi-definite tensor whose principal moments satisfy the triangle "
                            "inequality")
    o = about_com + m * (c @ c * np.eye(3) - np.outer(c, c))
    return np.array([m, *(m * c), o[0, 0], o[0, 1], o[1, 1], o[0, 2], o[1, 2], o[2, 2]])


def kin_names():
    """Names of the 219 kin entries, in order (docs/model-layout.md)."""
    names = ["gravity_x", "gravity_y", "gravity_z"]
    frames = ["base", *(f"joint{k}" for k in range(1, TASK_DIM + 1)), "tip", "grasp"]
    for tag in _TAGS:
        names += [f"{tag}.{frame}.{field}" for frame in frames for field in _FRAME_FIELDS]
    return names


def theta_names():
    """Names of the 130 Θ entries, in order (docs/model-layout.md)."""
    names = [f"{tag}.link{k}.{field}" for tag in _TAGS for k in range(1, TASK_DIM + 1)
             for field in _LINK_FIELDS]
    return names + [f"object.{field}" for field in _LINK_FIELDS]
