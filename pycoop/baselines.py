"""Benchmark baselines of ``pycoop bench``: MuJoCo and Pinocchio on the same two-arm model.

MuJoCo and Pinocchio are optional extras (``pip install .[bench]``); both are imported
lazily, inside the functions, and :func:`available` says why one is missing.

The MuJoCo model (:func:`mjcf_from_scenario`)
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

__all__ = ["available", "mjcf_from_scenario", "start_state", "mujoco_step_ns", "mujoco_step_sample",
           "reset_start", "mujoco_weld_violation", "pinocchio_arm_models", "pinocchio_terms_ns", "ARM_NAMES"]

ARM_NAMES = ("a", "b")
TIMESTEP = 1e-3


def available():
    """{"mujoco": None or reason, "pinocchio": None or reason}: None when importable."""
    out = {}
    for key, module in (("mujoco", "mujoco"), ("pinocchio", "pinocchio")):
        try:
            __import__(module)
            out[key] = None
        except Exception as exc:  # ImportError, or a broken binary wheel
            out[key] = f"{type(exc).__name__}: {exc}"
    return out


def start_state(scenario):
    """(q_a, q_b, object pose) of the scenario's start: arm a on the trajectory's first
    point, arm b closing the chain, the object at ``start_pose``."""
    from ._pack import start_pose
    from .model import Model
    from .scenario import load_scenario
    scenario = load_scenario(scenario)
    model = Model(scenario)
    pose = np.asarray(start_pose(scenario), dtype=float)
    q_a = model.desired(pose, np.zeros(3), np.zeros(3))[0]
    q_b = model.dependent(q_a)
    return np.asarray(q_a, float), np.asarray(q_b, float), pose


def _f(x):
    return repr(float(x))


def _v(*xs):
    return " ".join(_f(x) for x in xs)


def mjcf_header(name, timestep, gravity, compiler=""):
    """The opening lines of our MJCF models, up to ``<worldbody>``: radians, Euler at ``timestep``
    (s), ``gravity`` (3, m/s^2), no contacts, joints without armature, damping, springs, friction
    or limits; ``compiler``: extra attributes of ``<compiler>``."""
    extra = f" {compiler}" if compiler else ""
    return [f'<mujoco model="pycoop_{name}">',
            f'  <compiler angle="radian" autolimits="true"{extra}/>',
            f'  <option timestep="{_f(timestep)}" gravity="{_v(*gravity)}" integrator="Euler">',
            '    <flag contact="disable"/>',
            '  </option>',
            '  <default>',
            '    <joint armature="0" damping="0" stiffness="0" frictionloss="0" limited="false"/>',
            '  </default>',
            '  <worldbody>']


def _diaginertia(izz):
    return _v(0.5 * izz, 0.5 * izz, izz)


def mjcf_from_scenario(scenario):
    """An MJCF model (str) of the scenario's two arms and object, at its start (see module doc).

    Names: joints ``{a,b}_q{1,2,3}``, ``obj_x``, ``obj_y``, ``obj_phi``; bodies
    ``{a,b}_link{1,2,3}``, ``object``; sites ``{a,b}_ee`` (tip of link 3) and
    ``{a,b}_grasp`` (on the object); equalities ``{a,b}_weld``; keyframe ``start``.
    qpos order: arm a's 3 joints, arm b's 3, object x, y, φ.
    A spatial scenario (arms from URDF) gets ``pycoop.baselines_spatial.mjcf_from_spatial``.
    """
    from .scenario import load_scenario
    scenario = load_scenario(scenario)
    if scenario.kind == "spatial":
        from .baselines_spatial import mjcf_from_spatial
        return mjcf_from_spatial(scenario)
    q_a, q_b, pose = start_state(scenario)
    gx, gy = scenario.gravity
    lines = mjcf_header(scenario.name, TIMESTEP, (gx, gy, 0.0))
    for name, arm, q0 in zip(ARM_NAMES, scenario.arms, (q_a, q_b)):
        x, y, th = arm.base
        indent = "    "
        for k, link in enumerate(arm.links):
            pos = _v(x, y, 0.0) if k == 0 else _v(arm.links[k - 1].length, 0.0, 0.0)
            angle = (th if k == 0 else 0.0) + q0[k]
            lines.append(f'{indent}<body name="{name}_link{k + 1}" pos="{pos}" euler="{_v(0.0, 0.0, angle)}">')
            lines.append(f'{indent}  <joint name="{name}_q{k + 1}" type="hinge" axis="0 0 1" ref="{_f(q0[k])}"/>')
            lines.append(f'{indent}  <inertial pos="{_v(link.com, 0.0, 0.0)}" mass="{_f(link.mass)}" '
                         f'diaginertia="{_diaginertia(link.inertia)}"/>')
            indent += "  "
        lines.append(f'{indent}<site name="{name}_ee" pos="{_v(arm.links[-1].length, 0.0, 0.0)}"/>')
        for k in range(len(arm.links)):
            indent = indent[:-2]
            lines.append(f"{indent}</body>")
    # object: the slide axes are in the body frame (rotated by φ0), so give them as R(φ0)ᵀ e_x, R(φ0)ᵀ e_y
    ox, oy, phi = pose
    c, s = math.cos(phi), math.sin(phi)
    lines.append(f'    <body name="object" pos="{_v(ox, oy, 0.0)}" euler="{_v(0.0, 0.0, phi)}">')
    lines.append(f'      <joint name="obj_x" type="slide" axis="{_v(c, -s, 0.0)}" ref="{_f(ox)}"/>')
    lines.append(f'      <joint name="obj_y" type="slide" axis="{_v(s, c, 0.0)}" ref="{_f(oy)}"/>')
    lines.append(f'      <joint name="obj_phi" type="hinge" axis="0 0 1" ref="{_f(phi)}"/>')
    lines.append(f'      <inertial pos="0 0 0" mass="{_f(scenario.object_mass)}" '
                 f'diaginertia="{_diaginertia(scenario.object_inertia)}"/>')
    for name, arm in zip(ARM_NAMES, scenario.arms):
        gxp, gyp, gang = arm.grasp
        lines.append(f'      <site name="{name}_grasp" pos="{_v(gxp, gyp, 0.0)}" euler="{_v(0.0, 0.0, gang)}"/>')
    lines.append('    </body>')
    lines.append('  </worldbody>')
    lines.append('  <equality>')
    for name in ARM_NAMES:
        lines.append(f'    <weld name="{name}_weld" site1="{name}_ee" site2="{name}_grasp"/>')
    lines.append('  </equality>')
    qpos = np.concatenate([q_a, q_b, pose])
    lines.append('  <keyframe>')
    lines.append(f'    <key name="start" qpos="{_v(*qpos)}"/>')
    lines.append('  </keyframe>')
    lines.append('</mujoco>')
    return "\n".join(lines) + "\n"


def _mujoco_model(scenario, integrator="Euler"):
    import mujoco
    m = mujoco.MjModel.from_xml_string(mjcf_from_scenario(scenario))
    try:
        m.opt.integrator = {"euler": mujoco.mjtIntegrator.mjINT_EULER,
                            "rk4": mujoco.mjtIntegrator.mjINT_RK4}[integrator.lower()]
    except KeyError:
        raise ValueError(f"integrator: expected 'Euler' or 'RK4', got {integrator!r}") from None
    return m


def reset_start(m, d):
    """Reset ``d`` to the keyframe ``start`` (planar and spatial MJCF both define it)."""
    import mujoco
    mujoco.mj_resetDataKeyframe(m, d, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "start"))


def mujoco_step_sample(m, d, steps):
    """ns per step of one timed run: reset ``d`` to the keyframe ``start``, then
    ``mj_step(m, d, nstep=steps)`` with zero control (looped in C)."""
    import mujoco
    reset_start(m, d)
    t0 = time.perf_counter_ns()
    mujoco.mj_step(m, d, nstep=steps)
    return (time.perf_counter_ns() - t0) / steps


def mujoco_weld_violation(m, d):
    """Per arm: (distance ee site – grasp site, m; angle between the site frames, rad), at d's state.

    Calls mj_kinematics on d (positions only)."""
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


def _median_per_step_ns(run, steps, repeats):
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter_ns()
        run()
        samples.append((time.perf_counter_ns() - t0) / steps)
    return statistics.median(samples)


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
    from .scenario import load_scenario
    scenario = load_scenario(scenario)
    m = _mujoco_model(scenario, integrator)
    d = mujoco.MjData(m)
    steps, repeats = int(steps), int(repeats)
    if steps < 1 or repeats < 1:
        raise ValueError("steps and repeats must be positive")

    reset_start(m, d)
    v0 = mujoco_weld_violation(m, d)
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
    v1 = mujoco_weld_violation(m, d)
    vg = moving_ns = None
    if check_gravity is not None:
        mg = _mujoco_model(scenario.with_overrides({"world.gravity": [float(x) for x in check_gravity]}),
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
        vg = mujoco_weld_violation(mg, dg)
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


def _link_rows(arm):
    return np.array([[l.length, l.mass, l.com, l.inertia] for l in arm.links])


def pinocchio_arm_models(scenario):
    """Per arm, (pinocchio.Model, end-effector frame id): 3 revolute-Z joints from the base
    pose, links as in the MJCF (mass at com, inertia diag(I/2, I/2, I) about it), frame
    ``ee`` at the tip of link 3, gravity (gx, gy, 0)."""
    import pinocchio as pin
    from .scenario import load_scenario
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


def _pin_terms(pin, model, data, fid, q, v):
    """The per-arm term set our generated code computes: M, C q̇ + G, J_ee and J̇_ee."""
    M = pin.crba(model, data, q)
    b = pin.nonLinearEffects(model, data, q, v)
    pin.computeJointJacobiansTimeVariation(model, data, q, v)
    pin.updateFramePlacements(model, data)
    J = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    dJ = pin.getFrameJacobianTimeVariation(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return M, b, J, dJ


def _reference_arm_terms():
    """``arm_terms`` of tests/reference_dynamics.py: importable as ``reference_dynamics`` (under
    pytest), else loaded from the source checkout around the cwd; None when neither."""
    try:
        from reference_dynamics import arm_terms
        return arm_terms
    except ImportError:
        pass
    import importlib.util
    from .generate import source_tree
    root = source_tree()
    path = None if root is None else root / "tests" / "reference_dynamics.py"
    if path is None or not path.exists():
        return None
    spec = importlib.util.spec_from_file_location("_pycoop_reference_dynamics", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.arm_terms


def pinocchio_check(scenario, q=None, dq=None):
    """Pinocchio's per-arm terms against ``tests/reference_dynamics.arm_terms`` (if importable).

    At (q, dq) per arm (default: the scenario's start, and dq = (0.7, -1.1, 1.9) rad/s).
    Returns {"a": {...}, "b": {...}} of max abs differences for M, nle (= c + G), J (rows
    vx, vy, ω) and J̇q̇; or None when the reference is not found (it lives in tests/ of the
    source checkout, not in the installed package: run from inside the checkout).
    """
    import pinocchio as pin
    from .scenario import load_scenario
    arm_terms = _reference_arm_terms()
    if arm_terms is None:
        return None
    scenario = load_scenario(scenario)
    if q is None:
        q_a, q_b, _ = start_state(scenario)
        q = (q_a, q_b)
    if dq is None:
        dq = (np.array([0.7, -1.1, 1.9]),) * 2
    out = {}
    for i, ((model, fid), arm) in enumerate(zip(pinocchio_arm_models(scenario), scenario.arms)):
        data = model.createData()
        qi, vi = np.asarray(q[i], float), np.asarray(dq[i], float)
        M, b, J, dJ = _pin_terms(pin, model, data, fid, qi, vi)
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
      ``check`` (see :func:`pinocchio_check`; None without tests/reference_dynamics.py),
      ``check_gravity`` and ``check_gravity_max_abs``: the same check with gravity replaced
      by ``check_gravity`` (the seed's is zero, which would leave G unchecked),
      ``check_max_abs`` (max over arms of the M and nle differences, or None),
      ``pinocchio_version``.
    """
    import pinocchio as pin
    from .scenario import load_scenario
    scenario = load_scenario(scenario)
    q_a, q_b, _ = start_state(scenario)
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
