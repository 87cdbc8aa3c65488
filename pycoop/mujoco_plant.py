"""MuJoCo as an independent plant of the C controller (``pycoop simulate SCENARIO --plant mujoco``).

The same C controller that ``pycoop.simulate`` runs (:class:`pycoop.Controller`, i.e. the
runtime's ``pycoop_controller_step``) closes the loop on MuJoCo's physics of the same two arms and
object: the MJCF of :func:`pycoop.mjcf.mjcf_from_spatial` (one body per moving link
with its merged inertial, the object a free body, two ``weld`` equalities at the grasps, contacts
off), started from its keyframe ``start``. Our own plant (closed-chain dynamics, rigid grasps,
RK4) is not used.

The loop, at each control tick k (t_k = k h, h = 1 / ``control.rate``), as ``pycoop_simulate``:

1. measure at the current MuJoCo state under the torque held over the last period (``mj_forward``
   with ``qfrc_applied`` = τ_{k−1}, zero before the first tick): both arms' joints and rates
   (``qpos``, ``qvel``; arm b's revolute joints wrapped as the runtime does) and the internal
   wrench f (:func:`internal_wrench`);
2. step the controller: τ_k;
3. hold τ_k (``qfrc_applied`` on the 12 arm joints) while MuJoCo advances ``substeps`` steps of
   h / ``substeps``.

Integrator: MuJoCo's ``Euler`` (semi-implicit: velocity first, then position with the new
velocity). The model has no joint damping, no actuators and no velocity-dependent passive force, so
``implicitfast`` would treat nothing implicitly that Euler does not and would give the same step at a
higher cost; RK4 is 4× the cost and MuJoCo's constraint solver (the welds) is the dominant error, not
the integration of smooth dynamics. The welds' damping is in the constraint solver (``solref``), so
no implicit damping is needed for stability.

Internal wrench from the welds (docs/conventions.md): F_i is the wrench arm i applies to the object at its
grasp point (the tip frame's origin), world axes. MuJoCo's arm equation is
M q̈ + c = τ + qfrc_constraint and ours is M q̈ + c + J_iᵀ F_i = τ, and with contacts and joint limits
off the only constraint rows touching arm i's joints are weld i's, so
J_iᵀ F_i = −(efc_Jᵀ efc_force) over weld i's rows and arm i's dofs, with J_i the geometric Jacobian
(``mj_jacSite``, world axes) of the site ``{a,b}_ee``: F_i = −J_i⁻ᵀ (that generalized force).
Then D_iᵀF_i = (f_i, m_i + r_i × f_i) with r_i from the object frame's origin (the object body's
frame; its COM sits at ``[object] com`` in it) to the tip site, and f = ½ R̃ᵀ (D_aᵀF_a − D_bᵀF_b) in
the object frame (R_o the object body's rotation).
"""
import math
import sys
import time

import numpy as np

from . import defaults as _defaults
from .defaults import with_starts
from ._abi import wrap_angles
from .controller import Controller, ControllerError
from .errors import SingularConfigurationError
from .limits import tick_count
from .mjcf import arm_names, mjcf_from_spatial, mujoco_spatial_model, require_spatial, reset_start
from .model import pack_theta
from .scenario import load_scenario
from .simulation import SimResult

__all__ = ["INTEGRATOR", "DEFAULT_SUBSTEPS", "MujocoPlant", "grasp_wrenches", "internal_wrench",
           "object_wrench", "rigid_weld_forces", "simulate_mujoco", "require_mujoco"]

#: MuJoCo's integrator of the plant (module doc: why Euler).
INTEGRATOR = "Euler"
#: MuJoCo steps per control period by default (h / 4 = 0.25 ms at 1 kHz).
DEFAULT_SUBSTEPS = 4

_HINT = 'the MuJoCo plant needs mujoco: pip install "pycoop[bench]"'


def require_mujoco():
    """The ``mujoco`` module, or ImportError saying how to install it."""
    try:
        import mujoco
    except ImportError as exc:
        raise ImportError(_HINT) from exc
    return mujoco


