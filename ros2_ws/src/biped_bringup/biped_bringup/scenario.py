"""Scenario files (DESIGN.md section 9): the gait, the leader, obstacles, duration, rate.

A malformed file is refused before any node starts, with a one-line message naming the
file, the field and the problem. Every number has a range (docs/interfaces.md, "Scenario
files"); the duration's and the control rate's are the plant node's own
(``biped_sim.ranges``), the stiffness's and the damping's the leader node's
(``leader_node.ranges``), so a scenario that passes here is one the nodes accept.
"""
from __future__ import annotations

import math
import os
import re
import reprlib
import stat
from dataclasses import dataclass
from pathlib import Path

import yaml

from biped_controller.gait_file import default_gait_file
from biped_description.resources import share_path
from biped_sim import ranges as plant_ranges
from leader_node import ranges as leader_ranges


DEFAULT_SCENARIO = "config/scenarios/steering.yaml"

#: Files larger than this [bytes] are refused unread. The caps below written out in full
#: precision take about 100 kB; parsing 256 kB of YAML takes about a second here.
MAX_FILE_BYTES = 256 * 1024
#: The leader's path is resampled 400 times per segment, so its memory grows with this.
MAX_WAYPOINTS = 1000
MAX_SPEED_POINTS = 1000
#: The summary and the plots measure every base position against every obstacle.
MAX_OBSTACLES = 100
#: The scenario's name is printed and stored in summary.json: one short line.
MAX_NAME_LENGTH = 100

#: Waypoints and obstacle centres lie within this distance [m] of the origin along x and y:
#: 10 km is beyond any walk, and far from where chord lengths or the spline lose precision.
COORDINATE_LIMIT = 1e4
#: The leader's speed [m/s] along its path: 10 m/s is a human sprint, far beyond a walk.
SPEED_LIMIT = 10.0
#: An obstacle's radius or box side [m].
OBSTACLE_SIZE_LIMIT = 1e4
#: A box's yaw [rad]: up to a full turn either way.
YAW_LIMIT = 2.0 * math.pi
#: Consecutive waypoints closer than this [m] leave the path's direction undefined.
MIN_WAYPOINT_SPACING = 1e-6

#: The plant's declared ranges: sim time [s] and control period [s].
DURATION_RANGE = plant_ranges.DURATION
CONTROL_PERIOD_RANGE = plant_ranges.CONTROL_PERIOD
#: Control rates [Hz] whose period is in the plant's range.
CONTROL_RATE_RANGE = (1.0 / CONTROL_PERIOD_RANGE[1], 1.0 / CONTROL_PERIOD_RANGE[0])
#: The leader's declared range of stiffness [N/m] and damping [N s/m].
GAIN_RANGE = leader_ranges.GAIN


class ScenarioError(ValueError):
    """A scenario file is malformed; the message names the field and the problem."""


@dataclass(frozen=True)
class Scenario:
    """name; gait: a gait file path; duration [s]; control_rate [Hz]; stiffness [N/m] and
    damping [N s/m] of the leader; waypoints [[x, y], ...] [m]; speed [[t, v], ...]
    [s, m/s]; obstacles: list of {circle: {center, radius}} or {box: {center, size, yaw}};
    source: the file it was read from."""

    name: str
    gait: str
    duration: float
    control_rate: float
    stiffness: float
    damping: float
    waypoints: list
    speed: list
    obstacles: list
    source: str = ""
    #: Where the leader's intended motion comes from: "path" (waypoints and speed),
    #: "cmd_vel" (a person, through geometry_msgs/Twist; see ``commands``) or "external" (a
    #: device outside the project publishes /leader/wrench itself).
    leader_source: str = "path"
    #: For "cmd_vel": topic, and the limits of ``leader_node.core.commanded.CommandLimits``.
    commands: dict | None = None


# -- reading ---------------------------------------------------------------------------------

