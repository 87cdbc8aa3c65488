"""Spatial scenario files: the built-in dual-ur5 and the refusals of a malformed spatial file
(each message names the file, the key or the joint/link, and what was expected)."""
import numpy as np
import pytest

import pycoop
from pycoop.errors import ScenarioError

ARMS = """
[[arms]]
urdf = "{urdf}"
base = [-0.6, 0.0, 0.0, 0.0, 0.0, 0.0]
grasp = [-0.15, 0.0, 0.0, 0.0, 1.5708, 0.0]
start = [-0.24, -1.26, 2.14, -4.07, -1.18, 1.69]

[[arms]]
urdf = "{urdf}"
base = [0.6, 0.0, 0.0, 0.0, 0.0, 3.14159]
grasp = [0.15, 0.0, 0.0, 0.0, 1.5708, 3.14159]
start = [-0.54, -1.40, 2.23, -3.91, -0.88, 1.43]
"""


def _write(tmp_path, text):
    path = tmp_path / "mine.toml"
    path.write_text(text)
    return path


def _minimal(urdf="../robots/ur5.urdf"):
    return "[world]\ngravity = [0.0, 0.0, -9.81]\n" + ARMS.format(urdf=urdf) + \
        "\n[object]\nmass = 5.0\ninertia = [0.05, 0.04, 0.03, 0.0, 0.0, 0.0]\n"


def test_builtin_dual_ur5_parses_without_any_library():
    s = pycoop.load_scenario("dual-ur5")
    assert s.kind == "spatial" and len(s.chains) == 2 and len(s.gravity) == 3
    assert [j.name for j in s.chains[0].joints][:2] == ["shoulder_pan_joint", "shoulder_lift_joint"]
    assert s.sections["control"]["adapt"][0] == "object.m" and len(s.sections["control"]["adapt"]) == 7
    assert len(s.object_inertia) == 6 and "dual-ur5" in pycoop.builtin_scenarios()


def test_a_file_with_only_the_mechanism_is_valid(tmp_path):
    # a minimal file, the mechanism only: every experiment key has a default; the URDF relative to the file
    from pycoop._library import package_folder
    urdf = (package_folder() / "robots" / "ur5.urdf").as_posix()
    s = pycoop.load_scenario(_write(tmp_path, _minimal(urdf)))
    assert s.sections["disturbance"]["arm_offset"] == 0.0          # every joint of every arm
    assert s.sections["desired_force"]["offset"] == (0.0,) * 6
    assert s.sections["trajectory"]["period"] == 6.0


@pytest.mark.parametrize("edit, match", [
    (lambda t: t.replace("gravity = [0.0, 0.0, -9.81]", "gravity = [0.0, -9.81]"),
     r"world\.gravity: expected a list of 3 numbers"),
    (lambda t: t.replace("inertia = [0.05, 0.04, 0.03, 0.0, 0.0, 0.0]", "inertia = 0.05"),
     r"object\.inertia: expected a list of 6 numbers"),
    (lambda t: t.replace("inertia = [0.05, 0.04, 0.03, 0.0, 0.0, 0.0]", "inertia = [0.01, 0.01, 0.05, 0, 0, 0]"),
     r"object: inertia .* is not physical"),
    (lambda t: t.replace("start = [-0.24, -1.26, 2.14, -4.07, -1.18, 1.69]\n", "", 1),
     r'arms\[0\]\.start = "auto" needs the object\'s pose: \[object\] start'),
    (lambda t: t.replace('urdf = "{u}"'.format(u=UR5), 'urdf = "nowhere.urdf"', 1),
     r"arms\[0\]: URDF .*nowhere\.urdf"),
    (lambda t: t.replace("[[arms]]\nurdf", "[[arms]]\ntip_link = \"wrist_9\"\nurdf", 1),
     r"arms\[0\].*wrist_9"),
    (lambda t: t + "\n[control]\nkp = [0.5, 0.5, 0.5]\n",
     r"control\.kp: expected a number or 6 numbers \(one per channel\)"),
    (lambda t: t + "\n[control]\nadapt = [\"object.I\"]\n",
     r"control\.adapt: unknown parameter 'object\.I'"),
])
def test_malformed_spatial_files_are_refused_naming_the_key(tmp_path, edit, match):
    with pytest.raises(ScenarioError, match=match) as info:
        pycoop.load_scenario(_write(tmp_path, edit(_minimal(UR5))))
    assert "mine.toml" in str(info.value)


def test_planar_arm_in_a_spatial_file_is_refused(tmp_path):
    # arm b written as a planar arm beside a URDF arm a
    head, _, _ = _minimal(UR5).rpartition("[[arms]]")
    text = head + ("[[arms]]\nbase = [0.5, 0.0, 0.0]\ngrasp = [0.15, 0.0, 0.0]\n"
                   "\n[object]\nmass = 5.0\ninertia = [0.05, 0.04, 0.03, 0.0, 0.0, 0.0]\n")
    with pytest.raises(ScenarioError, match=r"arms\[1\]: expected a URDF arm"):
        pycoop.load_scenario(_write(tmp_path, text))


def _ur5():
    from pycoop._library import package_folder
    return (package_folder() / "robots" / "ur5.urdf").as_posix()


UR5 = _ur5()


def test_without_casadi_a_missing_spatial_model_is_refused_saying_how(tmp_path, monkeypatch):
    # an empty cache and no CasADi: Model refuses with the install hint, not a traceback
    import sys
    monkeypatch.setenv("PYCOOP_CACHE", str(tmp_path / "empty-cache"))
    monkeypatch.setitem(sys.modules, "casadi", None)      # `import casadi` raises ImportError
    with pytest.raises(ScenarioError, match=r'its model is not in the cache .* needs CasADi: pip install "pycoop\[generate\]"'):
        pycoop.Model("dual-ur5")


def test_margins_from_a_spatial_scenario_cover_its_six_channels(capsys):
    # the delayed PI loop per channel with the scenario's gains (kp = 0.5, ki = 20 1/s), delay and
    # rate (no library needed), against pycoop.delay.margins for the same numbers (itself checked
    # against the closed form and simulation in tests/test_delay*.py)
    import json
    from pycoop import delay
    from pycoop.cli import main
    assert main(["margins", "--scenario", "dual-ur5", "--set", "control.force_delay=0.003", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["channels"]) == 6
    want = delay.margins(0.5, 20.0, delay=0.003, period=1 / 2000)   # dual-ur5 runs at 2 kHz
    assert out["delay_margin"] == pytest.approx(want.delay_margin, rel=1e-12)
    assert out["stable"] is True
    assert main(["margins"]) == 2
