"""
A person as the leader.

Velocity commands steer the biped in a paced run; the keyboard teleop sends what its keys say; when
the commands stop the leader holds, then walks on straight at the gait's speed, and the status says
the input is stale.

Every process runs with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST on a domain of its test's
own (the run's, reserved by the runner).
"""
import math
import os
from pathlib import Path
import re
import shutil
import subprocess
import sys
import threading
import time

from biped_bringup.runner import run_scenario
from biped_bringup.scenario import load_scenario
from biped_lockstep.network import localhost_environment
from biped_record.summary import summarize
from mcap_ros2.reader import read_ros2_messages
import numpy as np
import pytest
import yaml

TWIST_SCRIPT = Path(__file__).with_name("twist_script.py")
FLOODER = Path(__file__).with_name("flooder.py")


def live_scenario(tmp_path: Path, duration: float) -> Path:
    path = tmp_path / "live.yaml"
    path.write_text(yaml.safe_dump({
        "scenario": "live-test", "gait": "default", "duration": duration,
        "control_rate": 1000.0,
        "leader": {"source": "cmd_vel", "stiffness": 10.0, "damping": 2.0,
                   "commands": {"max_speed": 0.75, "max_turn_rate": 0.4,
                                "max_acceleration": 0.2, "max_angular_acceleration": 0.4,
                                "hold": 1.0}}}))
    return path


def recorded(bag: Path, topics) -> dict:
    files = sorted(bag.glob("*.mcap"))
    by_topic = {topic: [] for topic in topics}
    for message in read_ros2_messages(str(files[0]), topics=list(topics)):
        by_topic[message.channel.topic].append(message)
    return by_topic