class MujocoPlant:
    """A compiled MuJoCo model of a spatial scenario with the name look-ups the loop needs.

    Parameters
    ----------
    scenario : Scenario or str
        A spatial scenario (arms from URDF).
    substeps : int
        MuJoCo steps per control period (timestep h / substeps).
    weld_solref, weld_solimp : sequence of float, optional
        The welds' ``solref`` (time constant s, damping ratio) and ``solimp`` (d0, d_width, width m,
        midpoint, power); default MuJoCo's ((0.02, 1), (0.9, 0.95, 0.001, 0.5, 2)).
    model : pycoop.Model, optional
        The scenario's model (to solve the start's closure).
    """

    def __init__(self, scenario, substeps=DEFAULT_SUBSTEPS, weld_solref=None, weld_solimp=None, model=None):
        mujoco = require_mujoco()
        self.scenario = scenario = with_starts(scenario)
        require_spatial(scenario)
        if int(substeps) != substeps or substeps < 1:
            raise ValueError(f"substeps: expected a positive integer, got {substeps!r}")
        self.substeps = int(substeps)
        self.period = 1.0 / scenario.sections["control"]["rate"]
        xml = mjcf_from_spatial(scenario, model, weld_solref)
        self.m = m = mujoco_spatial_model(scenario, INTEGRATOR, xml=xml, timestep=self.period / self.substeps)
        m.opt.jacobian = mujoco.mjtJacobian.mjJAC_DENSE   # efc_J dense: rows read directly
        if weld_solimp is not None:
            solimp = np.asarray(weld_solimp, float)
            if solimp.shape != (5,):
                raise ValueError(f"weld_solimp: expected 5 numbers (d0, d_width, width, midpoint, power), "
                                 f"got {weld_solimp!r}")
            m.eq_solimp[:] = solimp
        self.d = mujoco.MjData(m)
        obj = mujoco.mjtObj
        names = arm_names(scenario)
        self.n = len(scenario.chains[0].joints)
        self.eq = [mujoco.mj_name2id(m, obj.mjOBJ_EQUALITY, f"{a}_weld") for a in names]
        self.ee = [mujoco.mj_name2id(m, obj.mjOBJ_SITE, f"{a}_ee") for a in names]
        self.grasp = [mujoco.mj_name2id(m, obj.mjOBJ_SITE, f"{a}_grasp") for a in names]
        self.dofs = [np.array([m.jnt_dofadr[mujoco.mj_name2id(m, obj.mjOBJ_JOINT, f"{a}_q{k + 1}")]
                               for k in range(len(chain.joints))]) for a, chain in zip(names, scenario.chains)]
        self.object = mujoco.mj_name2id(m, obj.mjOBJ_BODY, "object")
        self.object_dofs = np.arange(m.jnt_dofadr[mujoco.mj_name2id(m, obj.mjOBJ_JOINT, "object")], m.nv)
        # the arms after arm a report revolute angles wrapped, as the runtime's closure gives them
        self.revolute = np.concatenate([np.zeros(self.n, bool)] + [
            np.array([j.type != "prismatic" for j in chain.joints]) for chain in scenario.chains[1:]])
        self.joint_dofs = np.concatenate(self.dofs)
        self.reset()

    def reset(self):
        """Back to the keyframe ``start``, zero applied force, kinematics and forces computed."""
        import mujoco
        reset_start(self.m, self.d)
        self.d.qfrc_applied[:] = 0.0
        mujoco.mj_forward(self.m, self.d)

    def joints(self):
        """(q, dq): every arm's joints (arm order, rad; the revolute joints of the arms after arm a
        wrapped to [−π, π] as the runtime reports them) and rates (rad/s)."""
        q = self.d.qpos[self.joint_dofs].copy()
        q[self.revolute] = wrap_angles(q[self.revolute])
        return q, self.d.qvel[self.joint_dofs].copy()

    def measure(self, tau):
        """``mj_forward`` at the current state with τ (2n, N m) applied on the arm joints; returns
        (q, dq, f) as the controller takes them."""
        import mujoco
        self.apply(tau)
        mujoco.mj_forward(self.m, self.d)
        q, dq = self.joints()
        return q, dq, internal_wrench(self)

    def apply(self, tau):
        self.d.qfrc_applied[:] = 0.0
        self.d.qfrc_applied[self.joint_dofs] = tau

    def advance(self, tau):
        """Hold τ over one control period (``substeps`` MuJoCo steps)."""
        import mujoco
        self.apply(tau)
        mujoco.mj_step(self.m, self.d, nstep=self.substeps)

    def weld_violation(self):
        """(max distance between the ee and grasp sites, m; max angle between them, rad) over both
        welds, at the current kinematics."""
        d = self.d
        dist, angle = 0.0, 0.0
        for i, j in zip(self.ee, self.grasp):
            dist = max(dist, float(np.linalg.norm(d.site_xpos[i] - d.site_xpos[j])))
            r = d.site_xmat[i].reshape(3, 3).T @ d.site_xmat[j].reshape(3, 3)
            axis = 0.5 * np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
            angle = max(angle, math.atan2(float(np.linalg.norm(axis)), 0.5 * (np.trace(r) - 1.0)))
        return dist, angle


def _weld_rows(plant, arm):
    import mujoco
    d = plant.d
    rows = np.flatnonzero((d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY) & (d.efc_id == plant.eq[arm]))
    if rows.size != 6:
        raise RuntimeError(f"weld {arm}: expected 6 active constraint rows, found {rows.size}")
    return rows


