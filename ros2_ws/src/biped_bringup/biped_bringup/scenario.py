"""
Scenario files (docs/design.md section 9), read by one loader into frozen dataclasses with units.

A scenario file gives the gait, the robot, the leader, obstacles, duration and rate.

A malformed file is refused before any node starts, with a one-line message naming the
file, the field and the problem. Every number has a range (docs/interfaces.md, "Scenario
files"); the duration's and the control rate's are the plant node's own
(``biped_sim.parameters``), the leader's the leader node's (``leader_node.parameters``), so
a scenario that passes here is one the nodes accept. The file is read and its fields are
checked as the robot parameter file is (``biped_description.yaml_file``,
``biped_description.fields``).
"""
from __future__ import annotations

from dataclasses import dataclass, replace
import math
import os
from pathlib import Path
import re
import stat

from biped_controller.gait_file import default_gait_file
from biped_description.fields import (FieldError, interval, items, mapping, number_field,
                                      pair, shown, unknown)
from biped_description.obstacles import Box, Circle, obstacles_from_list, point
from biped_description.params import default_params_path, load_params
from biped_description.resources import share_path
from biped_description.yaml_file import read_yaml
from biped_sim.parameters import PLANT_PARAMETERS
from leader_node.core.commanded import CommandLimits
from leader_node.parameters import LEADER_PARAMETERS, LIMIT_FIELDS, SPEED_RANGE

DEFAULT_SCENARIO = "config/scenarios/steering.yaml"
#: Where the shipped scenarios are, in biped_bringup's share directory.
SCENARIO_DIRECTORY = "config/scenarios"

#: The leader's path is resampled 400 times per segment, so its memory grows with this.
MAX_WAYPOINTS = 1000
MAX_SPEED_POINTS = 1000
#: The scenario's name is printed and stored in summary.json: one short line.
MAX_NAME_LENGTH = 100
#: Consecutive waypoints closer than this [m] leave the path's direction undefined.
MIN_WAYPOINT_SPACING = 1e-6

#: The plant's declared ranges: sim time [s] and control period [s].
DURATION_RANGE = PLANT_PARAMETERS["duration"].range
CONTROL_PERIOD_RANGE = PLANT_PARAMETERS["control_period"].range
#: Control rates [Hz] whose period is in the plant's range.
CONTROL_RATE_RANGE = (1.0 / CONTROL_PERIOD_RANGE[1], 1.0 / CONTROL_PERIOD_RANGE[0])
#: The leader's declared range of stiffness [N/m] and damping [N s/m].
GAIN_RANGE = LEADER_PARAMETERS["stiffness"].range
#: The leader node's sources, and a device of its own that replaces the node.
LEADER_SOURCES = (*LEADER_PARAMETERS["source"].choices, "external")
#: A live leader's fields (CommandLimits') -> the leader node's parameter, whose range and
#: unit they take.
COMMAND_FIELDS = {field: LEADER_PARAMETERS[name] for name, field in LIMIT_FIELDS.items()}


class ScenarioError(FieldError):
    """A scenario file is malformed; the message names the field and the problem."""


@dataclass(frozen=True)
class CommandSpec:
    """
    A live leader's commands.

    The geometry_msgs/Twist topic they come on, and how the leader follows them (max_speed
    [m/s], max_turn_rate [rad/s], max_acceleration [m/s^2], max_angular_acceleration
    [rad/s^2], hold [s], fallback_speed [m/s]).
    """

    topic: str
    limits: CommandLimits


@dataclass(frozen=True)
class LeaderSpec:
    """
    The leader: where its intended motion comes from, its impedance and its path.

    source: ``path`` (``path`` and ``speed``), ``cmd_vel`` (a person, through ``commands``)
    or ``external`` (a device outside the project that publishes /leader/wrench itself, of
    an impedance unknown here: stiffness and damping None).

    stiffness K_L [N/m], damping N_L [N s/m]; path: waypoints ((x, y), ...) [m] in odom;
    speed: the profile ((t, v), ...) [s, m/s] along the path (both empty unless ``path``).
    """

    source: str
    stiffness: float | None
    damping: float | None
    path: tuple[tuple[float, float], ...] = ()
    speed: tuple[tuple[float, float], ...] = ()
    commands: CommandSpec | None = None


