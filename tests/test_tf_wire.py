"""
/tf and /tf_static on the wire in a pip install, as a viewer (RViz, foxglove_bridge) hears them.

tf2_msgs is generated at setup from its official definitions (interfaces/tf2_msgs,
scripts/build_interfaces). These tests hold it to Jazzy's type (the RIHS01 hash that ROS 2
subscribers match on, the CDR layout) by an independent implementation (rosbags), then listen
to a live run and to ``biped play`` through rclpy with ``from tf2_msgs.msg import TFMessage``,
and to a live run as a DDS participant of another vendor (Cyclone DDS), and compare what came
with the record.

Every process runs with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST on a domain of its own.
"""
import json
from pathlib import Path
import signal
import subprocess
import sys
import time

from biped_bringup.runner import DomainReservation, run_scenario
from biped_bringup.scenario import load_scenario
from biped_lockstep.network import localhost_environment
from mcap_ros2.reader import read_ros2_messages
import pytest
from tf_listener import row

LISTENER = Path(__file__).with_name("tf_listener.py")
TF_TYPE = "tf2_msgs/msg/TFMessage"
DURATION = 3.0


def jazzy_store():
    from rosbags.typesys import get_typestore, Stores

    return get_typestore(Stores.ROS2_JAZZY)


def two_transforms():
    """Return a TFMessage of two transforms whose strings leave odd padding before doubles."""
    from geometry_msgs.msg import TransformStamped
    from tf2_msgs.msg import TFMessage

    first, second = TransformStamped(), TransformStamped()
    first.header.stamp.sec, first.header.stamp.nanosec = 12, 345_000_000
    first.header.frame_id, first.child_frame_id = "odom", "base_link"
    first.transform.translation.x, first.transform.translation.z = 0.25, 0.87
    first.transform.rotation.z, first.transform.rotation.w = 0.6, 0.8
    second.header.frame_id, second.child_frame_id = "base_link", "l_thigh"
    second.transform.translation.y = -0.1
    second.transform.rotation.w = 1.0
    return TFMessage(transforms=[first, second])


def rows(message) -> list:
    """Return a TFMessage as tf_listener.py writes one (parent, child, stamp, pose)."""
    return [row(transform) for transform in message.transforms]


def recorded(bag: Path) -> dict:
    """Return topic -> the rows of each recorded /tf and /tf_static message, in order."""
    files = sorted(bag.glob("*.mcap"))
    assert len(files) == 1
    found = {"/tf": [], "/tf_static": []}
    for message in read_ros2_messages(str(files[0]), topics=list(found)):
        found[message.channel.topic].append(rows(message.ros_msg))
    return found


def assert_heard_as_recorded(heard: dict, record: dict, who: str, least: int) -> None:
    """Every message heard is the recorded one of its stamp, exactly, and ``least`` came."""
    assert heard["/tf_static"], f"{who}: no /tf_static"
    assert heard["/tf_static"][-1] == record["/tf_static"][0], who
    by_stamp = {message[0][2]: message for message in record["/tf"]}
    assert len(heard["/tf"]) >= least, f"{who}: {len(heard['/tf'])} /tf messages"
    for message in heard["/tf"]:
        assert message == by_stamp[message[0][2]], who
    stamps = [message[0][2] for message in heard["/tf"]]
    assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps), who


def test_the_generated_tf2_msgs_has_jazzy_s_type_hash_and_cdr_layout(ros_domain):
    from rclpy.serialization import deserialize_message, serialize_message
    from tf2_msgs.msg import TFMessage

    import rclpy

    store = jazzy_store()
    node = rclpy.create_node("tf_type_probe")
    try:
        node.create_publisher(TFMessage, "/tf", 10)
        (endpoint,) = node.get_publishers_info_by_topic("/tf")
    finally:
        node.destroy_node()
    # What a ROS 2 Jazzy subscriber built from the official tf2_msgs matches on.
    assert endpoint.topic_type == TF_TYPE
    assert str(endpoint.topic_type_hash) == store.hash_rihs01(TF_TYPE)
    message = two_transforms()
    data = serialize_message(message)
    theirs = store.deserialize_cdr(data, TF_TYPE)
    assert [(t.header.frame_id, t.child_frame_id, t.header.stamp.sec, t.header.stamp.nanosec,
             t.transform.translation.x, t.transform.translation.y, t.transform.translation.z,
             t.transform.rotation.z, t.transform.rotation.w) for t in theirs.transforms] == [
        ("odom", "base_link", 12, 345_000_000, 0.25, 0.0, 0.87, 0.6, 0.8),
        ("base_link", "l_thigh", 0, 0, 0.0, -0.1, 0.0, 0.0, 1.0)]
    back = deserialize_message(bytes(store.serialize_cdr(theirs, TF_TYPE)), TFMessage)
    assert rows(back) == rows(message)


