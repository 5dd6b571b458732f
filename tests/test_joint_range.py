"""
The URDF's joint limits (the robot file's ``joint_range``) hold the robot's own walking.

The model and the plant do not use the limits; a viewer or ros2_control does, so a walk the
robot really does must stay inside them, joint by joint, with room to spare.
"""
import xml.etree.ElementTree as ElementTree

from biped_bringup.in_process import scenario_leader
from biped_bringup.scenario import load_scenario
from biped_controller.gait_file import load_gait
from biped_description.joints import PHYSICAL_JOINTS
from biped_description.resources import share_path
from biped_gait.closed_loop import walk
import numpy as np

#: How far inside its limits every joint stays [rad].
MARGIN = 0.1


def urdf_limits() -> dict:
    robot = ElementTree.parse(share_path("biped_description", "urdf/biped.urdf")).getroot()
    return {joint.get("name"): (float(joint.find("limit").get("lower")),
                                float(joint.find("limit").get("upper")))
            for joint in robot.findall("joint") if joint.get("type") == "revolute"}


def test_the_steering_scenario_keeps_every_joint_inside_its_urdf_limits(biped):
    scenario = load_scenario()          # the main job: Fig. 2's turns and acceleration, 30 s
    result = walk(biped, load_gait(scenario.gait), 10 ** 6, leader=scenario_leader(scenario),
                  through_sensors=True, record=True, max_time=scenario.duration - 1e-9)
    assert result.failure is None
    angles = np.asarray(result.series["joint_positions"])
    limits = urdf_limits()
    for index, name in enumerate(PHYSICAL_JOINTS):
        lower, upper = limits[name]
        assert lower + MARGIN < angles[:, index].min(), name
        assert angles[:, index].max() < upper - MARGIN, name
