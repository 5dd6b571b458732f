"""
The live 3D view.

A WebSocket client speaking Foxglove's protocol subscribes to a run's channels and receives the
robot's transforms, the URDF and the markers while it walks. Viewers connect under either name
of the protocol (foxglove.websocket.v1, foxglove.sdk.v1); in a live leader's run a viewer
publishes Twists on /cmd_vel, as Foxglove's Teleop panel does, and the biped turns.

Every process runs with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST on a domain of its own
(the runner reserves one); the view serves 127.0.0.1 only.
"""
import json
import math
import re
import struct
import threading
import time
import xml.etree.ElementTree as ElementTree

from biped_bringup.runner import run_scenario
from biped_bringup.scenario import load_scenario
from mcap_ros2.reader import read_ros2_messages
import numpy as np
import pytest
from rosbags.typesys import get_typestore, Stores
from websockets.exceptions import ConnectionClosed, InvalidStatus
from websockets.sync.client import connect
import yaml

MESSAGE_DATA = 0x01
WANTED = ("/tf", "/robot_description", "/markers", "/leader/wrench")
OLD, NEW = "foxglove.websocket.v1", "foxglove.sdk.v1"
STORE = get_typestore(Stores.ROS2_JAZZY)


def watch(log_path, seen: dict, stop: threading.Event) -> None:
    """Connect once the plant says where the view is; collect what it sends."""
    deadline = time.monotonic() + 90
    url = None
    while url is None and time.monotonic() < deadline:
        match = log_path.exists() and re.search(r"ws://127\.0\.0\.1:(\d+)",
                                                log_path.read_text(errors="replace"))
        url = f"ws://127.0.0.1:{match.group(1)}" if match else None
        time.sleep(0.05)
    with connect(url, subprotocols=["foxglove.sdk.v1", "foxglove.websocket.v1"],
                 max_size=None) as socket:
        seen["subprotocol"] = socket.subprotocol
        channels, subscribed = {}, {}
        while not stop.is_set():
            try:
                frame = socket.recv(timeout=0.2)
            except TimeoutError:
                continue
            except (ConnectionClosed, OSError):      # the run ended: the server is gone
                return
            if isinstance(frame, str):
                message = json.loads(frame)
                if message.get("op") == "advertise":
                    for channel in message["channels"]:
                        channels[channel["topic"]] = channel
                    wanted = [channels[topic] for topic in WANTED
                              if topic in channels and topic not in subscribed.values()]
                    for channel in wanted:
                        subscribed[len(subscribed) + 1] = channel["topic"]
                    socket.send(json.dumps({"op": "subscribe", "subscriptions": [
                        {"id": ident, "channelId": channels[topic]["id"]}
                        for ident, topic in subscribed.items()]}))
                    seen["channels"] = channels
            elif frame[0] == MESSAGE_DATA:
                ident, log_time = struct.unpack_from("<IQ", frame, 1)
                seen.setdefault(subscribed[ident], []).append((log_time, frame[13:]))


def test_a_foxglove_client_receives_the_robots_transforms_while_it_walks(tmp_path):
    seen, stop = {}, threading.Event()

    def start(_):
        threading.Thread(target=watch, args=(tmp_path / "logs" / "biped_sim.log", seen,
                                             stop), daemon=True).start()
    result = run_scenario(load_scenario(), tmp_path, duration=3.0, viz_port=0,
                          on_start=start)
    stop.set()
    assert result.plant_code == 0
    assert seen.get("subprotocol"), seen
    for topic in WANTED:
        assert seen.get(topic), f"nothing received on {topic}"
    channels = seen["channels"]
    assert channels["/tf"]["encoding"] == "cdr"
    assert channels["/tf"]["schemaName"] == "tf2_msgs/msg/TFMessage"
    store = get_typestore(Stores.ROS2_JAZZY)
    urdf = store.deserialize_cdr(seen["/robot_description"][-1][1], "std_msgs/msg/String").data
    links = {link.get("name") for link in ElementTree.fromstring(urdf).iter("link")}
    transforms = [store.deserialize_cdr(data, "tf2_msgs/msg/TFMessage")
                  for _, data in seen["/tf"]]
    assert len(transforms) >= 100                     # 100 Hz, a second at least
    children = {t.child_frame_id for t in transforms[-1].transforms}
    static = {"torso", "hand"}                        # the fixed joints, on /tf_static
    assert links - static - {"base_link"} <= children and "base_link" in children
    base = [next(t for t in m.transforms if t.child_frame_id == "base_link")
            for m in transforms]
    advance = base[-1].transform.translation.x - base[0].transform.translation.x
    assert advance > 0.3                              # it walks along +x
    times = [log_time for log_time, _ in seen["/tf"]]
    assert times == sorted(times)


