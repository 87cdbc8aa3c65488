"""A 3-D animation of a spatial run: every arm, the box and its desired and actual COM paths (GIF).

Every drawn position comes from the model: the arms' joint origins from the generated ``frames``
kernel (:func:`pycoop.model.frames`), the box pose and the COM paths from ``object_state`` (the
desired path is the object pose at the run's q_d, which the controller's inverse kinematics made
from the path kernel). The axes, ticks, legend and desired paths are drawn once; each frame
restores that background and draws only what moves (the arms, the box, the actual path, the
markers and the title), and the frames share one palette: a 12 s run takes a few seconds, not
half a minute. The GIF is written by Pillow (it comes with matplotlib) and opens in any browser.
"""
from pathlib import Path

import numpy as np

from . import mechanisms
from .model import Model, frames as frame_points
from .object_pose import object_poses, rotation_angle
from .urdf import pose_matrix

__all__ = ["box_geometry", "box_edges", "sample_indices", "draw_bases_and_gravity", "animate", "FRAMES", "FPS"]

#: Frames of the GIF and its frame rate (1/s): the whole run in about FRAMES / FPS = 10 s.
FRAMES, FPS = 150, 15

#: The box's width and height as fractions of its length (the distance between the grasps); the
#: built-in dual-ur5 box is 0.3 × 0.2 × 0.15 m.
_WIDTH, _HEIGHT = 2.0 / 3.0, 0.5

#: The 12 edges of a cuboid as pairs of corner indices (corner i has signs from the bits of i).
_EDGES = [(i, i | b) for i in range(8) for b in (1, 2, 4) if not i & b]


def box_geometry(scenario):
    """Centre (3,, m), axes (3×3, columns) and half-extents (3,, m) of the box drawn for
    ``scenario``, in the object frame.

    The box is centred between the two grasp points; its length is their distance, along the
    line joining them; width and height are 2/3 and 1/2 of it (dual-ur5: 0.3 × 0.2 × 0.15 m).
    With more arms it is the slab through the grasp points: centred on their mean, along their
    principal axes, as wide as they spread and a quarter of its length thick.

    Raises
    ------
    ValueError
        When the grasp points coincide (no length to draw).
    """
    grasps = np.array([arm.grasp[:3] for arm in scenario.arms], dtype=float)
    if len(grasps) > 2:
        centre = grasps.mean(axis=0)
        _, spread, axes = np.linalg.svd(grasps - centre)
        if not spread[0] > 0:
            raise ValueError(f"[[arms]] grasp: the grasp points coincide at {grasps[0].tolist()} m; "
                             "expected them apart to draw the box between them")
        axes = axes.T * np.sign(np.linalg.det(axes.T))
        extent = np.abs((grasps - centre) @ axes).max(axis=0)
        extent[2] = max(extent[2], 0.25 * extent[0])
        return centre, axes, extent
    ga, gb = grasps
    length = float(np.linalg.norm(gb - ga))
    if not length > 0:
        raise ValueError(f"[[arms]] grasp: the two grasp points coincide at {ga.tolist()} m; "
                         "expected them apart to draw the box between them")
    u = (gb - ga) / length
    helper = np.eye(3)[int(np.argmin(np.abs(u)))]
    v = helper - u * (helper @ u)
    v /= np.linalg.norm(v)
    axes = np.column_stack([u, v, np.cross(u, v)])
    return 0.5 * (ga + gb), axes, 0.5 * length * np.array([1.0, _WIDTH, _HEIGHT])


def box_edges(position, rotation, box):
    """The box's 12 edges in the world (12 × 2 × 3, m) at object pose (``position`` of the COM, m;
    ``rotation``), ``box`` = ``box_geometry(scenario)``."""
    centre, axes, half = box
    signs = np.array([[1 if i & b else -1 for b in (1, 2, 4)] for i in range(8)], dtype=float)
    corners = position + (centre + (signs * half) @ axes.T) @ np.asarray(rotation).T
    return np.array([[corners[i], corners[j]] for i, j in _EDGES])


