"""
Scenario files: the shipped ones load unchanged; a malformed one is refused.

It is refused before any node starts, with one line naming the file, the field and the
problem.
"""
import json
import math
import os
from pathlib import Path
import re

from biped_bringup import scenario as scenario_module
from biped_bringup.scenario import load_scenario, MAX_SPEED_POINTS, MAX_WAYPOINTS, ScenarioError
from biped_controller.gait_file import default_gait_file
from biped_description.obstacles import Circle, MAX_OBSTACLES
from biped_description.params import default_params_path
from biped_description.resources import share_path
from biped_description.yaml_file import MAX_FILE_BYTES, Yaml12Loader
from biped_gait.gaits import gait_path, NOMINAL
import pytest
import yaml

SCENARIOS = share_path("biped_bringup", "config/scenarios")
#: The shipped scenarios' values as the loader read them before every field had a range.
SHIPPED_VALUES = Path(__file__).parent / "data" / "shipped_scenarios.json"
GOOD = (SCENARIOS / "straight.yaml").read_text()


def test_the_default_scenario_is_the_steering_experiment():
    scenario = load_scenario()
    assert scenario.name == "steering" and scenario.duration == 30.0
    assert scenario.leader.stiffness == 10.0 and scenario.leader.damping == 2.0
    assert scenario.robot == str(default_params_path())
    assert len(scenario.obstacles) == 2 and isinstance(scenario.obstacles[0], Circle)


def flat(scenario) -> dict:
    """
    Return the scenario in the flat form the loader returned before it was nested.

    Obstacles are as in the file.
    """
    def obstacle(o):
        if isinstance(o, Circle):
            return {"circle": {"center": o.center, "radius": o.radius}}
        return {"box": {"center": o.center, "size": o.size, "yaw": o.yaw}}
    leader = scenario.leader
    return {"name": scenario.name, "duration": scenario.duration,
            "control_rate": scenario.control_rate, "stiffness": leader.stiffness,
            "damping": leader.damping, "waypoints": leader.path, "speed": leader.speed,
            "obstacles": [obstacle(o) for o in scenario.obstacles]}


def test_the_shipped_scenarios_load_to_the_same_values_as_before():
    expected = json.loads(SHIPPED_VALUES.read_text())
    # live.yaml came later, with a leader the old loader did not know.
    assert sorted([*expected, "live.yaml"]) == sorted(
        path.name for path in SCENARIOS.glob("*.yaml"))
    assert load_scenario(SCENARIOS / "live.yaml").leader.source == "cmd_vel"
    for name, values in expected.items():
        scenario = load_scenario(SCENARIOS / name)
        # The paper's scenarios name the paper's gait; the others take the default.
        paper = name in ("steering.yaml", "slow_leader.yaml", "sharp_turn.yaml")
        assert scenario.gait == str(gait_path(NOMINAL) if paper else default_gait_file())
        assert scenario.source == str((SCENARIOS / name).resolve())
        assert (scenario.leader.source, scenario.leader.commands) == ("path", None)
        # Through JSON, so that an int where a float was (or the reverse) shows too.
        assert json.dumps(flat(scenario)) == json.dumps(values), name


def test_numbers_are_read_as_yaml_1_2_reads_them():
    data = yaml.load("[1e9, 1E9, .5, -1e-3, +2.5e+2, 1., 012, 0x1f, 0o17, -7, .inf, .NaN, "
                     "yes, on, 2024-01-01, true, ~]", Loader=Yaml12Loader)
    assert data[:10] == [1e9, 1e9, 0.5, -1e-3, 250.0, 1.0, 12, 31, 15, -7]
    assert all(type(v) is float for v in data[:6]) and all(type(v) is int for v in data[6:10])
    assert data[10] == math.inf and math.isnan(data[11])
    assert data[12:] == ["yes", "on", "2024-01-01", True, None]


def edited(old: str, new: str) -> str:
    """Return the straight scenario with one piece of its text replaced."""
    assert old in GOOD, old
    return GOOD.replace(old, new, 1)


