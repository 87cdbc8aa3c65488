"""The C ABI described once: what libpycoop exports, the tables its Python mirrors are built
from, and the meaning of a model table's revolute_mask (one bit per joint of both arms).

References: the installed public header (pycoop/include/pycoop.h, pycoop_model.h) for the
exported functions and the constants; ``nm -D`` of the installed libpycoop for its exports.
"""
import ctypes
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pycoop
from pycoop import _abi
from pycoop._abi import package_folder, runtime_path

ROOT = Path(__file__).resolve().parents[1]


def _header(name):
    return (package_folder() / "include" / name).read_text()


def _header_functions():
    """Names of the functions pycoop.h declares PYCOOP_API."""
    return set(re.findall(r"^PYCOOP_API [^;(]*?\b(pycoop_\w+)\(", _header("pycoop.h"), re.M))


def test_the_runtime_exports_exactly_the_headers_functions():
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("nm not found")
    out = subprocess.run([nm, "-D", "--defined-only", str(runtime_path())], capture_output=True, text=True,
                         check=True).stdout
    exported = {line.split()[-1] for line in out.splitlines() if len(line.split()) == 3 and line.split()[1] == "T"}
    declared = _header_functions()
    assert len(declared) >= 25 and "pycoop_controller_step" in declared and "pycoop_constants" in declared
    # the benchmark's timing loops are exported by bench.c while it is one of the runtime's sources
    extra = {"pycoop_bench_kernel", "pycoop_bench_controller"} if (ROOT / "cbuild/src/bench.c").exists() else set()
    assert exported - extra == declared, (sorted(exported - extra - declared), sorted(declared - exported))


def _header_defines():
    """{NAME: value} of every `#define PYCOOP_NAME <number>` in the two public headers (an int
    where the header writes an integer)."""
    out = {}
    for name in ("pycoop_model.h", "pycoop.h"):
        for key, text in re.findall(r"^#define PYCOOP_(\w+) ([-+0-9.e]+)\b", _header(name), re.M):
            out[key] = int(text) if re.fullmatch(r"[-+]?\d+", text) else float(text)
    return out


def test_constants_come_from_the_runtime_and_equal_the_header():
    defines = _header_defines()
    table = _abi._CONSTANTS
    assert {"MAX_ARMS", "MAX_COORDINATES", "MAX_CARRIED", "MAX_JOINTS", "MAX_FORCE", "MAX_TASK", "MAX_DELAY",
            "MAX_PATH", "MAX_SUBSTEPS", "MIN_PERIOD", "MAX_PERIOD", "MAX_TICK_GAP", "START_TOLERANCE", "MIN_PSEUDO_INERTIA", "MIN_ALIGNMENT", "MODEL_ABI_VERSION"} <= set(table)
    for name, value in table.items():
        if name in defines:
            assert (value, type(value)) == (defines[name], type(defines[name])), name
        assert getattr(_abi, name) == value
    # the three that the header writes as expressions: an enum count and two products
    assert table["N_KERNELS"] == len(_abi.KERNEL_SLOTS) == 11
    assert table["MAX_THETA"] == 10 * (table["MAX_JOINTS"] + 1)
    assert table["MAX_CARRIED"] == 6 * (table["MAX_ARMS"] - 1)
    assert set(table) - set(defines) == {"N_KERNELS", "MAX_THETA", "MAX_CARRIED"}
    # the capacities of docs/model-layout.md
    assert [table[k] for k in ("MAX_ARMS", "MAX_COORDINATES", "MAX_JOINTS", "MAX_FORCE", "MAX_TASK")] == \
        [4, 16, 28, 18, 6]


def test_mirrors_are_built_from_the_layout_table():
    # every array's length and every nested struct comes from the table: the controller's delay
    # line is (MAX_DELAY + 1) × MAX_FORCE doubles, its torque MAX_JOINTS, its errors
    # MAX_COORDINATES; the model table holds N_KERNELS kernel entries
    c = _abi.Controller
    assert c.f_ring.size == (_abi.MAX_DELAY + 1) * _abi.MAX_FORCE * 8
    assert c.tau.size == _abi.MAX_JOINTS * 8
    assert c.e_p.size == _abi.MAX_COORDINATES * 8
    assert _abi.Disturbance.object_offset.size == _abi.MAX_TASK * 8
    assert _abi.ModelTable.kernels.size == _abi.N_KERNELS * ctypes.sizeof(_abi.KernelEntry)
    assert [name for name, _ in _abi.ControllerParams._fields_][:4] == ["model", "kin", "theta0", "adaptation_gain"]
    assert dict(_abi.ControllerParams._fields_)["reference"] is _abi.Reference
    _abi.check_layout(_abi.runtime())


