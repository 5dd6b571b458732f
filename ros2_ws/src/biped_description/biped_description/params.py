"""
Robot parameters: one YAML file, read into frozen dataclasses.

Every model of the robot (simulator, controller, analysis, URDF) is built from a
:class:`RobotParams`; see ``config/robot.yaml`` for the values and their units.
"""
from __future__ import annotations

from dataclasses import dataclass
import math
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
    #: (joint kind, lower, upper) [rad] for each kind of JOINT_KINDS, both legs alike: the
    #: joints' position ranges, for the URDF (viewers, ros2_control). The model and the plant
    #: do not use them.
    joint_range: tuple = ()

    def range_of(self, kind: str) -> tuple[float, float]:
        """Return (lower, upper) [rad] of a kind of joint (``hip_pitch``, ``elbow``, ...)."""
        return next((low, high) for name, low, high in self.joint_range if name == kind)

    @property
    def total_mass(self) -> float:
        return (self.torso_mass + 2 * self.thigh.mass + 2 * self.shin.mass
                + self.upper_arm.mass + self.forearm.mass)


#: Plausibility bounds of every quantity of a robot file, kind -> (low, high, unit): the
#: low end is excluded. They are wide (the shipped robot's values are 1 to 3 orders of
#: magnitude inside) and refuse only values no walker of this kind could have, such as a
#: 1e300 kg shin, which would pass a mere positivity check and wreck the dynamics. The
#: torque bound is the plant's (``biped_sim.replies.ABSURD_TORQUE``): beyond it a command is
#: refused as bad input.
#: The kinds of joint, each with one position range (``joint_range`` in the robot file).
JOINT_KINDS = ("ankle_roll", "hip_roll", "hip_pitch", "knee", "shoulder_yaw", "shoulder_pitch",
               "elbow")
PLAUSIBLE = {
    "mass": (0.0, 1000.0, "kg"),
    "length": (0.0, 5.0, "m"),
    "inertia": (0.0, 1000.0, "kg m^2"),
    "gravity": (0.0, 100.0, "m/s^2"),
    "torque": (0.0, 1e4, "N m"),
    "friction_coefficient": (0.0, 10.0, "-"),
}


def _plausible(section: dict, key: str, where: str, kind: str) -> float:
    low, high, unit = PLAUSIBLE[kind]
    return number_field(section, key, where, low, high, "" if unit == "-" else unit,
                        low_open=True)


def _inertia(section: dict, where: str) -> tuple[float, float, float]:
    low, high, unit = PLAUSIBLE["inertia"]
    inertia = vector(required(section, "inertia", where), f"{where}inertia", 3, low, high,
                     unit, low_open=True)
    # A rigid body's principal moments obey the triangle inequality.
    for i, moment in enumerate(inertia):
        others = sum(inertia) - moment
        if moment > others * (1 + 1e-9):
            raise FieldError(f"{where}inertia[{i}]: {moment:g} kg m^2 exceeds the sum of the "
                             f"other two ({others:g} kg m^2): no rigid body has it")
    return inertia


def _section(data: dict, key: str, allowed: set[str]) -> dict:
    section = mapping(required(data, key), key)
    unknown(section, allowed, key)
    return section


def _link(data: dict, key: str) -> Link:
    section = _section(data, key, {"mass", "length", "com_from_proximal", "inertia"})
    where = f"{key}."
    link = Link(mass=_plausible(section, "mass", where, "mass"),
                length=_plausible(section, "length", where, "length"),
                com_from_proximal=_plausible(section, "com_from_proximal", where, "length"),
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
                   "shin", "shoulder_position", "upper_arm", "forearm", "limits",
                   "joint_range"}, "")
    version = data.get("schema_version")
    if version != SCHEMA_VERSION:
        raise FieldError(f"schema_version: expected {SCHEMA_VERSION}, got {shown(version)}")
    torso = _section(data, "torso", {"mass", "height", "com_height", "inertia"})
    limits = _section(data, "limits", {"leg_torque", "foot_roll_torque", "arm_torque",
                                       "friction_coefficient"})
    length = PLAUSIBLE["length"]
    params = RobotParams(
        gravity=_plausible(data, "gravity", "", "gravity"),
        torso_mass=_plausible(torso, "mass", "torso.", "mass"),
        torso_height=_plausible(torso, "height", "torso.", "length"),
        torso_com_height=_plausible(torso, "com_height", "torso.", "length"),
        torso_inertia=_inertia(torso, "torso."),
        hip_width=_plausible(data, "hip_width", "", "length"),
        body_radius=_plausible(data, "body_radius", "", "length"),
        thigh=_link(data, "thigh"),
        shin=_link(data, "shin"),
        shoulder_position=vector(required(data, "shoulder_position"), "shoulder_position", 3,
                                 -length[1], length[1], length[2]),
        upper_arm=_link(data, "upper_arm"),
        forearm=_link(data, "forearm"),
        limits=Limits(
            leg_torque=_plausible(limits, "leg_torque", "limits.", "torque"),
            foot_roll_torque=_plausible(limits, "foot_roll_torque", "limits.", "torque"),
            arm_torque=_plausible(limits, "arm_torque", "limits.", "torque"),
            friction_coefficient=_plausible(limits, "friction_coefficient", "limits.",
                                            "friction_coefficient"),
        ),
        joint_range=_joint_range(data),
    )
    _check_proportions(params)
    return params


def _joint_range(data: dict) -> tuple:
    """Return ``joint_range`` as (kind, lower, upper) [rad], within half a turn, lower < upper."""
    section = _section(data, "joint_range", set(JOINT_KINDS))
    ranges = []
    for kind in JOINT_KINDS:
        where = f"joint_range.{kind}"
        low, high = vector(required(section, kind, "joint_range."), where, 2, -math.pi,
                           math.pi, "rad")
        if not low < high:
            raise FieldError(f"{where}: the lower end {low:g} rad is not below the upper "
                             f"{high:g} rad")
        ranges.append((kind, low, high))
    return tuple(ranges)


def _check_proportions(params: RobotParams) -> None:
    """
    Refuse a robot whose parts do not fit together, measured against its own table.

    The torso's COM lies within its height; the body radius (the cylinder that holds the
    torso and the legs in plan view) holds the hips and is no wider than a leg is long.
    """
    if params.torso_com_height > params.torso_height:
        raise FieldError(f"torso.com_height: {params.torso_com_height:g} m is above the "
                         f"torso's height, {params.torso_height:g} m")
    leg = params.thigh.length + params.shin.length
    if not params.hip_width / 2 <= params.body_radius <= leg:
        raise FieldError(f"body_radius: {params.body_radius:g} m is outside "
                         f"[{params.hip_width / 2:g}, {leg:g}] m, from half the hip width "
                         "(the cylinder holds the hips) to the leg's length (thigh + shin)")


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
