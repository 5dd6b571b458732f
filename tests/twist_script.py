"""
A scripted leader at a keyboard.

``python twist_script.py T0:V:W T1:V:W ...`` publishes geometry_msgs/Twist on /cmd_vel at 20 Hz,
linear.x = V [m/s] and angular.z = W [rad/s] from sim time T [s] on (read from the run's /clock),
until killed.
"""
import struct
import sys
import time

from geometry_msgs.msg import Twist
import rclpy
from rclpy.executors import ExternalShutdownException
from rosgraph_msgs.msg import Clock


def main(phases) -> None:
    rclpy.init()
    node = rclpy.create_node("twist_script")
    publisher = node.create_publisher(Twist, "/cmd_vel", 10)
    now = [0.0]

    def on_clock(data: bytes) -> None:
        sec, nanosec = struct.unpack_from("<iI", data, 4)
        now[0] = sec + 1e-9 * nanosec

    node.create_subscription(Clock, "/clock", on_clock, 10, raw=True)
    next_send = time.monotonic()
    try:
        while rclpy.ok():
            rclpy.spin_once(node, timeout_sec=max(0.0, next_send - time.monotonic()))
            if time.monotonic() >= next_send:
                # The probe before tick 0 is stamped -1 s.
                speed, turn = [(v, w) for t, v, w in phases if t <= max(now[0], 0.0)][-1]
                twist = Twist()
                twist.linear.x, twist.angular.z = speed, turn
                publisher.publish(twist)
                next_send += 0.05
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()


if __name__ == "__main__":
    main([tuple(float(x) for x in phase.split(":")) for phase in sys.argv[1:]])
