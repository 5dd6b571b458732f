"""
The figures of a run (paper Fig. 2), made from its record alone.

(a) ``workspace.png``: obstacles, the leader's intended path, the hip's path, footsteps;
(b) ``force.png``: F_x and F_y of the hand force against time;
(c) ``speed.png``: the leader's and the biped's average speed per step;
(d) ``theta.png``: theta against dtheta/dt;
(e) ``heading.png``: q1 against dq1/dt.
In (d) and (e) the unforced cycle of the run's gait is black, the run's last two steps red
and the steps before grey. The scenario and the gait are read from the recording's custom
data; the chart state from the sensors, as the controller rebuilds it.
With them, ``walk.gif``: the robot walking in 3D (:mod:`biped_bringup.figures.animation`).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from biped_bringup.figures.animation import write_animation
from biped_controller.core.gait import gait_from_dict
from biped_controller.core.reconstruction import state_from_sensors
from biped_description import obstacles
from biped_description.kinematics import theta, theta_rate
from biped_description.model import load_biped
from biped_description.obstacles import obstacles_from_list
from biped_description.yaml_file import parse
from biped_record import messages
from biped_record import topics
from biped_record.progress import Progress
from biped_record.reader import open_record
from biped_record.step_measures import per_step_speeds
import matplotlib

matplotlib.use("Agg")
from matplotlib.patches import Circle, Rectangle  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

FINAL_STEPS = 2


@dataclass
class FigureSeries:
    """
    What the figures plot of a run: per-tick arrays, footsteps, and what the record embeds.

    Per tick: t [s]; q, dq in the stance chart; stance +1 left / -1 right; base xy [m]; hand
    force [N]; intended xy [m]. Footsteps: (t, x, y). Embedded: the scenario's name and
    obstacles, the gait.

    ``base_position``, ``hand_position`` (from ``/hand/odom``) and ``intended_position`` are
    the same ticks in 3D [m, odom]; the animation draws the robot from them.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    stance: np.ndarray
    base: np.ndarray
    force: np.ndarray
    intended: np.ndarray
    footsteps: np.ndarray
    scenario_name: str
    obstacles: tuple
    gait: dict
    base_position: np.ndarray
    hand_position: np.ndarray
    intended_position: np.ndarray
    #: One line if the record was damaged and only its intact part was read, else ''.
    note: str = ""


def read_figure_series(run, progress=None) -> FigureSeries:
    """
    Read a run's record into per-tick arrays.

    ``progress(text)``: told how far the reading is, about once a second (None: silent).
    """
    told = Progress(progress)
    record = open_record(run, progress=progress)
    path, embedded = record.path, record.embedded
    ticks, feet = {}, []
    per_tick = (topics.JOINT_STATES, topics.ODOM, topics.LEFT_SOLE_WRENCH,
                topics.RIGHT_SOLE_WRENCH, topics.LEADER_WRENCH, topics.INTENDED_POSE,
                topics.HAND_ODOM)
    end = f" of {record.end_ns * 1e-9:.1f} s" if record.end_ns else ""
    for _, channel, message in record.messages(topics=[*per_tick, topics.FOOTSTEP]):
        told.every(lambda: f"reading the record: t = {message.log_time * 1e-9:.1f} s{end}")
        if channel.topic == topics.FOOTSTEP:
            p = messages.read_pose(message.data)[1]
            feet.append((message.log_time * 1e-9, p[0], p[1]))
        else:
            ticks.setdefault(message.log_time, {})[channel.topic] = message.data
    biped = load_biped()
    data = {side: biped[side].model.createData() for side in ("left", "right")}
    rows = []
    # An external leader owes no intended pose: the figures then draw none (NaN).
    leader_poses = any(topics.INTENDED_POSE in box for box in ticks.values())
    required = len(per_tick) - (not leader_poses)
    unknown = np.full(3, np.nan)
    for ns in sorted(ticks):
        told.every(lambda: f"rebuilding the chart state: t = {ns * 1e-9:.1f} s{end}")
        box = ticks[ns]
        if len(box) < required:
            continue
        sensors = messages.robot_sensors(box)
        side, q, dq = state_from_sensors(biped, data, sensors)
        force = messages.read_wrench(box[topics.LEADER_WRENCH])[1]
        p_intended = (messages.read_pose(box[topics.INTENDED_POSE])[1] if leader_poses
                      else unknown)
        p_hand = messages.hand_motion(box[topics.HAND_ODOM])[1]
        rows.append((ns * 1e-9, q, dq, 1.0 if side == "left" else -1.0,
                     sensors.base_position, force, p_intended, p_hand))
    if not rows:
        raise ValueError(f"{path}: no complete tick recorded")
    t, q, dq, stance, base, force, intended, hand = (np.array(col) for col in zip(*rows))
    return FigureSeries(t, q, dq, stance, base[:, :2], force, intended[:, :2],
                        np.array(feet) if feet else np.zeros((0, 3)),
                        *_recorded_scenario(embedded.get("scenario", "")),
                        parse(embedded.get("gait", "")) or {},
                        base_position=base, hand_position=hand, intended_position=intended,
                        note=record.note())


