"""The controller node: answers each tick's sensors with joint torques.

It waits until it holds every measurement stamped t_k (joint states, base odometry, both
sole wrenches and the wrist force, i.e. the leader's wrench), rebuilds the stance-chart
state, evaluates the HZD + impedance law and publishes ``/joint_commands`` stamped t_k.
A re-request of a tick it already answered gets the same reply again; older stamps are
ignored. The probe (stamp -1 s) is answered once the leader's probe wrench has arrived too.
"""
from __future__ import annotations

import sys
import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from biped_controller.core.law import Gains, HZDController
from biped_controller.core.reconstruction import state_from_sensors
from biped_controller.gait_file import default_gait_file, load_gait
from biped_description.joints import PHYSICAL_JOINTS
from biped_description.model import load_biped
from biped_description.sensors import Sensors

PROBE_NS = -1_000_000_000
QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
INPUTS = ("/joint_states", "/odom", "/l_sole/wrench", "/r_sole/wrench", "/leader/wrench")


def stamp_ns(message_stamp) -> int:
    return message_stamp.sec * 1_000_000_000 + message_stamp.nanosec


def _vector(v) -> np.ndarray:
    return np.array([v.x, v.y, v.z])


def sensors_from_messages(ns: int, messages: dict) -> tuple:
    """(Sensors, wrist force [N, odom]) from one tick's messages."""
    joints, odom = messages["/joint_states"], messages["/odom"]
    if list(joints.name) != list(PHYSICAL_JOINTS):
        raise ValueError(f"/joint_states: expected joints {PHYSICAL_JOINTS}, got {joints.name}")
    pose, twist = odom.pose.pose, odom.twist.twist
    orientation = np.array([pose.orientation.x, pose.orientation.y, pose.orientation.z,
                            pose.orientation.w])
    unused = np.zeros(3)
    sensors = Sensors(
        t=ns * 1e-9, joint_positions=np.array(joints.position),
        joint_velocities=np.array(joints.velocity),
        base_position=_vector(pose.position), base_orientation=orientation,
        base_linear_velocity=_vector(twist.linear), base_angular_velocity=_vector(twist.angular),
        hand_position=unused, hand_orientation=np.array([0.0, 0.0, 0.0, 1.0]),
        hand_linear_velocity=unused, hand_angular_velocity=unused,
        left_sole_force=_vector(messages["/l_sole/wrench"].wrench.force),
        right_sole_force=_vector(messages["/r_sole/wrench"].wrench.force))
    return sensors, _vector(messages["/leader/wrench"].wrench.force)


class ControllerNode(Node):
    def __init__(self):
        super().__init__("biped_controller")
        declare = self.declare_parameter
        gait = declare("gait", "", ParameterDescriptor(
            description="gait file ('' = the shipped gait)", read_only=True)).value
        robot = declare("robot", "", ParameterDescriptor(
            description="robot parameter YAML ('' = the shipped one)", read_only=True)).value
        self.watchdog = declare("watchdog_timeout", 30.0, ParameterDescriptor(
            description="exit when the plant has been silent this long after tick 0 [s]",
            read_only=True)).value
        self.last_heard = None
        defaults = Gains()
        gains = {name: declare(name, getattr(defaults, name), ParameterDescriptor(
            description=f"{name} of the law (14)/(10): {unit}", read_only=True)).value
            for name, unit in (("eps_l", "[-]"), ("K_l", "[-]"), ("N_l", "[-]"),
                               ("M_m", "[kg]"), ("K_m", "[N/m]"), ("N_m", "[N s/m]"),
                               ("eps_m", "[-]"))}
        self.biped = load_biped(robot or None)
        self.gait = load_gait(gait or default_gait_file())
        self.law = HZDController(self.biped, self.gait, Gains(**gains))
        self.data = {side: self.biped[side].model.createData() for side in ("left", "right")}
        self.pending = {}
        self.ticks, self.compute_time = 0, 0.0
        self.answered_ns, self.answer = None, None
        self.finished = False
        self.publisher = self.create_publisher(JointState, "/joint_commands", QOS)
        for topic, kind in zip(INPUTS, (JointState, Odometry, WrenchStamped, WrenchStamped,
                                        WrenchStamped)):
            self.create_subscription(kind, topic,
                                     lambda message, topic=topic: self._on(topic, message), QOS)
        self.create_subscription(DiagnosticArray, "/biped/status", self._on_status, QOS)

    def _on_status(self, message: DiagnosticArray):
        for status in message.status:
            values = {kv.key: kv.value for kv in status.values}
            if values.get("state") in ("finished", "failed", "aborted"):
                self.finished = True

    def _on(self, topic: str, message):
        ns = stamp_ns(message.header.stamp)
        if ns >= 0:
            self.last_heard = time.monotonic()
        if ns == self.answered_ns:
            if topic == "/joint_states":           # a re-request: same reply again
                self.publisher.publish(self.answer)
            return
        if self.answered_ns is not None and ns < self.answered_ns:
            return                                  # stale
        box = self.pending.setdefault(ns, {})
        box[topic] = message
        if len(box) == len(INPUTS):
            self._answer(ns, self.pending.pop(ns))
            for old in [n for n in self.pending if n < ns]:
                del self.pending[old]

    def _answer(self, ns: int, messages: dict):
        started = time.perf_counter()
        reply = JointState()
        reply.header.stamp = messages["/joint_states"].header.stamp
        reply.name = list(PHYSICAL_JOINTS)
        if ns == PROBE_NS:
            reply.effort = [0.0] * len(PHYSICAL_JOINTS)
        else:
            try:
                sensors, force = sensors_from_messages(ns, messages)
                side, q, dq, _ = state_from_sensors(self.biped, self.data, sensors)
                reply.effort = self.law(side, q, dq, force).joint_torques.tolist()
            except (ValueError, ArithmeticError, np.linalg.LinAlgError) as err:
                # Answer anyway, with torques the plant refuses: the run ends as bad input
                # naming this node, not as a silent peer.
                self.get_logger().error(f"cannot compute torques for t = {ns * 1e-9:.3f} s: "
                                        f"{err}")
                reply.effort = [float("nan")] * len(PHYSICAL_JOINTS)
        self.answered_ns, self.answer = ns, reply
        self.publisher.publish(reply)
        if ns >= 0:
            self.ticks += 1
            self.compute_time += time.perf_counter() - started


def spin(node) -> int:
    """Spin until the plant reports the end of the run, or Ctrl-C / SIGTERM."""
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


def main(args=None) -> int:
    import signal
    rclpy.init(args=args)
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    return spin(ControllerNode())


if __name__ == "__main__":
    sys.exit(main())