def listener(kind: str, out: Path, domain_id: int) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, str(LISTENER), kind, str(out)],
                            env=localhost_environment(domain_id), stdout=subprocess.PIPE,
                            text=True)


def finish(process: subprocess.Popen, timeout: float = 30.0) -> None:
    try:
        process.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.terminate()
        process.wait(timeout=10)


def test_a_live_run_publishes_tf_and_tf_static_to_rclpy_and_to_cyclone_dds(tmp_path):
    pytest.importorskip("cyclonedds")
    scenario = load_scenario()
    out = tmp_path / "run_out"
    heard = {"rclpy": tmp_path / "rclpy.json", "cyclonedds": tmp_path / "cyclonedds.json"}
    listeners = []

    def start(processes):
        # Discovery can take seconds: the run is held (its leader stopped, the plant waiting
        # for it) until each listener has matched the plant's /tf publisher.
        domain_id = int((out / "domain_id").read_text())
        processes["leader"].send_signal(signal.SIGSTOP)
        try:
            listeners.extend(listener(kind, path, domain_id) for kind, path in heard.items())
            for process in listeners:          # a listener that never matches ends at TIMEOUT
                assert process.stdout.readline().strip() == "matched", process.args
        finally:
            processes["leader"].send_signal(signal.SIGCONT)

    try:
        result = run_scenario(scenario, out, duration=DURATION, on_start=start)
    finally:
        for process in listeners:
            finish(process)
    assert result.plant_code == 0, (result.logs / "biped_sim.log").read_text()[-2000:]
    record = recorded(result.bag)
    # Matched before tick 0, they hear the run's /tf (100 Hz, 3 s).
    for kind, path in heard.items():
        assert_heard_as_recorded(json.loads(path.read_text()), record, kind, least=100)


@pytest.mark.slow
def test_play_publishes_tf_and_a_latched_tf_static_to_a_late_subscriber(tmp_path):
    scenario = load_scenario()
    result = run_scenario(scenario, tmp_path / "run_out", duration=1.0)
    assert result.plant_code == 0, (result.logs / "biped_sim.log").read_text()[-2000:]
    record = recorded(result.bag)
    with DomainReservation() as reservation:
        env = localhost_environment(reservation.domain_id)
        player = subprocess.Popen(
            [sys.executable, "-m", "biped_bringup.cli", "play", str(result.bag), "--rate", "0.2",
             "--topics", "/tf", "/tf_static"], env=env, stderr=subprocess.PIPE, text=True)
        # The listener joins after the player has started: /tf_static reaches it only if the
        # player latches it (transient local), as rosbag2 replays it.
        time.sleep(1.0)
        heard_path = tmp_path / "play.json"
        ear = listener("rclpy", heard_path, reservation.domain_id)
        try:
            _, stderr = player.communicate(timeout=60)
        finally:
            finish(ear)
    assert player.returncode == 0, stderr
    # 101 messages over 5 s of replay, those before the listener was matched missed (how
    # many depends on discovery): from its first one on, every later one came.
    heard = json.loads(heard_path.read_text())
    assert_heard_as_recorded(heard, record, "rclpy after biped play", least=5)
    recorded_stamps = [message[0][2] for message in record["/tf"]]
    first = recorded_stamps.index(heard["/tf"][0][0][2])
    assert [message[0][2] for message in heard["/tf"]] == recorded_stamps[first:]