def with_duration(value: str) -> str:
    return edited("duration: 10.0", f"duration: {value}")


def with_leader(field: str, value: str) -> str:
    return edited({"stiffness": "stiffness: 10.0", "damping": "damping: 2.0",
                   "waypoints": "waypoints: [[0.0, 0.0], [50.0, 0.0]]",
                   "speed": "speed: [[0.0, 0.577]]"}[field], f"{field}: {value}")


def with_obstacles(value: str) -> str:
    return edited("obstacles: []", f"obstacles: {value}")


def pairs(count: int, step: float) -> str:
    return "[" + ", ".join(f"[{i * step}, 0.5]" for i in range(count)) + "]"


def alias_bomb(levels: int = 8, width: int = 8) -> str:
    """
    Build a YAML list of anchored lists, each of ``width`` aliases of the one before.

    Its few hundred bytes expand to ``width ** levels`` numbers.
    """
    items = [f"&n0 [{', '.join(['1'] * width)}]"]
    items += [f"&n{i} [{', '.join([f'*n{i - 1}'] * width)}]" for i in range(1, levels)]
    return f"[{', '.join(items)}]"


def binary(path: Path) -> Path:
    path.write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff")
    return path


def fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


def directory(path: Path) -> Path:
    path.mkdir()
    return path


