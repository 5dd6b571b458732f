"""
The plant and the controller in one process, at a control rate with zero-order hold.

The same core functions run here and in the ROS nodes: each tick the controller sees the
plant's state and the hand force, its torques are held over the tick, and the plant
advances. Per step it records the impact state, step length and width, duration, heading
and average speed.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
import math
import sys
import time

from biped_controller.core.gait import Gait
from biped_controller.core.law import Gains
from biped_controller.core.reconstruction import Reconstruction
from biped_controller.core.schedule import controller_for, GaitLibrary
from biped_description.joints import NJ
from biped_description.kinematics import update_frames
from biped_description.model import Biped
from biped_gait.footsteps import step_length_and_width
from biped_gait.robustness import NoisySensing, VelocityNoise
from biped_sim.core.checks import CheckLimits
from biped_sim.core.integrator import HybridPlant, PlantState
from biped_sim.core.sensors import Measurement
import numpy as np


@dataclass(frozen=True)
class StepRecord:
    """
    One completed step (or the step that failed).

    step: index from 0; stance: the leg it stood on; start, duration [s]; step_length,
    step_width [m]: along and across the line of travel, from the footprints
    (``footsteps.step_length_and_width``; NaN for the walk's last step, whose next footprint
    is not down); heading [rad]: q1 at the impact; speed [m/s]:
    horizontal distance the hip moved during the step over its duration; foot [m]: where the
    swing foot struck, in odom; q_minus, dq_minus: the pre-impact state; max_condition: the
    largest condition number of L_g L_f h in the step; failure: a reason, or None; gait:
    the name of the gait the law ran the step on.
    """

    step: int
    stance: str
    start: float
    duration: float
    step_length: float
    step_width: float
    heading: float
    speed: float
    foot: np.ndarray
    q_minus: np.ndarray
    dq_minus: np.ndarray
    max_condition: float
    failure: str | None = None
    gait: str = ""

    def as_json(self) -> dict:
        """Return the step as JSON values; a length or width not yet known is null."""
        return {"step": self.step, "stance": self.stance, "start": self.start,
                "duration": self.duration, "step_length": _known(self.step_length),
                "step_width": _known(self.step_width), "heading": self.heading,
                "speed": self.speed,
                "foot": [float(v) for v in self.foot],
                "max_condition": self.max_condition, "failure": self.failure}


def _known(value: float) -> float | None:
    return None if math.isnan(value) else value


def _print_step(r: StepRecord) -> None:
    geometry = (f"L = {r.step_length:.3f} m  W = {r.step_width:.3f} m" if not
                math.isnan(r.step_length) else "L, W: no next footprint")
    print(f"  step {r.step:3d}  {r.stance:5s}  T = {r.duration:.3f} s  {geometry}  "
          f"heading = {r.heading:+.4f} rad  v = {r.speed:.3f} m/s", file=sys.stderr)


@dataclass
class WalkResult:
    """
    Steps walked, the failure that ended the walk (if any), and an optional time series.

    series: dict of arrays sampled every tick (``t``, ``q``, ``dq``, ``y``, ``dy``,
    ``force``, ``joint_torques``, ``stance`` as +1 left / -1 right; with sensing also the
    measured ``joint_positions`` and ``base_position``).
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


