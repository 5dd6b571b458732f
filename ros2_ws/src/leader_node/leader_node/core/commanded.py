"""
A leader steered live.

Its intended hand position p_L(t) is a unicycle driven by velocity commands (a person at a keyboard
or a joystick, as ``geometry_msgs/Twist`` on ``/cmd_vel``).

The unicycle's speed and turn rate follow the commands within limits on their size and on
their rate of change, so p_L stays smooth (twice differentiable) whatever is sent. A
command that is not a finite number or lies beyond ``ABSURD`` is refused and counted; the
last good one stays. When the commands stop, the last one is held for ``hold`` seconds,
then the unicycle ramps (at the acceleration limits) to ``fallback_speed`` straight ahead:
the leader keeps walking and the biped keeps following.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

from leader_node.core.impedance import LeaderImpedance
from leader_node.core.leader import ImpedanceLeader
from leader_node.core.trajectory import Sample
import numpy as np

#: Commands beyond these are refused as bad input, not clipped: |v| [m/s], |w| [rad/s].
ABSURD = (10.0, 10.0)


@dataclass(frozen=True)
class CommandLimits:
    """
    How fast the leader may walk and turn, and how fast it may change either.

    max_speed [m/s] (no walking backwards: speeds are clipped to [0, max_speed]);
    max_turn_rate [rad/s]; max_acceleration [m/s^2]; max_angular_acceleration [rad/s^2];
    hold [s]: how long the last command lasts when no new one comes;
    fallback_speed [m/s]: the speed the leader ramps to, straight ahead, after that.
    """

    max_speed: float = 1.0
    max_turn_rate: float = 0.6
    max_acceleration: float = 0.5
    max_angular_acceleration: float = 1.0
    hold: float = 1.0
    fallback_speed: float = 0.577

    def __post_init__(self):
        for name, value in self.__dict__.items():
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name}: must be a finite number >= 0, got {value}")
        for name in ("max_acceleration", "max_angular_acceleration", "hold"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name}: must be positive")
        if self.fallback_speed > self.max_speed:
            raise ValueError(f"fallback_speed {self.fallback_speed} m/s is above max_speed "
                             f"{self.max_speed} m/s")


def _toward(value: float, target: float, step: float) -> float:
    return value + float(np.clip(target - value, -step, step))


class CommandedLeader(ImpedanceLeader):
    """
    Replies to the hand's position and velocity at time t with the force on the hand.

    Like :class:`~leader_node.core.leader.Leader`, but with p_L from velocity commands.

    p_L starts at the hand, walking along +x of odom at ``limits.fallback_speed`` (the gait's
    speed, so that the biped is not pulled to a stop); ``command(t, v, w)`` sets the
    commanded speed [m/s] and turn rate [rad/s] from time t [s] on.
    """

    def __init__(self, limits: CommandLimits, impedance: LeaderImpedance):
        self.limits = limits
        self.impedance = impedance
        self.position = None                 # p_L [m] in odom, set at the first reply
        self.heading = 0.0
        self.speed, self.turn_rate = limits.fallback_speed, 0.0
        self.commanded = (limits.fallback_speed, 0.0)
        self.last_command_time = None        # [s] of sim time
        self.time = None
        self.refused = 0

    def command(self, t: float, speed: float, turn_rate: float) -> bool:
        """Take a command at time t [s]; False (and counted) if it is refused."""
        if not (math.isfinite(speed) and math.isfinite(turn_rate)
                and abs(speed) <= ABSURD[0] and abs(turn_rate) <= ABSURD[1]):
            self.refused += 1
            return False
        self.commanded = (float(np.clip(speed, 0.0, self.limits.max_speed)),
                          float(np.clip(turn_rate, -self.limits.max_turn_rate,
                                        self.limits.max_turn_rate)))
        self.last_command_time = t
        return True

    def stale(self, t: float) -> bool:
        """Commands have stopped: none for longer than ``hold`` (or none yet)."""
        return self.last_command_time is None or t - self.last_command_time > self.limits.hold

    def target(self, t: float) -> tuple:
        """(speed, turn rate) the unicycle is steered toward at time t."""
        if self.last_command_time is not None and not self.stale(t):
            return self.commanded
        return self.limits.fallback_speed, 0.0

    def _advance(self, t: float) -> np.ndarray:
        """Integrate the unicycle to t; its acceleration [m/s^2] in odom."""
        dt = t - self.time
        if dt <= 0:
            return np.zeros(3)
        speed, turn_rate = self.target(t)
        v0, w0 = self.speed, self.turn_rate
        self.speed = _toward(v0, speed, self.limits.max_acceleration * dt)
        self.turn_rate = _toward(w0, turn_rate, self.limits.max_angular_acceleration * dt)
        # Midpoint rule on the heading: exact for a constant turn rate over the interval.
        heading = self.heading + 0.5 * (w0 + self.turn_rate) * dt
        middle = self.heading + 0.25 * (w0 + self.turn_rate) * dt
        self.position = self.position + 0.5 * (v0 + self.speed) * dt * np.array(
            [math.cos(middle), math.sin(middle), 0.0])
        tangential = (self.speed - v0) / dt
        self.heading, self.time = heading, t
        return tangential * self._direction() + self.speed * self.turn_rate * self._normal()

    def _direction(self) -> np.ndarray:
        return np.array([math.cos(self.heading), math.sin(self.heading), 0.0])

    def _normal(self) -> np.ndarray:
        return np.array([-math.sin(self.heading), math.cos(self.heading), 0.0])

    def intended(self, t: float, hand_position) -> Sample:
        if self.position is None:
            self.position = np.array(hand_position, dtype=float)
            self.time = t
            acceleration = np.zeros(3)
        else:
            acceleration = self._advance(t)
        return Sample(self.position.copy(), self.speed * self._direction(), acceleration,
                      self.heading)
