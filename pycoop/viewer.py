"""The browser replay of a run, built on viser (``pip install "pycoop[view]"``).

:class:`Replay` draws the :class:`pycoop.replay.Frames` of a run in a viser scene: both arms (their
URDF meshes where the URDF has visual geometry, ``package://`` names resolved against the URDF's
own folder tree; stick figures through the joint origins otherwise, and for planar arms, which lie
in the plane z = 0), the object as its box with the desired pose as a wire box, the world and base
frames, gravity, the desired (black) and actual (green) COM paths, the grasp wrenches and the
internal wrench as arrows, and a time slider with play and speed; beside the scene, each arm's
joint errors and the force errors plotted up to the shown time. :func:`serve` runs it on loopback
until interrupted; :func:`save` writes the self-contained replay (one HTML file with viser's web
client and the recorded scene inlined, or viser's ``.viser`` recording).

This module imports viser at import time; ``import pycoop`` never imports it.
"""
import threading
from functools import partial
from pathlib import Path

import numpy as np
import viser
from viser import transforms as tf

from .replay import load_run, scene_frames

__all__ = ["Replay", "serve", "save", "check_save_path", "root_placement", "load_urdf", "SPEEDS", "ARROW_LENGTH",
           "SAVE_SUFFIXES"]

#: Playback speeds offered (simulated seconds per wall second).
SPEEDS = ("0.25x", "0.5x", "1x", "2x", "4x")
#: Length of the largest force (and moment) arrow of the run, m.
ARROW_LENGTH = 0.25
#: File types :func:`save` writes.
SAVE_SUFFIXES = (".html", ".viser")
_ARM_COLOURS = ((31, 119, 180), (255, 127, 14))
_FORCE, _MOMENT, _DESIRED = (214, 39, 40), (148, 103, 189), (90, 90, 90)
_FPS = 30.0


def _tag(i):
    """The letter of arm ``i`` (a, b, …) in node names and labels."""
    return chr(ord("a") + i)


def _wxyz(rotation):
    return tf.SO3.from_matrix(np.asarray(rotation)).wxyz


def _polyline(points):
    """Line segments (m − 1, 2, 3) through ``points`` (m, 3)."""
    return np.stack([points[:-1], points[1:]], axis=1)


def load_urdf(path):
    """yourdfpy's URDF of ``path`` with its meshes, ``package://`` names looked up in the folders
    above the file; None when it has no visual geometry (or its meshes cannot be read)."""
    import yourdfpy
    robot = yourdfpy.URDF.load(str(path), filename_handler=partial(yourdfpy.filename_handler_magic,
                                                                   dir=str(Path(path).parent)))
    scene = robot.scene
    return robot if scene is not None and len(scene.geometry) > 0 else None


def root_placement(robot, base_link, base):
    """The world pose (4×4) of ``robot``'s (a yourdfpy URDF) root link when its ``base_link`` sits
    at ``base`` (4×4): the fixed joints between the two folded in."""
    robot.update_cfg(np.zeros(len(robot.actuated_joint_names)))
    return base @ np.linalg.inv(robot.get_transform(base_link, robot.base_link))


