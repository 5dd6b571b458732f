"""The leader node: answers the hand's odometry with the force of its impedance (2).

Replies are stamped like the odometry they answer and are pure functions of it: the
intended pose p_L(t_k) (also published on ``/leader/intended_pose``) and
F_e = K_L (p_L - p_E) + N_L (dp_L - dp_E), in odom.
"""
from __future__ import annotations

import signal
import sys
import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from leader_node.core.impedance import LeaderImpedance
from leader_node.core.leader import Leader

PROBE_NS = -1_000_000_000
QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)


def stamp_ns(message_stamp) -> int:
    return message_stamp.sec * 1_000_000_000 + message_stamp.nanosec


def _pairs(values, name: str) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    if values.size % 2:
        raise ValueError(f"{name}: expected pairs, got {values.size} numbers")
    return values.reshape(-1, 2)


class LeaderNode(Node):
    def __init__(self):
        super().__init__("leader")
        declare = self.declare_parameter
        self.watchdog = declare("watchdog_timeout", 30.0, ParameterDescriptor(
            description="exit when the plant has been silent this long after tick 0 [s]",
            read_only=True)).value
        self.last_heard = None
        stiffness = declare("stiffness", 10.0, ParameterDescriptor(
            description="K_L [N/m]", read_only=True,
            floating_point_range=[FloatingPointRange(from_value=0.0, to_value=1e4)])).value
        damping = declare("damping", 2.0, ParameterDescriptor(
            description="N_L [N s/m]", read_only=True,
            floating_point_range=[FloatingPointRange(from_value=0.0, to_value=1e4)])).value
        waypoints = declare("waypoints", [0.0, 0.0, 100.0, 0.0], ParameterDescriptor(
            description="path x0, y0, x1, y1, ... [m] in odom; shifted to start at the hand",
            read_only=True)).value
        speed = declare("speed_profile", [0.0, 0.577], ParameterDescriptor(
            description="speed along the path t0, v0, t1, v1, ... [s, m/s]",
            read_only=True)).value
        self.leader = Leader(_pairs(waypoints, "waypoints"), _pairs(speed, "speed_profile"),
                             LeaderImpedance(stiffness, damping))
        self.answered_ns, self.answer = None, None
        self.finished = False
        self.ticks, self.compute_time = 0, 0.0
        self.wrench_publisher = self.create_publisher(WrenchStamped, "/leader/wrench", QOS)
        self.pose_publisher = self.create_publisher(PoseStamped, "/leader/intended_pose", QOS)
        self.create_subscription(Odometry, "/hand/odom", self._on_hand, QOS)
        self.create_subscription(DiagnosticArray, "/biped/status", self._on_status, QOS)

    def _on_status(self, message: DiagnosticArray):
        for status in message.status:
            values = {kv.key: kv.value for kv in status.values}
            if values.get("state") in ("finished", "failed", "aborted"):
                self.finished = True

    def _on_hand(self, message: Odometry):
        started = time.perf_counter()
        ns = stamp_ns(message.header.stamp)
        if ns >= 0:
            self.last_heard = time.monotonic()
        if ns == self.answered_ns:
            for publisher, reply in zip((self.wrench_publisher, self.pose_publisher),
                                        self.answer):
                publisher.publish(reply)
            return
        if self.answered_ns is not None and ns < self.answered_ns:
            return
        wrench = WrenchStamped()
        wrench.header.stamp, wrench.header.frame_id = message.header.stamp, "odom"
        pose = PoseStamped()
        pose.header.stamp, pose.header.frame_id = message.header.stamp, "odom"
        if ns != PROBE_NS:
            p, o, v = message.pose.pose.position, message.pose.pose.orientation, \
                message.twist.twist.linear
            from biped_description.sensors import rotation   # the hand's twist is in its frame
            hand = np.array([p.x, p.y, p.z])
            velocity = rotation([o.x, o.y, o.z, o.w]) @ np.array([v.x, v.y, v.z])
            t = ns * 1e-9
            force = self.leader.force(t, hand, velocity)
            intended = self.leader.intended(t, hand)
            wrench.wrench.force.x, wrench.wrench.force.y, wrench.wrench.force.z = (
                float(c) for c in force)
            pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (
                float(c) for c in intended.position)
            pose.pose.orientation.z = float(np.sin(intended.heading / 2))
            pose.pose.orientation.w = float(np.cos(intended.heading / 2))
        self.answered_ns, self.answer = ns, (wrench, pose)
        self.wrench_publisher.publish(wrench)
        self.pose_publisher.publish(pose)     # the probe's too: the handshake covers it
        if ns != PROBE_NS:
            self.ticks += 1
            self.compute_time += time.perf_counter() - started


def main(args=None) -> int:
    rclpy.init(args=args)
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    node = LeaderNode()
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok() and not node.finished:
            executor.spin_once(timeout_sec=0.1)
            if node.last_heard is not None and time.monotonic() - node.last_heard > node.watchdog:
                node.get_logger().error(f"the plant has been silent for {node.watchdog} s: "
                                        "exiting")
                return 3
        if node.ticks:
            node.get_logger().info(f"timing: {node.ticks} ticks, compute "
                                   f"{1e6 * node.compute_time / node.ticks:.0f} us per tick")
        return 0
    except (KeyboardInterrupt, ExternalShutdownException):
        return 130
    finally:
        executor.shutdown()
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()


if __name__ == "__main__":
    sys.exit(main())