def test_kernel_slots_are_the_headers_list():
    listed = re.findall(r"^\s+X\((\w+), (\w+), (\d+)\)", _header("pycoop_model.h"), re.M)
    assert [name for _, name, _ in listed] == list(_abi.KERNEL_SLOTS)
    assert [slot for slot, _, _ in listed] == [name.upper() for name in _abi.KERNEL_SLOTS]


def test_every_kind_has_the_contracts_outputs_in_order(spatial_model):
    # the planar model (closed form: the solution appended) and the two-UR5 model (Newton) against
    # the header's lists, read by the generator
    from pycoop.generate import symbolic_package
    from pycoop._library import model_library
    codegen = symbolic_package().codegen
    assert codegen.SLOTS == _abi.KERNEL_SLOTS
    for library, closed_form in ((model_library(), True), (spatial_model.library, False)):
        for name, spec in library.functions.items():
            want = list(codegen.SLOT_OUTPUTS[name])
            extra = (codegen.SOLUTION_OUTPUTS if closed_form else codegen.CARRIED_OUTPUTS).get(name)
            want += [extra] if extra else []
            assert [port["name"] for port in spec["outputs"]][:len(want)] == want, (library.name, name)
    assert codegen.SOLUTION_OUTPUTS == {"closure": "omega", "terms": "omega", "forward_dynamics": "omega",
                                        "desired": "qd"}
    assert codegen.CARRIED_OUTPUTS == {"plant_rhs": "dqc"}


def test_the_generator_refuses_a_kernel_off_the_contract():
    ca = pytest.importorskip("casadi")
    from pycoop.generate import symbolic_package
    codegen = symbolic_package().codegen
    q = ca.SX.sym("q", 3)
    swapped = ca.Function("m_closure", [q, ca.SX.sym("qc", 3), ca.SX.sym("kin", 2)], [q, q, q, q[0]],
                          ["q", "qc", "kin"], ["step", "residual", "health", "alignment"])
    with pytest.raises(RuntimeError, match=r"m_closure: 3 inputs and outputs \['step', 'residual', 'health', "
                                           r"'alignment'\]; the kernel contract \(pycoop_model.h\) asks for 3 "
                                           r"inputs and outputs beginning \['residual', 'step', 'health', "
                                           r"'alignment'\]"):
        codegen.check_contract([swapped], "m_", closed_form=False)


# ---- revolute_mask: bit k n + i is joint i of arm k (arm a's n bits first) ----------------------

def test_the_generator_gives_each_arms_joints_their_own_bits():
    pytest.importorskip("casadi")
    from pycoop.generate import symbolic_package
    from pycoop.urdf import description, read_chain
    import dual_ur5
    where = "test"
    six_dof = ROOT / "tests" / "urdf" / "six_dof.urdf"     # its third joint is prismatic
    ur5 = dual_ur5.example_robot_data_ur5()
    chains = [read_chain(six_dof, "base_link", "tool0", where), read_chain(ur5, "base_link", "tool0", where)]
    for arms, want in (((0, 1), 0b111111_111011), ((1, 0), 0b111011_111111)):
        dims = symbolic_package().codegen.spatial_dims(description([chains[k] for k in arms]))
        assert dims["revolute_mask"] == want, bin(dims["revolute_mask"])


def _table_with_mask(library, mask):
    """A copy of a model library's table with another revolute_mask (the kernels are the same)."""
    table = _abi.ModelTable()
    ctypes.memmove(ctypes.addressof(table), library.table, ctypes.sizeof(table))
    table.revolute_mask = mask
    return table