def _efc_jacobian(plant):
    d = plant.d
    return np.asarray(d.efc_J).reshape(-1, plant.m.nv)[:d.nefc]


def _weld_generalized(plant, arm, efc_force=None):
    """efc_Jᵀ efc_force over weld ``arm``'s rows: the weld's generalized force on all dofs (nv)."""
    rows = _weld_rows(plant, arm)
    force = plant.d.efc_force if efc_force is None else efc_force
    return _efc_jacobian(plant)[rows].T @ force[rows]


def rigid_weld_forces(plant):
    """MuJoCo's constraint forces in the rigid limit at the current state (nefc): the solution of
    A λ = a_ref − J q̈_smooth with A = J M⁻¹ Jᵀ, i.e. the soft model's (A + R) λ = a_ref − J q̈_smooth
    without its regulariser R (``efc_R``). Needs ``mj_forward`` at the state."""
    import mujoco
    m, d = plant.m, plant.d
    jac = _efc_jacobian(plant)
    minv_jt = np.zeros((d.nefc, m.nv))
    mujoco.mj_solveM(m, d, minv_jt, np.ascontiguousarray(jac))
    a = jac @ minv_jt.T
    return np.linalg.solve(a, d.efc_aref[:d.nefc] - jac @ d.qacc_smooth)


def grasp_wrenches(plant, efc_force=None):
    """(2, 6): F_a, F_b, the wrench each arm applies to the object at its tip site, world axes
    (fx, fy, fz, mx, my, mz; N, N m), from weld i's constraint force on arm i's joints (module doc).
    Needs ``mj_forward`` (or a step) at the state; ``efc_force``: constraint forces to use instead
    of MuJoCo's (e.g. :func:`rigid_weld_forces`)."""
    import mujoco
    m, d = plant.m, plant.d
    out = np.zeros((len(plant.dofs), 6))
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    for arm in range(len(plant.dofs)):
        generalized = _weld_generalized(plant, arm, efc_force)[plant.dofs[arm]]
        mujoco.mj_jacSite(m, d, jacp, jacr, plant.ee[arm])
        jac = np.vstack([jacp, jacr])[:, plant.dofs[arm]]
        # τ = Jᵀ(−F): solved in least squares for an arm with more than 6 joints (exact: Jᵀ has full
        # column rank and the weld's generalized force lies in its range)
        out[arm] = -np.linalg.lstsq(jac.T, generalized, rcond=None)[0]
    return out


def _at_origin(plant, F):
    """D_iᵀF_i for every arm (N, 6): each wrench moved from its tip site to the object frame's origin."""
    d = plant.d
    origin = d.xpos[plant.object]
    out = np.array(F, float)
    for arm in range(len(out)):
        r = d.site_xpos[plant.ee[arm]] - origin
        out[arm, 3:] += np.cross(r, out[arm, :3])
    return out


def internal_wrench(plant, F=None):
    """The internal wrenches f_j = ū − u_j, u_i = R̃ᵀD_iᵀF_i, j = b, c, … (6 per arm after arm a:
    object frame, at its origin; N, N m; two arms: f = ½ R̃ᵀ(D_aᵀF_a − D_bᵀF_b); docs/redundancy.md)
    from MuJoCo's welds (``F``: :func:`grasp_wrenches`, computed if not given)."""
    F = grasp_wrenches(plant) if F is None else F
    moved = _at_origin(plant, F)
    rot = plant.d.xmat[plant.object].reshape(3, 3)
    local = np.concatenate([moved[:, :3] @ rot, moved[:, 3:] @ rot], axis=1)   # u_i, object axes
    return np.concatenate([local.mean(axis=0) - u for u in local[1:]])


def object_wrench(plant, efc_force=None):
    """The welds' total wrench on the object at its frame's origin, world axes (6: N, N m), from
    the object's side of the constraint rows (free joint at the body's frame: linear dofs in world
    axes, angular in body axes). Rigidly welded it equals D_aᵀF_a + D_bᵀF_b (a consistency check of :func:`grasp_wrenches`)."""
    total = sum(_weld_generalized(plant, arm, efc_force)[plant.object_dofs] for arm in range(len(plant.dofs)))
    rot = plant.d.xmat[plant.object].reshape(3, 3)
    return np.concatenate([total[:3], rot @ total[3:]])


def _check_no_disturbance(scenario):
    dist = scenario.sections.get("disturbance", {})
    bad = [k for k in ("arm_offset", "arm_amplitude", "object_offset", "object_amplitude")
           if np.any(np.asarray(dist.get(k, 0.0), float) != 0.0)]
    if bad:
        raise ValueError(f"{scenario.source}: the MuJoCo plant applies no disturbances; set "
                         + ", ".join(f"disturbance.{k}" for k in bad) + " to zero (or use --plant model)")