def _integer(loader, node) -> int:
    text = loader.construct_scalar(node)
    sign = -1 if text[:1] == "-" else 1
    digits = text[1:] if text[:1] in ("-", "+") else text
    try:
        if digits[:2] in ("0x", "0o"):
            return sign * int(digits[2:], 16 if digits[1] == "x" else 8)
        if len(digits) > 4000 and digits.isdigit():
            # Python will not parse this many decimal digits; a number of the same size is
            # as far outside every range and keeps the message about the field.
            return sign * 10 ** (len(digits) - 1)
        return sign * int(digits, 10)
    except ValueError:
        raise yaml.constructor.ConstructorError(
            None, None, f"{text!r} is not an integer", node.start_mark) from None


class Yaml12Loader(yaml.SafeLoader):
    """YAML 1.2 (core schema) where PyYAML reads YAML 1.1: ``1e9`` and ``.5`` are floats,
    ``012`` is twelve, ``yes``, ``on`` and ``2024-01-01`` are text; and a key given twice
    in one mapping is refused instead of the second silently winning."""

    def construct_mapping(self, node, deep=False):
        first_seen = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                first = first_seen.setdefault(key, key_node)
            except TypeError:
                continue    # an unhashable key: the base class says so
            if first is not key_node:
                raise ScenarioError(f"{key if isinstance(key, str) else _shown(key)}: "
                                    f"duplicate key on line "
                                    f"{key_node.start_mark.line + 1} (first on line "
                                    f"{first.start_mark.line + 1})")
        return super().construct_mapping(node, deep)


Yaml12Loader.yaml_implicit_resolvers = {}
for _tag, _pattern, _first in (
        ("null", r"~|null|Null|NULL|", ["~", "n", "N", ""]),
        ("bool", r"true|True|TRUE|false|False|FALSE", list("tTfF")),
        ("int", r"[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+", list("-+0123456789")),
        ("float", r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?"
                  r"|[-+]?\.(inf|Inf|INF)|\.nan|\.NaN|\.NAN", list("-+.0123456789"))):
    Yaml12Loader.add_implicit_resolver(f"tag:yaml.org,2002:{_tag}",
                                       re.compile(f"^(?:{_pattern})$"), _first)
Yaml12Loader.add_constructor("tag:yaml.org,2002:int", _integer)


def _read_text(path: Path) -> str:
    """The file's text; refused unread if it is not a regular file or too large."""
    try:
        # Non-blocking, so that opening a FIFO returns at once and is refused below.
        descriptor = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as err:
        raise ScenarioError(f"cannot open ({err.strerror})") from err
    try:
        mode = os.fstat(descriptor).st_mode
        if not stat.S_ISREG(mode):
            kind = ("a directory" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode)
                    else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode)
                    else "a socket" if stat.S_ISSOCK(mode) else "not a file")
            raise ScenarioError(f"not a regular file ({kind})")
        chunks, size = [], 0
        # Read to one byte past the cap: st_size may be 0 or stale (e.g. /proc files).
        while size <= MAX_FILE_BYTES:
            chunk = os.read(descriptor, MAX_FILE_BYTES + 1 - size)
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as err:
        raise ScenarioError(f"cannot read ({err.strerror})") from err
    finally:
        os.close(descriptor)
    if size > MAX_FILE_BYTES:
        raise ScenarioError(f"larger than the cap of {MAX_FILE_BYTES} bytes")
    content = b"".join(chunks)
    try:
        return content.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ScenarioError(f"not UTF-8 text (byte 0x{content[err.start]:02x} at offset "
                            f"{err.start})") from None


def _parse(text: str):
    try:
        return yaml.load(text, Loader=Yaml12Loader)
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        what = "; ".join(part for part in (err.context, err.problem) if part)
        raise ScenarioError(f"not valid YAML: {where}{what}") from None
    except yaml.reader.ReaderError as err:
        line = text.count("\n", 0, err.position) + 1
        raise ScenarioError(f"not valid YAML: line {line}: character #x{err.character:04x} "
                            "is not allowed") from None
    except yaml.YAMLError as err:
        raise ScenarioError(f"not valid YAML: {' '.join(str(err).split())}") from None
    except RecursionError:
        raise ScenarioError("not valid YAML: nested too deeply") from None


