"""
Checks that end a step, each with a named reason.

A walking gait is valid only while every one of them passes; the plant stops at the first
that fires and reports it. Torque, contact and progress are read as the signed margins of
``constraints``, the definitions the gait measurements and the optimizer use too.
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from functools import cached_property

from biped_description.joints import joint_torque_limits, PHYSICAL_JOINTS
from biped_description.params import RobotParams
from biped_sim.core import constraints
import numpy as np


class FailureReason(str, Enum):
    NORMAL_FORCE = "normal_force"          # the ground would have to pull on the stance foot
    FRICTION_CONE = "friction_cone"        # the stance foot would slip
    TORQUE_LIMIT = "torque_limit"          # a motor is asked for more than it can give
    IMPACT_IMPULSE = "impact_impulse"      # the strike's impulse pulls or slips
    NO_LIFTOFF = "no_liftoff"              # the old stance foot does not leave the ground
    FALL = "fall"                          # the hip dropped below its minimum height
    THETA_STALLED = "theta_stalled"        # theta stopped progressing: the step cannot end
    GROUND_PENETRATION = "ground_penetration"  # the swing foot went into the ground unstruck


@dataclass(frozen=True)
class Failure:
    reason: FailureReason
    time: float         # s
    message: str

    def __str__(self) -> str:
        return f"{self.reason.value} at t = {self.time:.6f} s: {self.message}"


@dataclass(frozen=True)
class CheckLimits:
    """
    Thresholds of the checks.

    torque [N m] per physical joint (``PHYSICAL_JOINTS`` order); friction_coefficient [-];
    min_hip_height [m] of base_link above the ground; max_step_duration [s].
    """

    torque: tuple
    friction_coefficient: float
    min_hip_height: float = 0.45
    max_step_duration: float = 3.0

    @cached_property
    def torque_array(self) -> np.ndarray:
        """``torque`` as an array [N m], made once: the torque check reads it every tick."""
        return np.asarray(self.torque, dtype=float)

    @classmethod
    def from_params(cls, params: RobotParams, **overrides) -> CheckLimits:
        return cls(torque=tuple(joint_torque_limits(params)),
                   friction_coefficient=params.limits.friction_coefficient, **overrides)


def check_contact(force: np.ndarray, mu: float, t: float, what: str,
                  normal_reason: FailureReason, cone_reason: FailureReason):
    """Positive normal part and inside the friction cone, for a force or an impulse."""
    normal = constraints.normal_force(force)
    if not normal > 0.0:                       # NaN fails too
        return Failure(normal_reason, t, f"{what} normal part {normal:.4g} <= 0")
    if constraints.friction(force, mu) < 0.0:
        tangential = float(np.hypot(force[0], force[1]))
        return Failure(cone_reason, t, f"{what} tangential/normal = {tangential / normal:.4g}"
                                       f" exceeds the friction coefficient {mu:.4g}")
    return None


def check_ground_reaction(force, limits: CheckLimits, t: float):
    return check_contact(force, limits.friction_coefficient, t, "ground reaction [N]",
                         FailureReason.NORMAL_FORCE, FailureReason.FRICTION_CONE)


def check_impulse(impulse, limits: CheckLimits, t: float):
    return check_contact(impulse, limits.friction_coefficient, t, "impact impulse [N s]",
                         FailureReason.IMPACT_IMPULSE, FailureReason.IMPACT_IMPULSE)


def check_liftoff(old_stance_velocity, t: float):
    vz = old_stance_velocity[2]
    if not vz > 0.0:
        return Failure(FailureReason.NO_LIFTOFF, t,
                       f"old stance foot vertical velocity {vz:.4g} m/s <= 0 after impact")
    return None


#: How far below the ground a swing foot may be without a strike (a foot that starts a
#: step on the ground and moves down never crosses it from above) [m].
PENETRATION_TOLERANCE = 1e-6


def check_swing_foot(swing_height: float, t: float):
    if swing_height < -PENETRATION_TOLERANCE:
        return Failure(FailureReason.GROUND_PENETRATION, t,
                       f"swing foot {-swing_height:.3g} m below the ground without a strike")
    return None


def check_torques(joint_torques, limits: CheckLimits, t: float):
    margin = constraints.torque(joint_torques, limits.torque_array)
    if (margin < 0.0).any():          # the method: np.any's dispatch costs more per tick
        i = int(np.argmin(margin))
        return Failure(FailureReason.TORQUE_LIMIT, t,
                       f"{PHYSICAL_JOINTS[i]} torque {joint_torques[i]:.4g} N m exceeds"
                       f" {limits.torque[i]:.4g} N m")
    return None


def check_hip_height(hip_height: float, limits: CheckLimits, t: float):
    if hip_height < limits.min_hip_height:
        return Failure(FailureReason.FALL, t, f"hip height {hip_height:.4f} m below"
                                              f" {limits.min_hip_height:.4f} m")
    return None


def check_progress(theta_rate: float, step_time: float, limits: CheckLimits, t: float):
    """Check that theta keeps decreasing, as it does walking forward (REP 103 pitch)."""
    if not constraints.theta_rate(theta_rate) > 0.0:     # NaN fails too
        return Failure(FailureReason.THETA_STALLED, t,
                       f"dtheta/dt = {theta_rate:.4g} rad/s: the hip no longer moves forward"
                       " over the stance foot")
    if step_time > limits.max_step_duration:
        return Failure(FailureReason.THETA_STALLED, t,
                       f"step lasted {step_time:.3f} s > {limits.max_step_duration} s")
    return None
