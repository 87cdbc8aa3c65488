"""A second formulation of the spatial closed chain: one Pinocchio model, ``pin.constraintDynamics``.

Arm a, arm b (renamed ``b:…``) and the object as a free-flyer joint with its inertia at the joint
origin (the COM) form one kinematic tree; two CONTACT_6D RigidConstraintModels tie each tool frame
to the object's grasp frame. Pinocchio then assembles and solves the constrained dynamics itself
(its own object dynamics, its own constraint Jacobians and drifts), so agreeing with
:class:`reference_spatial.SpatialReference` tests that KKT assembly, not only its solve.

Pinocchio's constrained equation is M q̈ + h = τ + J_cᵀ λ with J_c the constraint Jacobian of
frame 1 (the arm's tip) relative to frame 2 (the object's grasp frame), λ in the LOCAL axes of
frame 1: λ is the wrench the object applies on the tip, so F_i = −(R_tip λ_lin, R_tip λ_ang).
The free-flyer's velocity is (v, ω) in the object's own axes; its acceleration output is the
spatial one, so the COM's classical acceleration is R (a_lin + ω × v).
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from reference_spatial import Accelerations, SpatialReference

__all__ = ["ContactReference"]


class ContactReference:
    """The chain of ``ref`` (a :class:`SpatialReference`) as one model with two 6-D constraints."""

    def __init__(self, ref: SpatialReference):
        self.ref = ref
        arm_a, arm_b = ref.arms
        model_b = pin.Model(arm_b.model)
        for k in range(len(model_b.frames)):
            model_b.frames[k].name = "b:" + model_b.frames[k].name
        for j in range(model_b.njoints):
            model_b.names[j] = "b:" + model_b.names[j]
        model = pin.appendModel(arm_a.model, model_b, 0, pin.SE3.Identity())
        self.object_joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "object")
        model.appendBodyToJoint(self.object_joint, pin.Inertia(ref.mass, np.zeros(3), ref.inertia),
                                pin.SE3.Identity())
        model.gravity = pin.Motion(np.concatenate([ref.gravity, np.zeros(3)]))
        self.model = model
        self.data = model.createData()
        self.constraints = pin.StdVec_RigidConstraintModel()
        for arm, prefix, grasp in ((arm_a, "", ref.grasp[0]), (arm_b, "b:", ref.grasp[1])):
            tip = arm.model.frames[arm.tip_frame]
            joint = model.getJointId(prefix + arm.model.names[tip.parentJoint])
            self.constraints.append(pin.RigidConstraintModel(
                pin.ContactType.CONTACT_6D, model, joint, tip.placement, self.object_joint, grasp,
                pin.ReferenceFrame.LOCAL))
        self.constraint_data = pin.StdVec_RigidConstraintData()
        for c in self.constraints:
            self.constraint_data.append(c.createData())
        pin.initConstraintDynamics(model, self.data, self.constraints, self.constraint_data)
        self.prox = pin.ProximalSettings(1e-14, 0.0, 1)

    def configuration(self, q_a, q_b, dq_a):
        """(q (19,), v (18,)) of the combined model at a closed state of ``ref``."""
        pose_o = self.ref.object_pose(q_a)
        dx_o = self.ref.object_twist(q_a, dq_a)
        dq_b = self.ref.dependent_rates(q_a, q_b, dq_a)
        R = pose_o.rotation
        quat = pin.Quaternion(R).coeffs()            # (x, y, z, w)
        q = np.concatenate([q_a, q_b, pose_o.translation, quat])
        v = np.concatenate([dq_a, dq_b, R.T @ dx_o[:3], R.T @ dx_o[3:]])
        return q, v

    def forward_dynamics(self, q_a, q_b, dq_a, tau, d_t=None, d_o=None):
        """:class:`Accelerations` from ``pin.constraintDynamics`` (same arguments as the KKT reference)."""
        d_t = np.zeros(12) if d_t is None else np.asarray(d_t, float)
        d_o = np.zeros(6) if d_o is None else np.asarray(d_o, float)
        q, v = self.configuration(q_a, q_b, dq_a)
        R = self.ref.object_pose(q_a).rotation
        # d_o is a world wrench applied to the object at its COM (docs/conventions.md): the free-flyer's
        # generalised force is d_o in the object's axes.
        gen = np.concatenate([np.asarray(tau, float) - d_t, R.T @ d_o[:3], R.T @ d_o[3:]])
        ddq = pin.constraintDynamics(self.model, self.data, q, v, gen, self.constraints,
                                     self.constraint_data, self.prox)
        F = []
        for k in range(2):
            lam = self.constraint_data[k].contact_force.vector
            Rtip = self.data.oMi[self.constraints[k].joint1_id].rotation @ self.constraints[k].joint1_placement.rotation
            F.append(-np.concatenate([Rtip @ lam[:3], Rtip @ lam[3:]]))
        Fa, Fb = F
        v_lin, w_loc = v[12:15], v[15:18]
        a_lin, a_ang = ddq[12:15], ddq[15:18]
        ddx_o = np.concatenate([R @ (a_lin + np.cross(w_loc, v_lin)), R @ a_ang])
        _, _, (Da, Db) = self.ref._grasp_geometry(self.ref.object_pose(q_a))
        Rt = np.zeros((6, 6))
        Rt[:3, :3] = Rt[3:, 3:] = R
        f = 0.5 * Rt.T @ (Da.T @ Fa - Db.T @ Fb)
        return Accelerations(ddq[0:6].copy(), ddq[6:12].copy(), np.vstack([Fa, Fb]), f, ddx_o)

    def energy(self, q_a, q_b, dq_a):
        """(kinetic, potential) [J] of the combined model (arms and object), Pinocchio's own sums."""
        q, v = self.configuration(q_a, q_b, dq_a)
        return (float(pin.computeKineticEnergy(self.model, self.data, q, v)),
                float(pin.computePotentialEnergy(self.model, self.data, q)))