# (the file's text, or a function that makes the file from a path; a regular expression
# for the field and the problem in the message)
MALFORMED = {
    # -- the file itself
    "empty file": ("", "empty"),
    "only comments": ("# a scenario\n\n", "empty"),
    "binary file": (binary, r"not UTF-8 text \(byte 0x89 at offset 0\)"),
    "FIFO": (fifo, r"not a regular file \(a FIFO\)"),
    "directory": (directory, r"not a regular file \(a directory\)"),
    "/dev/zero": (lambda p: Path("/dev/zero"), r"not a regular file \(a device\)"),
    "missing file": (lambda p: p, "cannot open"),
    "over the size cap": (GOOD + "#" * MAX_FILE_BYTES + "\n",
                          f"larger than the cap of {MAX_FILE_BYTES} bytes"),
    "not YAML": (with_duration("[10.0"), r"not valid YAML: line \d+, column \d+: "),
    "a tab": ("a:\t\tb: 1\n\tc", "not valid YAML: line 1"),
    "two documents": (GOOD + "---\n" + GOOD, "not valid YAML: .*single document"),
    "control character": (GOOD + "note: \x07\n", r"not valid YAML: line 14: character #x0007"),
    # libyaml stops at 1000 levels while it scans ahead; the reader's own check at 32.
    "nested too deeply": ("a: " + "[" * 20000, "line 1, column [0-9]+: (nested more than 32 "
                          "levels|while increasing flow level; exceeded maximum nesting)"),
    "unhashable key": (GOOD + "? [1, 2]\n: 3\n", "not valid YAML: .*unhashable key"),
    "duplicate key": (edited("duration: 10.0", "duration: 10.0\nduration: 20.0"),
                      r"duration: duplicate key on line 6 \(first on line 5\)"),
    "duplicate nested key": (edited("damping: 2.0", "damping: 2.0\n  damping: 3.0"),
                             "damping: duplicate key on line 10"),
    "a list at the top level": ("- 1\n- 2\n", "top level: expected a mapping"),
    # -- unknown and missing fields
    "unknown top-level field": (GOOD + "wind: 3\n", "top level: unknown field.* wind"),
    "non-text field names": (GOOD + "1: 3\nwind: 2\n", "top level: unknown field.* 1, wind"),
    "unknown leader field": (edited("leader:", "leader:\n  colour: red"),
                             "leader: unknown field.* colour"),
    "unknown path field": (edited("path:", "path:\n    smooth: true"),
                           "leader.path: unknown field.* smooth"),
    "unknown obstacle field": (with_obstacles("[{circle: {center: [5, 0], radius: 1, h: 2}}]"),
                               r"obstacles\[0\].circle: unknown field.* h"),
    "missing duration": (edited("duration: 10.0", ""), "duration: missing"),
    "missing control rate": (edited("control_rate: 1000.0", ""), "control_rate: missing"),
    "missing stiffness": (edited("stiffness: 10.0", ""), "leader.stiffness: missing"),
    "missing leader": (GOOD.split("leader:")[0] + "obstacles: []\n", "leader: missing"),
    "missing waypoints": (edited("waypoints: [[0.0, 0.0], [50.0, 0.0]]", "{}"),
                          "leader.path.waypoints: missing"),
    "missing speed": (edited("speed: [[0.0, 0.577]]", ""), "leader.speed: missing"),
    "obstacle without centre": (with_obstacles("[{circle: {radius: 1.0}}]"),
                                r"obstacles\[0\].circle.center: missing"),
    # -- wrong types
    "name not text": (edited("scenario: straight", "scenario: [1, 2]"), "scenario: expected"),
    "name an alias bomb": (edited("scenario: straight", f"scenario: {alias_bomb()}"),
                           "line 3, column 12: the anchor &n0 is refused: anchors and "
                           "aliases are not accepted"),
    "name over two lines": (edited("scenario: straight", 'scenario: "a\\nb"'),
                            "scenario: expected a name"),
    "gait not text": (edited("gait: default", "gait: 5"), "gait: expected a file"),
    "duration as text": (with_duration("ten"), r"duration: expected a number \[s\]"),
    "duration a boolean": (with_duration("true"), r"duration: expected a number .* True"),
    "stiffness a boolean": (with_leader("stiffness", "yes"), "leader.stiffness: expected a"),
    "leader not a mapping": (GOOD.split("leader:")[0] + "leader: 3\nobstacles: []\n",
                             "leader: missing or not a mapping"),
    "waypoints as text": (with_leader("waypoints", "here"),
                          "leader.path.waypoints: expected a list"),
    "speed as a mapping": (with_leader("speed", "{t: 0, v: 1}"), "leader.speed: expected a list"),
    "waypoint of three numbers": (with_leader("waypoints", "[[0, 0, 0], [1, 0, 0]]"),
                                  r"leader.path.waypoints\[0\]: expected \[x, y\]"),
    "waypoint a boolean": (with_leader("waypoints", "[[true, 0], [1, 0]]"),
                           r"leader.path.waypoints\[0\]: x: expected a number \[m\]"),
    "obstacles not a list": (with_obstacles("{circle: {center: [5, 0], radius: 1}}"),
                             "obstacles: expected a list"),
    "obstacle of unknown shape": (with_obstacles("[{triangle: {}}]"), r"obstacles\[0\]: expected"),
    "obstacle body not a mapping": (with_obstacles("[{circle: 3}]"),
                                    r"obstacles\[0\].circle: expected a mapping"),
    # -- not finite
    "NaN stiffness": (with_leader("stiffness", ".nan"), "leader.stiffness: expected a finite"),
    "infinite duration": (with_duration(".inf"), "duration: expected a finite number, got inf"),
    "overflowing float": (with_duration("1e400"), "duration: expected a finite number, got inf"),
    "infinite waypoint": (with_leader("waypoints", "[[0, 0], [-.inf, 0]]"),
                          r"leader.path.waypoints\[1\]: x: expected a finite"),
    "NaN speed": (with_leader("speed", "[[0, .NaN]]"), r"leader.speed\[0\]: v: expected a finite"),
    "NaN yaw": (with_obstacles("[{box: {center: [5, 0], size: [1, 1], yaw: .nan}}]"),
                r"obstacles\[0\].box.yaw: expected a finite"),
    # -- out of range
    "400-digit duration": (with_duration("9" * 400),
                           r"duration: an integer of 400 digits is outside"),
    "5000-digit waypoint": (with_leader("waypoints", f"[[0, 0], [{'9' * 5000}, 0]]"),
                            r"leader.path.waypoints\[1\]: x = an integer of 5000 digits"),
    "400-digit rate": (edited("control_rate: 1000.0", "control_rate: -" + "9" * 400),
                       r"control_rate: an integer of 400 digits is outside \[10, 100000\]"),
    "duration 1e-9 s": (with_duration("1e-9"),
                        r"duration: 1e-09 s is outside \[0.001, 100000\] s"),
    "duration 0.0005 s": (with_duration("0.0005"), r"duration: 0.0005 s is outside \[0.001, "),
    "duration 200000 s": (with_duration("200000"), r"duration: 200000 s is outside .*100000\] s"),
    "duration 1e9 s (YAML 1.2 float)": (with_duration("1e9"), r"duration: 1e\+09 s is outside"),
    "negative duration": (with_duration("-1.0"), "duration: -1 s is outside"),
    "duration under one tick": (edited("control_rate: 1000.0", "control_rate: 10").replace(
        "duration: 10.0", "duration: 0.05"), "duration: 0.05 s is shorter than one control"),
    "rate 5 Hz": (edited("control_rate: 1000.0", "control_rate: 5"),
                  r"control_rate: 5 Hz is outside \[10, 100000\] Hz"),
    "rate 1 MHz": (edited("control_rate: 1000.0", "control_rate: 1e6"), "control_rate: 1e\\+06"),
    "rate 0 Hz": (edited("control_rate: 1000.0", "control_rate: 0"), "control_rate: 0 Hz is out"),
    "rate 3000 Hz": (edited("control_rate: 1000.0", "control_rate: 3000"),
                     "control_rate: .*not a whole number of nanoseconds"),
    "stiffness -5": (with_leader("stiffness", "-5"), r"leader.stiffness: -5 N/m is outside \[0, "),
    "stiffness 2e4": (with_leader("stiffness", "2e4"), r"leader.stiffness: 20000 N/m is outside"),
    "damping 1e5": (with_leader("damping", "1e5"), r"leader.damping: 100000 N s/m is outside"),
    "waypoint 1e308 m": (with_leader("waypoints", "[[0, 0], [1e308, 0]]"),
                         r"leader.path.waypoints\[1\]: x = 1e\+308 m is outside \[-10000, "),
    "waypoint y -2e4 m": (with_leader("waypoints", "[[0, 0], [1, -2e4]]"),
                          r"leader.path.waypoints\[1\]: y = -20000 m is outside"),
    "too few waypoints": (with_leader("waypoints", "[]"),
                          "leader.path.waypoints: expected 2 to 1000"),
    "coinciding waypoints": (with_leader("waypoints", "[[0, 0], [1e-9, 0]]"),
                             r"leader.path.waypoints\[1\]: within 1e-06 m"),
    "speed 1e300 m/s": (with_leader("speed", "[[0, 1e300]]"),
                        r"leader.speed\[0\]: v = 1e\+300 m/s is outside \[0, 10\] m/s"),
    "negative speed": (with_leader("speed", "[[0, 0.5], [1, -0.1]]"),
                       r"leader.speed\[1\]: v = -0.1 m/s is outside"),
    "speed time 1e6 s": (with_leader("speed", "[[0, 0.5], [1e6, 0.5]]"),
                         r"leader.speed\[1\]: t = 1e\+06 s is outside \[0, 100000\] s"),
    "speed gap 1e-300 s": (with_leader("speed", "[[0, 0.5], [1e-300, 0.6]]"),
                           r"leader.speed\[1\]: 1e-300 s after .* less than one control period"),
    "speed gap half a tick": (with_leader("speed", "[[0, 0.5], [0.0005, 0.6]]"),
                              r"leader.speed\[1\]: 0.0005 s after"),
    "speed times repeat": (with_leader("speed", "[[0, 0.5], [0, 0.6]]"),
                           r"leader.speed\[1\]: times must increase"),
    "speed profile late": (with_leader("speed", "[[1, 0.5]]"),
                           r"leader.speed\[0\]: the profile must start at t = 0"),
    "circle radius 0": (with_obstacles("[{circle: {center: [5, 0], radius: 0}}]"),
                        r"obstacles\[0\].circle.radius: 0 m is outside \(0, 10000\] m"),
    "circle radius 1e5": (with_obstacles("[{circle: {center: [5, 0], radius: 1e5}}]"),
                          r"obstacles\[0\].circle.radius: 100000 m is outside"),
    "centre 1e300 m": (with_obstacles("[{circle: {center: [5, 1e300], radius: 1}}]"),
                       r"obstacles\[0\].circle.center: y = 1e\+300 m is outside"),
    "box of negative width": (with_obstacles("[{box: {center: [5, 0], size: [1, -1]}}]"),
                              r"obstacles\[0\].box.size: width = -1 m is outside \(0, "),
    "box yaw 7 rad": (with_obstacles("[{box: {center: [5, 0], size: [1, 1], yaw: 7}}]"),
                      r"obstacles\[0\].box.yaw: 7 rad is outside \[-6.28319, 6.28319\] rad"),
    # -- the start
    "obstacle over the start": (with_obstacles("[{circle: {center: [0, 0], radius: 1}}]"),
                                r"obstacles\[0\]: overlaps the biped at the start: .* inside"),
    "obstacle within the body radius": (
        with_obstacles("[{circle: {center: [5, 0], radius: 1}}, "
                       "{circle: {center: [-0.158, -0.35], radius: 0.15}}]"),
        r"obstacles\[1\]: overlaps the biped at the start: .* less than the body radius"),
    "obstacle over the hand": (with_obstacles("[{box: {center: [0.4, -0.05], size: [0.2, 0.2]}}]"),
                               r"obstacles\[0\]: covers the hand .* where the leader's path"),
    # -- caps
    "too many waypoints": (with_leader("waypoints", pairs(MAX_WAYPOINTS + 1, 1.0)),
                           f"leader.path.waypoints: expected 2 to {MAX_WAYPOINTS} .* got"),
    "too many speed points": (with_leader("speed", pairs(MAX_SPEED_POINTS + 1, 1.0)),
                              f"leader.speed: expected 1 to {MAX_SPEED_POINTS} .* got"),
    "too many obstacles": (with_obstacles("[" + ", ".join(
        ["{circle: {center: [5, 3], radius: 1}}"] * (MAX_OBSTACLES + 1)) + "]"),
        f"obstacles: expected 0 to {MAX_OBSTACLES} obstacles, got {MAX_OBSTACLES + 1}"),
    # -- the gait
    "gait does not exist": (edited("gait: default", "gait: no/such/gait.yaml"),
                            "gait: .*no/such/gait.yaml does not exist"),
    "gait a device": (edited("gait: default", "gait: /dev/null"),
                      "gait: /dev/null is not a regular file"),
    "gait not a gait file": (edited("gait: default", f"gait: {SCENARIOS / 'straight.yaml'}"),
                             "gait: .*straight.yaml"),
    # -- the robot
    "robot not text": (GOOD + "robot: 5\n", "robot: expected a file name or 'default', got 5"),
    "robot does not exist": (GOOD + "robot: no/such/robot.yaml\n",
                             "robot: .*no/such/robot.yaml does not exist"),
    "robot a device": (GOOD + "robot: /dev/null\n", "robot: /dev/null is not a regular file"),
    "robot not a robot file": (GOOD + f"robot: {SCENARIOS / 'straight.yaml'}\n",
                               r"robot: .*straight.yaml: top level: unknown field\(s\) "),
}


