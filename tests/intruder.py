"""
A process on a run's domain that is not part of the run and tries to steer it.

``python intruder.py MODE [MODE ...]`` (ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE from
the environment, no run key) follows the run's ticks on /clock and, until killed, at each
tick (and every 50 ms between):

- ``zero-torque``: publishes zero torques on /joint_commands for the current tick and the
  next 20 (future stamps, so that they are there before the run's own reply);
- ``huge-wrench``: a 900 N hand force on /leader/wrench, stamped the same way;
- ``fake-status``: a ``finished`` /biped/status, which would make the peers exit;
- ``fake-sensors``: the run's own /joint_states replayed with the stamp of the next tick
  (before it has heard any, a reading of all joints at zero);
- ``flood``: all of the above as fast as it can, instead of once per tick.
"""
from __future__ import annotations

import struct
import sys
import time

from biped_description.joints import NJ, PHYSICAL_JOINTS
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
PERIOD_NS = 1_000_000
AHEAD = 20
REPEAT = 0.05


def stamp(message, ns: int):
    message.header.stamp.sec, message.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    return message


def main(modes) -> None:
    rclpy.init()
    node = rclpy.create_node("biped_controller")      # the run's own names, to confuse
    publishers = {"/joint_commands": node.create_publisher(JointState, "/joint_commands", QOS),
                  "/leader/wrench": node.create_publisher(WrenchStamped, "/leader/wrench", QOS),
                  "/biped/status": node.create_publisher(DiagnosticArray, "/biped/status", QOS),
                  "/joint_states": node.create_publisher(JointState, "/joint_states", QOS)}
    now = {"ns": 0, "joint_states": None}

    def on_clock(data: bytes):
        sec, nanosec = struct.unpack_from("<iI", data, 4)
        now["ns"] = sec * 1_000_000_000 + nanosec

    def on_joint_states(data: bytes):
        now["joint_states"] = data

    node.create_subscription(Clock, "/clock", on_clock, QOS, raw=True)
    node.create_subscription(JointState, "/joint_states", on_joint_states, QOS, raw=True)
    from rclpy.serialization import deserialize_message

    def attack(ns: int) -> None:
        for k in range(AHEAD):
            at = ns + k * PERIOD_NS
            if "zero-torque" in modes or "flood" in modes:
                publishers["/joint_commands"].publish(stamp(JointState(
                    name=list(PHYSICAL_JOINTS), effort=[0.0] * NJ), at))
            if "huge-wrench" in modes or "flood" in modes:
                wrench = stamp(WrenchStamped(), at)
                wrench.header.frame_id = "hand_contact"
                wrench.wrench.force.x = 900.0
                publishers["/leader/wrench"].publish(wrench)
        if "fake-status" in modes or "flood" in modes:
            publishers["/biped/status"].publish(DiagnosticArray(status=[DiagnosticStatus(
                name="biped_sim", message="finished",
                values=[KeyValue(key="state", value="finished")])]))
        if "fake-sensors" in modes or "flood" in modes:
            sensors = (deserialize_message(now["joint_states"], JointState)  # CDR ignores the tag
                       if now["joint_states"] is not None else JointState(
                           name=list(PHYSICAL_JOINTS), position=[0.0] * NJ,
                           velocity=[0.0] * NJ, effort=[0.0] * NJ))
            publishers["/joint_states"].publish(stamp(sensors, ns + PERIOD_NS))

    last, attacked = -1, 0.0
    try:
        while rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.0 if "flood" in modes else 0.001)
            # Again every REPEAT s without a new tick: what was sent before the run's nodes
            # discovered this process is lost, and a run held still sends no /clock.
            if (now["ns"] != last or "flood" in modes
                    or time.monotonic() - attacked > REPEAT):
                last, attacked = now["ns"], time.monotonic()
                attack(last)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        time.sleep(0.05)


if __name__ == "__main__":
    main(set(sys.argv[1:]))
