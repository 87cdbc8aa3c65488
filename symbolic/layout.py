"""Layout of the parameter vectors every generated function takes.

``kin`` holds the kinematic and world parameters, ``theta`` the inertial parameters
in the form in which the dynamics are linear. The names are written into
``generated/manifest.json``; the runtime packs scenarios by these names.
"""

ARMS = ("a", "b")
N_JOINTS = 3          # joints per arm
N_TASK = 3            # components of a planar wrench (fx, fy, mz)
N_POSE = 3            # object pose coordinates (x, y, φ)
#: a configuration is singular where a health measure of the kernels falls below this
#: (|det J_i|/(l1 l2) of either arm, 1 − cos²q2 of arm b's inverse kinematics); written into
#: the manifest and the model table, the one source of the value
SINGULAR_TOLERANCE = 1e-6
#: per arm: the base pose (m, m, rad), the grasp frame in the object frame as its offset (m) and
#: its orientation's cosine and sine (a unit vector: the runtime refuses c² + s² more than 1e-12
#: from 1; constants of a run, so no kernel takes sin/cos of a grasp angle), the elbow branch
#: (±1) and the link lengths (m)
ARM_KIN = ("base_x", "base_y", "base_theta", "grasp_x", "grasp_y", "grasp_cos", "grasp_sin", "elbow",
           "length1", "length2", "length3")
LINK_THETA = ("m", "mc", "I")

KIN_NAMES = ("gravity_x", "gravity_y") + tuple(
    f"{arm}.{key}" for arm in ARMS for key in ARM_KIN)
THETA_NAMES = tuple(
    f"{arm}.link{k + 1}.{key}" for arm in ARMS for k in range(N_JOINTS) for key in LINK_THETA
) + ("object.m", "object.I")

UNITS = {
    "m": "kg", "mc": "kg m", "I": "kg m^2",
}


def index(names, name):
    """Position of ``name`` in a layout tuple."""
    return names.index(name)
