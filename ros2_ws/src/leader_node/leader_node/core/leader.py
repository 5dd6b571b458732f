"""The leader: its intended trajectory, anchored at the hand's start, and its impedance."""
from __future__ import annotations

from leader_node.core.impedance import LeaderImpedance
from leader_node.core.trajectory import IntendedTrajectory, Sample
import numpy as np


class ImpedanceLeader:
    """
    A leader that pulls the hand toward its intended sample through its impedance (2).

    A subclass says where the intended sample comes from (``intended``).
    """

    impedance: LeaderImpedance

    def intended(self, t: float, hand_position) -> Sample:
        raise NotImplementedError

    def respond(self, t: float, hand_position, hand_velocity):
        """
        Return (F_e [N] in odom, the intended sample) at time t [s].

        For the hand's position [m] and velocity [m/s].
        """
        sample = self.intended(t, hand_position)
        return self.impedance.force(sample.position, sample.velocity, hand_position,
                                    hand_velocity), sample

    def force(self, t: float, hand_position, hand_velocity) -> np.ndarray:
        """F_e [N] in odom at time t [s] for the hand's position [m] and velocity [m/s]."""
        return self.respond(t, hand_position, hand_velocity)[0]


class Leader(ImpedanceLeader):
    """
    Replies to the hand's position and velocity at time t with the force on the hand.

    The path is translated so that it starts where the hand is at the first reply, and its
    height is the hand's height then: the leader takes the object where the biped holds it.
    """

    def __init__(self, waypoints, speed_profile, impedance: LeaderImpedance):
        self._waypoints = np.asarray(waypoints, dtype=float)
        self._speed_profile = speed_profile
        self.impedance = impedance
        self.trajectory = None
        self.offset = None
        # Validate now, not at the first reply.
        IntendedTrajectory(self._waypoints, speed_profile, 0.0)

    def intended(self, t: float, hand_position) -> Sample:
        if self.trajectory is None:
            hand = np.asarray(hand_position, dtype=float)
            self.trajectory = IntendedTrajectory(self._waypoints, self._speed_profile, hand[2])
            self.offset = np.r_[hand[:2] - self._waypoints[0], 0.0]
        sample = self.trajectory(t)
        return Sample(sample.position + self.offset, sample.velocity, sample.acceleration,
                      sample.heading)
