"""An independent full-coordinate reference for N arms holding one object: Pinocchio models of the
arms and the object, one 6-D constraint per arm, and a KKT solve written here from Pinocchio's
crba, rnea and frame Jacobians (no derivation shared with ``symbolic/``).

Every arm is its own Pinocchio model of its URDF (``PinArm``: every joint off its chain locked at
its neutral position by ``pin.buildReducedModel``, as pycoop.urdf merges a gripper's fingers); the
object is a free-flyer body with its 10 dynamic parameters (about its frame, object axes). Arm i's
tip frame and the object's grasp-i frame coincide; LOCAL frame Jacobians and LOCAL spatial
accelerations are the constraint and its drift (as Pinocchio's CONTACT_6D):

    [M  −J_cᵀ] [a]   [τ − d − h]
    [J_c   0 ] [λ] = [   −γ    ],

λ_i the wrench on arm i's tip (tip axes), so F_i = −R̃_tip λ_i: what arm i applies to the object
at its grasp point, world axes (force, moment).
"""
import numpy as np
import pinocchio as pin


def rel_err(a, b):
    """max |a − b| / max(|b|, tiny)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


class PinArm:
    """One arm's chain ``base_link`` → ``tip_link`` of a URDF as Pinocchio models it, placed at
    ``base`` (pin.SE3 of base_link in the world) under ``gravity`` (world, m/s²)."""

    def __init__(self, path, base_link, tip_link, base, gravity, chain_joints):
        full = pin.buildModelFromUrdf(str(path))
        locked = [k for k in range(1, full.njoints) if full.names[k] not in set(chain_joints)]
        self.model = pin.buildReducedModel(full, locked, pin.neutral(full)) if locked else full
        assert [self.model.names[k] for k in range(1, self.model.njoints)] == list(chain_joints)
        self.data = self.model.createData()
        self.n = self.model.nv
        self.tip_id = self.model.getFrameId(tip_link)
        data = self.model.createData()
        pin.framesForwardKinematics(self.model, data, pin.neutral(self.model))
        # the Pinocchio root in the world: base_link's pose in the root is constant
        self.root = base * data.oMf[self.model.getFrameId(base_link)].inverse()
        self.model.gravity.linear = self.root.rotation.T @ np.asarray(gravity, float)

    def tip(self, q):
        """The tip frame's world pose (pin.SE3) at joints q."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.root * self.data.oMf[self.tip_id]