def opening(socket) -> tuple:
    """Read what a server says first: its serverInfo and its first advertise."""
    info = advertised = None
    while info is None or advertised is None:
        message = json.loads(socket.recv(timeout=5))
        if message["op"] == "serverInfo":
            info = message
        elif message["op"] == "advertise":
            advertised = {channel["topic"]: channel for channel in message["channels"]}
    return info, advertised


def client_message(channel: int, payload: bytes) -> bytes:
    """Frame a Client Message Data (ws-protocol: opcode 1, channel id, payload)."""
    return bytes([MESSAGE_DATA]) + struct.pack("<I", channel) + payload


def twist_json(speed: float, turn_rate: float) -> bytes:
    """Encode a Twist as Foxglove's Teleop panel sends it on a json client channel."""
    return json.dumps({"linear": {"x": speed, "y": 0, "z": 0},
                       "angular": {"x": 0, "y": 0, "z": turn_rate}}).encode()


def statuses(socket, wait: float) -> list:
    """Return the status texts the server sends within ``wait`` seconds."""
    texts, deadline = [], time.monotonic() + wait
    while time.monotonic() < deadline:
        try:
            frame = socket.recv(timeout=0.1)
        except TimeoutError:
            continue
        if isinstance(frame, str) and json.loads(frame)["op"] == "status":
            texts.append(json.loads(frame)["message"])
    return texts


def test_the_view_speaks_both_names_and_takes_only_twists_on_cmd_vel():
    from biped_lockstep.live_view import LiveView
    heard = []
    view = LiveView(0, 10_000_000, steer=lambda linear, angular: heard.append(
        (linear, angular)), command_topic="/teleop/cmd_vel")
    try:
        url = f"ws://127.0.0.1:{view.port}"
        for offered, expected in (([OLD], OLD), ([NEW], NEW), ([OLD, NEW], NEW)):
            with connect(url, subprotocols=offered) as socket:
                assert socket.subprotocol == expected
                info, channels = opening(socket)
                assert info["capabilities"] == ["clientPublish"]
                assert info["supportedEncodings"][0] == "json"     # what a viewer picks
                assert channels["/cmd_vel"]["schemaName"] == "geometry_msgs/msg/Twist"
        with connect(url, subprotocols=[OLD]) as socket:
            opening(socket)
            socket.send(json.dumps({"op": "advertise", "channels": [
                {"id": 1, "topic": "/cmd_vel", "encoding": "json",
                 "schemaName": "geometry_msgs/Twist"},
                {"id": 2, "topic": "/teleop/cmd_vel", "encoding": "cdr",
                 "schemaName": "geometry_msgs/msg/Twist"},
                {"id": 3, "topic": "/joint_commands", "encoding": "json",
                 "schemaName": "sensor_msgs/msg/JointState"},
                {"id": 4, "topic": "/cmd_vel", "encoding": "json",
                 "schemaName": "std_msgs/msg/String"},
                {"id": 5, "topic": "/cmd_vel", "encoding": "protobuf",
                 "schemaName": "geometry_msgs/msg/Twist"}]}))
            twist = STORE.types["geometry_msgs/msg/Twist"]
            vector = STORE.types["geometry_msgs/msg/Vector3"]
            cdr = STORE.serialize_cdr(twist(linear=vector(x=0.4, y=0.0, z=0.0),
                                            angular=vector(x=0.0, y=0.0, z=-0.1)),
                                      "geometry_msgs/msg/Twist")
            socket.send(client_message(1, twist_json(0.6, 0.2)))
            socket.send(client_message(2, bytes(cdr)))
            socket.send(client_message(1, b'{"linear": {"x": "fast"}}'))
            socket.send(client_message(1, json.dumps({"angular": {"z": 0.3}}).encode()))
            for refused in (3, 4, 5):
                socket.send(client_message(refused, twist_json(9.0, 9.0)))
            told = statuses(socket, 1.0)
    finally:
        view.close()
    assert heard == [((0.6, 0.0, 0.0), (0.0, 0.0, 0.2)), ((0.4, 0.0, 0.0), (0.0, 0.0, -0.1)),
                     ((0.0, 0.0, 0.0), (0.0, 0.0, 0.3))]
    assert any("'/joint_commands'" in text for text in told), told
    assert any("schema 'std_msgs/msg/String'" in text for text in told), told
    assert any("encoding 'protobuf'" in text for text in told), told
    assert any("linear.x: expected a number, got 'fast'" in text for text in told), told