@dataclass(frozen=True)
class Scenario:
    """
    A scenario, read and checked.

    name; gait and robot: the files (gait, robot parameters) every node is given; duration
    [s] of sim time; control_rate [Hz]; the leader; obstacles in odom; source: the file it
    was read from ('' if built from a mapping).
    """

    name: str
    gait: str
    robot: str
    duration: float
    control_rate: float
    leader: LeaderSpec
    obstacles: tuple[Circle | Box, ...] = ()
    source: str = ""


# -- fields ----------------------------------------------------------------------------------

def _name(data: dict) -> str:
    name = data.get("scenario", "unnamed")
    if not isinstance(name, str) or not 0 < len(name) <= MAX_NAME_LENGTH \
            or not name.isprintable():
        raise FieldError(f"scenario: expected a name of 1 to {MAX_NAME_LENGTH} printable "
                         f"characters, got {shown(name)}")
    return name


def shipped_gait(name: str) -> Path | None:
    """Return the shipped gait (or gait library) file of that name, or None."""
    from biped_gait.gaits import gait_path

    if not name.replace("_", "").replace(".", "").replace("-", "").isalnum():
        return None
    try:
        return gait_path(name)
    except FileNotFoundError:
        return None


def _file(data: dict, key: str, default: Path, base: Path | None, shipped=None) -> str:
    """
    Return the file a field names ('default': the shipped one), relative to the scenario's folder.

    ``shipped(name)`` gives a shipped file by its name, where no file of that name is beside
    the scenario. It must be a regular file, since the nodes would block reading a FIFO, or
    fail late on a directory.
    """
    name = data.get(key, "default")
    if not isinstance(name, str) or not name:
        what = "a file name" if shipped is None else "a file name, a shipped one's name"
        raise FieldError(f"{key}: expected {what} or 'default', got {shown(name)}")
    if name == "default":
        name = str(default)
    else:
        given = name
        if base is not None and not Path(name).is_absolute():
            name = str(base / name)
        if shipped is not None and not os.path.exists(name) and shipped(given) is not None:
            name = str(shipped(given))
    try:
        mode = os.stat(name).st_mode
    except OSError:
        raise FieldError(f"{key}: {name} does not exist") from None
    if not stat.S_ISREG(mode):
        raise FieldError(f"{key}: {name} is not a regular file")
    return name


def _start_gait(gait: str):
    from biped_controller.gait_file import load_gait
    try:
        loaded = load_gait(gait)
    except ValueError as err:
        raise FieldError(f"gait: {' '.join(str(err).split())}") from err
    if loaded.start is None:
        raise FieldError(f"gait: {gait} has no start state")
    return loaded


def _robot(data: dict, base: Path | None) -> str:
    robot = _file(data, "robot", default_params_path(), base)
    try:
        load_params(robot)
    except ValueError as err:
        raise FieldError(f"robot: {err}") from None
    return robot


def _rate(data: dict) -> float:
    """
    Return the control rate [Hz], checked.

    Its period must be within the plant's range and a whole number of nanoseconds, since the
    plant's ticks are stamped in nanoseconds.
    """
    low, high = CONTROL_PERIOD_RANGE
    slowest, fastest = CONTROL_RATE_RANGE
    # The slack admits the rates whose reciprocal is just in the period's range; the period
    # is checked exactly next.
    rate = number_field(data, "control_rate", "", slowest * (1 - 1e-9), fastest * (1 + 1e-9),
                        "Hz")
    if not low <= 1.0 / rate <= high:
        raise FieldError(f"control_rate: {rate:g} Hz is outside "
                         f"{interval(*CONTROL_RATE_RANGE, 'Hz')} (the plant's control "
                         f"period {interval(low, high, 's')})")
    period_ns = 1e9 / rate
    if abs(period_ns - round(period_ns)) > 1e-6:
        raise FieldError(f"control_rate: {rate:g} Hz is not a whole number of nanoseconds "
                         "per tick")
    return rate


def _duration(data: dict, period: float) -> float:
    """At least one control period, so that the run has at least one tick."""
    duration = number_field(data, "duration", "", *DURATION_RANGE, "s")
    if duration < period:
        raise FieldError(f"duration: {duration:g} s is shorter than one control period "
                         f"({period:g} s); the plant's range is "
                         f"{interval(*DURATION_RANGE, 's')}")
    return duration


