"""The keyboard teleop's keys and readout, without a terminal."""
import curses
from types import SimpleNamespace

from biped_bringup.teleop import Command, Observer
import pytest
import yaml


def test_keys_step_the_command_within_its_limits_and_q_quits():
    command = Command(0.577, max_speed=0.7, max_turn_rate=0.1)
    for key in (curses.KEY_UP, ord("w"), ord("w"), curses.KEY_LEFT, ord("a"), ord("a")):
        assert command.press(key)
    assert (command.speed, command.turn_rate) == (0.7, 0.1)          # clipped
    for key in (curses.KEY_DOWN, ord("s"), curses.KEY_RIGHT, ord("d"), ord("d")):
        command.press(key)
    assert (command.speed, command.turn_rate) == (pytest.approx(0.6), pytest.approx(-0.05))
    command.press(ord(" "))
    assert command.turn_rate == 0.0
    for _ in range(30):
        command.press(ord("s"))
    assert command.speed == 0.0                                      # never backwards
    assert not command.press(ord("q"))


def footstep(t, x, y):
    sec, nanosec = divmod(round(t * 1e9), 1_000_000_000)
    return SimpleNamespace(header=SimpleNamespace(stamp=SimpleNamespace(sec=sec,
                                                                        nanosec=nanosec)),
                           pose=SimpleNamespace(position=SimpleNamespace(x=x, y=y)))


def test_the_last_step_speed_is_the_distance_between_footsteps_over_their_time():
    observer = Observer()
    observer.on_footstep(footstep(1.0, 0.0, 0.0))
    observer.on_footstep(footstep(1.5, 0.3, 0.4))
    assert observer.step_speed == pytest.approx(1.0)


@pytest.mark.parametrize("compose", [False, True])
def test_the_run_settings_are_the_live_leaders_parameters_with_or_without_compose(tmp_path,
                                                                                  compose):
    from biped_bringup.runner import node_parameters
    from biped_bringup.scenario import load_scenario
    from biped_bringup.teleop import run_settings
    from biped_description.resources import share_path

    scenario = load_scenario(share_path("biped_bringup", "config/scenarios/live.yaml"))
    parameters = node_parameters(scenario, tmp_path / "run", None, realtime=True)
    (tmp_path / "params").mkdir()
    (tmp_path / "domain_id").write_text("42\n")
    files = ({"biped_sim.yaml": {node: {"ros__parameters": values}
                                 for node, values in parameters.items()}} if compose else
             {f"{node}.yaml": {"/**": {"ros__parameters": values}}
              for node, values in parameters.items()})
    for name, content in files.items():
        (tmp_path / "params" / name).write_text(yaml.safe_dump(content))
    limits = scenario.leader.commands.limits
    assert run_settings(tmp_path) == {
        "domain_id": 42, "topic": "/cmd_vel", "speed": limits.fallback_speed,
        "max_speed": limits.max_speed, "max_turn_rate": limits.max_turn_rate}


def _status(values: dict, text: str):
    from biped_record.messages import status_message
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message

    return deserialize_message(status_message(12_300_000_000, values, False, text),
                               DiagnosticArray)


def test_the_screen_says_when_the_run_lags_the_wall_clock_and_by_how_much():
    observer = Observer()
    assert observer.run_line() == "(not heard yet)"
    observer.on_status(_status({"state": "running", "sim_time": "12.300000",
                                "behind": "1.312000"}, "behind real time by 1.3 s"))
    assert observer.run_line() == ("running, sim t = 12.3 s: BEHIND REAL TIME BY 1.3 s "
                                   "(commands act that much later)")
    observer.on_status(_status({"state": "running", "sim_time": "14.000000",
                                "behind": "0.010000"}, "leader input stale"))
    assert observer.run_line() == "running, sim t = 14.0 s: leader input stale"


def test_the_screen_shows_the_last_steps_margins():
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    observer = Observer()
    assert observer.edge_line() == "(no step yet)"
    observer.on_status(DiagnosticArray(status=[DiagnosticStatus(message="running", values=[
        KeyValue(key="state", value="running"), KeyValue(key="sim_time", value="3.0"),
        KeyValue(key="last_step_ankle_roll", value="0.912"),
        KeyValue(key="last_step_min_theta_rate", value="0.4")])]))
    assert observer.edge_line() == "ankle roll  91% of its limit, -dtheta/dt down to 0.40 rad/s"