# -- fields ----------------------------------------------------------------------------------

#: Bounded renderings: YAML aliases can make a small file a structure whose full repr()
#: would not fit in memory.
_BRIEF = reprlib.Repr()
_BRIEF.maxlevel, _BRIEF.maxlist, _BRIEF.maxdict = 3, 4, 4
_BRIEF.maxstring, _BRIEF.maxother = 50, 50


def _shown(value) -> str:
    """A short rendering of any value for a message."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10 ** 15:
        # Counted without str(), which refuses integers of more than 4300 digits.
        magnitude = abs(value)
        digits = int(magnitude.bit_length() * math.log10(2))
        while 10 ** digits <= magnitude:
            digits += 1
        while 10 ** (digits - 1) > magnitude:
            digits -= 1
        return f"an integer of {digits} digits"
    try:
        text = _BRIEF.repr(value)
    except ValueError:      # an integer of more than 4300 digits inside a list
        text = f"a {type(value).__name__}"
    return text if len(text) <= 60 else text[:57] + "..."


def _interval(low: float, high: float, unit: str, low_open: bool = False) -> str:
    return f"{'(' if low_open else '['}{low:g}, {high:g}] {unit}"


def _number(value, field: str, low: float, high: float, unit: str,
            low_open: bool = False, label: str = "") -> float:
    """``value`` as a float if it is a number in [low, high] ((low, high] if low_open);
    label: which of a pair it is (``x``, ``t``, ...)."""
    where = f"{field}: {label}:" if label else f"{field}:"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"{where} expected a number [{unit}], got {_shown(value)}")
    if isinstance(value, float) and not math.isfinite(value):
        raise ScenarioError(f"{where} expected a finite number, got {value}")
    # int and float compare exactly, so an integer too large for a float is no error here.
    if value < low or (low_open and value == low) or value > high:
        shown = _shown(value) if isinstance(value, int) else f"{value:g}"
        if shown[0].isdigit() or shown[0] == "-":
            shown += f" {unit}"
        raise ScenarioError(f"{field}: {label + ' = ' if label else ''}{shown} is outside "
                            f"{_interval(low, high, unit, low_open)}")
    return float(value)


def _field(section: dict, key: str, where: str, *limits, **options) -> float:
    if key not in section:
        raise ScenarioError(f"{where}{key}: missing")
    return _number(section[key], f"{where}{key}", *limits, **options)


def _list(value, field: str, fewest: int, most: int, what: str) -> list:
    if not isinstance(value, list):
        raise ScenarioError(f"{field}: expected a list of {what}, got {_shown(value)}")
    if not fewest <= len(value) <= most:
        raise ScenarioError(f"{field}: expected {fewest} to {most} {what}, got {len(value)}")
    return value


def _pair(value, field: str, labels: tuple, limits: tuple, low_open: bool = False) -> list:
    """[a, b] with a and b each a number within its (low, high, unit)."""
    if not isinstance(value, list) or len(value) != 2:
        raise ScenarioError(f"{field}: expected [{', '.join(labels)}], got {_shown(value)}")
    return [_number(v, field, *limit, low_open=low_open, label=label)
            for v, label, limit in zip(value, labels, limits)]


def _unknown(section: dict, allowed: set, where: str) -> None:
    extra = sorted(key if isinstance(key, str) else _shown(key)
                   for key in section if key not in allowed)
    if extra:
        raise ScenarioError(f"{where or 'top level'}: unknown field(s) {', '.join(extra)}")


def _name(data: dict) -> str:
    name = data.get("scenario", "unnamed")
    if not isinstance(name, str) or not 0 < len(name) <= MAX_NAME_LENGTH \
            or not name.isprintable():
        raise ScenarioError(f"scenario: expected a name of 1 to {MAX_NAME_LENGTH} printable "
                            f"characters, got {_shown(name)}")
    return name


def _gait_file(data: dict, base: Path | None) -> str:
    gait = data.get("gait", "default")
    if not isinstance(gait, str) or not gait:
        raise ScenarioError(f"gait: expected a file name or 'default', got {_shown(gait)}")
    if gait == "default":
        gait = str(default_gait_file())
    elif base is not None and not Path(gait).is_absolute():
        gait = str(base / gait)
    try:
        mode = os.stat(gait).st_mode
    except OSError:
        raise ScenarioError(f"gait: {gait} does not exist") from None
    if not stat.S_ISREG(mode):
        # The nodes would block reading a FIFO, or fail late on a directory.
        raise ScenarioError(f"gait: {gait} is not a regular file")
    return gait


def _start_gait(gait: str):
    from biped_controller.gait_file import load_gait
    try:
        loaded = load_gait(gait)
    except ValueError as err:
        raise ScenarioError(f"gait: {' '.join(str(err).split())}") from err
    if loaded.start is None:
        raise ScenarioError(f"gait: {gait} has no start state")
    return loaded


def _rate(data: dict) -> float:
    """The control rate [Hz]: its period within the plant's range and a whole number of
    nanoseconds, since the plant's ticks are stamped in nanoseconds."""
    low, high = CONTROL_PERIOD_RANGE
    slowest, fastest = CONTROL_RATE_RANGE
    # The slack admits the rates whose reciprocal is just in the period's range; the period
    # is checked exactly next.
    rate = _field(data, "control_rate", "", slowest * (1 - 1e-9), fastest * (1 + 1e-9), "Hz")
    if not low <= 1.0 / rate <= high:
        raise ScenarioError(f"control_rate: {rate:g} Hz is outside "
                            f"{_interval(*CONTROL_RATE_RANGE, 'Hz')} (the plant's control "
                            f"period {_interval(low, high, 's')})")
    period_ns = 1e9 / rate
    if abs(period_ns - round(period_ns)) > 1e-6:
        raise ScenarioError(f"control_rate: {rate:g} Hz is not a whole number of nanoseconds "
                            "per tick")
    return rate


