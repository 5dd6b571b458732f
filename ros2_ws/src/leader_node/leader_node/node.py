"""
The leader node: answers the hand's odometry with the force of its impedance (2).

Replies are stamped like the odometry they answer (``biped_lockstep.protocol.LEADER``):
F_e = K_L (p_L - p_E) + N_L (dp_L - dp_E) on ``/leader/wrench`` and the intended pose
p_L(t_k) on ``/leader/intended_pose``, in odom. With ``source: path`` p_L follows the
scripted path and speed profile, and each reply is a pure function of the odometry it
answers; with ``source: cmd_vel`` p_L is steered live by ``geometry_msgs/Twist`` commands
(``leader_node.core.commanded``), for a person at a keyboard or a joystick.
"""
from __future__ import annotations

import sys

from biped_lockstep import peer
from biped_lockstep.declaration import declare
from biped_lockstep.protocol import LEADER
from biped_record import messages
from biped_record import topics
from geometry_msgs.msg import Twist
from leader_node.core.commanded import CommandedLeader, CommandLimits
from leader_node.core.impedance import LeaderImpedance
from leader_node.core.leader import Leader
from leader_node.parameters import LEADER_PARAMETERS, LIMIT_FIELDS
import numpy as np


def _pairs(values, name: str) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    if values.size % 2:
        raise ValueError(f"{name}: expected pairs, got {values.size} numbers")
    return values.reshape(-1, 2)


class LeaderNode(peer.ReplyingNode):

    def __init__(self, **kwargs):
        super().__init__(LEADER, **kwargs)
        p = declare(self, LEADER_PARAMETERS)
        impedance = LeaderImpedance(p.stiffness, p.damping)
        if p.source == "path":
            self.leader = Leader(_pairs(p.waypoints, "waypoints"),
                                 _pairs(p.speed_profile, "speed_profile"), impedance)
            return
        self.leader = CommandedLeader(CommandLimits(
            **{field: getattr(p, name) for name, field in LIMIT_FIELDS.items()}), impedance)
        self.create_subscription(Twist, p.command_topic, self._on_command, 10, raw=True)
        self._command, self._stale = None, None

    def _on_command(self, data: bytes) -> None:
        # The latest command before a tick is the one it takes: a flood costs a tick one
        # assignment per message.
        self._command = data

    def _take_command(self, t: float) -> None:
        data, self._command = self._command, None
        if data is None:
            return
        speed, turn_rate = messages.read_twist_command(data)
        if not self.leader.command(t, speed, turn_rate) and self.leader.refused == 1:
            self.get_logger().warning(
                f"refusing a command (linear.x {speed}, angular.z {turn_rate}): not finite, "
                "absurd or no Twist; keeping the last good one")

    def _report_staleness(self, t: float) -> None:
        stale = self.leader.stale(t)
        if stale != self._stale:
            self._stale = stale
            limits = self.leader.limits
            self.get_logger().info(
                f"leader input stale at t = {t:.2f} s: ramping to {limits.fallback_speed} m/s "
                "straight ahead" if stale else f"leader input live at t = {t:.2f} s")

    def timing(self) -> str:
        refused = getattr(self.leader, "refused", 0)
        return super().timing() + (f"; refused commands (not finite or absurd): {refused}"
                                   if refused else "")

    def answer(self, ns: int, inputs: dict, prepared=None) -> dict:
        if ns == topics.PROBE_NS:      # the probe's pose too: the handshake covers both paths
            return {topics.LEADER_WRENCH: messages.wrench_message(ns, np.zeros(3)),
                    topics.INTENDED_POSE: messages.pose_message(ns, np.zeros(3), 0.0)}
        _, hand, velocity = messages.hand_motion(inputs[topics.HAND_ODOM])
        if isinstance(self.leader, CommandedLeader):
            self._take_command(ns * 1e-9)
            self._report_staleness(ns * 1e-9)
        force, intended = self.compute(self.leader.respond, ns * 1e-9, hand, velocity)
        return {topics.LEADER_WRENCH: messages.wrench_message(ns, force),
                topics.INTENDED_POSE: messages.pose_message(ns, intended.position,
                                                            intended.heading)}


def main(args=None) -> int:
    return peer.run(LeaderNode, args)


if __name__ == "__main__":
    sys.exit(main())
