"""
A process on a run's domain that floods one topic with unsigned messages.

``python flooder.py TOPIC [SECONDS [FIELD=VALUE ...]] [--rate HZ] [--now]`` (ROS_DOMAIN_ID and
ROS_AUTOMATIC_DISCOVERY_RANGE from the environment, no run key) publishes well-formed messages
of the topic's type with stamps near the run's current tick (followed on /clock) and the given
fields set (e.g. ``linear.x=0.5``), for SECONDS of wall time from its first message (default:
until killed), then prints how many it sent and idles until killed. It publishes as fast as
it can, or HZ messages a second; it begins at the first /clock message, or with ``--now`` at
once (stamped 0 until the clock is heard).
"""
from __future__ import annotations

import argparse
import struct
import time

from biped_lockstep.qos import QOS
from biped_record import topics
import rclpy
from rclpy.serialization import serialize_message


def main(topic: str, seconds: float, fields=(), rate: float | None = None,
         at_once: bool = False) -> None:
    rclpy.init()
    node = rclpy.create_node("flooder")
    kind = topics.message_class(topic)
    publisher = node.create_publisher(kind, topic, QOS)
    now = {"ns": 0 if at_once else None}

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
            elapsed = time.monotonic() - started
            if elapsed > seconds:
                break
            if rate is not None and sent > elapsed * rate:
                time.sleep(min(0.01, (sent - elapsed * rate) / rate))
                continue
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
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument("topic")
    parser.add_argument("seconds", nargs="?", type=float, default=float("inf"))
    parser.add_argument("fields", nargs="*")
    parser.add_argument("--rate", type=float, help="messages a second (default: at most)")
    parser.add_argument("--now", action="store_true", help="begin at once, not at /clock")
    args = parser.parse_args()
    main(args.topic, args.seconds, args.fields, args.rate, args.now)