def _duration(data: dict, period: float) -> float:
    """At least one control period, so that the run has at least one tick."""
    low, high = DURATION_RANGE
    duration = _field(data, "duration", "", *DURATION_RANGE, "s")
    if duration < period:
        raise ScenarioError(f"duration: {duration:g} s is shorter than one control period "
                            f"({period:g} s); the plant's range is {_interval(low, high, 's')}")
    return duration


def _waypoints(path) -> list:
    if not isinstance(path, dict) or "waypoints" not in path:
        raise ScenarioError("leader.path.waypoints: missing")
    _unknown(path, {"waypoints"}, "leader.path")
    field = "leader.path.waypoints"
    coordinate = (-COORDINATE_LIMIT, COORDINATE_LIMIT, "m")
    points = [_pair(point, f"{field}[{i}]", ("x", "y"), (coordinate, coordinate))
              for i, point in enumerate(_list(path["waypoints"], field, 2, MAX_WAYPOINTS,
                                              "[x, y] points"))]
    for i in range(1, len(points)):
        if math.dist(points[i], points[i - 1]) < MIN_WAYPOINT_SPACING:
            raise ScenarioError(f"{field}[{i}]: within {MIN_WAYPOINT_SPACING:g} m of the "
                                "previous point")
    return points


def _speed_profile(value, period: float) -> list:
    """[[t, v], ...]: from t = 0, consecutive times at least one control period apart (the
    leader's speed cannot change between two ticks)."""
    field = "leader.speed"
    limits = ((0.0, DURATION_RANGE[1], "s"), (0.0, SPEED_LIMIT, "m/s"))
    profile = [_pair(point, f"{field}[{i}]", ("t", "v"), limits)
               for i, point in enumerate(_list(value, field, 1, MAX_SPEED_POINTS,
                                               "[t, v] points"))]
    if profile[0][0] != 0.0:
        raise ScenarioError(f"{field}[0]: the profile must start at t = 0, got "
                            f"{profile[0][0]:g}")
    for i in range(1, len(profile)):
        gap = profile[i][0] - profile[i - 1][0]
        if gap <= 0.0:
            raise ScenarioError(f"{field}[{i}]: times must increase, {profile[i][0]:g} after "
                                f"{profile[i - 1][0]:g}")
        # A relative slack for times written in decimal, such as 0.003 after 0.002.
        if gap < period * (1.0 - 1e-9):
            raise ScenarioError(f"{field}[{i}]: {gap:g} s after the previous time, less than "
                                f"one control period ({period:g} s)")
    return profile