class Replay:
    """A run drawn in the viser ``server``'s scene, at frame :attr:`index` of ``frames``.

    Parameters
    ----------
    server : viser.ViserServer
    frames : pycoop.replay.Frames
    scenario : pycoop.scenario.Scenario
        The run's scenario (its URDF files give the meshes).
    plots : bool
        Add the error plots and the playback controls (a saved replay has its own timeline).
    """

    def __init__(self, server, frames, scenario, plots=True):
        self.server, self.frames, self.index = server, frames, 0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        scene = server.scene
        g = frames.gravity
        scene.set_up_direction(tuple(-g / np.linalg.norm(g)) if np.linalg.norm(g) > 0 else "+z")
        self._static(scene, scenario)
        self._urdfs, self._sticks = [], []
        for i in range(len(frames.bases)):
            self._add_arm(scene, scenario, i, _tag(i))
        half = frames.box[2]
        colour = (120, 170, 120)
        self._box = scene.add_box("/object/box", colour, tuple(2 * half), opacity=0.5)
        self._goal = scene.add_box("/object/desired", (0, 0, 0), tuple(2 * half), wireframe=True)
        self._com = scene.add_icosphere("/object/com", 0.012, (40, 160, 40))
        every = np.concatenate([frames.wrenches.reshape(-1, 6), frames.internal, frames.internal_desired])
        scale_f, scale_m = (ARROW_LENGTH / max(float(np.max(np.linalg.norm(every[:, part], axis=1))), 1e-12)
                            for part in (slice(0, 3), slice(3, 6)))
        self._scales = scale_f, scale_m
        zero = np.zeros((2, 2, 3))
        self._arrows = {
            "grasp_force": scene.add_arrows("/wrenches/grasp_forces", zero, _FORCE, shaft_radius=0.006,
                                            head_radius=0.014, head_length=0.03),
            "grasp_moment": scene.add_arrows("/wrenches/grasp_moments", zero, _MOMENT, shaft_radius=0.005,
                                             head_radius=0.012, head_length=0.025),
            "internal": scene.add_arrows("/wrenches/internal", zero,
                                         np.array([(20, 120, 20), _DESIRED], dtype=np.uint8),
                                         shaft_radius=0.006, head_radius=0.014, head_length=0.03),
            "internal_moment": scene.add_arrows("/wrenches/internal_moments", zero,
                                                np.array([_MOMENT, _DESIRED], dtype=np.uint8),
                                                shaft_radius=0.004, head_radius=0.010, head_length=0.02),
        }
        self._gui = self._controls(server, frames, scale_f, scale_m) if plots else None
        self.show(0)

    # -- the scene that does not move -------------------------------------------------------------
    def _static(self, scene, scenario):
        f = self.frames
        scene.add_frame("/world", axes_length=0.2, axes_radius=0.006)
        scene.add_label("/world/label", "world", position=(0.0, 0.0, -0.03))
        for i, base in enumerate(f.bases):
            tag = _tag(i)
            scene.add_frame(f"/bases/{tag}", axes_length=0.15, axes_radius=0.005, wxyz=_wxyz(base[:3, :3]),
                            position=base[:3, 3])
            scene.add_label(f"/bases/{tag}/label", f"arm {tag} base", position=(0.0, 0.0, -0.04))
        g = f.gravity
        size = float(np.linalg.norm(g))
        everything = np.concatenate([f.points.reshape(-1, 3), f.desired_path])
        lo, hi = everything.min(axis=0), everything.max(axis=0)
        up = -g / size if size > 0 else np.array([0.0, 0.0, 1.0])
        # the arrow starts beside the scene (−x of it), level with its highest point against gravity
        beside = np.array([lo[0] - 0.15, 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])])
        anchor = beside + (float(np.max(everything @ up)) - beside @ up) * up if size > 0 else \
            np.array([lo[0], hi[1] + 0.1, lo[2]])
        if size > 0:
            scene.add_arrows("/gravity", np.array([[anchor, anchor + 0.2 * g / size]]), (30, 30, 30),
                             shaft_radius=0.006, head_radius=0.016, head_length=0.04)
        scene.add_label("/gravity/label" if size > 0 else "/gravity_label",
                        f"gravity {size:.3g} m/s²" if size > 0 else "no gravity", position=anchor)
        scene.add_line_segments("/paths/desired", _polyline(f.desired_path), (0, 0, 0), thickness=0.002)
        scene.add_line_segments("/paths/actual", _polyline(f.actual_path), (40, 160, 40), thickness=0.004)
        centre = 0.5 * (lo + hi)
        span = float(np.max(hi - lo)) or 1.0
        self.server.initial_camera.look_at = tuple(centre)
        side = np.array([0.3, -1.0, 0.0]) if scenario.mechanism.has("frames_3d") else np.array([0.0, 0.0, 1.0])
        self.server.initial_camera.position = tuple(centre + 1.0 * span * (side + 0.45 * up))

    def _add_arm(self, scene, scenario, i, tag):
        colour = _ARM_COLOURS[i % len(_ARM_COLOURS)]
        robot = load_urdf(scenario.arms[i].urdf) if scenario.mechanism.has("urdf_arms") else None
        if robot is None:
            self._urdfs.append(None)
            self._sticks.append(scene.add_line_segments(f"/arms/{tag}", _polyline(self.frames.points[i, 0]),
                                                        colour, thickness=0.03 if scenario.mechanism.has("frames_3d")
                                                        else 0.02))
            return
        from viser.extras import ViserUrdf
        chain = scenario.chains[i]
        root = f"/arms/{tag}"
        placement = root_placement(robot, chain.base_link, self.frames.bases[i])
        scene.add_frame(root, show_axes=False, wxyz=_wxyz(placement[:3, :3]), position=placement[:3, 3])
        viewer = ViserUrdf(self.server, robot, root_node_name=root)
        names = list(robot.actuated_joint_names)
        columns = [names.index(joint.name) for joint in chain.joints]
        self._urdfs.append((viewer, len(names), columns))
        self._sticks.append(None)

    def _controls(self, server, f, scale_f, scale_m):
        gui = server.gui
        duration = float(f.t[-1] - f.t[0])
        gui.add_markdown(f"**{f.name}** ({f.kind}), {duration:.3g} s\n\n"
                         f"arrows: force 1 N = {1e3 * scale_f:.3g} mm, moment 1 N m = {1e3 * scale_m:.3g} mm; at the "
                         "grasps each arm's force (red) and moment (purple) on the object; at the COM the "
                         "internal force f (green) and moment (purple), f_d grey\n\n"
                         "paths: desired COM black, actual green; desired pose: wire box")
        step = duration / max(len(f.t) - 1, 1) or 1.0
        slider = gui.add_slider("time (s)", float(f.t[0]), float(f.t[-1]) if duration > 0 else float(f.t[0]) + 1.0,
                                step, float(f.t[0]))
        play = gui.add_checkbox("play", False)
        speed = gui.add_dropdown("speed", SPEEDS, initial_value="1x")

        @slider.on_update
        def _(_event):
            self.show(int(np.argmin(np.abs(f.t - slider.value))))

        plots = []
        with gui.add_folder("errors"):
            palette = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")
            joints = [f"q{j + 1}" for j in range(f.joint_errors.shape[2])]
            for name, curves, labels in (
                    [(f"arm {_tag(i)}: q_d − q (rad)", errors, joints) for i, errors in enumerate(f.joint_errors)]
                    + [("force error f_d − f", f.force_errors, list(f.force_labels))]):
                series = [viser.uplot.Series(label="t (s)")] + [
                    viser.uplot.Series(label=label, stroke=palette[j % len(palette)], width=1.5)
                    for j, label in enumerate(labels)]
                data = (f.path_t,) + tuple(curves.T)
                plots.append((gui.add_uplot(tuple(c[:1] for c in data), tuple(series), title=name, aspect=1.6,
                                            scales={"x": {"time": False}}), data))
        return {"slider": slider, "play": play, "speed": speed, "plots": plots}

    # -- one frame ----------------------------------------------------------------------------------
    def show(self, index):
        """Draw frame ``index`` (0 … len(frames.t) − 1)."""
        f = self.frames
        index = int(np.clip(index, 0, len(f.t) - 1))
        with self._lock:
            self.index = index
            for i, (urdf, stick) in enumerate(zip(self._urdfs, self._sticks)):
                if urdf is not None:
                    viewer, size, columns = urdf
                    cfg = np.zeros(size)
                    cfg[columns] = f.joints[i, index]
                    viewer.update_cfg(cfg)
                else:
                    stick.points = _polyline(f.points[i, index])
            centre, axes, _ = f.box
            for handle, p, r in ((self._box, f.position, f.rotation), (self._goal, f.desired_position,
                                                                         f.desired_rotation)):
                handle.position = p[index] + r[index] @ centre
                handle.wxyz = _wxyz(r[index] @ axes)
            self._com.position = f.position[index]
            scale_f, scale_m = self._scales
            tails = f.grasps[:, index]
            self._arrows["grasp_force"].points = np.stack([tails, tails + scale_f * f.wrenches[:, index, :3]], axis=1)
            self._arrows["grasp_moment"].points = np.stack([tails, tails + scale_m * f.wrenches[:, index, 3:]], axis=1)
            com = f.position[index]
            for key, part, scale in (("internal", slice(0, 3), scale_f), ("internal_moment", slice(3, 6), scale_m)):
                self._arrows[key].points = np.stack([[com, com + scale * f.internal[index, part]],
                                                     [com, com + scale * f.internal_desired[index, part]]])
            if self._gui is not None:
                shown = f.path_t <= f.t[index]
                shown[0] = True
                for handle, data in self._gui["plots"]:
                    handle.data = tuple(column[shown] for column in data)

    # -- playback ------------------------------------------------------------------------------------
    def start(self):
        """Run the play/speed controls in a background thread (stopped by :meth:`stop`)."""
        thread = threading.Thread(target=self._play, name="pycoop-replay", daemon=True)
        thread.start()
        return thread

    def _play(self):
        gui, f = self._gui, self.frames
        while not self._stop.wait(1.0 / _FPS):
            if gui is None or not gui["play"].value:
                continue
            now = gui["slider"].value + float(gui["speed"].value.rstrip("x")) / _FPS
            gui["slider"].value = float(f.t[0]) if now > f.t[-1] else now

    def stop(self):
        """Stop the playback thread and the server."""
        self._stop.set()
        self.server.stop()

    def record(self):
        """The scene played through every frame at the run's pace, as viser's serializer (its
        ``as_html()`` / ``serialize()`` give the file); the scene is left at the last frame."""
        serializer = self.server.get_scene_serializer()
        f = self.frames
        for k in range(len(f.t)):
            if k:
                serializer.insert_sleep(float(f.t[k] - f.t[k - 1]))
            self.show(k)
        return serializer


