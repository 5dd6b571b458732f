"""Robot parameters: one YAML file, read into frozen dataclasses.

Every model of the robot (simulator, controller, analysis, URDF) is built from a
:class:`RobotParams`; see ``config/robot.yaml`` for the values and their units.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import yaml

from biped_description.resources import share_path

SCHEMA_VERSION = 1


class ParameterError(ValueError):
    """A robot parameter file is malformed; the message names the field."""


@dataclass(frozen=True)
class Link:
    """A rigid link along its long axis.

    mass [kg]; length [m] from the proximal joint to the distal one (or the foot / hand
    point); com_from_proximal [m] along the link; inertia [kg m^2] diag(xx, yy, zz) about
    the COM with z along the link's long axis.
    """

    mass: float
    length: float
    com_from_proximal: float
    inertia: tuple[float, float, float]


@dataclass(frozen=True)
class Limits:
    """leg_torque, foot_roll_torque, arm_torque [N m]; friction_coefficient [-]."""

    leg_torque: float
    foot_roll_torque: float
    arm_torque: float
    friction_coefficient: float


@dataclass(frozen=True)
class RobotParams:
    """The whole robot; lengths in m, masses in kg, gravity in m/s^2."""

    gravity: float
    torso_mass: float
    torso_height: float
    torso_com_height: float
    torso_inertia: tuple[float, float, float]
    hip_width: float
    body_radius: float
    thigh: Link
    shin: Link
    shoulder_position: tuple[float, float, float]
    upper_arm: Link
    forearm: Link
    limits: Limits

    @property
    def total_mass(self) -> float:
        return (self.torso_mass + 2 * self.thigh.mass + 2 * self.shin.mass
                + self.upper_arm.mass + self.forearm.mass)


def _number(section: dict, key: str, where: str, positive: bool = True) -> float:
    if key not in section:
        raise ParameterError(f"{where}.{key}: missing")
    value = section[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{where}.{key}: expected a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(f"{where}.{key}: not finite ({value})")
    if positive and value <= 0.0:
        raise ParameterError(f"{where}.{key}: must be positive, got {value}")
    return value


def _vector(section: dict, key: str, where: str, positive: bool) -> tuple[float, float, float]:
    if key not in section:
        raise ParameterError(f"{where}.{key}: missing")
    value = section[key]
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise ParameterError(f"{where}.{key}: expected a list of 3 numbers, got {value!r}")
    items = {str(i): v for i, v in enumerate(value)}
    return tuple(_number(items, str(i), f"{where}.{key}", positive) for i in range(3))


def _section(data: dict, key: str, where: str = "robot") -> dict:
    if key not in data:
        raise ParameterError(f"{where}.{key}: missing")
    if not isinstance(data[key], dict):
        raise ParameterError(f"{where}.{key}: expected a mapping, got {data[key]!r}")
    return data[key]


def _check_keys(section: dict, allowed: set[str], where: str) -> None:
    unknown = sorted(set(section) - allowed)
    if unknown:
        raise ParameterError(f"{where}: unknown field(s) {', '.join(unknown)}")


def _link(data: dict, key: str) -> Link:
    section = _section(data, key)
    _check_keys(section, {"mass", "length", "com_from_proximal", "inertia"}, key)
    link = Link(
        mass=_number(section, "mass", key),
        length=_number(section, "length", key),
        com_from_proximal=_number(section, "com_from_proximal", key),
        inertia=_vector(section, "inertia", key, positive=True),
    )
    if link.com_from_proximal > link.length:
        raise ParameterError(f"{key}.com_from_proximal: beyond the link's length")
    return link


def params_from_dict(data: dict) -> RobotParams:
    """Validate a parsed parameter mapping; raise :class:`ParameterError` naming the field."""
    if not isinstance(data, dict):
        raise ParameterError("robot: expected a mapping at the top level")
    _check_keys(data, {"schema_version", "gravity", "torso", "hip_width", "body_radius",
                       "thigh", "shin", "shoulder_position", "upper_arm", "forearm", "limits"},
                "robot")
    version = data.get("schema_version")
    if version != SCHEMA_VERSION:
        raise ParameterError(f"robot.schema_version: expected {SCHEMA_VERSION}, got {version!r}")
    torso = _section(data, "torso")
    _check_keys(torso, {"mass", "height", "com_height", "inertia"}, "torso")
    limits = _section(data, "limits")
    _check_keys(limits, {"leg_torque", "foot_roll_torque", "arm_torque",
                         "friction_coefficient"}, "limits")
    return RobotParams(
        gravity=_number(data, "gravity", "robot"),
        torso_mass=_number(torso, "mass", "torso"),
        torso_height=_number(torso, "height", "torso"),
        torso_com_height=_number(torso, "com_height", "torso"),
        torso_inertia=_vector(torso, "inertia", "torso", positive=True),
        hip_width=_number(data, "hip_width", "robot"),
        body_radius=_number(data, "body_radius", "robot"),
        thigh=_link(data, "thigh"),
        shin=_link(data, "shin"),
        shoulder_position=_vector(data, "shoulder_position", "robot", positive=False),
        upper_arm=_link(data, "upper_arm"),
        forearm=_link(data, "forearm"),
        limits=Limits(
            leg_torque=_number(limits, "leg_torque", "limits"),
            foot_roll_torque=_number(limits, "foot_roll_torque", "limits"),
            arm_torque=_number(limits, "arm_torque", "limits"),
            friction_coefficient=_number(limits, "friction_coefficient", "limits"),
        ),
    )


def default_params_path() -> Path:
    return share_path("biped_description", "config/robot.yaml")


def load_params(path: str | Path | None = None) -> RobotParams:
    """Read a robot parameter file (default: the shipped ``config/robot.yaml``)."""
    path = Path(path) if path is not None else default_params_path()
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise ParameterError(f"{path}: not valid YAML ({err})") from err
    try:
        return params_from_dict(data)
    except ParameterError as err:
        raise ParameterError(f"{path}: {err}") from err