@pytest.mark.parametrize("content, message", MALFORMED.values(), ids=MALFORMED.keys())
def test_a_malformed_scenario_is_refused_naming_the_file_and_the_field(tmp_path, content,
                                                                       message):
    path = tmp_path / "scenario.yaml"
    if callable(content):
        path = content(path)
    else:
        path.write_text(content)
    with pytest.raises(ScenarioError) as refused:
        load_scenario(path)
    text = str(refused.value)
    assert text.startswith(f"{path}: ") and "\n" not in text, text
    assert re.search(message, text), text


def declared_range(node, name: str) -> tuple:
    declared = node.describe_parameter(name).floating_point_range[0]
    return declared.from_value, declared.to_value


def test_the_scenario_ranges_are_the_ones_the_nodes_declare(ros_domain):
    from rclpy.parameter import Parameter

    from biped_sim.node import PlantNode
    from leader_node.node import LeaderNode

    plant = PlantNode(parameter_overrides=[
        Parameter("start_state", value=str(default_gait_file()))])
    leader = LeaderNode()
    try:
        period = declared_range(plant, "control_period")
        duration = declared_range(plant, "duration")
        stiffness, damping = (declared_range(leader, name) for name in ("stiffness", "damping"))
    finally:
        plant.events.shutdown()
        for node in (plant, leader):
            node.destroy_node()
    assert scenario_module.CONTROL_PERIOD_RANGE == period
    assert scenario_module.CONTROL_RATE_RANGE == (1 / period[1], 1 / period[0])
    assert scenario_module.DURATION_RANGE == duration
    assert scenario_module.GAIN_RANGE == stiffness == damping

    def loads(rate, seconds):
        data = yaml.load(GOOD, Loader=Yaml12Loader)
        data.update(control_rate=rate, duration=seconds)
        try:
            scenario_module.scenario_from_dict(data)
        except ScenarioError:
            return False
        return True

    # At the plant's edges a scenario loads; just beyond them it does not.
    assert loads(1 / period[0], duration[0]) and loads(1 / period[1], duration[1])
    assert not loads(1 / period[0] * 1.01, 1.0) and not loads(1 / period[1] / 1.01, 1.0)
    assert not loads(1000.0, duration[0] * 0.99) and not loads(1000.0, duration[1] * 1.01)


