"""
Replay a recorded run with its original timing, as ``ros2 bag play`` does.

Messages are republished as recorded (serialized CDR, no re-encoding) on their topics with
their recorded types, spaced by their log times divided by ``rate``; the replay ends once
every matched subscriber has acknowledged every message, or says which topics it could not
confirm.
"""
from __future__ import annotations

from dataclasses import dataclass
import importlib
import os
import sys
import time

from biped_lockstep.qos import REPLAY_LATCHED_QOS, REPLAY_QOS
from biped_record.exit_codes import CommandExit
from biped_record.reader import open_record, RecordFile
from biped_record.topics import LATCHED

#: How long the end of a replay waits for the subscribers' acknowledgements [s].
DELIVERY_TIMEOUT = 30.0


def message_class(type_name: str):
    """Return the rclpy class of 'pkg/msg/Type'."""
    package, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


@dataclass
class PlayResult:
    """
    Count the messages published and, per topic, those the subscribers did not confirm.

    Returns (count published, topic -> count not confirmed), the latter for the topics whose
    delivery was not confirmed.
    """

    published: int
    unconfirmed: dict
    note: str = ""
    #: topic -> the type this install has no Python class for (tf2_msgs in a virtualenv
    #: made before scripts/setup generated it).
    skipped: dict = None


def play(run, rate: float = 1.0, topics=None, wait_subscribers: float = 0.0,
         progress: bool = True, delivery_timeout: float = DELIVERY_TIMEOUT) -> PlayResult:
    """
    Publish every message of ``run`` and wait until the subscribers have them all.

    ``run`` is a path, or a record already opened with ``open_record``; optionally only ``topics``
    are published. Waits until every matched subscriber has acknowledged them all (reliable QoS),
    up to ``delivery_timeout`` [s].
    """
    import rclpy
    from rclpy.duration import Duration

    if not rate > 0:
        raise ValueError(f"rate must be positive, got {rate}")
    record = run if isinstance(run, RecordFile) else open_record(run)
    if record.note() and progress:
        print(f"biped play: {record.note()}", file=sys.stderr)
    types = record.topic_types()
    wanted = set(types)
    if topics:
        missing = sorted(set(topics) - wanted)
        if missing:
            raise ValueError(f"{record.path}: no topic(s) {', '.join(missing)}")
        wanted = set(topics)
    classes, skipped = {}, {}
    for topic in sorted(wanted):
        try:
            classes[topic] = message_class(types[topic])
        except ImportError:
            skipped[topic] = types[topic]
    if topics and skipped:
        raise ValueError(f"no Python type here for {', '.join(sorted(set(skipped.values())))}"
                         f" (topics {', '.join(skipped)}): scripts/setup generates tf2_msgs,"
                         " a ROS install has them")
    wanted = set(classes)
    rclpy.init()
    node = rclpy.create_node("biped_play")
    count, per_topic = 0, dict.fromkeys(wanted, 0)
    try:
        publishers = {topic: node.create_publisher(
            kind, topic, REPLAY_LATCHED_QOS if topic in LATCHED else REPLAY_QOS)
            for topic, kind in classes.items()}
        deadline = time.monotonic() + wait_subscribers
        while wait_subscribers and time.monotonic() < deadline and not all(
                p.get_subscription_count() > 0 for p in publishers.values()):
            time.sleep(0.05)
        start_wall, start_log = time.monotonic(), None
        for _, channel, message in record.messages(topics=sorted(wanted)):
            if start_log is None:
                start_log = message.log_time
            due = start_wall + (message.log_time - start_log) * 1e-9 / rate
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            publishers[channel.topic].publish(message.data)
            count += 1
            per_topic[channel.topic] += 1
            if progress and count % 5000 == 0:
                print(f"  played {count} messages, t = "
                      f"{(message.log_time - start_log) * 1e-9:.2f} s", file=sys.stderr)
        # Destroying a reliable writer drops what its readers have not acknowledged yet
        # (at --rate 20 the last few percent): wait for the acknowledgements instead.
        if progress and any(p.get_subscription_count() for p in publishers.values()):
            print(f"  published {count} messages; waiting up to {delivery_timeout:g} s for "
                  "the subscribers to confirm them", file=sys.stderr)
        deadline = time.monotonic() + delivery_timeout
        unconfirmed = {}
        for topic, publisher in publishers.items():
            left = max(deadline - time.monotonic(), 0.0)
            if per_topic[topic] and not publisher.wait_for_all_acked(
                    Duration(nanoseconds=int(left * 1e9))):
                unconfirmed[topic] = per_topic[topic]
    finally:
        node.destroy_node()
        rclpy.shutdown()
    return PlayResult(count, unconfirmed, record.note(), skipped)


def _say(text: str) -> None:
    print(f"biped play: {text}", file=sys.stderr)


def play_on_domain(run, rate: float = 1.0, topics=None, wait_subscribers: float = 0.0,
                   domain_id: int | None = None) -> int:
    """
    Replay ``run`` on ``domain_id``, localhost only (``biped play``).

    ``domain_id`` defaults to the environment's ROS_DOMAIN_ID, else to a free one reserved
    for the replay. A domain that a run of this machine holds is refused (ValueError): the
    replay would publish a run's topics into a live one. One that a listener of this machine
    holds is joined, and a free one is reserved while the replay lasts. The exit code is
    ``CommandExit.SUCCESS`` when every message was confirmed delivered.
    """
    from biped_bringup.runner import (DomainHeldError, DomainReservation, refuse_held_domain,
                                      requested_domain)
    from biped_lockstep.network import localhost_environment

    domain_id, given_as = requested_domain(domain_id)
    # Refused here, before any node starts.
    record = run if isinstance(run, RecordFile) else open_record(run)
    holder = f"biped play (pid {os.getpid()}) of {record.path.resolve()}"
    reservation = None
    if domain_id is None:
        reservation = DomainReservation(holder=holder)
        domain_id, given_as = reservation.domain_id, "a free one"
    else:
        refuse_held_domain(domain_id, given_as, runs_only=True)
        try:
            reservation = DomainReservation(domain_id, holder=holder)
        except DomainHeldError:
            pass     # a listener of this machine holds it (a test, a viewer): join it
    os.environ.update(localhost_environment(domain_id))
    _say(f"on ROS_DOMAIN_ID={domain_id} ({given_as}), localhost only")
    try:
        played = play(record, rate=rate, topics=topics, wait_subscribers=wait_subscribers)
    finally:
        if reservation is not None:
            reservation.release()
    if played.skipped:
        _say("not published, no Python type here: "
             + ", ".join(f"{topic} ({kind})" for topic, kind in played.skipped.items())
             + " (scripts/setup generates tf2_msgs, a ROS install has them)")
    if played.unconfirmed:
        _say(f"published {played.published} messages; the subscribers did not confirm "
             f"delivery within {DELIVERY_TIMEOUT:.0f} s on "
             + ", ".join(f"{topic} (up to {count} messages)"
                         for topic, count in sorted(played.unconfirmed.items())))
        return CommandExit.NOT_COMPLETED
    _say(f"published {played.published} messages, every one delivered to the subscribers "
         "that matched")
    return CommandExit.SUCCESS