def _obstacle(obstacle, where: str) -> None:
    if not isinstance(obstacle, dict) or len(obstacle) != 1 \
            or next(iter(obstacle)) not in ("circle", "box"):
        raise ScenarioError(f"{where}: expected {{circle: {{center, radius}}}} or "
                            "{box: {center, size, yaw}}")
    kind, body = next(iter(obstacle.items()))
    where = f"{where}.{kind}"
    if not isinstance(body, dict):
        raise ScenarioError(f"{where}: expected a mapping, got {_shown(body)}")
    _unknown(body, {"circle": {"center", "radius"}, "box": {"center", "size", "yaw"}}[kind],
             where)
    if "center" not in body:
        raise ScenarioError(f"{where}.center: missing")
    coordinate = (-COORDINATE_LIMIT, COORDINATE_LIMIT, "m")
    _pair(body["center"], f"{where}.center", ("x", "y"), (coordinate, coordinate))
    size = (0.0, OBSTACLE_SIZE_LIMIT, "m")
    if kind == "circle":
        _field(body, "radius", f"{where}.", *size, low_open=True)
        return
    if "size" not in body:
        raise ScenarioError(f"{where}.size: missing")
    _pair(body["size"], f"{where}.size", ("length", "width"), (size, size), low_open=True)
    if "yaw" in body:
        _field(body, "yaw", f"{where}.", -YAW_LIMIT, YAW_LIMIT, "rad")


def _obstacles(data: dict) -> list:
    obstacles = _list(data.get("obstacles", []), "obstacles", 0, MAX_OBSTACLES, "obstacles")
    for i, obstacle in enumerate(obstacles):
        _obstacle(obstacle, f"obstacles[{i}]")
    return obstacles


def _check_start_is_clear(obstacles: list, gait) -> None:
    """No obstacle may overlap the biped's body (a cylinder of the robot's body radius about
    the base) where the gait starts, nor cover the hand, where the leader's path starts
    (the leader moves its path to begin at the hand)."""
    import numpy as np

    from biped_bringup.workspace import obstacle_distance
    from biped_description.kinematics import link_poses
    from biped_description.model import load_biped
    from biped_description.params import load_params

    chart = load_biped()[gait.start["stance"]]
    # The plant starts with the stance foot at the origin of odom.
    poses = link_poses(chart, chart.model.createData(), gait.start["q"], np.zeros(3))
    base, hand = poses["base_link"].translation[:2], poses["hand"].translation[:2]
    body_radius = load_params().body_radius
    for i, obstacle in enumerate(obstacles):
        to_base = float(obstacle_distance(base, obstacle)[0])
        if to_base < body_radius:
            where = (f"{-to_base:.3f} m inside it" if to_base < 0 else
                     f"{to_base:.3f} m from it, less than the body radius {body_radius:g} m")
            raise ScenarioError(f"obstacles[{i}]: overlaps the biped at the start: the base "
                                f"at ({base[0]:.3f}, {base[1]:.3f}) m is {where}")
        if float(obstacle_distance(hand, obstacle)[0]) < 0.0:
            raise ScenarioError(
                f"obstacles[{i}]: covers the hand at ({hand[0]:.3f}, {hand[1]:.3f}) m, where "
                "the leader's path starts")