class FullCoordinates:
    """Every arm's q̈ and the grasp wrenches of N arms (``PinArm``) holding one object by
    ``grasps`` (pin.SE3 of each tip frame in the object frame), its parameters ``object_theta``
    (Pinocchio's 10, about its frame), under ``gravity``."""

    def __init__(self, arms, grasps, object_theta, gravity):
        self.arms, self.grasps = list(arms), list(grasps)
        self.obj = pin.Model()
        joint = self.obj.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "object")
        self.obj.appendBodyToJoint(joint, pin.Inertia.FromDynamicParameters(np.asarray(object_theta, float)),
                                   pin.SE3.Identity())
        self.obj.gravity.linear = np.asarray(gravity, float)
        self.grasp_ids = [self.obj.addFrame(pin.Frame(f"grasp{i}", joint, 0, g, pin.FrameType.OP_FRAME))
                          for i, g in enumerate(self.grasps)]
        self.obj_data = self.obj.createData()
        self.offsets = np.cumsum([0] + [a.n for a in self.arms])

    def object_pose(self, qt):
        """The object's world pose (pin.SE3) held by arm a at every arm's joints qt (arm order)."""
        return self.arms[0].tip(qt[:self.arms[0].n]) * self.grasps[0].inverse()

    def dynamics(self, qt, vt, tau, d_t=None, d_o=None):
        """(q̈ (n_t, arm order), F (N, 6)) at a consistent state: every arm's joints qt and rates vt
        in arm order (the tips at their grasps, J_c v = 0: both asserted to 1e-10), joint torques
        tau, joint disturbances d_t (on the side of M q̈) and a wrench d_o on the object (world
        axes, at its frame's origin)."""
        n_t, n_arms = int(self.offsets[-1]), len(self.arms)
        d_t = np.zeros(n_t) if d_t is None else d_t
        d_o = np.zeros(6) if d_o is None else d_o
        # the object moves with arm a's tip: object = tip_a · grasp_a⁻¹, body twist Ad(grasp_a) v_tip
        arm_a = self.arms[0]
        qa, va = qt[:arm_a.n], vt[:arm_a.n]
        pin.forwardKinematics(arm_a.model, arm_a.data, qa, va)
        tip_twist = pin.getFrameVelocity(arm_a.model, arm_a.data, arm_a.tip_id, pin.LOCAL)
        pose = self.object_pose(qt)
        q_obj, v_obj = pin.SE3ToXYZQUAT(pose), self.grasps[0].act(tip_twist).vector
        size = n_t + 6
        mass, rhs = np.zeros((size, size)), np.zeros(size)
        constraint, drift = np.zeros((6 * n_arms, size)), np.zeros(6 * n_arms)
        pin.crba(self.obj, self.obj_data, q_obj)
        mass[n_t:, n_t:] = np.triu(self.obj_data.M) + np.triu(self.obj_data.M, 1).T
        rot = pose.rotation
        rhs[n_t:] = -pin.rnea(self.obj, self.obj_data, q_obj, v_obj, np.zeros(6)) + np.concatenate(
            [rot.T @ d_o[:3], rot.T @ d_o[3:]])
        pin.computeJointJacobians(self.obj, self.obj_data, q_obj)
        pin.forwardKinematics(self.obj, self.obj_data, q_obj, v_obj, np.zeros(6))
        pin.updateFramePlacements(self.obj, self.obj_data)
        rotations = []
        for i, arm in enumerate(self.arms):
            sl = slice(self.offsets[i], self.offsets[i + 1])
            qi, vi = qt[sl], vt[sl]
            pin.crba(arm.model, arm.data, qi)
            mass[sl, sl] = np.triu(arm.data.M) + np.triu(arm.data.M, 1).T
            rhs[sl] = tau[sl] - d_t[sl] - pin.rnea(arm.model, arm.data, qi, vi, np.zeros(arm.n))
            pin.computeJointJacobians(arm.model, arm.data, qi)
            pin.forwardKinematics(arm.model, arm.data, qi, vi, np.zeros(arm.n))
            pin.updateFramePlacements(arm.model, arm.data)
            rows = slice(6 * i, 6 * i + 6)
            constraint[rows, sl] = pin.getFrameJacobian(arm.model, arm.data, arm.tip_id, pin.LOCAL)
            constraint[rows, n_t:] = -pin.getFrameJacobian(self.obj, self.obj_data, self.grasp_ids[i], pin.LOCAL)
            drift[rows] = (pin.getFrameAcceleration(arm.model, arm.data, arm.tip_id, pin.LOCAL).vector
                           - pin.getFrameAcceleration(self.obj, self.obj_data, self.grasp_ids[i], pin.LOCAL).vector)
            # the arm's tip and the object's grasp frame coincide on a consistent state
            world_tip = arm.root * arm.data.oMf[arm.tip_id]
            world_grasp = self.obj_data.oMf[self.grasp_ids[i]]
            assert rel_err(world_tip.homogeneous, world_grasp.homogeneous) < 1e-10
            rotations.append(world_tip.rotation)
        full_v = np.concatenate([vt, v_obj])
        assert np.max(np.abs(constraint @ full_v)) < 1e-10 * max(1.0, np.max(np.abs(full_v)))
        kkt = np.block([[mass, -constraint.T], [constraint, np.zeros((6 * n_arms, 6 * n_arms))]])
        sol = np.linalg.solve(kkt, np.concatenate([rhs, -drift]))
        lam = sol[size:].reshape(n_arms, 6)
        wrenches = np.array([-np.concatenate([r @ l[:3], r @ l[3:]]) for r, l in zip(rotations, lam)])
        return sol[:n_t], wrenches
