"""
The three nodes as separate processes over DDS, launch-free.

A complete, deterministic, lossless record; a clean abort when a peer dies; replay of every message
in order.

Every process runs with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a domain id of its
test's own.
"""
import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time

from biped_bringup.in_process import scenario_leader
from biped_bringup.runner import DomainReservation, run_scenario
from biped_bringup.scenario import load_scenario
from biped_controller.gait_file import load_gait
from biped_description.joints import NJ
from biped_description.model import load_biped
from biped_description.resources import share_path
from biped_gait.closed_loop import walk
from biped_lockstep.lifecycle import handshake_done
from biped_record.summary import summarize
from biped_record.topics import TYPES
from mcap_ros2.reader import read_ros2_messages
import numpy as np
import pytest

DURATION = 5.0
TICKS = 5000
PER_TICK = ("/clock", "/joint_states", "/odom", "/hand/odom", "/l_sole/wrench",
            "/r_sole/wrench", "/joint_commands", "/leader/wrench", "/leader/intended_pose")


@pytest.fixture(scope="module")
def scenario():
    return load_scenario()


@pytest.fixture(scope="module")
def in_process(scenario):
    biped, gait = load_biped(), load_gait(scenario.gait)
    return walk(biped, gait, 10 ** 6, leader=scenario_leader(scenario), through_sensors=True,
                record=True, max_time=DURATION - 1e-9)


@pytest.fixture(scope="module")
def dds_run(scenario, tmp_path_factory):
    out = tmp_path_factory.mktemp("dds")
    result = run_scenario(scenario, out, duration=DURATION)
    assert result.plant_code == 0, (out / "logs" / "biped_sim.log").read_text()
    return result


def once_running(log_dir, action):
    """on_start hook: run ``action(processes)`` once the plant has simulated 1 s."""
    def hook(processes):
        def wait_then_act():
            log = log_dir / "logs" / "biped_sim.log"
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and "t =   1.00 s" not in log.read_text():
                time.sleep(0.1)
            action(processes)
        threading.Thread(target=wait_then_act, daemon=True).start()
    return hook


