"""
The plant and the controller in one process, at a control rate with zero-order hold.

The same core functions run here and in the ROS nodes: each tick the controller sees the
plant's state (or rebuilds it from the sensors, as the controller node does) and the hand
force, its torques are held over the tick, and the plant advances. :class:`ClosedLoop` is
assembled from one hand force (``hand_force.HandForce``), what the controller reads, and the
observers that record or print (``walk_observers``); per step it records the impact state,
step length and width, duration, heading and average speed (``step_records.StepRecord``).
``walk`` is the loop assembled from keyword options.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
import time

from biped_controller.core.gait import Gait
from biped_controller.core.law import Command, Gains
from biped_controller.core.reconstruction import Reconstruction
from biped_controller.core.schedule import controller_for, GaitLibrary
from biped_description.joints import NJ
from biped_description.model import Biped
from biped_description.sensors import Sensors
from biped_gait.hand_force import ConstantForce, ForceOfState, HandForce, LeaderForce, \
    TickInput
from biped_gait.robustness import NoisySensing, VelocityNoise
from biped_gait.step_records import StepLog
from biped_gait.walk_observers import SeriesRecorder, StepPrinter, WalkObserver
from biped_sim.core.checks import CheckLimits
from biped_sim.core.integrator import HybridPlant, PlantState, TickResult
from biped_sim.core.sensors import Measurement
import numpy as np


@dataclass
class WalkResult:
    """
    Steps walked, the failure that ended the walk (if any), and an optional time series.

    series: dict of arrays sampled every tick (``walk_observers.SeriesRecorder``: ``t``,
    ``q``, ``dq``, ``y``, ``dy``, ``force``, ``joint_torques``, ``stance`` as +1 left / -1
    right; with sensing also the measured ``joint_positions`` and ``base_position``);
    wall_time [s]: of the ticks alone.
    """

    steps: list
    failure: object | None
    final: PlantState
    series: dict = field(default_factory=dict)
    wall_time: float = 0.0


def start_state(gait: Gait | GaitLibrary) -> PlantState:
    if isinstance(gait, GaitLibrary):
        gait = gait.start_gait
    if gait.start is None:
        raise ValueError(f"gait {gait.name!r} has no start state")
    return PlantState(0.0, gait.start["stance"], gait.start["q"], gait.start["dq"])


class PlantStateInput:
    """The controller reads the plant's own state."""

    needs_sensors = False

    def command(self, controller, tick: TickInput, hand_force: np.ndarray) -> Command:
        state = tick.state
        return controller(state.stance, state.q, state.dq, hand_force)


class SensedStateInput:
    """
    The controller rebuilds its state from the sensors, as the ROS controller node does.

    noise: Gaussian noise on the joint velocities it measures (``robustness.VelocityNoise``),
    or None.
    """

    needs_sensors = True

    def __init__(self, biped: Biped, fast: bool, noise: VelocityNoise | None = None):
        self._noise = NoisySensing(noise) if noise is not None and noise.active else None
        self._impact_noise = self._noise is not None and noise.impact > 0.0
        self._reconstruct = Reconstruction(biped, fast)

    def command(self, controller, tick: TickInput, hand_force: np.ndarray) -> Command:
        measured = tick.sensors if self._noise is None else self._noise.every_tick(tick.sensors)
        side, q, dq = self._reconstruct(measured)
        if self._impact_noise and side != controller.side:
            # The step starts: h_c is set from the rates with the impact noise too.
            _, _, dq_impact = self._reconstruct(self._noise.at_step_start(measured))
            controller.start_step(side, q, dq_impact)
        return controller(side, q, dq, hand_force)


class Sensing:
    """The plant's sensors, read each tick from its state and the last tick's ground reaction."""

    def __init__(self, plant: HybridPlant, biped: Biped, fast: bool, state: PlantState):
        self._measure = Measurement(biped, fast)
        # Before the first tick: the ground holding the start state with no torque or force.
        self.ground_reaction = plant.ground_reaction(state, np.zeros(NJ), np.zeros(3))

    def read(self, state: PlantState) -> Sensors:
        return self._measure(state, self.ground_reaction)


