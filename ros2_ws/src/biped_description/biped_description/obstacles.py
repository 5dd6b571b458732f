"""
Obstacles in the plane of odom, as a scenario file gives them.

A scenario file (docs/interfaces.md, "Scenario files") gives each as
``{circle: {center, radius}}`` or ``{box: {center, size, yaw}}``.

The scenario reader (``biped_bringup.scenario``), the plant's markers and the figures all
read them through :func:`obstacles_from_list`, so that all hold the same checked values.
"""
from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path

from biped_description.fields import (FieldError, items, mapping, number_field, pair,
                                      required, unknown)
from biped_description.yaml_file import read_yaml

#: Positions lie within this distance [m] of the origin along x and y: 10 km is beyond any
#: walk, and far from where chord lengths or the spline lose precision.
COORDINATE_LIMIT = 1e4
#: An obstacle's radius or box side [m].
OBSTACLE_SIZE_LIMIT = 1e4
#: A box's yaw [rad]: up to a full turn either way.
YAW_LIMIT = 2.0 * math.pi
#: The summary and the plots measure every base position against every obstacle.
MAX_OBSTACLES = 100

COORDINATE = (-COORDINATE_LIMIT, COORDINATE_LIMIT, "m")
SIZE = (0.0, OBSTACLE_SIZE_LIMIT, "m")


@dataclass(frozen=True)
class Circle:
    """A round obstacle: center (x, y) [m] in odom, radius [m]."""

    center: tuple[float, float]
    radius: float


@dataclass(frozen=True)
class Box:
    """
    A rectangular obstacle.

    center (x, y) [m] in odom, size (length along its own x, width) [m], yaw [rad] of its x
    axis from odom's.
    """

    center: tuple[float, float]
    size: tuple[float, float]
    yaw: float = 0.0


Obstacle = Circle | Box


def point(value, field: str) -> tuple[float, float]:
    """[x, y] [m] in the plane of odom."""
    return pair(value, field, ("x", "y"), (COORDINATE, COORDINATE))


def _obstacle(obstacle, where: str) -> Obstacle:
    if not isinstance(obstacle, dict) or len(obstacle) != 1 \
            or next(iter(obstacle)) not in ("circle", "box"):
        raise FieldError(f"{where}: expected {{circle: {{center, radius}}}} or "
                         "{box: {center, size, yaw}}")
    kind, body = next(iter(obstacle.items()))
    where = f"{where}.{kind}"
    body = mapping(body, where)
    unknown(body, {"circle": {"center", "radius"}, "box": {"center", "size", "yaw"}}[kind],
            where)
    center = point(required(body, "center", f"{where}."), f"{where}.center")
    if kind == "circle":
        return Circle(center, number_field(body, "radius", f"{where}.", *SIZE, low_open=True))
    size = pair(required(body, "size", f"{where}."), f"{where}.size", ("length", "width"),
                (SIZE, SIZE), low_open=True)
    if "yaw" not in body:
        return Box(center, size)
    return Box(center, size, number_field(body, "yaw", f"{where}.", -YAW_LIMIT, YAW_LIMIT,
                                          "rad"))


def obstacles_from_list(value, field: str = "obstacles") -> tuple[Obstacle, ...]:
    """Return a scenario's ``obstacles`` list, checked; FieldError names the field."""
    return tuple(_obstacle(obstacle, f"{field}[{i}]") for i, obstacle in
                 enumerate(items(value, field, 0, MAX_OBSTACLES, "obstacles")))


def read_obstacles(scenario_file: str | Path) -> tuple[Obstacle, ...]:
    """
    Read the obstacles of a scenario file (none if it gives none).

    The file goes through the same reader and checks as the scenario's own
    (``biped_bringup.scenario.load_scenario``).
    """
    try:
        data = read_yaml(scenario_file)
        return obstacles_from_list(mapping(data, "top level").get("obstacles", []))
    except FieldError as err:
        raise FieldError(f"{scenario_file}: {err}") from None
