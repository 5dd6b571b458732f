"""
Robot parameters: one YAML file, read into frozen dataclasses.

Every model of the robot (simulator, controller, analysis, URDF) is built from a
:class:`RobotParams`; see ``config/robot.yaml`` for the values and their units.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from biped_description.fields import (FieldError, mapping, number_field, required, shown,
                                      unknown, vector)
from biped_description.resources import share_path
from biped_description.yaml_file import read_yaml

SCHEMA_VERSION = 1


class ParameterError(FieldError):
    """A robot parameter file is malformed; the message names the file and the field."""


@dataclass(frozen=True)
class Link:
    """
    A rigid link along its long axis.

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


#: Every length, mass and inertia is positive; the shoulder may sit anywhere.
POSITIVE = {"low": 0.0, "low_open": True}


def _positive(section: dict, key: str, where: str, unit: str) -> float:
    return number_field(section, key, where, unit=unit, **POSITIVE)


def _inertia(section: dict, where: str) -> tuple[float, float, float]:
    return vector(required(section, "inertia", where), f"{where}inertia", 3, unit="kg m^2",
                  **POSITIVE)


def _section(data: dict, key: str, allowed: set[str]) -> dict:
    section = mapping(required(data, key), key)
    unknown(section, allowed, key)
    return section


def _link(data: dict, key: str) -> Link:
    section = _section(data, key, {"mass", "length", "com_from_proximal", "inertia"})
    where = f"{key}."
    link = Link(mass=_positive(section, "mass", where, "kg"),
                length=_positive(section, "length", where, "m"),
                com_from_proximal=_positive(section, "com_from_proximal", where, "m"),
                inertia=_inertia(section, where))
    if link.com_from_proximal > link.length:
        raise FieldError(f"{where}com_from_proximal: {link.com_from_proximal:g} m is beyond "
                         f"the link's length, {link.length:g} m")
    return link


def params_from_dict(data) -> RobotParams:
    """Check a parsed parameter mapping; raise a ``FieldError`` naming the field."""
    if not isinstance(data, dict):
        raise FieldError(f"top level: expected a mapping of fields, got {shown(data)}")
    unknown(data, {"schema_version", "gravity", "torso", "hip_width", "body_radius", "thigh",
                   "shin", "shoulder_position", "upper_arm", "forearm", "limits"}, "")
    version = data.get("schema_version")
    if version != SCHEMA_VERSION:
        raise FieldError(f"schema_version: expected {SCHEMA_VERSION}, got {shown(version)}")
    torso = _section(data, "torso", {"mass", "height", "com_height", "inertia"})
    limits = _section(data, "limits", {"leg_torque", "foot_roll_torque", "arm_torque",
                                       "friction_coefficient"})
    return RobotParams(
        gravity=_positive(data, "gravity", "", "m/s^2"),
        torso_mass=_positive(torso, "mass", "torso.", "kg"),
        torso_height=_positive(torso, "height", "torso.", "m"),
        torso_com_height=_positive(torso, "com_height", "torso.", "m"),
        torso_inertia=_inertia(torso, "torso."),
        hip_width=_positive(data, "hip_width", "", "m"),
        body_radius=_positive(data, "body_radius", "", "m"),
        thigh=_link(data, "thigh"),
        shin=_link(data, "shin"),
        shoulder_position=vector(required(data, "shoulder_position"), "shoulder_position", 3,
                                 unit="m"),
        upper_arm=_link(data, "upper_arm"),
        forearm=_link(data, "forearm"),
        limits=Limits(
            leg_torque=_positive(limits, "leg_torque", "limits.", "N m"),
            foot_roll_torque=_positive(limits, "foot_roll_torque", "limits.", "N m"),
            arm_torque=_positive(limits, "arm_torque", "limits.", "N m"),
            friction_coefficient=_positive(limits, "friction_coefficient", "limits.", "-"),
        ),
    )


def default_params_path() -> Path:
    return share_path("biped_description", "config/robot.yaml")


def load_params(path: str | Path | None = None) -> RobotParams:
    """
    Read a robot parameter file (default: the shipped ``config/robot.yaml``) as YAML 1.2.

    A file that is not regular or is too large is refused (``biped_description.yaml_file``).
    """
    path = Path(path) if path is not None else default_params_path()
    try:
        return params_from_dict(read_yaml(path))
    except FieldError as err:
        raise ParameterError(f"{path}: {err}") from None