@pytest.mark.parametrize("duration", ["1e-9", "0.0005", "200000"])
def test_biped_run_refuses_a_duration_outside_the_plants_range_before_starting(
        tmp_path, capsys, duration):
    from biped_bringup.cli import main
    assert main(["run", "--duration", duration, "--out", str(tmp_path / "run")]) == 2
    assert "--duration must be within [0.001, 100000] s" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_the_robot_is_the_scenarios_own_file_given_to_the_plant_and_the_controller(tmp_path):
    from biped_bringup.runner import node_parameters

    wide = default_params_path().read_text().replace("body_radius: 0.20", "body_radius: 0.40")
    (tmp_path / "robots").mkdir()
    (tmp_path / "robots" / "wide.yaml").write_text(wide)
    # About 0.35 m from the base: clear of the shipped robot's body radius, not of this one's.
    near = with_obstacles("[{circle: {center: [-0.158, -0.55], radius: 0.15}}]")
    (tmp_path / "shipped.yaml").write_text(near)
    assert load_scenario(tmp_path / "shipped.yaml").robot == str(default_params_path())
    (tmp_path / "wide.yaml").write_text(near + "robot: robots/wide.yaml\n")
    with pytest.raises(ScenarioError, match=r"obstacles\[0\]: overlaps the biped at the "
                       r"start: .* less than the body radius 0.4 m"):
        load_scenario(tmp_path / "wide.yaml")
    (tmp_path / "wide.yaml").write_text(GOOD + "robot: robots/wide.yaml\n")
    scenario = load_scenario(tmp_path / "wide.yaml")
    assert scenario.robot == str(tmp_path / "robots" / "wide.yaml")
    parameters = node_parameters(scenario, tmp_path / "run", None)
    assert parameters["biped_sim"]["robot"] == parameters["biped_controller"]["robot"] \
        == scenario.robot


def test_a_scenario_names_a_shipped_gait_by_name_unless_a_file_of_that_name_is_beside_it(
        tmp_path):
    path = tmp_path / "by_name.yaml"
    path.write_text(GOOD.replace("gait: default", "gait: nominal", 1))
    assert load_scenario(path).gait == str(gait_path(NOMINAL))
    beside = tmp_path / "nominal"
    beside.write_text((share_path("biped_controller", "gaits/follow.yaml")).read_text())
    assert load_scenario(path).gait == str(beside)
    path.write_text(GOOD.replace("gait: default", "gait: no_such_gait", 1))
    with pytest.raises(ScenarioError, match="gait: .*no_such_gait does not exist"):
        load_scenario(path)