def sample_indices(t, frames=FRAMES):
    """Rows of ``t`` (s) nearest ``frames`` instants spread evenly over the run, first and last
    included, without repeats."""
    t = np.asarray(t, dtype=float)
    if t.size == 0:
        raise ValueError("the run has no samples to animate")
    if not int(frames) >= 1:
        raise ValueError(f"frames: expected at least 1, got {frames!r}")
    wanted = np.linspace(t[0], t[-1], int(frames))
    rows = np.clip(np.searchsorted(t, wanted), 0, t.size - 1)
    return np.unique(rows)


def _limits(points):
    """Axis ranges around ``points`` with a common margin (m); drawn with a box aspect of their
    lengths, so the three axes share one scale and no space is wasted on an empty cube."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    pad = 0.06 * float(np.max(hi - lo))
    return [(a - pad, b + pad) for a, b in zip(lo, hi)]


def _setup_axes(ax, points, title):
    limits = _limits(points)
    for setter, lim in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), limits):
        setter(*lim)
    ax.set_box_aspect([b - a for a, b in limits], zoom=0.95)
    ax.set_xlabel("x (m)", fontsize=8, labelpad=-2)
    ax.set_ylabel("y (m)", fontsize=8, labelpad=-2)
    ax.set_zlabel("z (m)", fontsize=8, labelpad=-2)
    ax.tick_params(labelsize=7, pad=0)
    ax.view_init(elev=28, azim=-70)
    ax.set_title(title, fontsize=9, y=0.96)


def draw_bases_and_gravity(ax, scenario, points, length=0.1):
    """Draw on the 3-D axes ``ax`` each arm's base frame (x red, y green, z blue, ``length`` m) and,
    where ``scenario.gravity`` is not zero, gravity as a black arrow of 1.5 ``length`` from the top
    corner of ``points`` (n × 3, m) with its magnitude; so a wall-mounted pair is told from a
    floor-mounted one. Returns the arrow's (start, vector) in m, or None without gravity."""
    for arm in scenario.arms:
        pose = pose_matrix(arm.base)
        for axis, colour in zip(pose[:3, :3].T, ("r", "g", "b")):
            ax.quiver(*pose[:3, 3], *(length * axis), color=colour, lw=1.5, arrow_length_ratio=0.0)
    g = np.asarray(scenario.gravity, dtype=float)
    size = float(np.linalg.norm(g))
    if not size > 0:
        return None
    lo, up = points.min(axis=0), -g / size
    start = lo + (float(np.max(points @ up)) - lo @ up) * up   # level with the scene's highest point
    vector = 1.5 * length * g / size
    ax.quiver(*start, *vector, color="k", lw=1.5, arrow_length_ratio=0.3)
    ax.text(*start, f"  g {size:.3g} m/s²", fontsize=7)
    return start, vector


