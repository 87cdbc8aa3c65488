"""Bad input is refused with an exception that says what and where, never a crash.

Scenario files are written into tmp_path by editing the built-in seed text; each bad
case must raise ScenarioError naming the key and the file. Model methods validate every
array before any pointer reaches C (ValueError naming the argument); a singular state
raises SingularConfigurationError; a library built from other generated code raises
LibraryMismatchError; ``import pycoop`` never imports CasADi.
"""
import math
import subprocess
import sys
import textwrap
from importlib import resources

import numpy as np
import pytest

import pycoop
from pycoop import LibraryMismatchError, ScenarioError, SingularConfigurationError

SEED = (resources.files("pycoop.scenarios") / "seed.toml").read_text()

# the seed's arm a first lines, used as edit anchors
BASE_A = "base  = [-0.5, 0.0, 0.0]"
BASE_B = "base  = [0.5, 0.0, 0.0]"
ARM_B = "[[arms]]\nbase  = [0.5, 0.0, 0.0]"
LINK = "[[arms.links]]\nlength = 0.4\nmass = 1.5\ncom = 0.2\ninertia = 0.02\n"


def _replace_once(text, old, new):
    assert old in text, f"seed.toml does not contain {old!r}; update the test's anchors"
    return text.replace(old, new, 1)


def _singular_start(text):
    """Move arm a's base so its wrist is exactly at full stretch (sin q2 = 0) at t = 0.

    Start pose (model.start_pose): x = cx − √2 r = −√2·0.1, y = 0.5, φ = 0. Arm a's
    end-effector sits at the object's (−0.15, 0) with angle 0, so the wrist (joint 3) is
    l3 = 0.15 further along −x: (−√2·0.1 − 0.3, 0.5). With l1 + l2 = 0.8, a base 0.8
    straight below the wrist puts arm a at full stretch, q2 = 0.
    """
    wx, wy = -math.sqrt(2.0) * 0.1 - 0.15 - 0.15, 0.5
    return _replace_once(text, BASE_A, f"base  = [{wx!r}, {wy - 0.8!r}, 0.0]")


# id: (edit of the seed text, fragments the message must contain besides the file)
CASES = {
    "unknown key in object": (lambda t: _replace_once(t, "[object]\n", "[object]\ncolour = 1\n"),
                              ["object.colour"]),
    "unknown key in link": (lambda t: _replace_once(t, "com = 0.2\n", "com = 0.2\nstiffness = 3.0\n"),
                            ["arms[0].links[0].stiffness"]),
    "unknown key in arm": (lambda t: _replace_once(t, BASE_A, BASE_A + "\nreach = 2"),
                           ["arms[0].reach"]),
    "unknown section": (lambda t: t + "\n[robot]\nspeed = 1\n", ["[robot]"]),
    "unknown key in sim": (lambda t: _replace_once(t, "duration = 12.0", "duraton = 12.0"),
                           ["sim.duraton"]),
    "missing object.mass": (lambda t: _replace_once(t, "mass = 20.0\n", ""), ["object.mass"]),
    "missing object table": (lambda t: _replace_once(t, "[object]\nmass = 20.0\ninertia = 5.0\n", ""),
                             ["[object]"]),
    "missing arms[0].base": (lambda t: _replace_once(t, BASE_A + "\n", ""), ["arms[0].base"]),
    "missing link length": (lambda t: _replace_once(t, "length = 0.4\n", ""),
                            ["arms[0].links[0].length"]),
    "base of 2 numbers": (lambda t: _replace_once(t, BASE_A, "base = [-0.5, 0.0]"),
                          ["arms[0].base", "3 numbers"]),
    "one arm": (lambda t: t[:t.index(ARM_B)] + t[t.index("[object]"):], ["arms", "2", "got 1"]),
    "two links": (lambda t: _replace_once(t, LINK, ""), ["arms[0].links", "3", "got 2"]),
    "zero object mass": (lambda t: _replace_once(t, "mass = 20.0", "mass = 0.0"),
                         ["object.mass", "positive"]),
    "negative link length": (lambda t: _replace_once(t, "length = 0.4", "length = -0.4"),
                             ["arms[0].links[0].length", "positive"]),
    "zero link mass": (lambda t: _replace_once(t, "mass = 1.5", "mass = 0"),
                       ["arms[0].links[0].mass", "positive"]),
    "zero link inertia": (lambda t: _replace_once(t, "inertia = 0.02", "inertia = 0.0"),
                          ["arms[0].links[0].inertia", "positive"]),
    "negative object inertia": (lambda t: _replace_once(t, "inertia = 5.0", "inertia = -5.0"),
                                ["object.inertia", "positive"]),
    "string gravity": (lambda t: _replace_once(t, "gravity = [0.0, 0.0]", 'gravity = ["down", 0.0]'),
                       ["world.gravity"]),
    "invalid TOML": (lambda t: _replace_once(t, "mass = 20.0", "mass = = 20.0"), ["not valid TOML"]),
    # the seed states its [control] table: edit its adapt line
    "unknown adapted parameter": (lambda t: _replace_once(t, 'adapt = ["object.m", "object.I"]',
                                                          'adapt = ["object.m", "object.mass"]'),
                                  ["control.adapt", "'object.mass'", "a.link1.m"]),
    "repeated adapted parameter": (lambda t: _replace_once(t, 'adapt = ["object.m", "object.I"]',
                                                           'adapt = ["object.m", "object.m"]'),
                                   ["control.adapt", "repeated"]),
}

