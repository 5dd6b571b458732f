"""
``walk.gif``: the robot walking, drawn from its recording alone.

Each frame is one recorded tick, sampled at :data:`FRAME_RATE` frames per second of sim time
and played back in real time. The camera follows the robot: a square of ground
``2 * VIEW_HALF_WIDTH`` on a side, midway between the hip and the hand, up to
:data:`VIEW_HEIGHT`, equal scale on the three axes, seen from odom's -y side a little ahead
(:data:`CAMERA`). A frame shows

- the links as thick segments with the joints as dots: torso and arm dark grey, the left leg
  blue, the right leg orange; the stance foot a filled black square, the swing foot a hollow
  circle;
- the hand force (on the hand, from the leader) as a green arrow from the hand, at the scale
  of :func:`force_scale` stated in the legend, and the leader's intended hand position as a
  red star with a drop line to the ground;
- on the ground: a grid every :data:`GRID_SPACING`, the obstacles filled grey, the body
  radius about the hip (dashed), the leader's intended path (red), the hip's path so far
  (purple) and the footsteps so far (black crosses);
- a title with the scenario, the sim time, the steps so far, the hip's position and the
  hand force.

The link positions come from the recorded state: ``q`` (as the controller rebuilds it from
the sensors) gives every link relative to the stance foot in odom's axes, and the recorded
base position places the stance foot in odom (:func:`link_positions`).
"""
from __future__ import annotations

from pathlib import Path

from biped_description.kinematics import link_poses
from biped_description.model import load_biped
from biped_description.obstacles import Circle, Obstacle
from biped_record.progress import Progress
import matplotlib

matplotlib.use("Agg")
from matplotlib.lines import Line2D  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection  # noqa: E402
import numpy as np  # noqa: E402
from PIL import GifImagePlugin, Image  # noqa: E402

#: Frames per second of sim time; the GIF plays at the same rate, so in real time (GIF frame
#: delays are whole centiseconds: 20 fps is exactly 50 ms).
FRAME_RATE = 20.0
#: Frame size [px] (width, height).
FRAME_SIZE = (640, 480)
#: Half the side [m] of the square of ground drawn, centred midway between the hip and the
#: hand, and the height [m] drawn.
VIEW_HALF_WIDTH = 0.8
VIEW_HEIGHT = 1.5
#: mplot3d's zoom of that box in the frame: as large as keeps the whole floor in view.
ZOOM = 1.25
#: Camera elevation and azimuth [deg]: from odom's -y side, a little ahead along +x (the
#: robot's right while it walks along +x).
CAMERA = (20.0, -65.0)
GRID_SPACING = 0.5
#: The longest hand-force arrow [m]: the scale is the roundest N per m that keeps the
#: record's largest force within it.
LONGEST_ARROW = 0.5
_ROUND_SCALES = (1.0, 2.0, 5.0)

LEFT_COLOR, RIGHT_COLOR, BODY_COLOR = "tab:blue", "tab:orange", "0.25"
FORCE_COLOR, INTENDED_COLOR, OBSTACLE_COLOR = "tab:green", "red", "0.6"
GROUND_COLOR, GRID_COLOR, HIP_PATH_COLOR = "#ecebe2", "0.75", "tab:purple"


def frame_ticks(t: np.ndarray, rate: float = FRAME_RATE) -> np.ndarray:
    """
    Return the indices of the ticks drawn.

    The first tick at or after each ``k / rate`` s from the first tick, up to the last tick;
    ``floor((t[-1] - t[0]) * rate) + 1`` frames.
    """
    if len(t) == 0:
        raise ValueError("frame_ticks: no ticks to draw")
    count = int(np.floor((t[-1] - t[0]) * rate + 1e-9)) + 1
    wanted = t[0] + np.arange(count) / rate
    # The tolerance keeps a tick stamped exactly at k / rate from being skipped by round-off.
    return np.minimum(np.searchsorted(t, wanted - 1e-9), len(t) - 1)


