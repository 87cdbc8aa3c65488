"""Layout of the parameter vectors every generated function takes.

``kin`` holds the kinematic and world parameters, ``theta`` the inertial parameters
in the form in which the dynamics are linear. The names are written into
``generated/manifest.json``; the runtime packs scenarios by these names.
"""

ARMS = ("a", "b")
N_JOINTS = 3
ARM_KIN = ("base_x", "base_y", "base_theta", "grasp_x", "grasp_y", "grasp_angle", "elbow",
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