def test_a_view_without_a_live_leader_offers_no_publishing():
    from biped_lockstep.live_view import LiveView
    view = LiveView(0, 10_000_000)
    try:
        with connect(f"ws://127.0.0.1:{view.port}", subprotocols=[OLD]) as socket:
            info, _ = opening(socket)
        with pytest.raises(InvalidStatus):            # no Foxglove subprotocol: refused
            connect(f"ws://127.0.0.1:{view.port}", subprotocols=["chat"]).close()
    finally:
        view.close()
    assert info["capabilities"] == []


def live_scenario(tmp_path, duration: float):
    path = tmp_path / "live.yaml"
    path.write_text(yaml.safe_dump({
        "scenario": "live-viewer-test", "gait": "default", "duration": duration,
        "control_rate": 1000.0,
        "leader": {"source": "cmd_vel", "stiffness": 10.0, "damping": 2.0,
                   "commands": {"max_speed": 0.75, "max_turn_rate": 0.4,
                                "max_acceleration": 0.2, "max_angular_acceleration": 0.4,
                                "hold": 1.0}}}))
    return load_scenario(path)


#: What the viewer commands: (wall time from its first command [s], speed [m/s], turn rate
#: [rad/s]); a 0.5 rad left turn at the gait's speed.
TELEOP = ((0.0, 0.577, 0.0), (1.0, 0.577, 0.25), (3.0, 0.577, 0.0))


def teleop_viewer(log_path, seen: dict, stop: threading.Event) -> None:
    """Steer as Foxglove's Teleop panel does, over the old name of the protocol, at 20 Hz."""
    url = wait_for_view(log_path)
    with connect(url, subprotocols=[OLD]) as socket:
        seen["teleop"] = opening(socket)
        socket.send(json.dumps({"op": "advertise", "channels": [
            {"id": 7, "topic": "/cmd_vel", "encoding": "json",
             "schemaName": "geometry_msgs/Twist"}]}))
        start = time.monotonic()
        while not stop.is_set():
            elapsed = time.monotonic() - start
            _, speed, turn_rate = [phase for phase in TELEOP if phase[0] <= elapsed][-1]
            try:
                socket.send(client_message(7, twist_json(speed, turn_rate)))
            except ConnectionClosed:                 # the run ended: the view is gone
                return
            time.sleep(0.05)


def echo_viewer(log_path, seen: dict, stop: threading.Event) -> None:
    """Watch /cmd_vel as the run records it, over the SDK's name of the protocol."""
    url = wait_for_view(log_path)
    with connect(url, subprotocols=[NEW], max_size=None) as socket:
        _, channels = opening(socket)
        socket.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": 1, "channelId": channels["/cmd_vel"]["id"]}]}))
        while not stop.is_set():
            try:
                frame = socket.recv(timeout=0.2)
            except TimeoutError:
                continue
            except (ConnectionClosed, OSError):
                return
            if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                twist = STORE.deserialize_cdr(frame[13:], "geometry_msgs/msg/Twist")
                seen.setdefault("echo", []).append((twist.linear.x, twist.angular.z))