def force_scale(forces: np.ndarray) -> float:
    """
    Return the hand-force arrow's scale [N per m].

    It is the smallest of 1, 2, 5 x 10^k, and at least 1, that draws the largest force no
    longer than :data:`LONGEST_ARROW`.
    """
    largest = float(np.max(np.linalg.norm(forces, axis=1))) if len(forces) else 0.0
    needed = largest / LONGEST_ARROW
    if needed <= 1.0:
        return 1.0
    decade = 10.0 ** np.floor(np.log10(needed))
    for step in _ROUND_SCALES:
        if step * decade >= needed * (1 - 1e-12):
            return step * decade
    return 10.0 * decade


def link_positions(biped, data: dict, side: str, q: np.ndarray,
                   base_position: np.ndarray) -> dict:
    """
    Return every named link frame's origin in odom [m] (``name -> xyz``) at one tick.

    Two points are added: ``torso_top`` (the torso's upper end) and ``torso_shoulder_level``
    (its axis level with the shoulder). ``q`` places the links relative to the stance foot
    (odom's axes); the stance foot is where the recorded base position, less the base's
    offset from the foot, puts it.
    """
    from_stance_foot = link_poses(biped[side], data[side], q, np.zeros(3))
    p_stance = (np.asarray(base_position, float)
                - from_stance_foot["base_link"].translation)
    points = {name: p_stance + pose.translation
              for name, pose in from_stance_foot.items()}
    base = from_stance_foot["base_link"]
    points["torso_top"] = p_stance + base.act(
        np.array([0.0, 0.0, biped.params.torso_height]))
    # The shoulder sits in front of the torso's axis; this point joins them.
    points["torso_shoulder_level"] = p_stance + base.act(
        np.array([0.0, 0.0, biped.params.shoulder_position[2]]))
    return points


def _chains(stance: str) -> list:
    """
    Return the chains of the stick figure as (frame names along a chain, colour).

    The stance leg's chain starts at its sole, the swing leg's at its hip.
    """
    swing = "r" if stance == "l" else "l"
    color = {"l": LEFT_COLOR, "r": RIGHT_COLOR}
    return [((f"{stance}_sole", f"{stance}_shin", f"{stance}_thigh"), color[stance]),
            ((f"{swing}_thigh", f"{swing}_shin", f"{swing}_sole"), color[swing]),
            (("l_thigh", "base_link", "r_thigh"), BODY_COLOR),
            (("base_link", "torso_top"), BODY_COLOR),
            (("torso_shoulder_level", "upper_arm", "forearm", "hand"), BODY_COLOR)]