def _recorded_scenario(text: str) -> tuple[str, tuple]:
    """
    Return the name and the obstacles of the scenario a record embeds.

    They are '' and none if it embeds none, and are read and checked as the scenario reader
    reads them.
    """
    data = parse(text) if text else None
    if not isinstance(data, dict):
        return "", ()
    return str(data.get("scenario", "")), obstacles_from_list(data.get("obstacles", []))


def _steps(series: FigureSeries) -> list:
    """
    Return the index ranges [start, end) of each completed step (by stance changes).

    The step the run ended in is left out.
    """
    changes = np.flatnonzero(np.diff(series.stance) != 0) + 1
    edges = np.r_[0, changes]
    return [(a, b) for a, b in zip(edges[:-1], edges[1:]) if b - a > 1]


def _unforced_cycle(gait_data: dict):
    """theta, dtheta, q1, dq1 over the last two steps of a 6-step unforced walk."""
    from biped_gait.closed_loop import walk

    gait = gait_from_dict(gait_data)
    result = walk(load_biped(), gait, 6, record=True)
    s = result.series
    keep = s["t"] >= result.steps[-2].start if len(result.steps) >= 2 else slice(None)
    q, dq = s["q"][keep], s["dq"][keep]
    return (np.array([theta(x) for x in q]), np.array([theta_rate(x) for x in dq]),
            q[:, 0], dq[:, 0], s["stance"][keep])


def _phase_plot(ax, x, y, stance, **style):
    jumps = np.flatnonzero(np.diff(stance) != 0) + 1
    ax.plot(np.insert(x, jumps, np.nan), np.insert(y, jumps, np.nan), **style)