def animate(result, path, model=None, frames=FRAMES, fps=FPS, dpi=80):
    """Write the GIF of a spatial run ``result`` (``SimResult``) to ``path``; return ``path``.

    Parameters
    ----------
    result : SimResult
        A spatial run (q holds every arm's joints, arm order, rad).
    path : str or Path
        The GIF to write.
    model : Model, optional
        The run's model (default: ``Model(result.scenario)``).
    frames : int
        Frames, spread evenly over the run (the title gives each one's time).
    fps : float
        Frames per second of the GIF (1/s).
    dpi : int
        Resolution of the 9 × 4.5 inch figure (dots per inch; 80 gives 720 × 360 pixels): the
        whole scene on the left, the desired and actual COM paths enlarged on the right.

    Raises
    ------
    ValueError
        For a planar run (drawn by the 2-D figures instead).
    """
    import matplotlib.pyplot as plt
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    mechanisms.require(result, "frames_3d", "animate")   # a planar run is shown by pycoop.figures
    model = model or Model(result.scenario)
    data = model.create_data()
    # a diverged run is drawn up to its last finite sample
    count = int(np.argmin(np.all(np.isfinite(result.q), axis=1).tolist() + [False]))
    rows = sample_indices(result.t[:count], frames)
    dense = np.unique(np.append(np.arange(0, count, max(1, count // 600)), count - 1))
    q, qc = model.split_joints(result.q)
    desired = object_poses(model, data, result.q_d[dense])[0]
    actual = object_poses(model, data, q[dense])[0]
    positions, rotations = object_poses(model, data, q[rows])
    arms = np.array([frame_points(model, data, q[k], qc[k]) for k in rows])
    # each arm's points: its base, joint frames and tip (the frames kernel's columns, arm by arm)
    offsets = np.cumsum([0] + [n + 2 for n in model.n_joints_per_arm])
    box = box_geometry(result.scenario)
    boxes = np.array([box_edges(p, r, box) for p, r in zip(positions, rotations)])

    goals, goal_rotations = object_poses(model, data, result.q_d[rows])
    fig = plt.figure(figsize=(9.0, 4.5))
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.02, top=0.86, wspace=0.0)
    scene = fig.add_subplot(1, 2, 1, projection="3d")
    zoom = fig.add_subplot(1, 2, 2, projection="3d")
    every = np.concatenate([arms.transpose(0, 2, 1).reshape(-1, 3), boxes.reshape(-1, 3), desired])
    _setup_axes(scene, every, "arms and box")
    draw_bases_and_gravity(scene, result.scenario, every)
    _setup_axes(zoom, np.concatenate([desired, actual]), "object COM (zoom)")
    arm_lines = [scene.plot([], [], [], "-o", color=c, lw=3, ms=4, label=f"arm {name}")[0]
                 for c, name in zip(("C0", "C1", "C3", "C4"), "abcd"[:model.n_arms])]
    box_lines = [scene.plot([], [], [], color="0.2", lw=1.3)[0] for _ in range(len(_EDGES))]
    box_lines[0].set_label("box")
    trails, paths = [], []
    for ax in (scene, zoom):
        trails.append(ax.plot([], [], [], color="C2", lw=3.0, alpha=0.7, label="actual COM path", zorder=1)[0])
        paths.append(ax.plot(*desired.T, "k--", lw=1.0, label="desired COM path", zorder=2)[0])
    com, = zoom.plot([], [], [], "o", color="C2", ms=7, label="COM now", zorder=3)
    goal, = zoom.plot([], [], [], "kx", ms=8, mew=1.5, label="desired COM now", zorder=4)
    handles = arm_lines + [box_lines[0]] + zoom.get_legend_handles_labels()[0][::-1]
    fig.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, 0.925), ncol=len(handles),
               fontsize=7, frameon=False, handlelength=1.8, columnspacing=1.2)
    title = fig.suptitle("", y=0.985, fontsize=11)
    name = getattr(result.scenario, "name", "") or "spatial run"
    t_dense = result.t[dense]

    def show(i):
        """Move the artists to frame i."""
        k = rows[i]
        for a, line in enumerate(arm_lines):
            pts = arms[i][:, offsets[a]:offsets[a + 1]]
            line.set_data_3d(pts[0], pts[1], pts[2])
        for line, edge in zip(box_lines, boxes[i]):
            line.set_data_3d(edge[:, 0], edge[:, 1], edge[:, 2])
        seen = actual[t_dense <= result.t[k]]
        for trail in trails:
            trail.set_data_3d(seen[:, 0], seen[:, 1], seen[:, 2])
        goal.set_data_3d(goals[i, :1], goals[i, 1:2], goals[i, 2:])
        com.set_data_3d(positions[i, :1], positions[i, 1:2], positions[i, 2:])
        error = 1e3 * float(np.linalg.norm(positions[i] - goals[i]))
        turn = np.degrees(rotation_angle(goal_rotations[i].T @ rotations[i]))
        title.set_text(f"{name}: t = {result.t[k]:5.2f} s of {result.t[-1]:.1f} s; object pose error "
                       f"{error:.3f} mm, {turn:.3f}°")

    moving = arm_lines + box_lines + trails + paths + [com, goal]   # drawn in this order: desired path over the trail
    for artist in moving + [title]:
        artist.set_animated(True)   # left out of the background
    fig.set_dpi(dpi)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)

    def render(i):
        show(i)
        canvas.restore_region(background)
        for artist in moving:
            artist.axes.draw_artist(artist)
        fig.draw_artist(title)
        return Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba(), "raw", "RGBA", 0,
                                1).convert("RGB")

    palette = render(len(rows) - 1).quantize(colors=255)   # the last frame holds every colour drawn
    images = [render(i).quantize(palette=palette, dither=Image.Dither.NONE) for i in range(len(rows))]
    path = Path(path)
    images[0].save(path, format="GIF", save_all=True, append_images=images[1:], duration=round(1000 / fps),
                   loop=0)
    plt.close(fig)
    return path