def _clip_polygon(points: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """
    Cut a polygon (N, 2) to the rectangle [low, high] (Sutherland-Hodgman).

    A ground shape partly in view is thus drawn up to the view's edge, not past it.
    """
    for axis in (0, 1):
        for bound, inside in ((low[axis], np.greater_equal), (high[axis], np.less_equal)):
            if len(points) == 0:
                return points
            kept = []
            for a, b in zip(points, np.roll(points, -1, axis=0)):
                a_in, b_in = inside(a[axis], bound), inside(b[axis], bound)
                if a_in:
                    kept.append(a)
                if a_in != b_in:
                    kept.append(a + (b - a) * (bound - a[axis]) / (b[axis] - a[axis]))
            points = np.array(kept).reshape(-1, 2)
    return points


def _obstacle_outline(obstacle: Obstacle) -> np.ndarray:
    """Return the obstacle's boundary in plan (N, 2) [m]."""
    if isinstance(obstacle, Circle):
        angle = np.linspace(0, 2 * np.pi, 72, endpoint=False)
        return np.asarray(obstacle.center, float) + float(obstacle.radius) * np.c_[
            np.cos(angle), np.sin(angle)]
    yaw = float(obstacle.yaw)
    half = 0.5 * np.asarray(obstacle.size, float)
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half
    rotation = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    return np.asarray(obstacle.center, float) + corners @ rotation.T


def _arrow_segments(start: np.ndarray, vector: np.ndarray) -> list:
    """
    Return an arrow's segments: a shaft and a two-stroke head.

    The head spreads horizontally across the vector (along x for a vertical one).
    """
    length = float(np.linalg.norm(vector))
    if length < 1e-6:
        return []
    tip = start + vector
    direction = vector / length
    side = np.cross(direction, [0.0, 0.0, 1.0])
    if np.linalg.norm(side) < 1e-6:
        side = np.array([1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    head = min(0.3 * length, 0.08)
    return [(start, tip)] + [(tip, tip - head * direction + sign * 0.5 * head * side)
                             for sign in (1.0, -1.0)]


def _on_ground(x, y) -> np.ndarray:
    """Points (N, 3) at height 0."""
    return np.column_stack([x, y, np.zeros(len(x))])


class _Scene:
    """The figure and its artists, made once and updated for each frame."""

    def __init__(self, recording, scale: float, body_radius: float):
        width, height = FRAME_SIZE
        dpi = 80
        self.figure = plt.figure(figsize=(width / dpi, height / dpi), dpi=dpi)
        ax = self.ax = self.figure.add_axes((0.0, 0.0, 1.0, 0.9), projection="3d")
        ax.view_init(*CAMERA)
        side = 2 * VIEW_HALF_WIDTH
        ax.set_box_aspect((side, side, VIEW_HEIGHT), zoom=ZOOM)
        ax.set_zlim(0.0, VIEW_HEIGHT)
        # Axis ticks and labels cost most of a frame's drawing; the ground grid gives the
        # scale instead, and the title the hip's coordinates.
        ax.set_axis_off()
        # Drawing order is set here, not by mplot3d's depth sort of whole artists, which
        # puts large ground shapes in front of the robot; the links are ordered by depth
        # in each frame (see draw).
        ax.computed_zorder = False
        elevation, azimuth = np.radians(CAMERA)
        self.toward_camera = np.array([np.cos(elevation) * np.cos(azimuth),
                                       np.cos(elevation) * np.sin(azimuth),
                                       np.sin(elevation)])

        self.floor = Poly3DCollection([], facecolors=GROUND_COLOR, edgecolors="none",
                                      zorder=0)
        self.grid = Line3DCollection([], colors=GRID_COLOR, linewidths=0.7, zorder=1)
        self.obstacles = [_obstacle_outline(o) for o in recording.obstacles]
        self.obstacle_patches = Poly3DCollection([], facecolors=OBSTACLE_COLOR,
                                                 edgecolors="0.3", linewidths=1.0, zorder=2)
        for collection in (self.floor, self.grid, self.obstacle_patches):
            ax.add_collection3d(collection, autolim=False)
        # The paths need no more than 50 points a second to look smooth.
        period = float(np.median(np.diff(recording.t))) if len(recording.t) > 1 else 0.02
        self.path_ticks = np.arange(0, len(recording.t),
                                    max(1, int(round(0.02 / max(period, 1e-9)))))
        self.intended_path, = ax.plot([], [], [], color=INTENDED_COLOR, lw=1.2, alpha=0.6,
                                      zorder=3)
        self.hip_path, = ax.plot([], [], [], color=HIP_PATH_COLOR, lw=1.2, alpha=0.6, zorder=3)
        self.footsteps, = ax.plot([], [], [], "k+", ms=7, mew=1.2, zorder=3)
        self.body_circle, = ax.plot([], [], [], color="0.35", lw=0.9, ls="--", zorder=3)
        self.intended_drop, = ax.plot([], [], [], color=INTENDED_COLOR, lw=0.9, ls=":",
                                      zorder=3)
        self.links = [ax.plot([], [], [], "-o", lw=6, ms=5, mfc="k", mec="k",
                              solid_capstyle="round")[0] for _ in range(len(_chains("l")))]
        self.stance_foot, = ax.plot([], [], [], "s", color="k", ms=9)
        self.swing_foot, = ax.plot([], [], [], "o", mfc="white", mec="k", mew=1.6, ms=9)
        self.intended, = ax.plot([], [], [], "*", color=INTENDED_COLOR, mec="darkred",
                                 ms=15, zorder=40)
        self.arrow = Line3DCollection([], colors=FORCE_COLOR, linewidths=3.0, zorder=41)
        ax.add_collection3d(self.arrow, autolim=False)
        self.title = self.figure.text(0.5, 0.985, "", ha="center", va="top", fontsize=11,
                                      linespacing=1.5)
        self.legend = self._render_legend(scale)
        self.recording, self.scale, self.body_radius = recording, scale, body_radius
        self.name = recording.scenario_name

    def _render_legend(self, scale: float):
        """Render the legend once: it is the same in every frame, and is pasted into each."""
        handles = [
            Line2D([], [], color=LEFT_COLOR, lw=5, label="left leg"),
            Line2D([], [], color=RIGHT_COLOR, lw=5, label="right leg"),
            Line2D([], [], ls="", marker="s", color="k", label="stance foot"),
            Line2D([], [], ls="", marker="o", mfc="white", mec="k", label="swing foot"),
            Line2D([], [], ls="", marker="*", color=INTENDED_COLOR, mec="darkred", ms=11,
                   label="leader's intended hand position"),
            Line2D([], [], color=FORCE_COLOR, lw=3, label=f"hand force ({scale:g} N per m)"),
            Line2D([], [], color=INTENDED_COLOR, alpha=0.6, label="intended path"),
            Line2D([], [], color=HIP_PATH_COLOR, alpha=0.6, label="hip path"),
            Line2D([], [], ls="", marker="+", color="k", mew=1.2, label="footsteps"),
            Line2D([], [], color="0.35", ls="--", label="body radius"),
        ]
        if self.obstacles:
            handles.append(Line2D([], [], ls="", marker="s", ms=9, color=OBSTACLE_COLOR,
                                  mec="0.3", label="obstacle"))
        handles.append(Line2D([], [], color=GRID_COLOR, label=f"grid {GRID_SPACING:g} m"))
        legend = self.figure.legend(handles=handles, loc="upper left",
                                    bbox_to_anchor=(0.01, 0.89), fontsize=7.5,
                                    framealpha=1.0, borderaxespad=0.0)
        self.figure.canvas.draw()
        box = legend.get_window_extent()
        height = self.figure.canvas.get_width_height()[1]
        # A pixel more on each side keeps the antialiased frame line.
        left, top = int(np.floor(box.x0)) - 1, int(np.floor(height - box.y1)) - 1
        right, bottom = int(np.ceil(box.x1)) + 1, int(np.ceil(height - box.y0)) + 1
        left, top = max(left, 0), max(top, 0)
        pixels = np.asarray(self.figure.canvas.buffer_rgba())[top:bottom, left:right, :3]
        legend.remove()
        return Image.fromarray(pixels.copy()), (left, top)

    def _in_view(self, xy: np.ndarray, low, high) -> np.ndarray:
        """Ground points (N, 3), NaN outside the view (mplot3d does not clip)."""
        points = _on_ground(xy[:, 0], xy[:, 1])
        outside = ((xy < low) | (xy > high)).any(axis=1)
        points[outside] = np.nan
        return points

    def draw(self, tick: int, points: dict, stance: str) -> None:
        recording, ax = self.recording, self.ax
        hip = recording.base_position[tick]
        # Between the hip and the hand, so that the arm and the force arrow stay in view.
        centre = 0.5 * (hip[:2] + points["hand"][:2])
        low, high = centre - VIEW_HALF_WIDTH, centre + VIEW_HALF_WIDTH
        ax.set_xlim(low[0], high[0])
        ax.set_ylim(low[1], high[1])
        self.floor.set_verts([[(low[0], low[1], 0.0), (high[0], low[1], 0.0),
                               (high[0], high[1], 0.0), (low[0], high[1], 0.0)]])
        # A grid fixed to the ground shows the robot's progress while the camera follows it.
        lines = [[(x, low[1], 0.0), (x, high[1], 0.0)] for x in
                 np.arange(np.ceil(low[0] / GRID_SPACING), high[0] / GRID_SPACING)
                 * GRID_SPACING]
        lines += [[(low[0], y, 0.0), (high[0], y, 0.0)] for y in
                  np.arange(np.ceil(low[1] / GRID_SPACING), high[1] / GRID_SPACING)
                  * GRID_SPACING]
        self.grid.set_segments(lines)
        shapes = [_clip_polygon(o, low, high) for o in self.obstacles]
        self.obstacle_patches.set_verts(
            [_on_ground(s[:, 0], s[:, 1]) for s in shapes if len(s) >= 3])

        path = self.path_ticks
        self.intended_path.set_data_3d(
            *self._in_view(recording.intended_position[path, :2], low, high).T)
        past = path[path <= tick]
        self.hip_path.set_data_3d(
            *self._in_view(recording.base_position[np.r_[past, tick], :2], low, high).T)
        taken = int(np.searchsorted(recording.footsteps[:, 0], recording.t[tick],
                                    side="right"))
        self.footsteps.set_data_3d(
            *self._in_view(recording.footsteps[:taken, 1:3], low, high).T)
        angle = np.linspace(0, 2 * np.pi, 49)
        self.body_circle.set_data_3d(*_on_ground(hip[0] + self.body_radius * np.cos(angle),
                                                 hip[1] + self.body_radius * np.sin(angle)).T)

        swing = "r" if stance == "l" else "l"
        for line, (names, color) in zip(self.links, _chains(stance)):
            chain = np.array([points[name] for name in names])
            line.set_data_3d(*chain.T)
            line.set_color(color)
            line.set_markerfacecolor("k")
            line.set_markeredgecolor("k")
            # Nearer links over farther ones: depth along the camera's direction.
            line.set_zorder(20 + float(chain.mean(axis=0) @ self.toward_camera - hip
                                       @ self.toward_camera))
        for marker, name in ((self.stance_foot, f"{stance}_sole"),
                             (self.swing_foot, f"{swing}_sole")):
            marker.set_data_3d(*points[name][:, None])
            marker.set_zorder(30 + float((points[name] - hip) @ self.toward_camera))
        intended = recording.intended_position[tick]
        self.intended.set_data_3d(*intended[:, None])
        self.intended_drop.set_data_3d(*np.array([intended, [*intended[:2], 0.0]]).T)
        force = recording.force[tick]
        self.arrow.set_segments(_arrow_segments(points["hand"], force / self.scale))
        heading = f"{self.name}: " if self.name else ""
        self.title.set_text(
            f"{heading}t = {recording.t[tick]:.2f} s (sim), step {taken}\n"
            f"hip at x = {hip[0]:.2f} m, y = {hip[1]:.2f} m; "
            f"hand force {np.linalg.norm(force):.2f} N")

    def image(self) -> Image.Image:
        self.figure.canvas.draw()
        rgba = np.asarray(self.figure.canvas.buffer_rgba())
        frame = Image.fromarray(rgba[..., :3])
        frame.paste(*self.legend)
        return frame.quantize(colors=64, method=Image.Quantize.FASTOCTREE,
                              dither=Image.Dither.NONE)


def frames(recording, ticks=None):
    """Yield each frame as a palette image, with the tick it shows."""
    biped = load_biped()
    data = {side: biped[side].model.createData() for side in ("left", "right")}
    scene = _Scene(recording, force_scale(recording.force), biped.params.body_radius)
    try:
        for tick in frame_ticks(recording.t) if ticks is None else ticks:
            side = "left" if recording.stance[tick] > 0 else "right"
            points = link_positions(biped, data, side, recording.q[tick],
                                    recording.base_position[tick])
            scene.draw(int(tick), points, "l" if side == "left" else "r")
            yield int(tick), scene.image()
    finally:
        plt.close(scene.figure)


def write_animation(recording, path: Path, progress=None) -> Path:
    """
    Write ``walk.gif`` of ``recording`` to ``path``: :data:`FRAME_SIZE` px, looping.

    One frame per ``1 / FRAME_RATE`` s of sim time (:func:`frame_ticks`). Frames go to the
    file as they are drawn: Pillow's ``save_all`` would hold all of them until the end
    (docs/performance.md, "Choices measured"). ``progress(text)``: told how many frames are
    drawn, about once a second (None: silent).
    """
    path = Path(path)
    delay_ms = int(round(1000 / FRAME_RATE))
    total = len(frame_ticks(recording.t))
    told = Progress(progress)
    told.now(f"drawing {path.name}: {total} frames")
    with open(path, "wb") as stream:
        for number, (_, image) in enumerate(frames(recording)):
            told.every(lambda: f"drawing {path.name}: frame {number + 1} of {total}")
            if number == 0:
                header, _ = GifImagePlugin.getheader(image, info={"loop": 0})
                stream.writelines(header)
            # Each frame has its own palette (its own quantization), hence the local table.
            stream.writelines(GifImagePlugin.getdata(image, duration=delay_ms,
                                                     include_color_table=True))
        stream.write(b";")   # the GIF trailer
    return path
