"""The model table's dimensions (ABI 6, docs/model-layout.md): what the built-in planar model
declares, and the runtime refusing a table whose dimensions disagree, naming the field."""
import ctypes

import pytest

import pycoop._abi as _abi
from pycoop import Model
from pycoop._library import model_library
from pycoop._pack import pack
from pycoop.defaults import resolve


def _table():
    """A writable copy of the planar model's table (its pointers still reach the library's arrays)."""
    library = model_library()
    copy = _abi.ModelTable()
    ctypes.memmove(ctypes.byref(copy), library.table, ctypes.sizeof(copy))
    return copy


def _message(table):
    text = ctypes.create_string_buffer(256)
    status = _abi.runtime().pycoop_model_check_message(ctypes.byref(table), text, len(text))
    return status, text.value.decode()


def test_planar_dimensions_in_the_table_the_manifest_and_the_model():
    # two arms of three joints; arm a's joints the independent coordinates, arm b's carried
    table = _abi.ModelTable.from_address(model_library().table)
    assert (table.n_coordinates, table.n_carried, table.n_joints, table.n_arms, table.n_force, table.n_task) == \
        (3, 3, 6, 2, 3, 3)
    assert list(table.arm_joints[:2]) == [3, 3]
    assert list(table.coordinate_joint[:6]) == list(range(6))
    model = Model("seed")
    assert (model.n_coordinates, model.n_carried, model.n_joints, model.n_arms, model.n_force, model.n_task) == \
        (3, 3, 6, 2, 3, 3)
    assert model.n_joints_per_arm == (3, 3) and model.coordinate_joint == tuple(range(6))
    assert _message(_table()) == (_abi.Status.OK, "")


@pytest.mark.parametrize("change, field", [
    (lambda t: setattr(t, "n_carried", 4), "model.n_joints: expected n_coordinates + n_carried = 3 + 4 = 7, got 6"),
    (lambda t: setattr(t, "n_joints", 29), "model.n_joints: expected 1 to 28 joints in all arms"),
    (lambda t: setattr(t, "n_arms", 5), "model.n_arms: expected 2 to 4 arms"),
    (lambda t: setattr(t, "n_force", 19), "model.n_force: expected 1 to 18 internal-wrench channels"),
    (lambda t: setattr(t, "n_coordinates", 17), "model.n_coordinates: expected 1 to 16"),
    (lambda t: setattr(t, "revolute_mask", 1 << 6), "model.revolute_mask: expected bits 0 to 5 only"),
])
def test_a_table_with_inconsistent_dimensions_is_refused_naming_the_field(change, field):
    table = _table()
    change(table)
    status, message = _message(table)
    assert status == _abi.Status.ERR_MODEL
    assert message.startswith(field), message


def test_arm_joints_and_coordinate_joint_are_checked_entry_by_entry():
    table = _table()
    arms = (ctypes.c_int * 2)(3, 4)   # sums to 7, not n_joints = 6
    table.arm_joints = ctypes.cast(arms, ctypes.POINTER(ctypes.c_int))
    assert _message(table) == (_abi.Status.ERR_MODEL, "model.arm_joints: expected joints summing to n_joints = 6, "
                                                      "got 7")
    table = _table()
    joints = (ctypes.c_int * 6)(0, 1, 2, 3, 0, 5)   # joint 0 twice, joint 4 never
    table.coordinate_joint = ctypes.cast(joints, ctypes.POINTER(ctypes.c_int))
    assert _message(table) == (_abi.Status.ERR_MODEL, "model.coordinate_joint[4]: expected each of 0..5 once, "
                                                      "got 0 again")
    joints = (ctypes.c_int * 6)(0, 1, 2, 3, 4, 6)   # beyond the joints
    table.coordinate_joint = ctypes.cast(joints, ctypes.POINTER(ctypes.c_int))
    assert _message(table) == (_abi.Status.ERR_MODEL, "model.coordinate_joint[5]: expected a joint 0 to 5, got 6")
    table.coordinate_joint = None
    assert _message(table) == (_abi.Status.ERR_MODEL, "model.coordinate_joint: null pointer")


def test_the_parameter_check_names_the_model_field():
    """A controller whose model table is inconsistent is refused by pycoop_controller_params_check
    with the table's field in the message (and pycoop_controller_init refuses it too)."""
    packed = pack(resolve("seed"))
    table = _table()
    table.n_force = 0
    packed.controller.model = ctypes.addressof(table)
    status, message = _abi.params_message("controller", packed.controller)
    assert status == _abi.Status.ERR_MODEL
    assert message.startswith("controller.model.n_force: expected 1 to 18 internal-wrench channels"), message
    packed.plant.model = ctypes.addressof(table)
    status, message = _abi.params_message("plant", packed.plant)
    assert (status, message.split(":")[0]) == (_abi.Status.ERR_MODEL, "plant.model.n_force")