def scenario_from_dict(data, base: Path | None = None) -> Scenario:
    if not isinstance(data, dict):
        raise ScenarioError(f"top level: expected a mapping of fields, got {_shown(data)}")
    _unknown(data, {"scenario", "gait", "duration", "control_rate", "leader", "obstacles"}, "")
    name = _name(data)
    gait = _gait_file(data, base)
    rate = _rate(data)
    duration = _duration(data, 1.0 / rate)
    leader = data.get("leader")
    if not isinstance(leader, dict):
        raise ScenarioError("leader: missing or not a mapping")
    leader_source = leader.get("source", "path")
    if leader_source not in LEADER_SOURCES:
        raise ScenarioError(f"leader.source: expected one of {', '.join(LEADER_SOURCES)}, "
                            f"got {_shown(leader_source)}")
    live = leader_source == "cmd_vel"
    start_gait = _start_gait(gait)
    commands = None
    if leader_source == "external":      # a device of its own: nothing to set here
        _unknown(leader, {"source"}, "leader")
        stiffness = damping = 0.0
        waypoints, speed = [], [[0.0, 0.0]]
    else:
        _unknown(leader, {"source", "stiffness", "damping"}
                 | ({"commands"} if live else {"path", "speed"}), "leader")
        stiffness = _field(leader, "stiffness", "leader.", *GAIN_RANGE, "N/m")
        damping = _field(leader, "damping", "leader.", *GAIN_RANGE, "N s/m")
    if live:
        commands = _commands(leader.get("commands", {}), start_gait)
        waypoints, speed = [], [[0.0, commands["fallback_speed"]]]
    elif leader_source == "path":
        waypoints = _waypoints(leader.get("path"))
        if "speed" not in leader:
            raise ScenarioError("leader.speed: missing")
        speed = _speed_profile(leader["speed"], 1.0 / rate)
    obstacles = _obstacles(data)
    if obstacles:
        _check_start_is_clear(obstacles, start_gait)
    return Scenario(name=name, gait=gait, duration=duration, control_rate=rate,
                    stiffness=stiffness, damping=damping, waypoints=waypoints, speed=speed,
                    obstacles=obstacles, leader_source=leader_source, commands=commands)


LEADER_SOURCES = ("path", "cmd_vel", "external")
#: A live leader's fields: name -> (low, high, unit); the defaults are CommandLimits'.
COMMAND_FIELDS = {"max_speed": (0.0, SPEED_LIMIT, "m/s"),
                  "max_turn_rate": (0.0, 10.0, "rad/s"),
                  "max_acceleration": (1e-3, 100.0, "m/s^2"),
                  "max_angular_acceleration": (1e-3, 100.0, "rad/s^2"),
                  "hold": (1e-3, 3600.0, "s"),
                  "fallback_speed": (0.0, SPEED_LIMIT, "m/s")}


def _commands(section, gait) -> dict:
    """A live leader's topic and limits; the fallback speed defaults to the gait's."""
    from leader_node.core.commanded import CommandLimits
    if not isinstance(section, dict):
        raise ScenarioError(f"leader.commands: expected a mapping, got {_shown(section)}")
    _unknown(section, {"topic", *COMMAND_FIELDS}, "leader.commands")
    topic = section.get("topic", "/cmd_vel")
    if not isinstance(topic, str) or not re.fullmatch(r"(/[A-Za-z][A-Za-z0-9_]*)+", topic):
        raise ScenarioError(f"leader.commands.topic: expected a ROS topic name such as "
                            f"/cmd_vel, got {_shown(topic)}")
    defaults = CommandLimits().__dict__
    measured = (gait.measured or {}).get("speed")
    if measured is not None:
        defaults["fallback_speed"] = round(float(measured), 3)
    values = {name: (_field(section, name, "leader.commands.", *limits) if name in section
                     else defaults[name]) for name, limits in COMMAND_FIELDS.items()}
    try:
        CommandLimits(**values)
    except ValueError as err:
        raise ScenarioError(f"leader.commands: {err}") from None
    return {"topic": topic, **values}


def load_scenario(path: str | Path | None = None) -> Scenario:
    """Read a scenario (default: the shipped steering scenario)."""
    path = Path(path) if path else share_path("biped_bringup", DEFAULT_SCENARIO)
    try:
        data = _parse(_read_text(path))
        if data is None:
            raise ScenarioError("empty: no fields")
        scenario = scenario_from_dict(data, path.parent)
    except ScenarioError as err:
        raise ScenarioError(f"{path}: {err}") from err
    return Scenario(**{**scenario.__dict__, "source": str(path.resolve())})
