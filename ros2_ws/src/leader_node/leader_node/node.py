"""The leader node: answers the hand's odometry with the force of its impedance (2).

Replies are stamped like the odometry they answer and are pure functions of it
(``biped_lockstep.protocol.LEADER``): F_e = K_L (p_L - p_E) + N_L (dp_L - dp_E) on
``/leader/wrench`` and the intended pose p_L(t_k) on ``/leader/intended_pose``, in odom.
"""
from __future__ import annotations

import sys

import numpy as np
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor

from biped_lockstep import messages, peer
from biped_lockstep import topics as t
from biped_lockstep.protocol import LEADER
from leader_node.core.impedance import LeaderImpedance
from leader_node.core.leader import Leader
from leader_node.ranges import GAIN


def _pairs(values, name: str) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    if values.size % 2:
        raise ValueError(f"{name}: expected pairs, got {values.size} numbers")
    return values.reshape(-1, 2)


class LeaderNode(peer.ReplyingNode):
    def __init__(self, **kwargs):
        super().__init__(LEADER, **kwargs)
        declare = self.declare_parameter
        gain_range = FloatingPointRange(from_value=GAIN[0], to_value=GAIN[1])
        stiffness = declare("stiffness", 10.0, ParameterDescriptor(
            description="K_L [N/m]", read_only=True,
            floating_point_range=[gain_range])).value
        damping = declare("damping", 2.0, ParameterDescriptor(
            description="N_L [N s/m]", read_only=True,
            floating_point_range=[gain_range])).value
        waypoints = declare("waypoints", [0.0, 0.0, 100.0, 0.0], ParameterDescriptor(
            description="path x0, y0, x1, y1, ... [m] in odom; shifted to start at the hand",
            read_only=True)).value
        speed = declare("speed_profile", [0.0, 0.577], ParameterDescriptor(
            description="speed along the path t0, v0, t1, v1, ... [s, m/s]",
            read_only=True)).value
        self.leader = Leader(_pairs(waypoints, "waypoints"), _pairs(speed, "speed_profile"),
                             LeaderImpedance(stiffness, damping))

    def answer(self, ns: int, inputs: dict, prepared=None) -> dict:
        if ns == t.PROBE_NS:      # the probe's pose too: the handshake covers both paths
            return {t.LEADER_WRENCH: messages.wrench_message(ns, np.zeros(3)),
                    t.INTENDED_POSE: messages.pose_message(ns, np.zeros(3), 0.0)}
        _, hand, velocity = messages.hand_motion(inputs[t.HAND_ODOM])
        force, intended = self.compute(self.leader.respond, ns * 1e-9, hand, velocity)
        return {t.LEADER_WRENCH: messages.wrench_message(ns, force),
                t.INTENDED_POSE: messages.pose_message(ns, intended.position,
                                                       intended.heading)}


def main(args=None) -> int:
    return peer.run(LeaderNode, args)


if __name__ == "__main__":
    sys.exit(main())