def make_figures(run, out: Path | None = None, series: FigureSeries | None = None,
                 progress=None) -> list:
    """
    Write the five figures and ``walk.gif`` next to the record (or into ``out``).

    Return their paths. ``recording``: already read from ``run``; ``progress(text)``: told
    what is being drawn, about once a second (None: silent).
    """
    series = series or read_figure_series(run, progress)
    told = Progress(progress)
    run_dir = Path(run) if Path(run).is_dir() else Path(run).parent
    out = Path(out) if out else (run_dir.parent if run_dir.name == "run" else run_dir)
    out.mkdir(parents=True, exist_ok=True)
    steps = _steps(series)
    final = steps[-FINAL_STEPS][0] if len(steps) >= FINAL_STEPS else 0
    last = steps[-1][1] if steps else len(series.t)
    paths = []

    def save(fig, name):
        fig.tight_layout()
        paths.append(out / name)
        fig.savefig(paths[-1], dpi=120)
        plt.close(fig)
        told.now(f"wrote {paths[-1]}")

    # (a) workspace
    fig, ax = plt.subplots(figsize=(8, 5))
    for obstacle in series.obstacles:
        if isinstance(obstacle, obstacles.Circle):
            ax.add_patch(Circle(obstacle.center, obstacle.radius, color="0.6"))
        else:
            (cx, cy), (sx, sy), yaw = obstacle.center, obstacle.size, obstacle.yaw
            corner = np.array([cx, cy]) - np.array([[np.cos(yaw), -np.sin(yaw)],
                                                    [np.sin(yaw), np.cos(yaw)]]) @ [sx / 2,
                                                                                    sy / 2]
            ax.add_patch(Rectangle(corner, sx, sy, angle=np.degrees(yaw), color="0.6"))
    ax.plot(series.intended[:, 0], series.intended[:, 1], "r-", lw=1.2,
            label="leader's intended path")
    ax.plot(series.base[:, 0], series.base[:, 1], "b-", lw=1.0, label="biped hip")
    if len(series.footsteps):
        ax.plot(series.footsteps[:, 1], series.footsteps[:, 2], "k.", ms=4,
                label="footsteps")
    ax.set_xlabel("x [m] (odom)")
    ax.set_ylabel("y [m] (odom)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best")
    ax.set_title("(a) workspace")
    save(fig, "workspace.png")

    # (b) force
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(series.t, series.force[:, 0], "b-", lw=0.9, label="F_x")
    ax.plot(series.t, series.force[:, 1], "r--", lw=0.9, label="F_y")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("hand force [N] (odom)")
    ax.legend(loc="best")
    ax.set_title("(b) interaction force")
    save(fig, "force.png")

    # (c) average speed per step
    fig, ax = plt.subplots(figsize=(8, 3.5))
    speeds = {name: per_step_speeds(series.footsteps, np.column_stack([series.t, track]))
              for name, track in (("leader", series.intended), ("biped", series.base))}
    mids = [0.5 * (t0 + t1) for t0, t1, _ in speeds["biped"]]
    leader, biped = ([v for *_, v in speeds[name]] for name in ("leader", "biped"))
    ax.plot(mids, leader, "r-o", ms=3, label="leader (intended)")
    ax.plot(mids, biped, "b-o", ms=3, label="biped")
    ax.set_xlabel("t [s] (middle of the step)")
    ax.set_ylabel("average speed per step [m/s]")
    ax.legend(loc="best")
    ax.set_title("(c) speeds")
    save(fig, "speed.png")

    # (d), (e) phase portraits
    thetas = np.array([theta(x) for x in series.q])
    rates = np.array([theta_rate(x) for x in series.dq])
    if series.gait:
        told.now("walking the gait's unforced cycle for (d) and (e)")
    cycle = _unforced_cycle(series.gait) if series.gait else None
    for name, title, x, y, labels, index in (
            ("theta.png", "(d) stance leg angle", thetas, rates,
             ("theta [rad]", "dtheta/dt [rad/s]"), (0, 1)),
            ("heading.png", "(e) heading", series.q[:, 0], series.dq[:, 0],
             ("q1 [rad]", "dq1/dt [rad/s]"), (2, 3))):
        fig, ax = plt.subplots(figsize=(5.5, 4.5))
        _phase_plot(ax, x[:final + 1], y[:final + 1], series.stance[:final + 1],
                    color="0.65", lw=0.7, label="transition")
        _phase_plot(ax, x[final:last], y[final:last], series.stance[final:last], color="r",
                    lw=1.0, label=f"final (last {FINAL_STEPS} complete steps)")
        if cycle is not None:
            _phase_plot(ax, cycle[index[0]], cycle[index[1]], cycle[4], color="k", lw=1.0,
                        label="unforced cycle")
        ax.set_xlabel(labels[0])
        ax.set_ylabel(labels[1])
        ax.legend(loc="best")
        ax.set_title(title)
        save(fig, name)
    paths.append(write_animation(series, out / "walk.gif", progress))
    told.now(f"wrote {paths[-1]}")
    return paths
