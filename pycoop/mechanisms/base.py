"""What every kind of mechanism provides (docs/adding-a-kind.md).

A kind is one object (a ``Mechanism`` subclass, one module per kind) that the rest of pycoop
asks for whatever differs between kinds: its schema and parsing, its model library, how a
scenario packs into the kernels' ``kin`` and Θ, its reference, its start, its force channels
and a set of **capabilities** — what it can do that another kind may not. A caller asks the
mechanism (a method) or tests a capability (:meth:`Mechanism.has`); none tests a kind's name.
"""

__all__ = ["Mechanism", "CAPABILITIES", "fill", "force_reference"]

#: The capabilities a kind may have, and what each means.
CAPABILITIES = {
    "closed_form_desired": "arm a's desired joints in closed form (Model.desired)",
    "newton_closure": "arm b's closure solved by the runtime's Newton from a warm start",
    "sampled_path": "its desired path sampled by Newton (pycoop.desired_path, pycoop.feasibility)",
    "frames_3d": "a frames kernel, so that its arms can be drawn in 3-D",
    "placement": "starts chosen by inverse kinematics at an object pose (pycoop.placement)",
    "urdf_arms": "arms read from URDF files: their joint velocity, effort and position limits and meshes",
    "mujoco_plant": "a MuJoCo model of its URDF arms (--plant mujoco)",
    "generated_model": "a model generated for its own description (pycoop generate)",
}


def fill(dst, values):
    """Copy ``values`` into the first entries of the ctypes array ``dst``."""
    values = list(values)
    dst[:len(values)] = values


def force_reference(reference, scenario):
    """Fill the desired internal force of a ``pycoop_reference`` from ``[desired_force]``."""
    fd = scenario.sections["desired_force"]
    fill(reference.force_offset, fd["offset"])
    fill(reference.force_amplitude, fd["amplitude"])
    reference.force_period = fd["period"]


class Mechanism:
    """One kind of mechanism. Subclasses set the class attributes and implement the methods.

    Attributes
    ----------
    name : str
        The kind's name (``Scenario.kind``), e.g. ``"planar"``.
    capabilities : frozenset of str
        Keys of ``CAPABILITIES``.
    schema : dict
        {section: {key: spec}} (``pycoop.schema.spec``).
    channels : tuple of pycoop.units.ForceChannel
        The internal force's channels (n_task of them).
    object_inertia_entries : tuple of str
        The object's inertia entries of Θ (``object.<entry>``), in ``[object] inertia``'s order.
    """

    name = ""
    capabilities = frozenset()
    schema = {}
    channels = ()
    object_inertia_entries = ()

    def __repr__(self):
        return f"<mechanism {self.name}>"

    def __reduce__(self):   # pickled by reference: the module's KIND
        return "KIND"

    def channels_for(self, n_force):
        """The channels of an internal wrench of ``n_force`` entries, or None where this kind has
        none of that size."""
        return self.channels if len(self.channels) == n_force else None

    def has(self, capability):
        """Whether this kind has ``capability`` (a key of ``CAPABILITIES``)."""
        if capability not in CAPABILITIES:
            raise ValueError(f"capability {capability!r}: unknown; expected one of {', '.join(CAPABILITIES)}")
        return capability in self.capabilities

    # ---- parsing (pycoop.scenario.load_scenario) ----
    def claims(self, raw):
        """Whether a raw (parsed TOML) scenario is of this kind."""
        raise NotImplementedError

    def build(self, raw, name, source, base_dir):
        """The validated ``Scenario`` of a raw scenario of this kind (ScenarioError naming the key)."""
        raise NotImplementedError

    def raw_tables(self, scenario):
        """The mechanism's tables (world, arms, object) of ``scenario`` as raw values, for
        ``Scenario.with_overrides`` to rebuild from."""
        raise NotImplementedError

    def theta_names(self, scenario):
        """Names of Θ in the generated layout's order, from the description alone."""
        raise NotImplementedError

    def unresolved(self, scenario):
        """The keys of ``scenario`` left "auto" that its model needs chosen first (e.g. an arm's
        ``start``, chosen by ``pycoop.defaults.with_starts``); empty when it can be modelled."""
        raise NotImplementedError

    def joints(self, scenario):
        """Joints per arm."""
        raise NotImplementedError

    # ---- the model (pycoop.model) ----
    def library_for(self, scenario, **where):
        """The compiled model library of ``scenario``; a kind with ``generated_model`` takes
        ``out``, ``name``, ``prefix`` (the folder, model name and symbol prefix to generate into)."""
        raise NotImplementedError

    def pack_kin(self, scenario, library):
        """The kernels' kin vector of ``scenario``."""
        raise NotImplementedError

    def pack_theta(self, scenario, object_mass, object_inertia, arm_scale, library, object_com=None):
        """Θ of ``scenario`` (its true values where the estimates are None; ``object_com``, m, for a
        kind whose object has a centre of mass off its frame)."""
        raise NotImplementedError

    def warm_start(self, scenario, n):
        """The first warm start of arm b's closure (n values; unread by a closed form)."""
        raise NotImplementedError

    def object_state(self, out):
        """(pose, velocity) of the object from the ``object_state`` kernel's outputs."""
        raise NotImplementedError

    # ---- the run (pycoop._pack) ----
    def reference_struct(self, scenario, model):
        """The ``pycoop_reference`` of ``scenario``: its desired path and internal force."""
        raise NotImplementedError

    def start_q(self, scenario, model):
        """Arm a's joints at the start (where its path begins)."""
        raise NotImplementedError

    def closure_start(self, scenario, model):
        """Arm b's joints closing the chain at the start, or None where the kernels close it."""
        raise NotImplementedError

    # ---- for kinds whose kernels close the chain (pycoop.model.ClosedFormClosure) ----
    def start_pose(self, scenario):
        """The object's pose at the path's first point (t = 0)."""
        raise NotImplementedError

    def reach_report(self, scenario):
        """Why an unreachable start is out of reach ('; ...'), or ''."""
        raise NotImplementedError

    def desired_pose(self, scenario, t):
        """(pose, velocity, acceleration) of the object's desired path at time t (s)."""
        raise NotImplementedError

    def sizes(self, scenario):
        """(independent coordinates, joints of every arm) of the model of ``scenario``, from its
        description alone (docs/redundancy.md)."""
        n = self.joints(scenario)
        return n, 2 * n

    def solved_joints(self, scenario):
        """Per arm the 0-based indices of the joints that carry its grasp: all of them, but for an
        arm that holds some at their start values (docs/redundancy.md)."""
        return [tuple(range(self.joints(scenario)))] * len(scenario.arms)

    # ---- limits and drawing ----
    def levers(self, scenario, i):
        """(joint-to-joint lengths (m), link masses (kg), grasp distance (m)) of arm ``i``, for
        the derived torque limits (``pycoop.limits``)."""
        raise NotImplementedError

    def object_poses_3d(self, pose):
        """(positions (k, 3), rotations (k, 3, 3)) of the object from ``Model.object_state``'s
        batched pose."""
        raise NotImplementedError

    def arm_points(self, scenario, model, q_a, q_b):
        """World points (2, k, m, 3) of both arms' base, joints and tip at joints (k, n) each, m."""
        raise NotImplementedError

    def scene(self, scenario):
        """(base poses (6 values each: x y z roll pitch yaw), gravity (3,), grasp offsets (3,) in
        the object frame) of the mechanism in 3-D, for drawing."""
        raise NotImplementedError