@contextlib.contextmanager
def local_ros_domain():
    """
    Reserve a domain for this test process's own rclpy (and its children).

    Yields the environment to give them; restores ours after.
    """
    reservation = DomainReservation()
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               ROS_DOMAIN_ID=str(reservation.domain_id))
    saved = {k: os.environ.get(k) for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_DOMAIN_ID")}
    os.environ.update({k: env[k] for k in saved})
    try:
        yield env
    finally:
        reservation.release()
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def messages(bag, topics=None):
    files = sorted(bag.glob("*.mcap"))
    assert len(files) == 1
    by_topic = {}
    for message in read_ros2_messages(str(files[0]), topics=topics):
        by_topic.setdefault(message.channel.topic, []).append(message)
    return by_topic


def raw_messages(bag) -> dict:
    """Return topic -> [(log time, serialized bytes)] as recorded."""
    from mcap.reader import make_reader
    by_topic = {}
    with open(sorted(bag.glob("*.mcap"))[0], "rb") as stream:
        for _, channel, message in make_reader(stream).iter_messages():
            by_topic.setdefault(channel.topic, []).append((message.log_time, message.data))
    return by_topic


def test_the_record_is_complete_and_decodes_with_an_independent_reader(dds_run):
    recorded = messages(dds_run.bag)
    assert (dds_run.bag / "metadata.yaml").exists()
    for topic in PER_TICK:
        stamps = [m.ros_msg.header.stamp if topic != "/clock" else m.ros_msg.clock
                  for m in recorded[topic]]
        ns = np.array([s.sec * 1_000_000_000 + s.nanosec for s in stamps])
        assert len(ns) == TICKS, f"{topic}: {len(ns)} messages"
        np.testing.assert_array_equal(ns, np.arange(TICKS) * 1_000_000, err_msg=topic)
        log = np.array([m.log_time_ns for m in recorded[topic]])
        assert np.all(np.diff(log) > 0), topic
    assert len(recorded["/footstep"]) >= 8
    states = [{kv.key: kv.value for kv in m.ros_msg.status[0].values}["state"]
              for m in recorded["/biped/status"]]
    assert states[-1] == "finished" and set(states) <= {"running", "finished"}
    # What the runner learns the handshake from: the states of the statuses, a line each.
    assert (dds_run.logs / "biped_sim.lifecycle").read_text() == "running\nfinished\n"


def test_the_dds_run_is_the_in_process_closed_loop(dds_run, in_process):
    recorded = messages(dds_run.bag, ["/joint_states", "/odom"])
    dds = np.array([m.ros_msg.position for m in recorded["/joint_states"]])
    local = np.array(in_process.series["joint_positions"])
    assert dds.shape == local.shape == (TICKS, NJ)
    # The same arithmetic on the same doubles: equal, not merely close.
    np.testing.assert_array_equal(dds, local)
    base = np.array([[m.ros_msg.pose.pose.position.x, m.ros_msg.pose.pose.position.y,
                      m.ros_msg.pose.pose.position.z] for m in recorded["/odom"]])
    np.testing.assert_array_equal(base, np.array(in_process.series["base_position"]))


def test_the_three_nodes_in_one_process_are_the_same_run(scenario, in_process, tmp_path):
    result = run_scenario(scenario, tmp_path, duration=DURATION, compose=True)
    assert result.plant_code == 0 and list(result.codes) == ["biped_sim"]
    recorded = messages(result.bag)
    for topic in PER_TICK:
        assert len(recorded[topic]) == TICKS, topic
    dds = np.array([m.ros_msg.position for m in recorded["/joint_states"]])
    np.testing.assert_array_equal(dds, np.array(in_process.series["joint_positions"]))
    log = (result.logs / "biped_sim.log").read_text()
    for node in ("biped_sim", "biped_controller", "leader"):
        assert f"[{node}]: timing: {TICKS} ticks" in log


def test_the_summary_comes_from_the_record(dds_run, scenario, in_process):
    summary = summarize(dds_run, scenario)
    assert summary["completed"] and summary["steps"] == len(in_process.steps)
    assert summary["final_speed"] == pytest.approx(in_process.steps[-1].speed, rel=1e-3)


@pytest.mark.slow
def test_the_run_is_the_same_while_another_process_loads_the_cpu(scenario, tmp_path,
                                                                 dds_run):
    burner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        loaded = run_scenario(scenario, tmp_path, duration=DURATION)
    finally:
        burner.kill()
        burner.wait()
    assert loaded.plant_code == 0
    a = messages(dds_run.bag, ["/joint_states"])["/joint_states"]
    b = messages(loaded.bag, ["/joint_states"])["/joint_states"]
    assert len(a) == len(b) == TICKS
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.ros_msg.position, y.ros_msg.position)
    # Equal byte for byte, every message of every topic: no padding left uninitialized.
    first, second = raw_messages(dds_run.bag), raw_messages(loaded.bag)
    # Every topic the plant records but a live leader's commands.
    assert set(first) == set(second) == set(TYPES) - {"/cmd_vel"}
    for topic in first:
        assert first[topic] == second[topic], topic


def test_a_dead_controller_aborts_the_run_in_bounded_time_and_keeps_the_record(scenario,
                                                                               tmp_path):
    killed = []

    def kill(processes):
        processes["biped_controller"].send_signal(signal.SIGKILL)
        killed.append(time.monotonic())
    result = run_scenario(scenario, tmp_path, duration=30.0,
                          on_start=once_running(tmp_path, kill))
    ended = time.monotonic()
    assert result.plant_code == 3
    assert killed and ended - killed[0] < 15.0
    log = (tmp_path / "logs" / "biped_sim.log").read_text()
    assert "no reply from biped_controller" in log
    recorded = messages(result.bag)
    status = recorded["/biped/status"][-1].ros_msg.status[0]
    values = {kv.key: kv.value for kv in status.values}
    assert values["state"] == "aborted" and "biped_controller" in status.message
    assert len(recorded["/joint_states"]) >= 1000


def test_a_dead_leader_is_named_as_the_silent_peer(scenario, tmp_path):
    result = run_scenario(scenario, tmp_path, duration=30.0, on_start=once_running(
        tmp_path, lambda processes: processes["leader"].send_signal(signal.SIGKILL)))
    assert result.plant_code == 3
    status = messages(result.bag, ["/biped/status"])["/biped/status"][-1].ros_msg.status[0]
    assert "no reply from leader " in status.message