def _hip(biped: Biped, state: PlantState) -> np.ndarray:
    chart = biped[state.stance]
    data = chart.model.createData()
    update_frames(chart, data, state.q)
    return state.p_stance + data.oMf[chart.frame["base_link"]].translation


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
    limits: the plant's checks (default: the robot's own limits).
    fast: plant and law on the compiled chart kernels; False: on their numpy references.
    plant_biped: the robot the plant simulates and senses, when it is not the controller's
    model ``biped`` (``robustness.mass_error_biped``: links heavier or lighter).
    noise: Gaussian noise on the joint velocities the controller measures
    (``robustness.VelocityNoise``); it needs ``through_sensors``, as it corrupts the encoder
    rates the controller rebuilds its state from.
    """
    plant_biped = biped if plant_biped is None else plant_biped
    plant = HybridPlant(plant_biped, dt=dt, limits=limits, fast=fast)
    controller = controller_for(biped, gait, gains, fast=fast)
    state = start if start is not None else start_state(gait)
    max_time = max_time if max_time is not None else 3.0 * steps + 1.0
    records, failure = [], None
    series = {k: [] for k in ("t", "q", "dq", "y", "dy", "force", "joint_torques", "stance",
                              "joint_positions", "base_position")}
    step_start, hip_start, max_condition = state.t, _hip(plant_biped, state), 0.0
    footprints = [state.p_stance.copy()]
    zero = np.zeros(3)
    sensing = leader is not None or through_sensors
    noisy = noise is not None and noise.active
    if noisy and not through_sensors:
        raise ValueError("walk: velocity noise corrupts the sensors the controller reads; "
                         "walk through_sensors=True")
    if noisy:
        corrupt = NoisySensing(noise)
    if sensing:
        measure, reconstruct = Measurement(plant_biped, fast), Reconstruction(biped, fast)
        ground = plant.ground_reaction(state, np.zeros(NJ), zero)
    period_ns = round(dt * 1e9)
    tick = 0
    wall_start = time.perf_counter()
    while len(records) < steps and state.t < max_time:
        if sensing:
            sensors = measure(state, ground)
        if leader is not None:
            # The time the ROS leader reads from the tick's stamp.
            hand_force = leader.force(tick * period_ns * 1e-9, sensors.hand_position,
                                      sensors.hand_velocity_odom())
        else:
            hand_force = zero if force is None else np.asarray(force(state.t, state), float)
        if through_sensors:
            measured = corrupt.every_tick(sensors) if noisy else sensors
            side, q, dq = reconstruct(measured)
            if noisy and noise.impact > 0.0 and side != controller.side:
                # The step starts: h_c is set from the rates with the impact noise too.
                _, _, dq_impact = reconstruct(corrupt.at_step_start(measured))
                controller.start_step(side, q, dq_impact)
            command = controller(side, q, dq, hand_force)
        else:
            command = controller(state.stance, state.q, state.dq, hand_force)
        max_condition = max(max_condition, command.condition)
        if record:
            for key, value in (("t", state.t), ("q", state.q), ("dq", state.dq),
                               ("y", command.y), ("dy", command.dy), ("force", hand_force),
                               ("joint_torques", command.joint_torques),
                               ("stance", 1.0 if state.stance == "left" else -1.0)):
                series[key].append(value)
        if record and sensing:
            series["joint_positions"].append(sensors.joint_positions)
            series["base_position"].append(sensors.base_position)
        result = plant.advance(state, command.joint_torques, hand_force)
        ground = result.ground_reaction
        tick += 1
        for event in result.impacts:
            if records:
                # This impact puts down the footprint that gives the last step its line of
                # travel.
                length, width = step_length_and_width(footprints[-2], footprints[-1],
                                                      event.result.p_stance)
                records[-1] = replace(records[-1], step_length=length, step_width=width)
                if progress:
                    _print_step(records[-1])
            duration = event.time - step_start
            hip = _hip(plant_biped, PlantState(event.time, event.stance_before,
                                               event.q_minus, event.dq_minus,
                                               event.p_stance_before))
            records.append(StepRecord(
                step=len(records), stance=event.stance_before, start=step_start,
                duration=duration, step_length=math.nan, step_width=math.nan,
                heading=float(event.q_minus[0]),
                speed=float(np.linalg.norm((hip - hip_start)[:2]) / duration),
                foot=event.result.p_stance.copy(), q_minus=event.q_minus,
                dq_minus=event.dq_minus, max_condition=max_condition,
                failure=result.failure.reason.value if result.failure else None,
                gait=controller.gait.name))
            footprints.append(event.result.p_stance.copy())
            step_start, hip_start, max_condition = event.time, hip, 0.0
        state = result.state
        if result.failure is not None:
            failure = result.failure
            break
    wall = time.perf_counter() - wall_start
    if progress and records:
        _print_step(records[-1])
    return WalkResult(records, failure, state,
                      {k: np.array(v) for k, v in series.items()} if record else {}, wall)