# a start that cannot be grasped is refused where a model is built, not by parsing:
# id: (edit of the seed text, fragments the message must contain besides the file)
BAD_STARTS = {
    "unreachable grasp (bases 3 m apart)": (
        lambda t: _replace_once(_replace_once(t, BASE_A, "base  = [-1.5, 0.0, 0.0]"),
                                BASE_B, "base  = [1.5, 0.0, 0.0]"),
        ["starting grasp", "arms[].base"]),
    "singular start (arm a at full stretch)": (_singular_start,
                                               ["starting grasp", "arm a", "singular"]),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_scenario_file(case, tmp_path):
    edit, fragments = CASES[case]
    path = tmp_path / "bad.toml"
    path.write_text(edit(SEED))
    with pytest.raises(ScenarioError) as info:
        pycoop.load_scenario(path)
    message = str(info.value)
    assert str(path) in message, f"message does not name the file: {message}"
    for fragment in fragments:
        assert fragment in message, f"{fragment!r} not in: {message}"


def _check_message(message, path, fragments):
    assert str(path) in message, f"message does not name the file: {message}"
    for fragment in fragments:
        assert fragment in message, f"{fragment!r} not in: {message}"


@pytest.mark.parametrize("case", list(BAD_STARTS))
def test_bad_start_is_refused_by_model_and_simulate(case, tmp_path):
    edit, fragments = BAD_STARTS[case]
    path = tmp_path / "bad.toml"
    path.write_text(edit(SEED))
    scenario = pycoop.load_scenario(path)  # parsing is pure: the description itself is well-formed
    for build in (pycoop.Model, pycoop.simulate):
        with pytest.raises(ScenarioError) as info:
            build(scenario)
        _check_message(str(info.value), path, fragments)
    with pytest.raises(ScenarioError) as info:  # an override of a good scenario that breaks the start
        pycoop.simulate("seed", **{"trajectory.radius": 3.0})
    assert "starting grasp" in str(info.value) and "with overrides" in str(info.value)


@pytest.mark.parametrize("case", list(BAD_STARTS))
def test_bad_start_is_refused_by_the_cli(case, tmp_path, capsys):
    from pycoop.cli import main
    edit, fragments = BAD_STARTS[case]
    path = tmp_path / "bad.toml"
    path.write_text(edit(SEED))
    for command in (["simulate", str(path), "--out", str(tmp_path / "run")],
                    ["export-params", str(path), "--out", str(tmp_path / "p.params")]):
        assert main(command) == 2
        out, err = capsys.readouterr()
        assert out == "", f"{command[0]} printed before refusing: {out}"
        assert err.startswith(f"pycoop {command[0]}: error: "), err
        _check_message(err, path, fragments)
    assert not (tmp_path / "run").exists() and not (tmp_path / "p.params").exists()


def test_theta_names_from_the_description_equal_the_manifest():
    # the pure rule of scenario.theta_names against the layout the generator wrote
    from pycoop import scenario
    from pycoop._library import model_library
    seed = pycoop.load_scenario("seed")
    assert scenario.theta_names(seed.arms) == tuple(model_library().manifest["theta_names"])
    assert seed.theta_names == pycoop.Model(seed).theta_names


def test_import_and_load_scenario_load_no_library(tmp_path):
    # parsing is pure: neither ``import pycoop`` nor load_scenario maps a libpycoop*; the control
    # at the end shows that the probe sees the libraries once a Model is built
    stdout = _python("""
        import pycoop

        def mapped():
            with open("/proc/self/maps") as maps:
                return sorted({line.split()[-1] for line in maps if "libpycoop" in line})

        after_import = mapped()
        scenario = pycoop.load_scenario("seed")
        scenario.with_overrides({"control.kp": 0.8, "control.adapt": ["object.m"]})
        print(after_import, mapped())
        pycoop.Model(scenario)
        print(mapped())
        """, tmp_path)
    before, after = stdout.splitlines()[-2:]
    assert before == "[] []", f"import pycoop / load_scenario loaded a library: {before}"
    assert "libpycoop" in after, f"the probe did not see the loaded library: {after}"


def test_edited_seed_is_valid_without_the_edit(tmp_path):
    # the control for the cases above: the seed text itself loads from a file
    path = tmp_path / "good.toml"
    path.write_text(SEED)
    scenario = pycoop.load_scenario(path)
    assert scenario.source == str(path)


def test_missing_file_names_it(tmp_path):
    with pytest.raises(ScenarioError, match="nope.toml"):
        pycoop.load_scenario(tmp_path / "nope.toml")


@pytest.mark.parametrize("overrides, fragments", [
    ({"object.colour": 1}, ["object.colour", "colour"]),
    ({"world.wind": [1.0, 0.0]}, ["world.wind"]),
    ({"robot.speed": 1.0}, ["robot.speed", "robot"]),
    ({"gravity": [0.0, -9.81]}, ["gravity"]),
    ({"world.gravity": "down"}, ["world.gravity"]),
    ({"world.gravity": [0.0, -9.81, 0.0]}, ["world.gravity", "2 numbers"]),
    ({"sim.duration": "long"}, ["sim.duration"]),
    ({"object.mass": -1.0}, ["object.mass", "positive"]),
    ({"control.robust": "maybe"}, ["control.robust"]),
], ids=lambda v: str(v) if isinstance(v, dict) else "")
def test_bad_override(overrides, fragments):
    seed = pycoop.load_scenario("seed")
    with pytest.raises(ScenarioError) as info:
        seed.with_overrides(overrides)
    for fragment in fragments:
        assert fragment in str(info.value), f"{fragment!r} not in: {info.value}"


# --------------------------------------------------------------------------- Model inputs
@pytest.fixture(scope="module")
def model():
    return pycoop.Model("seed")


@pytest.fixture(scope="module")
def good(model):
    from conftest import random_states
    q, dq = random_states(model, 1, seed=2)[0]
    pose, dpose = model.object_state(q, dq)
    return {"q": q, "dq": dq, "tau": np.ones(6), "d": np.zeros(6), "d_o": np.zeros(3),
            "dqr": np.ones(3), "ddqr": np.ones(3), "pose": pose, "dpose": dpose,
            "ddpose": np.zeros(3)}


# method: argument names, in call order
METHODS = {
    "dependent": ["q"],
    "closure_residual": ["q"],
    "terms": ["q", "dq"],
    "forward_dynamics": ["q", "dq", "tau", "d", "d_o"],
    "forward_dynamics_full": ["q", "dq", "tau", "d", "d_o"],
    "regressor": ["q", "dq", "dqr", "ddqr"],
    "object_state": ["q", "dq"],
    "energy": ["q", "dq"],
    "desired": ["pose", "dpose", "ddpose"],
}
BAD = {
    "wrong shape": lambda v: np.zeros(v.size + 1),
    "matrix": lambda v: np.zeros((v.size, 2)),
    "scalar": lambda v: 1.0,
    "string": lambda v: "abc",
    "NaN": lambda v: np.where(np.arange(v.size) == 0, np.nan, v),
    "inf": lambda v: np.where(np.arange(v.size) == v.size - 1, np.inf, v),
    "None": lambda v: None,
    "object list": lambda v: [object()] * v.size,
}
# None is a valid d or d_o (no disturbance), so that pair is not a bad argument
CALLS = [(m, a, b) for m, args in METHODS.items() for a in args for b in BAD
         if not (a in ("d", "d_o") and b == "None")]


@pytest.mark.parametrize("method, arg, bad", CALLS, ids=[f"{m}-{a}-{b}" for m, a, b in CALLS])
def test_model_rejects_bad_argument(model, good, method, arg, bad):
    args = [good[a] for a in METHODS[method]]
    index = METHODS[method].index(arg)
    args[index] = BAD[bad](np.asarray(good[arg], float))
    with pytest.raises(ValueError) as info:
        getattr(model, method)(*args)
    assert not isinstance(info.value, SingularConfigurationError)
    assert str(info.value).startswith(f"{arg}:"), f"message does not name {arg!r}: {info.value}"


@pytest.mark.parametrize("bad", ["wrong shape", "string", "NaN"])
def test_model_rejects_bad_theta(bad):
    theta = pycoop.Model("seed").theta()
    with pytest.raises(ValueError, match=r"^theta:"):
        pycoop.Model("seed", theta=BAD[bad](theta))


def test_good_arguments_pass(model, good):
    # the control for the cases above: the same calls with the good values work
    for method, names in METHODS.items():
        getattr(model, method)(*[good[a] for a in names])


# arm a at full stretch (q2 = 0): q1 = 60°, q3 = −60° puts the object at (0.2, 0.69, 0),
# which arm b reaches comfortably, so the only singular measure is arm a's Jacobian.
Q_SINGULAR = np.array([math.pi / 3, 0.0, -math.pi / 3])


@pytest.mark.parametrize("call", ["dependent", "terms", "forward_dynamics", "forward_dynamics_full"])
def test_singular_configuration(model, call):
    args = {"dependent": (Q_SINGULAR,), "terms": (Q_SINGULAR, np.zeros(3)),
            "forward_dynamics": (Q_SINGULAR, np.zeros(3), np.zeros(6)),
            "forward_dynamics_full": (Q_SINGULAR, np.zeros(3), np.zeros(6))}[call]
    with pytest.raises(SingularConfigurationError, match="arm a's Jacobian"):
        getattr(model, call)(*args)
    # arm b does reach: the closure itself is satisfied
    assert np.max(np.abs(model.closure_residual(Q_SINGULAR))) < 1e-12


def test_singular_desired_pose(model):
    # the object pose that Q_SINGULAR holds; desired() must refuse it too
    pose, _ = model.object_state(Q_SINGULAR, np.zeros(3))
    with pytest.raises(SingularConfigurationError):
        model.desired(pose, np.zeros(3), np.zeros(3))


def test_unreachable_desired_pose(model):
    with pytest.raises(SingularConfigurationError):
        model.desired([5.0, 5.0, 0.0], np.zeros(3), np.zeros(3))


# --------------------------------------------------------------------------- subprocesses
def _python(code, tmp_path):
    """Run ``code`` in a fresh interpreter outside the source tree (installed pycoop)."""
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                         text=True, cwd=str(tmp_path), timeout=120)
    assert out.returncode >= 0, f"killed by signal {-out.returncode}:\n{out.stderr}"
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_library_mismatch(tmp_path):
    stdout = _python("""
        import json, shutil, sys, pathlib, pycoop, pycoop._library as L
        # a copy of the built-in model whose manifest names another hash than its library
        folder = pathlib.Path.cwd() / "planar"
        shutil.copytree(L.builtin_model_folder(), folder)
        manifest = json.loads((folder / "manifest.json").read_text())
        manifest["source_hash"] = "0" * 64
        (folder / "manifest.json").write_text(json.dumps(manifest))
        try:
            pycoop.Model("seed", library=L.model_library(folder))
        except pycoop.LibraryMismatchError as exc:
            print("MISMATCH", exc)
        else:
            print("NO ERROR")
        """, tmp_path)
    assert stdout.startswith("MISMATCH"), stdout
    assert "source_hash" in stdout and "regenerate it (pycoop generate)" in stdout
    assert issubclass(LibraryMismatchError, RuntimeError)