class ClosedLoop:
    """
    The plant and the controller, one tick at a time (``tick``), or a walk of steps (``run``).

    biped: the controller's model of the robot; gait: one gait, or a library whose gaits the
    law moves between (``ScheduledController``); dt [s]: the control period.
    hand_force: the force on the hand (``hand_force.HandForce``; default: none).
    through_sensors: the controller rebuilds its state from the plant's ``Sensors`` (as the
    ROS controller node does) instead of reading the plant's state.
    start: the plant's first state (default: the gait's); gains: the law's (``Gains``).
    limits: the plant's checks (default: the robot's own limits).
    fast: plant and law on the compiled chart kernels; False: on their numpy references.
    plant_biped: the robot the plant simulates and senses, when it is not ``biped``
    (``robustness.mass_error_biped``: links heavier or lighter).
    noise: Gaussian noise on the joint velocities the controller measures
    (``robustness.VelocityNoise``); it needs ``through_sensors``, as it corrupts the encoder
    rates the controller rebuilds its state from.
    observers: ``walk_observers.WalkObserver`` instances that hear the walk.
    """

    def __init__(self, biped: Biped, gait: Gait | GaitLibrary, *, dt: float = 1e-3,
                 hand_force: HandForce | None = None, through_sensors: bool = False,
                 start: PlantState | None = None, gains: Gains = Gains(),
                 limits: CheckLimits | None = None, fast: bool = True,
                 plant_biped: Biped | None = None, noise: VelocityNoise | None = None,
                 observers: tuple[WalkObserver, ...] = ()):
        if noise is not None and noise.active and not through_sensors:
            raise ValueError("closed loop: velocity noise corrupts the sensors the controller "
                             "reads; walk through_sensors=True")
        plant_biped = biped if plant_biped is None else plant_biped
        self.plant = HybridPlant(plant_biped, dt=dt, limits=limits, fast=fast)
        self.controller = controller_for(biped, gait, gains, fast=fast)
        self.state = start if start is not None else start_state(gait)
        self.hand_force = hand_force if hand_force is not None else ConstantForce()
        self.controller_input = (SensedStateInput(biped, fast, noise) if through_sensors
                                 else PlantStateInput())
        sensed = self.hand_force.needs_sensors or self.controller_input.needs_sensors
        self.sensing = Sensing(self.plant, plant_biped, fast, self.state) if sensed else None
        self.steps = StepLog(plant_biped, self.state)
        self.observers = tuple(observers)
        self.failure = None
        self.ticks = 0
        self._period_ns = round(dt * 1e9)

    def tick(self) -> TickResult:
        """Advance one control period: sense, take the hand force, command, advance the plant."""
        state = self.state
        # The stamp as the ROS nodes read it: whole nanoseconds per tick.
        tick = TickInput(self.ticks * self._period_ns * 1e-9, state,
                         None if self.sensing is None else self.sensing.read(state))
        hand_force = self.hand_force.force(tick)
        command = self.controller_input.command(self.controller, tick, hand_force)
        for observer in self.observers:
            observer.on_tick(tick, command, hand_force)
        result = self.plant.advance(state, command.joint_torques, hand_force)
        self.ticks += 1
        if self.sensing is not None:
            self.sensing.ground_reaction = result.ground_reaction
        steps = self.steps
        if command.condition > steps.max_condition:
            steps.max_condition = command.condition
        for event in result.impacts:
            self._impact(event, result.failure)
        self.state, self.failure = result.state, result.failure
        return result

    def _impact(self, event, failure) -> None:
        finished = self.steps.impact(event, failure.reason.value if failure else None,
                                     self.controller.gait.name)
        if finished is not None:
            for observer in self.observers:
                observer.on_step(finished)

    def run(self, steps: int, max_time: float | None = None) -> WalkResult:
        """
        Tick until ``steps`` steps are walked, the plant fails, or ``max_time`` [s] of sim time.

        max_time defaults to 3 s a step and 1 s more. The observers hear the walk's end.
        """
        max_time = max_time if max_time is not None else 3.0 * steps + 1.0
        records, tick = self.steps.records, self.tick
        wall_start = time.perf_counter()
        while len(records) < steps and self.state.t < max_time and self.failure is None:
            tick()
        wall = time.perf_counter() - wall_start
        for observer in self.observers:
            observer.on_end(records)
        return WalkResult(list(records), self.failure, self.state, {}, wall)


def walk(biped: Biped, gait: Gait | GaitLibrary, steps: int, *, dt: float = 1e-3, force=None,
         leader=None, through_sensors: bool = False, start: PlantState | None = None,
         gains: Gains = Gains(), record: bool = False, progress: bool = False,
         max_time: float | None = None, limits: CheckLimits | None = None,
         fast: bool = True, plant_biped: Biped | None = None,
         noise: VelocityNoise | None = None) -> WalkResult:
    """
    Walk ``steps`` steps (or until a failure, or ``max_time`` [s] of sim time).

    gait: one gait, or a library whose gaits the law moves between (``ScheduledController``).

    force: None, or ``force(t, state) -> (3,)`` hand force [N] in odom, held over each tick.
    leader: instead, an object whose ``force(t, hand_position, hand_velocity)`` answers the
    hand's measured motion (``leader_node.core.leader.Leader``).
    through_sensors: the controller rebuilds its state from the plant's ``Sensors`` (as the
    ROS controller node does) instead of reading the plant's state.
    record: keep the time series (``WalkResult.series``); progress: print each step to stderr.
    limits: the plant's checks (default: the robot's own limits).
    fast: plant and law on the compiled chart kernels; False: on their numpy references.
    plant_biped: the robot the plant simulates and senses, when it is not the controller's
    model ``biped`` (``robustness.mass_error_biped``: links heavier or lighter).
    noise: Gaussian noise on the joint velocities the controller measures
    (``robustness.VelocityNoise``); it needs ``through_sensors``, as it corrupts the encoder
    rates the controller rebuilds its state from.
    """
    if force is not None and leader is not None:
        raise ValueError("walk: give the hand a force or a leader, not both")
    hand_force = (LeaderForce(leader) if leader is not None
                  else ForceOfState(force) if force is not None else None)
    recorder = SeriesRecorder() if record else None
    observers = tuple(o for o in (recorder, StepPrinter() if progress else None)
                      if o is not None)
    loop = ClosedLoop(biped, gait, dt=dt, hand_force=hand_force,
                      through_sensors=through_sensors, start=start, gains=gains, limits=limits,
                      fast=fast, plant_biped=plant_biped, noise=noise, observers=observers)
    result = loop.run(steps, max_time)
    return replace(result, series=recorder.series()) if record else result
