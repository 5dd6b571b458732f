"""
The lock-step layer.

Where the imports may go, the protocol as declared, nodes built in a test process with parameter
overrides, and pacing to the wall clock.
"""
import re
import time

from biped_lockstep import protocol
from biped_lockstep.pacing import Pacer
from biped_record import topics
import pytest
from test_core_purity import imported_roots, SRC


def imported_packages(package: str) -> dict:
    """Map a module path to the top-level packages it imports (anywhere in the file)."""
    return {path.relative_to(SRC): imported_roots(path)
            for path in sorted((SRC / package / package).rglob("*.py"))}


@pytest.mark.parametrize("package, forbidden", [
    # The plant must never depend on what it simulates against.
    ("biped_sim", {"biped_controller", "leader_node", "biped_gait", "biped_bringup"}),
    # The lock-step layer is ROS glue: no physics, no node of its own.
    ("biped_lockstep", {"pinocchio", "scipy", "biped_sim", "biped_controller",
                        "leader_node", "biped_gait", "biped_bringup"}),
    ("biped_controller", {"biped_sim", "leader_node", "biped_gait", "biped_bringup"}),
    ("leader_node", {"biped_sim", "biped_controller", "biped_gait", "biped_bringup"}),
])
def test_imports_go_one_way(package, forbidden):
    modules = imported_packages(package)
    assert modules
    for path, roots in modules.items():
        assert not roots & forbidden, f"{path} imports {sorted(roots & forbidden)}"


def test_the_protocol_covers_every_reply_topic_once():
    outputs = [topic for peer in protocol.PEERS for topic in peer.outputs]
    assert len(outputs) == len(set(outputs))
    for peer in protocol.PEERS:
        assert set(peer.prepared_from) <= set(peer.inputs)
        for topic in (*peer.inputs, *peer.outputs):
            assert topic in topics.TYPES
        # Every input is the plant's sensors or an earlier peer's output.
        earlier = {x for p in protocol.PEERS[:protocol.PEERS.index(peer)] for x in p.outputs}
        assert set(peer.inputs) <= set(topics.SENSOR_TOPICS) | earlier
    # Besides the protocol's topics the plant publishes footsteps, its status and the
    # scene, and records a live leader's commands.
    assert set(topics.TYPES) == (set(topics.SENSOR_TOPICS) | set(outputs)
                                 | set(topics.SCENE_TOPICS)
                                 | {topics.FOOTSTEP, topics.STATUS, topics.CMD_VEL})


def test_the_first_silent_peer_in_the_flow_is_named():
    assert protocol.silent_peers([topics.LEADER_WRENCH, topics.JOINT_COMMANDS]) == ["leader"]
    assert protocol.silent_peers([topics.JOINT_COMMANDS]) == ["biped_controller"]
    assert protocol.silent_peers([topics.INTENDED_POSE]) == ["leader"]
    assert protocol.silent_peers([]) == []


def test_pacing_holds_each_tick_to_the_wall_clock_and_counts_late_ones():
    pacer = Pacer(0.01, realtime=True)
    pacer.start()
    started = time.perf_counter()
    for k in range(5):
        pacer.wait(k)
        assert time.perf_counter() - started >= k * 0.01 - 1e-4
        if k == 3:
            time.sleep(0.025)            # this tick ends well after its deadline
        pacer.done(k)
    assert pacer.overruns >= 1 and pacer.worst_lateness >= 0.01
    free = Pacer(0.01, realtime=False)
    free.start()
    started = time.perf_counter()
    for k in range(50):
        free.wait(k)
        free.done(k)
    assert time.perf_counter() - started < 0.1 and free.overruns == 0


def test_the_pacer_reports_lateness_percentiles_and_says_when_a_run_is_behind(monkeypatch):
    clock = [100.0]
    monkeypatch.setattr(time, "perf_counter", lambda: clock[0])
    pacer = Pacer(0.001, realtime=True)
    pacer.start()
    # 985 ticks on time, 14 late by 5 ms, then one that ends 0.4 s late.
    for k in range(1000):
        late = 0.4 if k == 999 else 0.005 if k >= 985 else -0.0002
        clock[0] = 100.0 + (k + 1) * 0.001 + late
        pacer.done(k)
        assert pacer.is_behind == (k == 999)
    report = pacer.report()
    assert report["ticks"] == 1000 and report["overruns"] == 15
    assert report["lateness_p50"] == report["lateness_p90"] == 0.0
    assert report["lateness_p99"] == pytest.approx(0.005, abs=2e-4)
    assert report["lateness_p999"] == pytest.approx(0.005, abs=2e-4)
    assert report["worst_lateness"] == report["drift"] == pytest.approx(0.4)
    clock[0] = 100.0 + 1001 * 0.001 + 0.1          # caught up to within 0.1 s
    pacer.done(1000)
    assert not pacer.is_behind and pacer.report()["drift"] == pytest.approx(0.1)