def _waypoints(path) -> tuple[tuple[float, float], ...]:
    if not isinstance(path, dict) or "waypoints" not in path:
        raise FieldError("leader.path.waypoints: missing")
    unknown(path, {"waypoints"}, "leader.path")
    field = "leader.path.waypoints"
    points = tuple(point(p, f"{field}[{i}]") for i, p in enumerate(
        items(path["waypoints"], field, 2, MAX_WAYPOINTS, "[x, y] points")))
    for i in range(1, len(points)):
        if math.dist(points[i], points[i - 1]) < MIN_WAYPOINT_SPACING:
            raise FieldError(f"{field}[{i}]: within {MIN_WAYPOINT_SPACING:g} m of the "
                             "previous point")
    return points


def _speed_profile(value, period: float) -> tuple[tuple[float, float], ...]:
    """
    Return the leader's speed profile ((t, v), ...), checked.

    It starts at t = 0, with consecutive times at least one control period apart (the
    leader's speed cannot change between two ticks).
    """
    field = "leader.speed"
    limits = ((0.0, DURATION_RANGE[1], "s"), (*SPEED_RANGE, "m/s"))
    profile = tuple(pair(p, f"{field}[{i}]", ("t", "v"), limits) for i, p in enumerate(
        items(value, field, 1, MAX_SPEED_POINTS, "[t, v] points")))
    if profile[0][0] != 0.0:
        raise FieldError(f"{field}[0]: the profile must start at t = 0, got "
                         f"{profile[0][0]:g}")
    for i in range(1, len(profile)):
        gap = profile[i][0] - profile[i - 1][0]
        if gap <= 0.0:
            raise FieldError(f"{field}[{i}]: times must increase, {profile[i][0]:g} after "
                             f"{profile[i - 1][0]:g}")
        # A relative slack for times written in decimal, such as 0.003 after 0.002.
        if gap < period * (1.0 - 1e-9):
            raise FieldError(f"{field}[{i}]: {gap:g} s after the previous time, less than "
                             f"one control period ({period:g} s)")
    return profile


def _commands(section, gait) -> CommandSpec:
    """Return a live leader's topic and limits; the fallback speed defaults to the gait's."""
    section = mapping(section, "leader.commands")
    unknown(section, {"topic", *COMMAND_FIELDS}, "leader.commands")
    topic = section.get("topic", LEADER_PARAMETERS["command_topic"].default)
    if not isinstance(topic, str) or not re.fullmatch(r"(/[A-Za-z][A-Za-z0-9_]*)+", topic):
        raise FieldError(f"leader.commands.topic: expected a ROS topic name such as "
                         f"/cmd_vel, got {shown(topic)}")
    defaults = CommandLimits().__dict__
    measured = (gait.measured or {}).get("speed")
    if measured is not None:
        defaults["fallback_speed"] = round(float(measured), 3)
    values = {name: (number_field(section, name, "leader.commands.", *parameter.range,
                                  parameter.unit) if name in section else defaults[name])
              for name, parameter in COMMAND_FIELDS.items()}
    try:
        return CommandSpec(topic, CommandLimits(**values))
    except ValueError as err:
        raise FieldError(f"leader.commands: {err}") from None


def _source(leader: dict) -> str:
    source = leader.get("source", "path")
    if source not in LEADER_SOURCES:
        raise FieldError(f"leader.source: expected one of {', '.join(LEADER_SOURCES)}, "
                         f"got {shown(source)}")
    return source


def _leader(leader: dict, source: str, rate: float, start_gait) -> LeaderSpec:
    if source == "external":      # a device of its own: nothing to set here
        unknown(leader, {"source"}, "leader")
        return LeaderSpec(source, None, None)
    live = source == "cmd_vel"
    unknown(leader, {"source", "stiffness", "damping"}
            | ({"commands"} if live else {"path", "speed"}), "leader")
    stiffness, damping = (
        number_field(leader, name, "leader.", *LEADER_PARAMETERS[name].range,
                     LEADER_PARAMETERS[name].unit) for name in ("stiffness", "damping"))
    if live:
        return LeaderSpec(source, stiffness, damping,
                          commands=_commands(leader.get("commands", {}), start_gait))
    path = _waypoints(leader.get("path"))
    if "speed" not in leader:
        raise FieldError("leader.speed: missing")
    return LeaderSpec(source, stiffness, damping, path, _speed_profile(leader["speed"],
                                                                       1.0 / rate))