def test_arm_b_is_reported_wrapped_by_its_own_bits(dual_ur5_scenario, tmp_path, monkeypatch):
    """A table that calls arm a's first joint prismatic and arm b's revolute (the arms differ in
    joint types): pycoop_simulate reports arm b's first joint wrapped to [−π, π] by arm b's bit.
    Arm b's closure is seeded 2π away in that joint, so its carried angle lies outside [−π, π].
    Reference: the same run with the seed as the scenario has it, the table as generated."""
    path, _, _, q_b0 = dual_ur5_scenario
    shifted = np.array(q_b0, dtype=float)
    shifted[0] -= math.copysign(2 * math.pi, shifted[0])
    assert abs(shifted[0]) > math.pi
    text = path.read_text()
    starts = [m for m in re.finditer(r"^start = \[.*\]$", text, re.M)]
    assert len(starts) == 2
    other = tmp_path / "dual_ur5.toml"
    other.write_text(text[:starts[1].start()] + "start = [" + ", ".join(repr(float(x)) for x in shifted) + "]"
                     + text[starts[1].end():])
    reference = pycoop.simulate(str(path), duration=0.05)
    library = pycoop.Model(str(other)).library
    generated = _abi.ModelTable.from_address(library.table).revolute_mask
    assert generated == (1 << 12) - 1                           # two UR5s: every joint revolute
    table = _table_with_mask(library, generated & ~1)           # arm a's joint 0 declared prismatic
    monkeypatch.setattr(library, "table", ctypes.addressof(table))
    run = pycoop.simulate(str(other), duration=0.05)
    assert np.all(np.abs(run.q[:, 6]) <= math.pi)
    # with its bit cleared arm a's joint 0 is not wrapped, and never needs it (|e_p| << π): the same numbers
    np.testing.assert_array_equal(run.q[:, :6], reference.q[:, :6])
    # arm b: the same angles up to the rounding of a Newton solve 2π away (≈ 2π · 2⁻⁵² per step)
    np.testing.assert_allclose(run.q[:, 6:], reference.q[:, 6:], rtol=0, atol=1e-12)


def test_a_runtime_built_with_other_capacities_needs_no_python_change(tmp_path):
    """The runtime compiled from the source tree with every capacity raised (PYCOOP_MAX_ARMS 5,
    _JOINTS 35, _COORDINATES 20, _FORCE 24, _TASK 7: every struct grows, the stack arrays too):
    this package loads it unchanged, builds its mirrors from it and runs the seed to the same
    numbers as the installed runtime (reference: the installed runtime, in this process)."""
    raised = {"ARMS 4": "ARMS 5", "JOINTS 28": "JOINTS 35", "COORDINATES 16": "COORDINATES 20",
              "FORCE 18": "FORCE 24", "TASK 6": "TASK 7"}
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.skip("gcc not found")
    include = tmp_path / "include"
    include.mkdir()
    for name in ("pycoop.h", "pycoop_model.h"):
        text = (ROOT / "cbuild" / "include" / name).read_text()
        if name == "pycoop_model.h":
            for old, new in raised.items():
                assert text.count(f"#define PYCOOP_MAX_{old}\n") == 1, old
                text = text.replace(f"#define PYCOOP_MAX_{old}\n", f"#define PYCOOP_MAX_{new}\n")
        (include / name).write_text(text)
    lib = tmp_path / "libpycoop.so"
    sources = sorted(str(p) for p in (ROOT / "cbuild" / "src").glob("*.c"))
    # the flags of the CMake build (Release: -O3), so that the numbers can be compared bit for bit
    subprocess.run([gcc, "-std=c99", "-O3", "-DNDEBUG", "-fno-math-errno", "-fno-semantic-interposition", "-fPIC",
                    "-shared", "-fvisibility=hidden", "-Wall", "-Wextra",
                    "-pedantic", "-Werror", "-Wvla", f"-I{include}", f"-I{ROOT / 'cbuild' / 'src'}", *sources,
                    "-o", str(lib), "-lm"], check=True, capture_output=True, text=True)
    script = ("import sys, numpy as np, pycoop, pycoop._abi as a\n"
              "r = pycoop.simulate('seed', duration=0.2)\n"
              "np.save(sys.argv[1], np.concatenate([r.q.ravel(), r.tau.ravel(), r.theta_hat.ravel()]))\n"
              "print(a.MAX_JOINTS, a.Controller.tau.size // 8, a.MAX_CARRIED, a.MAX_THETA)\n")
    env = dict(os.environ, PYCOOP_LIBRARY=str(lib))
    out = subprocess.run([sys.executable, "-c", script, str(tmp_path / "run.npy")], env=env, cwd=str(tmp_path),
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["35", "35", "24", "360"]
    here = pycoop.simulate("seed", duration=0.2)
    np.testing.assert_array_equal(np.load(tmp_path / "run.npy"),
                                  np.concatenate([here.q.ravel(), here.tau.ravel(), here.theta_hat.ravel()]))