def wait_for_view(log_path, timeout: float = 90.0) -> str:
    """Return the view's URL once the plant has logged it and its peers have answered."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        text = log_path.read_text(errors="replace") if log_path.exists() else ""
        match = re.search(r"ws://127\.0\.0\.1:(\d+)", text)
        if match and "handshake done" in text:
            return f"ws://127.0.0.1:{match.group(1)}"
        time.sleep(0.05)
    raise AssertionError(f"{log_path}: no live view after {timeout} s")


def heading_of(points: np.ndarray) -> float:
    """Return the direction [rad] from the first to the last of ``points`` (x, y)."""
    (x0, y0), (x1, y1) = points[0], points[-1]
    return math.atan2(y1 - y0, x1 - x0)


@pytest.mark.slow
def test_a_viewer_steers_a_live_run_and_another_sees_its_commands(tmp_path):
    seen, stop, threads = {}, threading.Event(), []
    log = tmp_path / "run_out" / "logs" / "biped_sim.log"

    def start(_):
        for viewer in (teleop_viewer, echo_viewer):
            threads.append(threading.Thread(target=viewer, args=(log, seen, stop),
                                            daemon=True))
            threads[-1].start()
    try:
        result = run_scenario(live_scenario(tmp_path, 14.0), tmp_path / "run_out",
                              realtime=True, compose=True, viz_port=0, on_start=start)
    finally:
        stop.set()
    assert result.plant_code == 0, log.read_text()[-2000:]
    info, channels = seen["teleop"]
    assert "clientPublish" in info["capabilities"]
    assert channels["/cmd_vel"]["schemaName"] == "geometry_msgs/msg/Twist"
    # The second viewer saw the first one's commands come back as the run heard them.
    assert {(0.577, 0.25), (0.577, 0.0)} <= {(round(v, 3), round(w, 3))
                                             for v, w in seen.get("echo", [])}
    by_topic = {}
    for message in read_ros2_messages(str(sorted(result.bag.glob("*.mcap"))[0]),
                                      topics=["/cmd_vel", "/leader/intended_pose",
                                              "/footstep", "/biped/status"]):
        by_topic.setdefault(message.channel.topic, []).append(message)
    commands = [(m.log_time_ns * 1e-9, m.ros_msg.angular.z) for m in by_topic["/cmd_vel"]]
    assert {round(w, 3) for _, w in commands} == {0.0, 0.25}
    # The turn the commands ask for, as heard in sim time (the ramps in and out cancel): 0.5 rad
    # when the run keeps pace, less when it lags the wall clock (2 s of the viewer's turn are
    # then less sim time; 0.22 rad seen on a loaded machine, 13 s behind).
    asked = sum(w * (t1 - t0) for (t0, w), (t1, _) in zip(commands, commands[1:]))
    assert 0.1 < asked < 0.55, asked
    poses = np.array([(m.log_time_ns * 1e-9, m.ros_msg.pose.position.x,
                       m.ros_msg.pose.position.y) for m in by_topic["/leader/intended_pose"]])
    last_second = poses[poses[:, 0] > poses[-1, 0] - 1.0]
    leader_heading = heading_of(last_second[:, 1:])
    assert leader_heading == pytest.approx(asked, abs=0.05)
    # The biped follows: its last strides (footstep k to k+2) head where the leader walks.
    feet = np.array([(m.ros_msg.pose.position.x, m.ros_msg.pose.position.y)
                     for m in by_topic["/footstep"]])
    strides = [heading_of(feet[k:k + 3:2]) for k in range(len(feet) - 6, len(feet) - 2)]
    assert np.abs(np.array(strides) - leader_heading).max() < 0.1, (strides, leader_heading)
    states = [{kv.key: kv.value for kv in m.ros_msg.status[0].values}
              for m in by_topic["/biped/status"]]
    assert "live" in {s.get("leader_input") for s in states if s["state"] == "running"}