def wait_for(path: Path, text: str, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.exists() and text in path.read_text(errors="replace"):
            return
        time.sleep(0.05)
    raise AssertionError(f"{path}: no {text!r} after {timeout} s")


def domain_of(out: Path) -> int:
    return int((out / "domain_id").read_text())


def stride_headings_and_speeds(footsteps) -> tuple:
    """Per stride (footstep k to k+2): heading [rad] and speed [m/s], with its end time."""
    steps = np.array([(m.log_time_ns * 1e-9, m.ros_msg.pose.position.x,
                       m.ros_msg.pose.position.y) for m in footsteps])
    ends, headings, speeds = [], [], []
    for (t0, x0, y0), (t1, x1, y1) in zip(steps[:-2], steps[2:]):
        ends.append(t1)
        headings.append(math.atan2(y1 - y0, x1 - x0))
        speeds.append(math.hypot(x1 - x0, y1 - y0) / (t1 - t0))
    return np.array(ends), np.array(headings), np.array(speeds)


@pytest.mark.slow
def test_the_biped_follows_velocity_commands_straight_then_left_then_slower(tmp_path):
    scenario = load_scenario(live_scenario(tmp_path, 24.0))
    turn_rate, turn_time, slow = 0.1, 5.0, 0.52            # a 0.5 rad left turn
    # Half a second of bad commands (not finite, then absurd) on the way: refused. They come
    # 10 s in, long after the script has discovered the run's /clock, however fast it starts.
    fallback = scenario.leader.commands.limits.fallback_speed
    phases = [f"0:{fallback}:0", "2:0.577:0", f"4:0.577:{turn_rate}", f"{4 + turn_time}:{slow}:0",
              "10:nan:0", f"10.25:{slow}:50", f"10.5:{slow}:0"]
    script = []

    def start(_):
        env = localhost_environment(domain_of(tmp_path / "run_out"))
        script.append(subprocess.Popen([sys.executable, str(TWIST_SCRIPT), *phases], env=env))
    try:
        result = run_scenario(scenario, tmp_path / "run_out", realtime=True, compose=True,
                              on_start=start)
    finally:
        for process in script:
            stop(process)
    assert result.plant_code == 0, (result.logs / "biped_sim.log").read_text()[-2000:]
    record = recorded(result.bag, ["/cmd_vel", "/footstep", "/biped/status"])
    commands = {(round(m.ros_msg.linear.x, 3), round(m.ros_msg.angular.z, 3))
                for m in record["/cmd_vel"]}
    assert {(0.577, 0.0), (0.577, turn_rate), (slow, 0.0)} <= commands
    ends, headings, speeds = stride_headings_and_speeds(record["/footstep"])
    settled = ends > 4 + turn_time + 8.0                    # the last strides, 8 s on
    assert settled.sum() >= 4
    commanded_heading = turn_rate * turn_time
    # Bounds: the heading within 0.05 rad of the leader's (0.02 seen), the speed within 5 %
    # (2.5 % seen).
    assert np.abs(headings[settled] - commanded_heading).max() < 0.05, headings[settled]
    assert np.abs(speeds[settled] / slow - 1.0).max() < 0.05, speeds[settled]
    states = [{kv.key: kv.value for kv in m.ros_msg.status[0].values}
              for m in record["/biped/status"]]
    assert {s.get("leader_input") for s in states if s["state"] == "running"} >= {"live"}
    refused = re.search(r"refused commands \(not finite or absurd\): (\d+)",
                        (result.logs / "biped_sim.log").read_text())
    assert refused and int(refused.group(1)) >= 5           # 20 Hz for half a second


def test_a_twist_flood_costs_each_tick_one_command_and_the_record_one_per_tick(tmp_path):
    # Two processes send the gait's speed as fast as they can: the leader takes the latest
    # command before each tick, and the plant records that one.
    scenario = load_scenario(live_scenario(tmp_path, 3.0))
    floods = []

    def start(_):
        env = localhost_environment(domain_of(tmp_path / "run_out"))
        floods.extend(subprocess.Popen([sys.executable, str(FLOODER), "/cmd_vel", "60",
                                        "linear.x=0.577"], env=env, stdout=subprocess.DEVNULL)
                      for _ in range(2))
    try:
        result = run_scenario(scenario, tmp_path / "run_out", realtime=True, compose=True,
                              on_start=start)
    finally:
        for process in floods:
            stop(process)
    assert result.plant_code == 0, (result.logs / "biped_sim.log").read_text()[-2000:]
    times = [m.log_time_ns for m in recorded(result.bag, ["/cmd_vel"])["/cmd_vel"]]
    commands = summarize(result, scenario)["commands"]
    assert len(times) == len(set(times)) == commands["recorded"] > 0, commands
    assert commands["heard"] >= commands["recorded"]


def tmux(*args) -> str:
    return subprocess.run(["tmux", *args], capture_output=True, text=True, check=True).stdout


@pytest.mark.skipif(shutil.which("tmux") is None, reason="needs tmux")
def test_the_keyboard_teleop_steers_and_when_it_dies_the_leader_walks_on(tmp_path):
    scenario = load_scenario(live_scenario(tmp_path, 9.0))
    out = tmp_path / "run_out"
    session = f"biped-teleop-{os.getpid()}"
    events = {}

    def drive(_):
        def keys():
            log = out / "logs" / "biped_sim.log"
            wait_for(log, "handshake done")
            tmux("new-session", "-d", "-s", session, "-x", "100", "-y", "12",
                 f"{sys.executable} -m biped_bringup.cli teleop {out}")
            wait_for(log, "leader input live")    # the teleop is up and discovered
            # A gentle turn (13.5 m radius): the shipped gait's stance ankle roll nears its
            # limit in turns of 4.5 m, which is the controller's edge, not the teleop's.
            for key in ("Up", "Up", "Left", "w", "s", "a", "d"):
                tmux("send-keys", "-t", session, key)
                time.sleep(0.05)
            events["screen"] = (time.sleep(1.0), tmux("capture-pane", "-p", "-t",
                                                      session))[1]
            time.sleep(1.0)
            tmux("kill-session", "-t", session)          # the teleop dies
            events["killed"] = True
        threading.Thread(target=keys, daemon=True).start()
    try:
        result = run_scenario(scenario, out, realtime=True, compose=True, on_start=drive)
    finally:
        subprocess.run(["tmux", "kill-session", "-t", session], capture_output=True)
    assert result.plant_code == 0 and events.get("killed")
    assert "commanded speed       0.68 m/s" in events["screen"], events["screen"]
    assert "commanded turn rate  +0.05 rad/s" in events["screen"], events["screen"]
    record = recorded(result.bag, ["/cmd_vel", "/biped/status", "/leader/intended_pose"])
    sent = [(round(m.ros_msg.linear.x, 3), round(m.ros_msg.angular.z, 3))
            for m in record["/cmd_vel"]]
    assert sent[0] == (0.577, 0.0) and sent[-1] == (0.677, 0.05), sent
    last_command = record["/cmd_vel"][-1].log_time_ns * 1e-9
    # Stale from 1 s (the hold) after the last command, and the status says so.
    inputs = [(m.log_time_ns * 1e-9, {kv.key: kv.value for kv in m.ros_msg.status[0].values},
               m.ros_msg.status[0].message) for m in record["/biped/status"]]
    stale = [(t, message) for t, values, message in inputs
             if t > last_command and values.get("leader_input") == "stale"]
    assert stale and stale[0][0] - last_command == pytest.approx(1.0, abs=0.01)
    assert all(message == "leader input stale" for _, message in stale[:-1])
    # Then the leader ramps to the gait's speed straight ahead: 1 s after the hold, its
    # heading no longer changes and its speed is the fallback speed.
    poses = np.array([(m.log_time_ns * 1e-9, m.ros_msg.pose.position.x,
                       m.ros_msg.pose.position.y) for m in record["/leader/intended_pose"]])
    late = poses[poses[:, 0] > last_command + 1.0 + 1.5]
    assert len(late) > 500
    velocity = np.diff(late[:, 1:], axis=0) / np.diff(late[:, 0])[:, None]
    np.testing.assert_allclose(np.linalg.norm(velocity, axis=1),
                               scenario.leader.commands.limits.fallback_speed, rtol=1e-6)
    headings = np.arctan2(velocity[:, 1], velocity[:, 0])
    assert np.ptp(headings) < 1e-6
    leader_log = (result.logs / "biped_sim.log").read_text()     # composed: one log
    assert leader_log.count("leader input stale at t =") == 2     # before and after
    assert "leader input live at t =" in leader_log


def run_with_external_leader(tmp_path: Path, duration: float, *scripts: str):
    """Run a scenario whose leader is tests/external_leader.py, with other scripts beside."""
    path = tmp_path / "external.yaml"
    path.write_text(yaml.safe_dump({"scenario": "external-test", "gait": "default",
                                    "duration": duration, "control_rate": 1000.0,
                                    "leader": {"source": "external"}}))
    started = []

    def start(_):
        env = localhost_environment(domain_of(tmp_path / "run_out"))
        started.append(subprocess.Popen(
            [sys.executable, str(Path(__file__).with_name("external_leader.py")), "0.577"],
            env=env))
        started.extend(subprocess.Popen([sys.executable, "-c", script], env=env)
                       for script in scripts)
    try:
        return run_scenario(load_scenario(path), tmp_path / "run_out", on_start=start)
    finally:
        for process in started:
            stop(process)


def stop(process: subprocess.Popen) -> None:
    """End a helper process; one that outlives SIGTERM by 10 s (a DDS teardown) is killed."""
    process.terminate()
    try:
        process.wait(10)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


@pytest.mark.slow
def test_a_device_outside_the_project_can_be_the_leader(tmp_path):
    """The stand-in (tests/external_leader.py) knows only the documented contract."""
    result = run_with_external_leader(tmp_path, 3.0)
    assert set(result.codes) == {"biped_sim", "biped_controller"}
    assert result.plant_code == 0, (result.logs / "biped_sim.log").read_text()[-2000:]
    record = recorded(result.bag, ["/hand/odom", "/leader/wrench", "/footstep"])
    assert len(record["/leader/wrench"]) == 3000 and len(record["/footstep"]) >= 4
    # The forces applied are the device's: its impedance on the recorded hand motion.
    from biped_record.messages import hand_motion, read_wrench
    from mcap.reader import make_reader
    raw = {}
    with open(sorted(result.bag.glob("*.mcap"))[0], "rb") as stream:
        for _, channel, message in make_reader(stream).iter_messages(
                topics=["/hand/odom", "/leader/wrench"]):
            raw.setdefault(channel.topic, []).append(message.data)
    hands = [hand_motion(data) for data in raw["/hand/odom"]]
    start_position = hands[0][1]
    for (ns, position, velocity), data in zip(hands, raw["/leader/wrench"]):
        stamp, force = read_wrench(data)
        assert stamp == ns
        intended = start_position + np.array([0.577 * ns * 1e-9, 0.0, 0.0])
        expected = 10.0 * (intended - position) + 2.0 * (np.array([0.577, 0, 0]) - velocity)
        np.testing.assert_allclose(force, expected, atol=1e-9)
    # The figures come from such a record too, without the leader's intended path.
    from biped_bringup.figures.plots import make_figures
    assert len(make_figures(result.bag, tmp_path / "figures")) >= 5


#: Payloads on an external leader's /leader/wrench that are no WrenchStamped: too short for
#: a stamp, too short for the message, a stamp and then garbage.
MALFORMED_WRENCHES = """
import sys, time
import rclpy
from geometry_msgs.msg import WrenchStamped
from rclpy.qos import QoSProfile, ReliabilityPolicy
rclpy.init()
node = rclpy.create_node("not_the_device")
publisher = node.create_publisher(WrenchStamped, "/leader/wrench",
                                  QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE))
payloads = [b"\\x00\\x01\\x00\\x00" + bytes(4), b"\\x00\\x01\\x00\\x00" + bytes(20),
            b"\\x00\\x01\\x00\\x00" + bytes(8) + b"\\xff" * 200]
while True:
    for payload in payloads:
        publisher.publish(payload)
    time.sleep(0.005)
"""


def test_malformed_wrenches_on_an_external_leaders_topic_are_refused_and_counted(tmp_path):
    """The topic is open to a device that cannot sign; what is no wrench there is refused."""
    result = run_with_external_leader(tmp_path, 2.0, MALFORMED_WRENCHES)
    plant_log = (result.logs / "biped_sim.log").read_text()
    controller_log = (result.logs / "biped_controller.log").read_text()
    assert result.codes == {"biped_sim": 0, "biped_controller": 0}, plant_log[-2000:]
    assert "Traceback" not in plant_log + controller_log, (plant_log + controller_log)[-3000:]
    for log in (plant_log, controller_log):
        assert "refusing messages on /leader/wrench (malformed) that are no /leader/wrench " \
            "message" in log, log[-2000:]
    record = recorded(result.bag, ["/leader/wrench", "/biped/status"])
    assert len(record["/leader/wrench"]) == 2000       # the device's, every tick
    final = {kv.key: kv.value for kv in record["/biped/status"][-1].ros_msg.status[0].values}
    count = re.search(r"/leader/wrench \(malformed\) (\d+)", final.get("refused", ""))
    assert count and int(count.group(1)) > 0, final


def test_the_plant_counts_as_live_what_the_leader_accepts():
    from biped_sim.live_commands import ABSURD_COMMAND
    from leader_node.core.commanded import ABSURD
    assert ABSURD_COMMAND == ABSURD