def simulate_mujoco(scenario, substeps=DEFAULT_SUBSTEPS, weld_solref=None, weld_solimp=None, overrides=None,
                    progress=False):
    """Run the C controller of a spatial scenario on MuJoCo's plant (module doc).

    Parameters
    ----------
    scenario : Scenario, str or path
        A spatial scenario without disturbances (the MuJoCo plant applies none).
    substeps, weld_solref, weld_solimp : see :class:`MujocoPlant`.
    overrides : dict of ``"section.key": value``, optional
    progress : bool
        Print percent done to stderr.

    Returns
    -------
    SimResult
        As ``pycoop.simulate``'s; ``closure`` is the larger of the welds' violations in m and rad
        (the two are in ``extra["weld_distance_m"]``, ``extra["weld_angle_rad"]``), ``extra["plant"]``
        describes the MuJoCo model. A refused controller step or a state beyond ``sim.max_speed`` /
        ``sim.max_force`` ends the run with ``diverged`` set.
    """
    require_mujoco()
    scenario = load_scenario(scenario)
    if overrides:
        scenario = scenario.with_overrides(dict(overrides))
    derived = _defaults.derive(scenario)
    scenario = _defaults.resolve(scenario)
    _check_no_disturbance(scenario)
    plant = MujocoPlant(scenario, substeps, weld_solref, weld_solimp)
    ctrl = Controller(scenario)
    library = ctrl._packed.library
    sim = scenario.sections["sim"]
    steps = tick_count(scenario)
    n, nj, nt, p = ctrl.n_coordinates, ctrl.n_joints, ctrl.n_force, len(ctrl.theta_names)
    rows = {"t": (), "q": (nj,), "dq": (n,), "q_d": (n,), "dq_d": (n,), "f": (nt,), "f_d": (nt,),
            "tau": (nj,), "theta_hat": (p,), "closure": ()}
    arr = {k: np.full((steps + 1,) + s, np.nan) for k, s in rows.items()}
    dist, angle = np.full(steps + 1, np.nan), np.full(steps + 1, np.nan)
    tau = np.zeros(nj)
    independent = list(library.manifest["coordinate_joint"][:n])   # the rates SimResult keeps (as simulate)
    diverged, cause, fail = False, "", float("nan")
    h = plant.period
    start = time.perf_counter()
    done = -1
    for k in range(steps + 1):
        t = k * h
        q, dq, f = plant.measure(tau)
        arr["t"][k], arr["q"][k], arr["dq"][k], arr["f"][k] = t, q, dq[independent], f
        arr["theta_hat"][k] = ctrl.estimates()
        dist[k], angle[k] = plant.weld_violation()
        arr["closure"][k] = max(dist[k], angle[k])
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq)) and np.all(np.isfinite(f))):
            diverged, cause = True, "a non-finite value appeared"
        elif np.max(np.abs(dq)) > sim["max_speed"]:
            diverged, cause = True, f"a divergence bound was exceeded (|q̇| > sim.max_speed = {sim['max_speed']:g})"
        elif np.max(np.abs(f)) > sim["max_force"]:
            diverged, cause = True, f"a divergence bound was exceeded (|f| > sim.max_force = {sim['max_force']:g})"
        else:
            try:
                tau = ctrl.step(t, q, dq, f)
            except (ControllerError, SingularConfigurationError) as exc:
                diverged, cause = True, str(exc)
        if diverged:
            fail = t
            break
        c = ctrl._c
        arr["q_d"][k], arr["dq_d"][k], arr["f_d"][k] = c.q_d[:n], c.dq_d[:n], c.f_d[:nt]
        arr["tau"][k] = tau
        done = k
        if progress and k % 500 == 0:
            print(f"\r  {100 * k / max(steps, 1):5.1f} %", end="", file=sys.stderr, flush=True)
        if k < steps:
            plant.advance(tau)
    if progress:
        print(file=sys.stderr)
    wall = time.perf_counter() - start
    keep = max(done + 1, 1)
    cut = {k: v[:keep] for k, v in arr.items()}
    result = SimResult(**cut, theta_names=tuple(library.manifest["theta_names"]),
                       theta_true=pack_theta(scenario, library=library), scenario=scenario, wall_time=wall,
                       diverged=diverged, cause=cause, fail_time=fail,
                       coordinate_joint=tuple(library.manifest["coordinate_joint"]))
    m = plant.m
    result.extra.update({
        "weld_distance_m": dist[:keep], "weld_angle_rad": angle[:keep],
        "plant": {"name": "mujoco", "integrator": INTEGRATOR, "timestep_s": float(m.opt.timestep),
                  "substeps": plant.substeps, "weld_solref": [float(x) for x in m.eq_solref[plant.eq[0]]],
                  "weld_solimp": [float(x) for x in m.eq_solimp[plant.eq[0]]]}})
    if derived is not None and derived.values:
        result.extra["derived_gains"] = derived.as_dict()
    return result
