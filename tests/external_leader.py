"""
A stand-in for a leader outside the project (a haptic device's driver).

Written from docs/interfaces.md, "An external leader", alone: it answers every /hand/odom with a
/leader/wrench of the same stamp, the force of a leader walking straight along +x of odom at
``SPEED`` from where the hand is at tick 0, through the impedance K (p_L - p) + N (v_L - v).

``python external_leader.py SPEED``; ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE from the
environment.
"""
import sys

from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import QoSProfile, ReliabilityPolicy

QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
STIFFNESS, DAMPING = 10.0, 2.0


def rotate(q, v):
    """Return v rotated by the unit quaternion q = (x, y, z, w)."""
    u, w = np.array(q[:3]), q[3]
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def main(speed: float) -> None:
    rclpy.init()
    node = rclpy.create_node("haptic_device")
    publisher = node.create_publisher(WrenchStamped, "/leader/wrench", QOS)
    start = {}

    def on_hand(odometry: Odometry) -> None:
        stamp = odometry.header.stamp
        t = stamp.sec + 1e-9 * stamp.nanosec
        wrench = WrenchStamped()
        wrench.header.stamp, wrench.header.frame_id = stamp, "hand_contact"
        if t >= 0:                                   # the probe (-1 s) gets a zero force
            pose, twist = odometry.pose.pose, odometry.twist.twist
            position = np.array([pose.position.x, pose.position.y, pose.position.z])
            orientation = (pose.orientation.x, pose.orientation.y, pose.orientation.z,
                           pose.orientation.w)
            velocity = rotate(orientation, np.array([twist.linear.x, twist.linear.y,
                                                     twist.linear.z]))
            start.setdefault("p", position)
            intended = start["p"] + np.array([speed * t, 0.0, 0.0])
            force = (STIFFNESS * (intended - position)
                     + DAMPING * (np.array([speed, 0.0, 0.0]) - velocity))
            wrench.wrench.force.x, wrench.wrench.force.y, wrench.wrench.force.z = force
        publisher.publish(wrench)

    node.create_subscription(Odometry, "/hand/odom", on_hand, QOS)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass


if __name__ == "__main__":
    main(float(sys.argv[1]))
