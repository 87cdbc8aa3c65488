"""``pycoop view``: the viser replay of a run, in a real headless browser.

The browser test starts the viewer on a short dual-UR5 run (example-robot-data's UR5, whose URDF has
meshes), opens it in Debian's Chromium (software WebGL, driven by Playwright), waits for the scene,
checks that the screenshot is not blank and that moving the time slider to its end moves the arms
(the page's pixels change, and the server drew the last frame). It skips, saying why, where Chromium,
Playwright or the ``view`` extra is absent. ``PYCOOP_VIEW_SCREENSHOT=FILE`` copies its screenshot to
FILE (how docs/figures/viewer.png was made).

References: the mesh placement is checked against the model's own forward kinematics (the ``frames``
kernel, itself checked against Pinocchio in test_animation.py): yourdfpy's pose of every joint's
child link, placed by :func:`pycoop.viewer.root_placement`, must sit on the model's joint origins.
"""
import os
import shutil
import socket
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import write_dual_ur5
from pycoop.cli import main

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def dual_run(spatial_cache, tmp_path_factory):
    """A 0.5 s run of the two example-robot-data UR5s (meshes), written by the CLI."""
    pytest.importorskip("viser", reason='the viewer\'s extra is not installed (pip install "pycoop[view]")')
    folder = tmp_path_factory.mktemp("dual_run")
    path = write_dual_ur5(folder, extra="[sim]\nduration = 0.5\n")[0]
    out = folder / "run"
    assert main(["simulate", str(path), "--out", str(out), "--no-figures"]) == 0
    return out


def test_view_without_the_extra_says_which_to_install(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "viser", None)       # import viser raises ImportError
    assert main(["view", str(tmp_path)]) == 1
    assert 'pip install "pycoop[view]"' in capsys.readouterr().err
    assert main(["simulate", "seed", "--out", str(tmp_path / "out"), "--replay", "r.html"]) == 1
    assert 'pip install "pycoop[view]"' in capsys.readouterr().err
    assert not (tmp_path / "out").exists()                # refused before the run


def test_import_pycoop_does_not_load_viser():
    import subprocess
    code = "import sys, pycoop, pycoop.cli, pycoop.replay; print('viser' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_bad_replay_names_are_refused_before_the_run(tmp_path, capsys):
    pytest.importorskip("viser")
    assert main(["simulate", "seed", "--out", str(tmp_path / "out"), "--replay", "run.txt"]) == 2
    assert "--replay 'run.txt': expected a file name ending .html or .viser" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
    assert main(["view", str(tmp_path), "--port", "70000"]) == 2
    assert "--port 70000" in capsys.readouterr().err


def test_simulate_writes_a_self_contained_planar_replay(tmp_path):
    pytest.importorskip("viser")
    out = tmp_path / "seed"
    assert main(["simulate", "seed", "--out", str(out), "--set", "sim.duration=0.3", "--no-figures",
                 "--no-check", "--replay", "replay.html"]) == 0
    page = (out / "replay.html").read_text()
    assert page.count('window.__VISER_EMBED_DATA__="') == 1
    # the recording inlined in the page (viser's format: sizes, zstd, msgpack) spans the whole run
    import base64
    import msgspec
    import zstandard
    blob = base64.b64decode(page.split('window.__VISER_EMBED_DATA__="')[1].split('"')[0])
    inner = zstandard.ZstdDecompressor().decompress(blob[8:], max_output_size=int.from_bytes(blob[:8], "little"))
    meta = msgspec.msgpack.decode(inner[8:8 + int.from_bytes(inner[:8], "little")])
    assert meta["durationSeconds"] == pytest.approx(0.3, abs=1e-9)
    assert len(meta["messages"]) > 200                     # the scene, then every frame's updates
    assert main(["view", str(out), "--save", str(tmp_path / "seed.viser")]) == 0
    assert (tmp_path / "seed.viser").stat().st_size > 1000


def test_meshes_sit_on_the_model_joints(dual_run):
    """Every moving link of each URDF, placed as the viewer places it, has its origin on the model's
    joint origin to 1e-9 m (yourdfpy and the generated kernels are independent kinematics)."""
    pytest.importorskip("viser")
    from pycoop import viewer
    from pycoop.replay import load_run, scene_frames
    run = load_run(dual_run)
    frames = scene_frames(run, frames=5)
    for i, (arm, chain) in enumerate(zip(run.scenario.arms, run.scenario.chains)):
        robot = viewer.load_urdf(arm.urdf)
        assert robot is not None, "example-robot-data's UR5 has visual meshes"
        placement = viewer.root_placement(robot, chain.base_link, frames.bases[i])
        names = list(robot.actuated_joint_names)
        for k in range(len(frames.t)):
            cfg = np.zeros(len(names))
            cfg[[names.index(j.name) for j in chain.joints]] = frames.joints[i, k]
            robot.update_cfg(cfg)
            for j, joint in enumerate(chain.joints):
                origin = (placement @ robot.get_transform(joint.link, robot.base_link))[:3, 3]
                np.testing.assert_allclose(origin, frames.points[i, k, j + 1], rtol=0, atol=1e-9)
            tip = (placement @ robot.get_transform(chain.tip_link, robot.base_link))[:3, 3]
            np.testing.assert_allclose(tip, frames.grasps[i, k], rtol=0, atol=1e-9)