def test_import_does_not_load_casadi(tmp_path):
    stdout = _python("""
        import sys
        import numpy as np
        import pycoop
        model = pycoop.Model("seed")
        q = model.desired([0.0, 0.5, 0.0], np.zeros(3), np.zeros(3))[0]
        model.terms(q, np.full(3, 0.1))
        model.forward_dynamics(q, np.full(3, 0.1), np.zeros(6))
        model.energy(q, np.zeros(3))
        print(pycoop.__file__)
        print("casadi" in sys.modules, "symbolic" in sys.modules)
        """, tmp_path)
    location, loaded = stdout.splitlines()[-2:]
    assert "site-packages" in location or "dist-packages" in location, location
    assert loaded == "False False", "import pycoop pulled in casadi/symbolic"


def test_bad_input_never_crashes_the_interpreter(tmp_path):
    # every refusal is a Python exception; the interpreter finishes normally
    stdout = _python("""
        import math
        import numpy as np
        import pycoop
        model = pycoop.Model("seed")
        bad = [np.nan * np.ones(3), np.ones(7), "q", None, np.inf * np.ones(3), [[1, 2], [3]]]
        seen = 0
        for value in bad:
            for call in (lambda v: model.terms(v, np.zeros(3)),
                         lambda v: model.forward_dynamics(np.zeros(3), v, np.zeros(6)),
                         lambda v: model.regressor(v, v, v, v),
                         lambda v: model.desired(v, np.zeros(3), np.zeros(3))):
                try:
                    call(value)
                except ValueError:
                    seen += 1
        for q in ([math.pi / 3, 0.0, -math.pi / 3], [0.0, 0.0, 0.0], [1e3, -1e3, 1e3]):
            for call in (model.dependent, lambda v: model.terms(v, np.zeros(3)),
                         lambda v: model.forward_dynamics(v, np.zeros(3), np.zeros(6))):
                try:
                    call(q)
                except pycoop.SingularConfigurationError:
                    seen += 1
        print("DONE", seen)
        """, tmp_path)
    assert stdout.split()[0] == "DONE" and int(stdout.split()[1]) >= 24, stdout