def _replay(run_dir, scenario, port, plots):
    run = load_run(run_dir, scenario)
    frames = scene_frames(run)
    server = viser.ViserServer(host="127.0.0.1", port=port, label=f"pycoop: {run.name}", verbose=False)
    try:
        return Replay(server, frames, run.scenario, plots=plots)
    except BaseException:
        server.stop()
        raise


def serve(run_dir, port=8080, scenario=None):
    """Start the viewer of the run folder ``run_dir`` on ``http://127.0.0.1:PORT/`` (``port`` 0: any
    free port; a taken one: the next free) with playback running; return the :class:`Replay`
    (``replay.server.get_port()`` is the port; :meth:`Replay.stop` ends it)."""
    replay = _replay(run_dir, scenario, port, plots=True)
    replay.start()
    return replay


def check_save_path(path, what="--save"):
    """``path`` as a Path when it names a file type :func:`save` writes; ValueError naming ``what``
    otherwise."""
    path = Path(path)
    if path.suffix.lower() not in SAVE_SUFFIXES:
        raise ValueError(f"{what} {str(path)!r}: expected a file name ending {' or '.join(SAVE_SUFFIXES)} "
                         "(a self-contained web page, or viser's recording)")
    return path


def save(run_dir, path, scenario=None):
    """Write the self-contained replay of ``run_dir`` to ``path``: ``.html`` (opens in a browser
    from the file, no server, no pycoop) or ``.viser`` (viser's recording); returns the path.

    Raises
    ------
    ValueError
        For another suffix.
    """
    path = check_save_path(path)
    replay = _replay(run_dir, scenario, 0, plots=False)
    try:
        serializer = replay.record()
        if path.suffix.lower() == ".html":
            path.write_text(serializer.as_html(), encoding="utf-8")
        else:
            path.write_bytes(serializer.serialize())
    finally:
        replay.stop()
    return path