def test_mujoco_plant_run_replays(spatial_cache, tmp_path):
    """A --plant mujoco run writes the same files, and its replay is saved."""
    pytest.importorskip("viser")
    pytest.importorskip("mujoco")
    path = write_dual_ur5(tmp_path, extra="[sim]\nduration = 0.05\n")[0]
    out = tmp_path / "mujoco"
    assert main(["simulate", str(path), "--out", str(out), "--no-figures", "--plant", "mujoco",
                 "--replay", "replay.html"]) == 0
    assert (out / "replay.html").stat().st_size > 100_000


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _shot(page):
    """A PNG of the page through the DevTools protocol (Playwright's own screenshot waits for an idle
    frame, which a software-rendered WebGL page seldom gives)."""
    import base64
    session = page.context.new_cdp_session(page)
    return base64.b64decode(session.send("Page.captureScreenshot", {"format": "png"})["data"])


def _pixels(png):
    import io
    from PIL import Image
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)


def test_browser_shows_the_run_and_the_slider_moves_the_arms(dual_run, tmp_path):
    if CHROMIUM is None:
        pytest.skip("Chromium is not installed (apt-get install chromium)")
    pytest.importorskip("viser", reason='the viewer\'s extra is not installed (pip install "pycoop[view]")')
    playwright = pytest.importorskip("playwright.sync_api",
                                     reason="Playwright is not installed (pip install playwright)")
    from pycoop import viewer
    replay = viewer.serve(dual_run, port=_free_port())
    url = f"http://127.0.0.1:{replay.server.get_port()}/"
    try:
        with playwright.sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, headless=True,
                                        args=["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"])
            try:
                page = browser.new_page(viewport={"width": 1280, "height": 720})
                page.goto(url)
                page.wait_for_selector("canvas", timeout=45_000)
                slider = page.get_by_role("slider")
                slider.first.wait_for(timeout=30_000)
                webgl = page.evaluate("() => !!document.querySelector('canvas').getContext('webgl2')"
                                      " || !!document.querySelector('canvas').getContext('webgl')")
                assert webgl, "no WebGL context: Chromium needs --use-angle=swiftshader --enable-unsafe-swiftshader"
                time.sleep(4.0)                             # the scene fades in
                # the notice that WebGL runs in software covers a corner of the scene
                page.evaluate("() => document.querySelectorAll('.mantine-Notification-closeButton')"
                              ".forEach(b => b.click())")
                time.sleep(1.0)
                first = _pixels(_shot(page))
                scene = first[:, : first.shape[1] * 2 // 3]  # left of the control panel
                background = np.all(scene > 245, axis=2)
                assert background.mean() < 0.97, "the scene is blank (white)"
                assert len(np.unique(scene.reshape(-1, 3) // 16, axis=0)) > 50, "the scene has too few colours"
                assert replay.index == 0
                slider.first.focus()
                page.keyboard.press("End")                 # the slider to the run's end
                deadline = time.monotonic() + 20
                while replay.index != len(replay.frames.t) - 1 and time.monotonic() < deadline:
                    time.sleep(0.2)
                assert replay.index == len(replay.frames.t) - 1
                time.sleep(2.0)
                png = _shot(page)
                last = _pixels(png)[:, : first.shape[1] * 2 // 3]
                changed = np.any(np.abs(last - scene) > 40, axis=2)
                assert changed.sum() > 300, f"the arms did not move on screen ({changed.sum()} pixels changed)"
            finally:
                browser.close()
    finally:
        replay.stop()
    (tmp_path / "viewer.png").write_bytes(png)
    if os.environ.get("PYCOOP_VIEW_SCREENSHOT"):
        Path(os.environ["PYCOOP_VIEW_SCREENSHOT"]).write_bytes(png)


def test_play_advances_the_shown_frame(tmp_path):
    """With play on, the playback thread moves the slider, and the slider the scene (no browser)."""
    pytest.importorskip("viser")
    from pycoop import viewer
    out = tmp_path / "seed"
    assert main(["simulate", "seed", "--out", str(out), "--set", "sim.duration=2", "--no-figures", "--no-check"]) == 0
    replay = viewer.serve(out, port=_free_port())
    try:
        gui = replay._gui
        assert replay.index == 0 and gui["slider"].value == 0.0
        gui["speed"].value = "4x"
        gui["play"].value = True
        deadline = time.monotonic() + 10
        while replay.index < 20 and time.monotonic() < deadline:
            time.sleep(0.1)
        assert replay.index >= 20, "playing did not move the replay"
        gui["play"].value = False
        time.sleep(0.3)
        held = replay.index
        time.sleep(0.5)
        assert replay.index == held                        # paused
        gui["slider"].value = 1.0
        assert abs(replay.frames.t[replay.index] - 1.0) <= 0.5 * (replay.frames.t[1] - replay.frames.t[0]) + 1e-12
    finally:
        replay.stop()


def test_simulate_view_serves_until_interrupted(tmp_path, monkeypatch, capsys):
    """simulate --view serves the run on loopback, and Ctrl-C (here raised at once) ends it with 0."""
    pytest.importorskip("viser")
    from types import SimpleNamespace
    from pycoop.cli import view

    def interrupted(_seconds):
        raise KeyboardInterrupt

    monkeypatch.setattr(view, "time", SimpleNamespace(sleep=interrupted))
    opened = []
    monkeypatch.setattr(view.webbrowser, "open", opened.append)
    assert main(["simulate", "seed", "--out", str(tmp_path / "seed"), "--set", "sim.duration=0.3", "--no-figures",
                 "--no-check", "--view", "--no-browser", "--port", "0"]) == 0
    assert "at http://127.0.0.1:" in capsys.readouterr().out
    assert opened == []
    assert main(["view", str(tmp_path / "seed"), "--port", "0"]) == 0
    assert len(opened) == 1 and opened[0].startswith("http://127.0.0.1:")