def test_the_local_bus_delivers_in_order_and_never_inside_a_publish():
    from biped_lockstep.bus import LocalBus

    bus, heard = LocalBus(), []
    bus.subscribe("/a", lambda data: (heard.append(("a", data)), bus.publish("/b", data + b"!")))
    bus.subscribe("/b", lambda data: heard.append(("b", data)))
    bus.subscribe("/b", lambda data: heard.append(("b2", data)))
    bus.publish("/a", b"1")
    bus.publish("/a", b"2")
    bus.publish("/nobody", b"x")                 # no node of the process takes it
    assert heard == [] and bus.takes("/a") and not bus.takes("/nobody")
    assert bus.deliver() == 4                     # the two, and the two they published
    assert heard == [("a", b"1"), ("a", b"2"), ("b", b"1!"), ("b2", b"1!"), ("b", b"2!"),
                     ("b2", b"2!")]
    assert bus.deliver() == 0


@pytest.fixture()
def rclpy_context():
    import rclpy
    from test_ros_system import local_ros_domain
    with local_ros_domain():
        rclpy.init()
        try:
            yield
        finally:
            rclpy.shutdown()


def test_every_node_is_built_in_a_test_process_with_parameter_overrides(rclpy_context,
                                                                        tmp_path):
    from biped_controller.gait_file import default_gait_file
    from biped_controller.node import ControllerNode
    from biped_sim.node import PlantNode
    from leader_node.node import LeaderNode
    from rclpy.parameter import Parameter

    gait = str(default_gait_file())
    plant = PlantNode(parameter_overrides=[
        Parameter("start_state", value=gait), Parameter("duration", value=2.5),
        Parameter("realtime", value=True)])
    controller = ControllerNode(parameter_overrides=[Parameter("eps_l", value=0.01)])
    leader = LeaderNode(parameter_overrides=[Parameter("stiffness", value=25.0),
                                             Parameter("waypoints", value=[0.0, 0.0, 5.0, 1.0])])
    try:
        assert plant.duration == 2.5 and plant.realtime and plant.state.stance in ("left",
                                                                                   "right")
        assert controller.law.gains.eps_l == 0.01
        assert leader.leader.impedance.stiffness == 25.0
        assert controller.get_parameter("watchdog_timeout").value == 30.0
    finally:
        for node in (plant, controller, leader):
            node.destroy_node()
    with pytest.raises(ValueError, match="start_state is required"):
        PlantNode()


def test_a_paced_plant_says_each_time_it_falls_behind_and_catches_up(rclpy_context):
    # Its log says so with a warning, then with an info line, as often as the machine makes
    # it (rclpy refuses one call site logging at two severities: an internal error once).
    from biped_controller.gait_file import default_gait_file
    from biped_sim.node import PlantNode
    from rclpy.parameter import Parameter

    plant = PlantNode(parameter_overrides=[
        Parameter("start_state", value=str(default_gait_file())),
        Parameter("realtime", value=True)])
    try:
        for behind in (1.3, 0.0, 2.0, 0.0):
            plant.pacer.behind = behind
            plant._tell_lag(0)
    finally:
        plant.destroy_node()


@pytest.mark.parametrize("force, torque, blamed", [
    (float("nan"), float("nan"), "leader"), (5000.0, 2e4, "leader"),
    (1.0, float("nan"), "biped_controller"), (1.0, 2e4, "biped_controller")])
def test_a_bad_reply_names_the_node_that_sent_it(rclpy_context, force, torque, blamed):
    """
    The controller's torques follow from the leader's force.

    When both are bad, the force is to blame.
    """
    from biped_controller.gait_file import default_gait_file
    from biped_description.joints import NJ
    from biped_record import messages
    from biped_sim.node import PlantNode, RunEnded
    import numpy as np
    from rclpy.parameter import Parameter

    plant = PlantNode(parameter_overrides=[
        Parameter("start_state", value=str(default_gait_file()))])
    try:
        replies = {topics.JOINT_COMMANDS: messages.command_message(0, np.full(NJ, torque)),
                   topics.LEADER_WRENCH: messages.wrench_message(0, np.array([force, 0.0, 0.0]))}
        with pytest.raises(RunEnded, match=f"from {blamed}:") as end:
            plant._inputs(0, 0, replies)
        assert end.value.failure == "bad_input"
    finally:
        plant.destroy_node()


def test_a_paced_run_keeps_to_the_wall_clock_and_reports_its_overruns(tmp_path):
    from biped_bringup.runner import run_scenario
    from biped_bringup.scenario import load_scenario
    from biped_record.summary import summarize

    scenario = load_scenario()
    result = run_scenario(scenario, tmp_path, duration=1.0, realtime=True)
    assert result.plant_code == 0
    log = (result.logs / "biped_sim.log").read_text()
    wall = float(re.search(r"(\d+) us wall per tick", log).group(1))
    assert wall >= 1000.0 - 1.0        # never ahead of the wall clock
    summary = summarize(result, scenario)
    late = summary["realtime"]
    assert late["ticks"] == 1000 and 0 <= late["overruns"] <= 1000
    assert (late["overruns"] == 0) == (late["worst_lateness"] == 0.0)
    assert f"realtime: {late['overruns']} overruns" in log