def test_play_delivers_every_recorded_message_in_order(dds_run):
    import rclpy
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    recorded = [m.ros_msg.position for m in messages(dds_run.bag, ["/joint_states"])
                ["/joint_states"]][:2000]
    with local_ros_domain() as env:
        rclpy.init()
        node = rclpy.create_node("play_listener")
        received = []
        qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
        node.create_subscription(JointState, "/joint_states",
                                 lambda m: received.append(list(m.position)), qos)
        player = subprocess.Popen(
            [sys.executable, "-m", "biped_bringup.cli", "play", str(dds_run.bag), "--rate",
             "4", "--topics", "/joint_states", "--wait-subscribers", "20"], env=env,
            stderr=subprocess.PIPE, text=True)
        try:
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and len(received) < TICKS:
                rclpy.spin_once(node, timeout_sec=0.1)
            player.wait(timeout=30)
        finally:
            node.destroy_node()
            rclpy.shutdown()
    assert player.returncode == 0, player.stderr.read()
    assert len(received) == TICKS
    np.testing.assert_array_equal(np.array(received[:2000]), np.array(recorded))


@pytest.mark.slow
def test_play_at_rate_20_delivers_every_message_of_every_topic(dds_run):
    """
    Replayed 20 times faster than recorded, the last messages are still delivered.

    They used to be dropped when the player's writers were destroyed before the subscriber had them
    all.
    """
    from biped_record.topics import message_class
    import rclpy
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    # Every recorded topic, /tf and /tf_static too (tf2_msgs is generated at setup).
    recorded = {topic: len(found) for topic, found in raw_messages(dds_run.bag).items()}
    assert {"/joint_states", "/markers", "/tf", "/tf_static"} <= set(recorded)
    received = dict.fromkeys(recorded, 0)

    def count(topic, _message):
        received[topic] += 1
    with local_ros_domain() as env:
        rclpy.init()
        node = rclpy.create_node("play_listener")
        qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
        for topic in recorded:
            node.create_subscription(message_class(topic), topic,
                                     lambda message, topic=topic: count(topic, message), qos,
                                     raw=True)
        player = subprocess.Popen(
            [sys.executable, "-m", "biped_bringup.cli", "play", str(dds_run.bag), "--rate",
             "20", "--wait-subscribers", "20"], env=env, stderr=subprocess.PIPE, text=True)
        try:
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline and player.poll() is None:
                rclpy.spin_once(node, timeout_sec=0.05)
            settled = time.monotonic() + 10    # what was delivered but not yet taken
            while time.monotonic() < settled and received != recorded:
                rclpy.spin_once(node, timeout_sec=0.05)
            player.wait(timeout=30)
        finally:
            node.destroy_node()
            rclpy.shutdown()
    stderr = player.stderr.read()
    assert player.returncode == 0, stderr
    assert received == recorded, stderr
    assert "every one delivered" in stderr


def test_sigterm_to_the_plant_finalizes_the_record(scenario, tmp_path):
    result = run_scenario(scenario, tmp_path, duration=30.0, on_start=once_running(
        tmp_path, lambda processes: processes["biped_sim"].send_signal(signal.SIGTERM)))
    assert result.plant_code == 130
    assert (result.bag / "metadata.yaml").exists()   # what ros2 bag play reads
    recorded = messages(result.bag, ["/joint_states", "/biped/status"])
    assert len(recorded["/joint_states"]) >= 1000
    values = {kv.key: kv.value for kv in recorded["/biped/status"][-1].ros_msg.status[0].values}
    assert values["state"] == "aborted" and values["failure"] == "interrupted"


