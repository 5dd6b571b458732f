"""
A process on a run's domain that floods one topic with unsigned messages, as fast as it can.

``python flooder.py TOPIC [SECONDS [FIELD=VALUE ...]]`` (ROS_DOMAIN_ID and
ROS_AUTOMATIC_DISCOVERY_RANGE from the environment, no run key) publishes well-formed messages
of the topic's type with stamps near the run's current tick (followed on /clock) and the given
fields set (e.g. ``linear.x=0.5``), for SECONDS of wall time from its first message (default:
until killed), then prints how many it sent and idles until killed.
"""
from __future__ import annotations

import struct
import sys
import time

from biped_lockstep.qos import QOS
from biped_record import topics
import rclpy
from rclpy.serialization import serialize_message


def main(topic: str, seconds: float, fields=()) -> None:
    rclpy.init()
    node = rclpy.create_node("flooder")
    kind = topics.message_class(topic)
    publisher = node.create_publisher(kind, topic, QOS)
    now = {"ns": None}

    def on_clock(data: bytes):
        sec, nanosec = struct.unpack_from("<iI", data, 4)
        now["ns"] = sec * 1_000_000_000 + nanosec

    node.create_subscription(topics.message_class(topics.CLOCK), topics.CLOCK, on_clock, QOS,
                             raw=True)
    message = kind()
    for field in fields:
        path, _, value = field.partition("=")
        *parents, name = path.split(".")
        target = message
        for parent in parents:
            target = getattr(target, parent)
        setattr(target, name, float(value))
    sent, started, batch = 0, None, []
    try:
        while rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.0 if started is not None else 0.01)
            if now["ns"] is None:
                continue
            if started is None:
                started = time.monotonic()
            if time.monotonic() - started > seconds:
                break
            # Serialized once per tick followed: a publish of bytes is the cheapest there is.
            if not batch or sent % 2000 == 0:
                batch = []
                for k in range(20):
                    if hasattr(message, "header"):
                        message.header.stamp.sec, message.header.stamp.nanosec = divmod(
                            now["ns"] + k * 1_000_000, 1_000_000_000)
                    batch.append(serialize_message(message))
            publisher.publish(batch[sent % 20])
            sent += 1
        print(f"flooder: {sent} messages on {topic}", flush=True)
        while rclpy.ok():
            time.sleep(0.1)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()


if __name__ == "__main__":
    main(sys.argv[1], float(sys.argv[2]) if len(sys.argv) > 2 else float("inf"), sys.argv[3:])
