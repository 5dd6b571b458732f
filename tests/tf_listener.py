"""
A viewer's ear on /tf and /tf_static: what a run puts on the wire, written to a JSON file.

``python tf_listener.py rclpy OUT.json`` subscribes through rclpy with tf2_msgs' own Python
type (``from tf2_msgs.msg import TFMessage``), as tf2's listener does: /tf reliable and
volatile, /tf_static reliable and transient local, so a late joiner still gets it.
``python tf_listener.py cyclonedds OUT.json`` does the same as a DDS participant of another
vendor (Eclipse Cyclone DDS, its Python binding), with the types declared below in IDL terms
as rosidl maps them (``tf2_msgs::msg::dds_::TFMessage_`` on ``rt/tf``), on the domain
``ROS_DOMAIN_ID``, over UDP to 127.0.0.1 only.

Each message is written as a list of ``[parent, child, stamp_ns, tx, ty, tz, qx, qy, qz, qw]``,
under "/tf" or "/tf_static". It prints ``matched`` once its /tf reader has matched a
publisher. It stops ``IDLE`` s after the last /tf message (once one came: /tf_static comes
before a run's first tick, which may be seconds later), at ``TIMEOUT`` s, or at SIGTERM,
and writes the file then.
"""
import json
import os
import signal
import sys
import time

#: Seconds without a /tf message, once one came, after which the run is taken to be over.
IDLE = 3.0
#: Seconds after which the listener gives up in any case.
TIMEOUT = 90.0


def row(transform) -> list:
    """Return one geometry_msgs/TransformStamped as its JSON list (same fields either way)."""
    stamp = transform.header.stamp
    t, r = transform.transform.translation, transform.transform.rotation
    return [transform.header.frame_id, transform.child_frame_id,
            stamp.sec * 1_000_000_000 + stamp.nanosec, t.x, t.y, t.z, r.x, r.y, r.z, r.w]


class Heard:
    """What came on each topic, and when the last message did."""

    def __init__(self):
        self.topics = {"/tf": [], "/tf_static": []}
        self.last = None
        self.told = False

    def add(self, topic: str, message) -> None:
        self.topics[topic].append([row(transform) for transform in message.transforms])
        if topic == "/tf":
            self.last = time.monotonic()

    def matched(self, publishers: int) -> None:
        """Print ``matched`` the first time the /tf reader has a publisher."""
        if publishers and not self.told:
            print("matched", flush=True)
            self.told = True

    def over(self, started: float) -> bool:
        now = time.monotonic()
        return now - started > TIMEOUT or (self.last is not None and now - self.last > IDLE)


def listen_rclpy(heard: Heard, stopped) -> None:
    import rclpy
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from tf2_msgs.msg import TFMessage

    rclpy.init()
    node = rclpy.create_node("tf_listener")
    dynamic = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
    static = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
    tf = node.create_subscription(TFMessage, "/tf", lambda m: heard.add("/tf", m), dynamic)
    node.create_subscription(TFMessage, "/tf_static", lambda m: heard.add("/tf_static", m),
                             static)
    started = time.monotonic()
    try:
        while not stopped() and not heard.over(started):
            rclpy.spin_once(node, timeout_sec=0.05)
            heard.matched(tf.get_publisher_count())
    finally:
        node.destroy_node()
        rclpy.shutdown()


def cyclone_types():
    """Return TFMessage declared as rosidl maps it to DDS (final structs, plain CDR)."""
    from dataclasses import dataclass

    from cyclonedds.idl import IdlStruct
    import cyclonedds.idl.annotations as annotate
    from cyclonedds.idl.types import float64, int32, sequence, uint32

    @dataclass
    @annotate.final
    class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
        sec: int32
        nanosec: uint32

    @dataclass
    @annotate.final
    class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
        stamp: Time
        frame_id: str

    @dataclass
    @annotate.final
    class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
        x: float64
        y: float64
        z: float64

    @dataclass
    @annotate.final
    class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
        x: float64
        y: float64
        z: float64
        w: float64

    @dataclass
    @annotate.final
    class Transform(IdlStruct, typename="geometry_msgs::msg::dds_::Transform_"):
        translation: Vector3
        rotation: Quaternion

    @dataclass
    @annotate.final
    class TransformStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TransformStamped_"):
        header: Header
        child_frame_id: str
        transform: Transform

    @dataclass
    @annotate.final
    class TFMessage(IdlStruct, typename="tf2_msgs::msg::dds_::TFMessage_"):
        transforms: sequence[TransformStamped]

    return TFMessage


#: Cyclone DDS on loopback only: no multicast, unicast discovery of the participants on
#: 127.0.0.1 (participant indices up to 30: a run's nodes, its tools and this listener).
CYCLONE_LOOPBACK = (
    "<CycloneDDS><Domain id='any'><General><Interfaces><NetworkInterface name='lo'/>"
    "</Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery>"
    "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>30"
    "</MaxAutoParticipantIndex><Peers><Peer address='127.0.0.1'/></Peers></Discovery>"
    "</Domain></CycloneDDS>")


def listen_cyclonedds(heard: Heard, stopped) -> None:
    os.environ["CYCLONEDDS_URI"] = CYCLONE_LOOPBACK
    from cyclonedds.core import Policy, Qos
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration

    message_type = cyclone_types()
    participant = DomainParticipant(int(os.environ["ROS_DOMAIN_ID"]))
    reliable = Policy.Reliability.Reliable(duration(seconds=1))
    everything = Policy.History.KeepAll
    readers = {
        "/tf": DataReader(participant, Topic(participant, "rt/tf", message_type),
                          qos=Qos(reliable, everything, Policy.Durability.Volatile)),
        "/tf_static": DataReader(participant, Topic(participant, "rt/tf_static", message_type),
                                 qos=Qos(reliable, everything, Policy.Durability.TransientLocal)),
    }
    started = time.monotonic()
    while not stopped() and not heard.over(started):
        for topic, reader in readers.items():
            for message in reader.take(N=100):
                if isinstance(message, message_type):    # not a writer's unregistering
                    heard.add(topic, message)
        heard.matched(len(readers["/tf"].get_matched_publications()))
        time.sleep(0.01)


def main(kind: str, out: str) -> None:
    heard, stop = Heard(), []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(True))
    listen = {"rclpy": listen_rclpy, "cyclonedds": listen_cyclonedds}[kind]
    try:
        listen(heard, lambda: bool(stop))
    finally:
        with open(out, "w") as handle:
            json.dump(heard.topics, handle)


if __name__ == "__main__":
    main(*sys.argv[1:3])
