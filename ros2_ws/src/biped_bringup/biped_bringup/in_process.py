"""
A scenario run in one process, without the middleware.

The same plant, controller and leader as ``biped run``. The controller rebuilds its state
from the sensors, as the node does, so the numbers equal the three-process run's
(``tests/test_ros_system.py``).
"""
from __future__ import annotations

from biped_bringup.scenario import Scenario
from biped_controller.gait_file import load_library
from biped_description.model import Biped, load_biped
from biped_gait.closed_loop import walk, WalkResult
from biped_gait.robustness import VelocityNoise
from leader_node.core.impedance import LeaderImpedance
from leader_node.core.leader import Leader


def scenario_leader(scenario: Scenario) -> Leader:
    leader = scenario.leader
    if leader.source != "path":
        raise ValueError(f"scenario {scenario.name!r}: its leader is steered live "
                         f"({leader.source}); run it with biped run --realtime")
    return Leader(leader.path, leader.speed, LeaderImpedance(leader.stiffness, leader.damping))


def refuse_walk_options(options: dict) -> None:
    """
    Refuse the ``biped walk`` options that a scenario walk cannot take.

    A scenario sets the gait, the robot, the force (its leader's), the control rate and the
    duration: ValueError names the options given (not None) among them.
    """
    given = [f"--{name.replace('_', '-')}" for name, value in options.items()
             if value is not None]
    if given:
        raise ValueError("--scenario sets the gait, the robot, the force (its leader's), the "
                         f"rate and the duration; {' and '.join(given)} "
                         f"{'does' if len(given) == 1 else 'do'} not apply")


def walk_scenario(scenario: Scenario, biped: Biped | None = None, record: bool = True,
                  progress: bool = False, leader=None, fast: bool = True,
                  plant_biped: Biped | None = None,
                  noise: VelocityNoise | None = None) -> tuple[WalkResult, Leader]:
    """
    Walk the scenario for its duration (or until a failure); return the walk and the leader.

    The leader's ``intended(t, None)`` gives ``p_L(t)`` after the first tick.

    biped: the scenario's robot, if already loaded (default: loaded from its file).
    leader: instead of the scenario's own leader, one built from it with something added
    (``biped_bringup.sweep.case.PushedLeader``: a constant push on top of its force); it must
    answer ``force(t, hand_position, hand_velocity)`` as ``Leader`` does.
    fast: plant and law on the compiled chart kernels (as the nodes run); False: on their numpy
    references.
    plant_biped: the robot the plant simulates, if not the controller's model ``biped``
    (``biped_gait.robustness.mass_error_biped``); noise: on the joint velocities the
    controller measures (``biped_gait.robustness.VelocityNoise``).
    """
    biped = biped if biped is not None else load_biped(scenario.robot)
    leader = leader if leader is not None else scenario_leader(scenario)
    result = walk(biped, load_library(scenario.gait), steps=10 ** 9,
                  dt=1.0 / scenario.control_rate, leader=leader, through_sensors=True,
                  record=record, progress=progress, max_time=scenario.duration, fast=fast,
                  plant_biped=plant_biped, noise=noise)
    return result, leader
