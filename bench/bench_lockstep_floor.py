"""
The floor of the lock-step layer.

The three-process exchange with no physics, law or impedance, only the messages, so that what
remains of a tick is ROS and the machine.

Run: .venv/bin/python bench/bench_lockstep_floor.py [--ticks N] [--record]
Starts a time owner (the plant's ``TickExchange``), a leader and a controller (the
``ReplyingNode`` base) as three processes on a private domain, localhost only; the peers
answer with fixed bytes, the owner publishes fixed sensors. Prints microseconds per tick.
"""
from __future__ import annotations

import argparse
from pathlib import Path
import subprocess
import sys
import tempfile
import time

import numpy as np


def peer(role: str) -> None:
    from biped_record import messages
    from biped_lockstep import peer as peer_module
    from biped_lockstep import protocol
    from biped_record import topics

    reply = protocol.LEADER if role == "leader" else protocol.CONTROLLER

    class Fixed(peer_module.ReplyingNode):

        def __init__(self):
            super().__init__(reply)

        def answer(self, ns, inputs, prepared=None):
            if role == "leader":
                return {topics.LEADER_WRENCH: messages.wrench_message(ns, np.zeros(3)),
                        topics.INTENDED_POSE: messages.pose_message(ns, np.zeros(3), 0.0)}
            return {topics.JOINT_COMMANDS: messages.command_message(ns, np.zeros(11))}

    sys.exit(peer_module.run(Fixed))


def owner(ticks: int, record: str) -> None:
    from biped_description.sensors import Sensors
    from biped_record import messages
    from biped_record import topics
    from biped_lockstep.exchange import TickExchange
    from biped_record.writer import RecordWriter
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node

    rclpy.init()
    node = Node("biped_sim")
    events = EventsExecutor()
    events.add_node(node)
    recorder = RecordWriter(record) if record else None
    link = TickExchange(node, events, recorder)
    z3, quat = np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0])
    sensors = Sensors(0.0, np.zeros(11), np.zeros(11), z3, quat, z3, z3, z3, quat, z3, z3,
                      z3, z3)
    if link.handshake(messages.sensor_messages(sensors, topics.PROBE_NS), 60.0):
        sys.exit("handshake failed")
    started = time.perf_counter()
    for k in range(ticks):
        ns = k * 1_000_000
        replies = link.exchange(ns, messages.sensor_messages(sensors, ns))
        messages.read_command(replies[topics.JOINT_COMMANDS])
        messages.read_wrench(replies[topics.LEADER_WRENCH])
    wall = time.perf_counter() - started
    link.record_queued()
    link.publish(topics.STATUS, messages.status_message(ns, {"state": "finished"}, False,
                                                        "finished"), ns)
    if recorder is not None:
        recorder.close()
    print(f"{1e6 * wall / ticks:.0f}")
    time.sleep(0.5)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument("--ticks", type=int, default=5000)
    parser.add_argument("--record", action="store_true", help="record as the plant does")
    parser.add_argument("--role", help=argparse.SUPPRESS)
    parser.add_argument("--record-to", default="", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.role in ("leader", "controller"):
        peer(args.role)
    if args.role == "owner":
        owner(args.ticks, args.record_to)
        return
    from biped_bringup.runner import DomainReservation, localhost_environment

    with DomainReservation() as domain, tempfile.TemporaryDirectory() as out:
        env = localhost_environment(domain.domain_id)
        peers = [subprocess.Popen([sys.executable, __file__, "--role", role], env=env,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                 for role in ("leader", "controller")]
        command = [sys.executable, __file__, "--role", "owner", "--ticks", str(args.ticks)]
        if args.record:
            command += ["--record-to", str(Path(out) / "run")]
        done = subprocess.run(command, env=env, capture_output=True, text=True, timeout=600)
        for process in peers:
            process.wait(timeout=30)
    if done.returncode != 0:
        sys.exit(done.stderr)
    print(f"lock-step floor, three processes, no compute, {args.ticks} ticks"
          f"{', recording' if args.record else ''}: {done.stdout.strip()} us per tick")


if __name__ == "__main__":
    main()
