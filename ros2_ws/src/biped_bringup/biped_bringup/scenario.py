"""Scenario files (DESIGN.md section 9): the gait, the leader, obstacles, duration, rate.

A malformed file is refused before any node starts, with a message naming the field.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import yaml

from biped_controller.gait_file import default_gait_file
from biped_description.resources import share_path


DEFAULT_SCENARIO = "config/scenarios/steering.yaml"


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


def _number(section: dict, key: str, where: str, minimum: float | None = None,
            strict: bool = False, maximum: float | None = None) -> float:
    if key not in section:
        raise ScenarioError(f"{where}{key}: missing")
    value = section[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value):
        raise ScenarioError(f"{where}{key}: expected a finite number, got {value!r}")
    if minimum is not None and (value < minimum or (strict and value == minimum)):
        relation = "greater than" if strict else "at least"
        raise ScenarioError(f"{where}{key}: must be {relation} {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise ScenarioError(f"{where}{key}: must be at most {maximum}, got {value}")
    return float(value)


def _rate(data: dict) -> float:
    """The control rate [Hz]: 10 Hz to 100 kHz, a whole number of nanoseconds per tick."""
    rate = _number(data, "control_rate", "", 10.0, maximum=1e5)
    period_ns = 1e9 / rate
    if abs(period_ns - round(period_ns)) > 1e-6:
        raise ScenarioError(f"control_rate: {rate} Hz is not a whole number of nanoseconds "
                            "per tick")
    return rate


def _obstacle(obstacle, where: str) -> None:
    if not isinstance(obstacle, dict) or len(obstacle) != 1 \
            or next(iter(obstacle)) not in ("circle", "box"):
        raise ScenarioError(f"{where}: expected {{circle: {{center, radius}}}} or "
                            "{box: {center, size, yaw}}")
    kind, body = next(iter(obstacle.items()))
    if not isinstance(body, dict):
        raise ScenarioError(f"{where}.{kind}: expected a mapping")
    fields = {"circle": {"center", "radius"}, "box": {"center", "size", "yaw"}}[kind]
    _unknown(body, fields, f"{where}.{kind}")
    _pairs([body.get("center")], f"{where}.{kind}.center", 1)
    if kind == "circle":
        _number(body, "radius", f"{where}.circle.", 0.0, strict=True)
    else:
        size = _pairs([body.get("size")], f"{where}.box.size", 1)[0]
        if min(size) <= 0:
            raise ScenarioError(f"{where}.box.size: must be positive, got {size}")
        if "yaw" in body:
            _number(body, "yaw", f"{where}.box.")


def _pairs(value, where: str, minimum: int) -> list:
    if not isinstance(value, list) or len(value) < minimum:
        raise ScenarioError(f"{where}: expected a list of at least {minimum} [a, b] pairs")
    pairs = []
    for i, pair in enumerate(value):
        if (not isinstance(pair, list) or len(pair) != 2
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                           and math.isfinite(v) for v in pair)):
            raise ScenarioError(f"{where}[{i}]: expected two finite numbers, got {pair!r}")
        pairs.append([float(pair[0]), float(pair[1])])
    return pairs


def _unknown(section: dict, allowed: set, where: str) -> None:
    extra = sorted(set(section) - allowed)
    if extra:
        raise ScenarioError(f"{where}: unknown field(s) {', '.join(map(str, extra))}")


def scenario_from_dict(data, base: Path | None = None) -> Scenario:
    if not isinstance(data, dict):
        raise ScenarioError("expected a mapping at the top level")
    _unknown(data, {"scenario", "gait", "duration", "control_rate", "leader", "obstacles"}, "")
    gait = data.get("gait", "default")
    if not isinstance(gait, str):
        raise ScenarioError(f"gait: expected a file name or 'default', got {gait!r}")
    if gait == "default":
        gait = str(default_gait_file())
    elif base is not None and not Path(gait).is_absolute():
        gait = str(base / gait)
    if not Path(gait).exists():
        raise ScenarioError(f"gait: {gait} does not exist")
    leader = data.get("leader")
    if not isinstance(leader, dict):
        raise ScenarioError("leader: missing or not a mapping")
    _unknown(leader, {"stiffness", "damping", "path", "speed"}, "leader")
    path = leader.get("path")
    if not isinstance(path, dict) or "waypoints" not in path:
        raise ScenarioError("leader.path.waypoints: missing")
    _unknown(path, {"waypoints"}, "leader.path")
    waypoints = _pairs(path["waypoints"], "leader.path.waypoints", 2)
    speed = _pairs(leader.get("speed"), "leader.speed", 1)
    if speed[0][0] != 0.0:
        raise ScenarioError(f"leader.speed[0]: the profile must start at t = 0, got {speed[0][0]}")
    for i in range(1, len(speed)):
        if speed[i][0] <= speed[i - 1][0]:
            raise ScenarioError(f"leader.speed[{i}]: times must increase, {speed[i][0]} after "
                                f"{speed[i - 1][0]}")
    if any(v < 0 for _, v in speed):
        raise ScenarioError("leader.speed: speeds must not be negative")
    for i in range(1, len(waypoints)):
        if math.dist(waypoints[i], waypoints[i - 1]) < 1e-6:
            raise ScenarioError(f"leader.path.waypoints[{i}]: within 1e-6 m of the previous "
                                "point")
    obstacles = data.get("obstacles", [])
    if not isinstance(obstacles, list):
        raise ScenarioError("obstacles: expected a list")
    for i, obstacle in enumerate(obstacles):
        _obstacle(obstacle, f"obstacles[{i}]")
    try:
        from biped_controller.gait_file import load_gait
        if load_gait(gait).start is None:
            raise ScenarioError(f"gait: {gait} has no start state")
    except ValueError as err:
        raise ScenarioError(f"gait: {err}") from err
    return Scenario(
        name=str(data.get("scenario", "unnamed")), gait=gait,
        duration=_number(data, "duration", "", 0.0, strict=True, maximum=1e5),
        control_rate=_rate(data),
        stiffness=_number(leader, "stiffness", "leader.", 0.0, maximum=1e4),
        damping=_number(leader, "damping", "leader.", 0.0, maximum=1e4),
        waypoints=waypoints, speed=speed, obstacles=obstacles)


def load_scenario(path: str | Path | None = None) -> Scenario:
    """Read a scenario (default: the shipped steering scenario)."""
    path = Path(path) if path else share_path("biped_bringup", DEFAULT_SCENARIO)
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as err:
        raise ScenarioError(f"{path}: cannot read ({err})") from err
    try:
        scenario = scenario_from_dict(data, Path(path).parent)
    except ScenarioError as err:
        raise ScenarioError(f"{path}: {err}") from err
    return Scenario(**{**scenario.__dict__, "source": str(Path(path).resolve())})
