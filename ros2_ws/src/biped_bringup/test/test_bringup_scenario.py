"""Scenario files: the shipped one loads; a malformed one is refused naming the field."""
import copy

import pytest
import yaml

from biped_bringup.scenario import ScenarioError, load_scenario, scenario_from_dict
from biped_description.resources import share_path


@pytest.fixture(scope="module")
def good():
    return yaml.safe_load(share_path("biped_bringup", "config/scenarios/straight.yaml")
                          .read_text())


def test_the_default_scenario_is_the_steering_experiment():
    scenario = load_scenario()
    assert scenario.name == "steering" and scenario.duration == 30.0
    assert scenario.stiffness == 10.0 and scenario.damping == 2.0
    assert len(scenario.obstacles) == 2


def test_every_shipped_scenario_loads():
    names = {load_scenario(path).name
             for path in share_path("biped_bringup", "config/scenarios").glob("*.yaml")}
    assert {"steering", "straight", "slow_leader", "sharp_turn"} <= names


def broken(good, path, value):
    data = copy.deepcopy(good)
    section = data
    for key in path[:-1]:
        section = section[key]
    if value is KeyError:
        del section[path[-1]]
    else:
        section[path[-1]] = value
    return data


@pytest.mark.parametrize("path, value, message", [
    (("duration",), KeyError, "duration: missing"),
    (("duration",), "ten", "duration: expected a finite number"),
    (("duration",), -1.0, "duration: must be greater than 0"),
    (("leader", "stiffness"), -5.0, "leader.stiffness: must be at least 0"),
    (("leader", "path", "waypoints"), [], "leader.path.waypoints: expected a list"),
    (("leader", "speed"), [[0, 0.5], [0, 0.6]], r"leader.speed\[1\]: times must increase"),
    (("leader", "speed"), [[1, 0.5]], r"leader.speed\[0\]: the profile must start"),
    (("leader", "colour"), "red", "leader: unknown field"),
    (("wind",), 3, "unknown field"),
    (("gait",), "no/such/gait.yaml", "gait: .* does not exist"),
    (("control_rate",), 5.0, "control_rate: must be at least 10"),
    (("control_rate",), 3000.0, "not a whole number of nanoseconds"),
    (("duration",), 2e5, "duration: must be at most"),
    (("leader", "stiffness"), 2e4, "leader.stiffness: must be at most"),
    (("leader", "path", "waypoints"), [[0, 0], [1e-9, 0]], "within 1e-6 m"),
    (("obstacles",), [{"circle": {"radius": 1.0}}], r"obstacles\[0\].circle.center"),
    (("obstacles",), [{"triangle": {}}], r"obstacles\[0\]: expected"),
    (("obstacles",), [{"box": {"center": [0, 0], "size": [1, -1]}}], "size: must be positive"),
])
def test_malformed_scenarios_are_refused_naming_the_field(good, path, value, message):
    with pytest.raises(ScenarioError, match=message):
        scenario_from_dict(broken(good, path, value))


def test_a_file_that_is_not_a_gait_is_refused(good):
    not_a_gait = str(share_path("biped_bringup", "config/scenarios/straight.yaml"))
    with pytest.raises(ScenarioError, match="gait: "):
        scenario_from_dict(broken(good, ("gait",), not_a_gait))