def _check_start_is_clear(obstacles: tuple, gait, robot: str) -> None:
    """
    Check that no obstacle is in the way where the run starts.

    No obstacle may overlap the biped's body (a cylinder of the robot's body radius about
    the base) where the gait starts, nor cover the hand, where the leader's path starts (the
    leader moves its path to begin at the hand).
    """
    import numpy as np

    from biped_description.clearance import obstacle_distance
    from biped_description.kinematics import link_poses
    from biped_description.model import load_biped

    biped = load_biped(robot)
    chart = biped[gait.start["stance"]]
    # The plant starts with the stance foot at the origin of odom.
    poses = link_poses(chart, chart.model.createData(), gait.start["q"], np.zeros(3))
    base, hand = poses["base_link"].translation[:2], poses["hand"].translation[:2]
    body_radius = biped.params.body_radius
    for i, obstacle in enumerate(obstacles):
        to_base = float(obstacle_distance(base, obstacle)[0])
        if to_base < body_radius:
            where = (f"{-to_base:.3f} m inside it" if to_base < 0 else
                     f"{to_base:.3f} m from it, less than the body radius {body_radius:g} m")
            raise FieldError(f"obstacles[{i}]: overlaps the biped at the start: the base "
                             f"at ({base[0]:.3f}, {base[1]:.3f}) m is {where}")
        if float(obstacle_distance(hand, obstacle)[0]) < 0.0:
            raise FieldError(
                f"obstacles[{i}]: covers the hand at ({hand[0]:.3f}, {hand[1]:.3f}) m, where "
                "the leader's path starts")


def _scenario(data, base: Path | None) -> Scenario:
    if not isinstance(data, dict):
        raise FieldError(f"top level: expected a mapping of fields, got {shown(data)}")
    unknown(data, {"scenario", "gait", "robot", "duration", "control_rate", "leader",
                   "obstacles"}, "")
    name = _name(data)
    gait = _file(data, "gait", default_gait_file(), base, shipped_gait)
    robot = _robot(data, base)
    rate = _rate(data)
    duration = _duration(data, 1.0 / rate)
    leader = data.get("leader")
    if not isinstance(leader, dict):
        raise FieldError("leader: missing or not a mapping")
    source = _source(leader)
    start_gait = _start_gait(gait)
    leader = _leader(leader, source, rate, start_gait)
    obstacles = obstacles_from_list(data.get("obstacles", []))
    if obstacles:
        _check_start_is_clear(obstacles, start_gait, robot)
    return Scenario(name=name, gait=gait, robot=robot, duration=duration, control_rate=rate,
                    leader=leader, obstacles=obstacles)


def scenario_from_dict(data, base: Path | None = None) -> Scenario:
    """
    Build a scenario from its parsed fields, as a scenario file holds them.

    Relative files are taken from ``base``; ScenarioError names the field and the problem.
    """
    try:
        return _scenario(data, base)
    except FieldError as err:
        raise ScenarioError(str(err)) from None


def shipped_scenarios() -> list:
    """Return the names of the shipped scenarios (``steering``, ``live``, ...)."""
    directory = share_path("biped_bringup", DEFAULT_SCENARIO).parent
    return sorted(path.stem for path in directory.glob("*.yaml"))


def scenario_path(text: str | Path) -> Path:
    """
    Return the scenario file ``text`` names: a file, else a shipped scenario by its name.

    A bare name (``steering`` or ``steering.yaml``, no folder) that is no file here is a shipped
    scenario's; ScenarioError lists the shipped ones when it is neither.
    """
    path = Path(text)
    if path.exists() or path.parent != Path("."):
        return path                     # a file, or a path whose reading says what is wrong
    name = path.stem if path.suffix == ".yaml" else path.name
    if name in shipped_scenarios():
        return share_path("biped_bringup", f"{SCENARIO_DIRECTORY}/{name}.yaml")
    raise ScenarioError(f"{text}: no such file, nor a shipped scenario "
                        f"({', '.join(shipped_scenarios())})")


def load_scenario(path: str | Path | None = None) -> Scenario:
    """Read a scenario: a file, or a shipped one by name (default: the steering scenario)."""
    path = scenario_path(path) if path else share_path("biped_bringup", DEFAULT_SCENARIO)
    try:
        data = read_yaml(path)
        if data is None:
            raise FieldError("empty: no fields")
        scenario = _scenario(data, path.parent)
    except FieldError as err:
        raise ScenarioError(f"{path}: {err}") from None
    return replace(scenario, source=str(path.resolve()))