def test_the_five_figures_come_from_the_recording_alone(dds_run, tmp_path):
    done = subprocess.run([sys.executable, "-m", "biped_bringup.cli", "plot", str(dds_run.bag),
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    for name in ("workspace", "force", "speed", "theta", "heading"):
        assert (tmp_path / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    assert (tmp_path / "walk.gif").read_bytes()[:6] == b"GIF89a"


@pytest.mark.parametrize("signals", [
    pytest.param([signal.SIGINT], id="ctrl-c"),
    pytest.param([signal.SIGINT, signal.SIGINT], id="ctrl-c-twice", marks=pytest.mark.slow),
    pytest.param([signal.SIGTERM], id="sigterm", marks=pytest.mark.slow)])
def test_ctrl_c_on_biped_run_stops_the_nodes_and_keeps_the_record(tmp_path, signals):
    out = tmp_path / "run"
    runner = subprocess.Popen([sys.executable, "-m", "biped_bringup.cli", "run", "--out",
                               str(out), "--duration", "20"], stderr=subprocess.PIPE,
                              text=True)
    log = out / "logs" / "biped_sim.log"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (log.exists() and "t =   1.00 s" in
                                               log.read_text()):
        time.sleep(0.1)
    for number in signals:
        runner.send_signal(number)
        time.sleep(0.05)
    _, stderr = runner.communicate(timeout=60)
    assert runner.returncode == 1 and "Traceback" not in stderr, stderr
    assert (out / "run" / "metadata.yaml").exists()
    recorded = messages(out / "run", ["/joint_states", "/biped/status"])
    assert len(recorded["/joint_states"]) >= 1000
    values = {kv.key: kv.value for kv in recorded["/biped/status"][-1].ros_msg.status[0].values}
    assert values["state"] == "aborted" and values["failure"] == "interrupted"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["outcome"] == "interrupted" and not summary["completed"]
    assert summary["failure"]["reason"] == "interrupted"


def test_ctrl_c_before_the_first_tick_ends_the_run_interrupted_at_once(
        tmp_path, monkeypatch, capsys):
    """No tick means nothing to finalize: no grace for the peers, no traceback, no figures."""
    from biped_bringup import cli, main_job, runner

    def interrupted_before_any_tick(*args, **kwargs):
        def hook(processes):
            # Without its leader the plant cannot pass the handshake: it never ticks.
            processes["leader"].kill()
            processes["leader"].wait()
            raise KeyboardInterrupt
        return runner.run_scenario(*args, **kwargs, on_start=hook)
    monkeypatch.setattr(main_job, "run_scenario", interrupted_before_any_tick)
    saved = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM), \
        signal.getsignal(signal.SIGHUP)
    started = time.monotonic()
    try:
        code = cli.main(["run", "--out", str(tmp_path), "--duration", "5"])
    finally:
        for number, handler in zip((signal.SIGINT, signal.SIGTERM, signal.SIGHUP), saved):
            signal.signal(number, handler)
    took = time.monotonic() - started
    err = capsys.readouterr().err
    assert code == 1 and "Traceback" not in err, err
    assert err.splitlines()[-1].startswith(
        "biped run: interrupted before the plant's first tick;"), err
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["failure"]["reason"] == "interrupted" and not summary["completed"]
    # The plant and the controller were stopped by the runner's one signal, not killed
    # after a timeout; none printed a traceback.
    assert all(summary["exit_codes"][node] in (130, -signal.SIGTERM)
               for node in ("biped_sim", "biped_controller")), summary["exit_codes"]
    for log in (tmp_path / "logs").glob("*.log"):
        assert "Traceback" not in log.read_text(), log
    assert took < runner.PEER_GRACE, took       # the peers were not given the grace
    assert not handshake_done(tmp_path / "logs" / runner.LIFECYCLE_FILE)


def test_a_peer_exits_when_the_plant_falls_silent(tmp_path):
    """Started by hand (ros2 run), the leader must not spin forever without its plant."""
    from nav_msgs.msg import Odometry
    import rclpy

    with local_ros_domain() as env:
        leader = subprocess.Popen([sys.executable, "-m", "leader_node.node", "--ros-args",
                                   "-p", "watchdog_timeout:=1.0"], env=env,
                                  stderr=subprocess.PIPE, text=True)
        rclpy.init()
        node = rclpy.create_node("fake_plant")
        publisher = node.create_publisher(Odometry, "/hand/odom", 10)
        try:
            deadline = time.monotonic() + 30
            while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
                time.sleep(0.05)
            for _ in range(5):          # tick 0, a few times: then the plant goes quiet
                message = Odometry()
                message.pose.pose.orientation.w = 1.0
                publisher.publish(message)
                time.sleep(0.05)
            assert leader.wait(timeout=20) == 3
            assert "the plant has been silent" in leader.stderr.read()
        finally:
            if leader.poll() is None:
                leader.kill()
            node.destroy_node()
            rclpy.shutdown()


@pytest.mark.slow
@pytest.mark.parametrize("name, reason", [("slow_leader", "theta_stalled"),
                                          ("sharp_turn", "torque_limit")])
def test_a_slow_leader_or_a_sharp_turn_ends_the_run_with_the_predicted_failure(
        tmp_path, name, reason):
    """
    Paper V-B: the force's moment about the stance ankle can stop a step.

    It either keeps the step from ending (a slow leader) or exceeds what the actuators can hold
    (our sharp turn).
    """
    scenario = load_scenario(share_path("biped_bringup", f"config/scenarios/{name}.yaml"))
    result = run_scenario(scenario, tmp_path)
    assert result.plant_code == 2
    summary = summarize(result, scenario)
    assert not summary["completed"] and summary["failure"]["reason"] == reason
    status = messages(result.bag, ["/biped/status"])["/biped/status"][-1].ros_msg.status[0]
    values = {kv.key: kv.value for kv in status.values}
    assert values["state"] == "failed" and values["failure"] == reason
