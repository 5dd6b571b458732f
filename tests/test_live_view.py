"""
The live 3D view.

A WebSocket client speaking Foxglove's protocol subscribes to a run's channels and receives the
robot's transforms, the URDF and the markers while it walks.

Every process runs with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST on a domain of its own
(the runner reserves one); the view serves 127.0.0.1 only.
"""
import json
import re
import struct
import threading
import time
import xml.etree.ElementTree as ElementTree

from biped_bringup.runner import run_scenario
from biped_bringup.scenario import load_scenario
from rosbags.typesys import get_typestore, Stores
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

MESSAGE_DATA = 0x01
WANTED = ("/tf", "/robot_description", "/markers", "/leader/wrench")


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
