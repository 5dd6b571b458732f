"""Replay a recorded run with its original timing, as ``ros2 bag play`` does.

Messages are republished as recorded (serialized CDR, no re-encoding) on their topics with
their recorded types, spaced by their log times divided by ``rate``.
"""
from __future__ import annotations

import importlib
import sys
import time
from pathlib import Path

from mcap.reader import make_reader
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)


def message_class(type_name: str):
    """The rclpy class of 'pkg/msg/Type'."""
    package, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def bag_file(run: Path) -> Path:
    run = Path(run)
    if run.is_file():
        return run
    for candidate in (run, run / "run"):
        files = sorted(candidate.glob("*.mcap")) if candidate.is_dir() else []
        if files:
            return files[0]
    raise FileNotFoundError(f"{run}: no .mcap file (give a run directory or a .mcap file)")


def play(run, rate: float = 1.0, topics=None, wait_subscribers: float = 0.0,
         progress: bool = True) -> int:
    """Publish every message of ``run`` (optionally only ``topics``); returns the count."""
    import rclpy

    if not rate > 0:
        raise ValueError(f"rate must be positive, got {rate}")
    path = bag_file(run)
    rclpy.init()
    node = rclpy.create_node("biped_play")
    publishers = {}
    count = 0
    try:
        with open(path, "rb") as stream:
            reader = make_reader(stream)
            summary = reader.get_summary()
            if summary is None:
                raise ValueError(f"{path}: no summary; the recording was not finalized")
            wanted = {c.topic for c in summary.channels.values()}
            if topics:
                missing = sorted(set(topics) - wanted)
                if missing:
                    raise ValueError(f"{path}: no topic(s) {', '.join(missing)}")
                wanted = set(topics)
            for channel in summary.channels.values():
                if channel.topic in wanted:
                    schema = summary.schemas[channel.schema_id]
                    publishers[channel.topic] = node.create_publisher(
                        message_class(schema.name), channel.topic, QOS)
            deadline = time.monotonic() + wait_subscribers
            while wait_subscribers and time.monotonic() < deadline and not all(
                    p.get_subscription_count() > 0 for p in publishers.values()):
                time.sleep(0.05)
            start_wall, start_log = time.monotonic(), None
            for _, channel, message in reader.iter_messages(topics=sorted(wanted),
                                                            log_time_order=True):
                if start_log is None:
                    start_log = message.log_time
                due = start_wall + (message.log_time - start_log) * 1e-9 / rate
                delay = due - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                publishers[channel.topic].publish(message.data)
                count += 1
                if progress and count % 5000 == 0:
                    print(f"  played {count} messages, t = "
                          f"{(message.log_time - start_log) * 1e-9:.2f} s", file=sys.stderr)
        time.sleep(0.2)  # let reliable writers deliver the tail
    finally:
        node.destroy_node()
        rclpy.shutdown()
    return count
