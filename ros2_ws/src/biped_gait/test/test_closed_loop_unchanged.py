"""
The assembled closed loop walks exactly as the flagged ``walk`` it replaced did.

``flagged_walk`` below is that function as it stood before ``ClosedLoop`` (one loop, its mode
switched by flags), kept here only as the oracle. Each configuration walks a few steps both
ways; the step records, the failure, the final state, the series and the per-step print must
agree to the bit (same dtype, shape and bytes), on the compiled and the numpy paths, from the
plant's state or through the sensors, with a force function, a path leader, noise, a model
error, a gait library and a failure. A step's measures (speed, length, width) are taken
from the one module that defines them (``biped_record.step_measures``) on both sides.
"""
from __future__ import annotations

from dataclasses import dataclass, fields, replace
import math
import sys
import time
from typing import Callable

from biped_controller.core.law import Gains
from biped_controller.core.reconstruction import Reconstruction
from biped_controller.core.schedule import controller_for, GaitLibrary
from biped_controller.gait_file import load_gait
from biped_description.joints import NJ
from biped_description.kinematics import update_frames
from biped_gait.closed_loop import walk, WalkResult
from biped_gait.gaits import FIRST_WALK, gait_path
from biped_gait.robustness import mass_error_biped, NoisySensing, VelocityNoise
from biped_gait.step_records import StepRecord
from biped_record.step_measures import average_speed, step_length_and_width
from biped_sim.core.checks import CheckLimits
from biped_sim.core.integrator import HybridPlant, PlantState
from biped_sim.core.sensors import Measurement
from leader_node.core.impedance import LeaderImpedance
from leader_node.core.leader import Leader
import numpy as np
import pytest


def _old_start_state(gait):
    if isinstance(gait, GaitLibrary):
        gait = gait.start_gait
    if gait.start is None:
        raise ValueError(f"gait {gait.name!r} has no start state")
    return PlantState(0.0, gait.start["stance"], gait.start["q"], gait.start["dq"])


def _old_hip(biped, state):
    chart = biped[state.stance]
    data = chart.model.createData()
    update_frames(chart, data, state.q)
    return state.p_stance + data.oMf[chart.frame["base_link"]].translation


def _old_print_step(r):
    geometry = (f"L = {r.step_length:.3f} m  W = {r.step_width:.3f} m" if not
                math.isnan(r.step_length) else "L, W: no next footprint")
    print(f"  step {r.step:3d}  {r.stance:5s}  T = {r.duration:.3f} s  {geometry}  "
          f"heading = {r.heading:+.4f} rad  v = {r.speed:.3f} m/s", file=sys.stderr)


def flagged_walk(biped, gait, steps, *, dt=1e-3, force=None, leader=None,
                 through_sensors=False, start=None, gains=Gains(), record=False,
                 progress=False, max_time=None, limits=None, fast=True, plant_biped=None,
                 noise=None):
    """Walk as ``closed_loop.walk`` did before ``ClosedLoop`` (main at bad4ba5)."""
    plant_biped = biped if plant_biped is None else plant_biped
    plant = HybridPlant(plant_biped, dt=dt, limits=limits, fast=fast)
    controller = controller_for(biped, gait, gains, fast=fast)
    state = start if start is not None else _old_start_state(gait)
    max_time = max_time if max_time is not None else 3.0 * steps + 1.0
    records, failure = [], None
    series = {k: [] for k in ("t", "q", "dq", "y", "dy", "force", "joint_torques", "stance",
                              "joint_positions", "base_position")}
    step_start, hip_start, max_condition = state.t, _old_hip(plant_biped, state), 0.0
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
            hand_force = leader.force(tick * period_ns * 1e-9, sensors.hand_position,
                                      sensors.hand_velocity_odom())
        else:
            hand_force = zero if force is None else np.asarray(force(state.t, state), float)
        if through_sensors:
            measured = corrupt.every_tick(sensors) if noisy else sensors
            side, q, dq = reconstruct(measured)
            if noisy and noise.impact > 0.0 and side != controller.side:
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
                length, width = step_length_and_width(footprints[-2], footprints[-1],
                                                      event.result.p_stance)
                records[-1] = replace(records[-1], step_length=length, step_width=width)
                if progress:
                    _old_print_step(records[-1])
            duration = event.time - step_start
            hip = _old_hip(plant_biped, PlantState(event.time, event.stance_before,
                                                   event.q_minus, event.dq_minus,
                                                   event.p_stance_before))
            records.append(StepRecord(
                step=len(records), stance=event.stance_before, start=step_start,
                duration=duration, step_length=math.nan, step_width=math.nan,
                heading=float(event.q_minus[0]),
                speed=average_speed(hip_start, hip, step_start, event.time),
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
        _old_print_step(records[-1])
    return WalkResult(records, failure, state,
                      {k: np.array(v) for k, v in series.items()} if record else {}, wall)


def path_leader():
    """Return a fresh leader at the gait's speed along +x (it anchors at its first reply)."""
    return Leader([[0.0, 0.0], [5.0, 0.0]], [[0.0, 0.577]], LeaderImpedance(10.0, 2.0))


def pull_forward(_t, _state):
    return np.array([3.0, 0.0, 0.0])       # N: the hip speeds up, the library's law moves up


def swaying(t, state):
    """Return a force [N] of both the time and the state: either one reaching it matters."""
    return np.array([1.5 * math.sin(3.0 * t), 0.4 * state.dq[0], 0.0])


def push_back_later(t, _state):
    return np.array([-40.0 * max(t - 0.6, 0.0), 0.0, 0.0])     # N, growing: theta stalls


@dataclass(frozen=True)
class Configuration:
    """
    A walk to compare: its steps and options, and what it must reach lest it bypass its mode.

    options(biped, gait) gives the walk's keyword arguments afresh for each walk (a leader
    keeps where it anchored); on_library: walk the two-gait library instead of the gait;
    reached(old) is checked on the flagged walk.
    """

    steps: int
    options: Callable = lambda biped, gait: {}
    on_library: bool = False
    reached: Callable = lambda old: True


CONFIGURATIONS = {
    "compiled, from the plant's state, unforced": Configuration(3),
    "numpy path, through the sensors, a path leader": Configuration(
        2, lambda biped, gait: {"fast": False, "through_sensors": True,
                                "leader": path_leader()},
        reached=lambda old: len(old.series["joint_positions"]) == len(old.series["t"])),
    "through the sensors, a force of time and state, other gains and rate": Configuration(
        3, lambda biped, gait: {"through_sensors": True, "force": swaying,
                                "gains": Gains(eps_l=0.01), "dt": 1 / 800}),
    "a path leader, the controller on the plant's state": Configuration(
        3, lambda biped, gait: {"leader": path_leader()}),
    "a path leader through noisy sensors on a heavier robot, until max_time": Configuration(
        10 ** 9, lambda biped, gait: {
            "leader": path_leader(), "through_sensors": True,
            "noise": VelocityNoise(joint=0.0005, impact=0.002, seed=3),
            "plant_biped": mass_error_biped(biped, 0.1, seed=0), "max_time": 1.3},
        reached=lambda old: old.final.t < 1.31),
    "zero noise through the sensors": Configuration(
        2, lambda biped, gait: {"through_sensors": True,
                                "noise": VelocityNoise(0.0, 0.0, seed=9)}),
    "a gait library pulled up it": Configuration(
        4, lambda biped, gait: {"force": pull_forward}, on_library=True,
        reached=lambda old: old.steps[-1].gait != FIRST_WALK),
    "a yawed start, stopped mid-step by max_time": Configuration(
        3, lambda biped, gait: {"start": yawed_start(gait, 0.3), "max_time": 1.2},
        reached=lambda old: old.final.t < 1.21 and len(old.series["joint_positions"]) == 0),
    "a failure at an impact (friction 0.3)": Configuration(
        4, lambda biped, gait: {"limits": replace(CheckLimits.from_params(biped.params),
                                                  friction_coefficient=0.3)},
        reached=lambda old: old.failure.reason.value == old.steps[-1].failure
        == "impact_impulse"),
    "a failure between impacts": Configuration(
        4, lambda biped, gait: {"force": push_back_later},
        reached=lambda old: old.failure is not None and old.steps[-1].failure is None),
}


def yawed_start(gait, angle):
    start = _old_start_state(gait)
    q = start.q.copy()
    q[0] += angle
    return PlantState(0.0, start.stance, q, start.dq)


@pytest.fixture(scope="module")
def library(gait):
    return GaitLibrary("pair", (load_gait(gait_path(FIRST_WALK)), gait), start=0)


def same_bits(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def assert_same_walk(new: WalkResult, old: WalkResult):
    assert len(new.steps) == len(old.steps)
    for n, o in zip(new.steps, old.steps):
        for f in fields(StepRecord):
            a, b = getattr(n, f.name), getattr(o, f.name)
            if isinstance(b, (float, np.ndarray)):
                assert same_bits(a, b), f"step {o.step}: {f.name} {a} != {b}"
            else:
                assert a == b, f"step {o.step}: {f.name} {a!r} != {b!r}"
    if old.failure is None:
        assert new.failure is None
    else:
        assert (new.failure.reason, new.failure.message) == (old.failure.reason,
                                                             old.failure.message)
        assert same_bits(new.failure.time, old.failure.time)
    for f in fields(PlantState):
        a, b = getattr(new.final, f.name), getattr(old.final, f.name)
        assert same_bits(a, b) if isinstance(b, (float, np.ndarray)) else a == b, f.name
    assert new.series.keys() == old.series.keys()
    for key, value in old.series.items():
        assert np.array_equal(new.series[key], value), key
        assert same_bits(new.series[key], value), f"{key}: dtype, shape or -0.0 differ"


@pytest.mark.parametrize("name", CONFIGURATIONS)
def test_the_walk_is_the_flagged_walk_to_the_bit(name, biped, gait, library, capsys):
    configuration = CONFIGURATIONS[name]
    walked = library if configuration.on_library else gait
    results, printed = [], []
    for walker in (walk, flagged_walk):
        results.append(walker(biped, walked, configuration.steps, record=True, progress=True,
                              **configuration.options(biped, gait)))
        printed.append(capsys.readouterr().err)
    new, old = results
    assert len(old.steps) >= 1 and len(old.series["t"]) > 100, "the configuration walks"
    assert configuration.reached(old), "the configuration reaches its mode"
    assert_same_walk(new, old)
    assert printed[0] == printed[1]
    # Unrecorded and silent, the same walk.
    quiet = walk(biped, walked, configuration.steps, **configuration.options(biped, gait))
    assert quiet.series == {} and capsys.readouterr().err == ""
    assert_same_walk(quiet, replace(old, series={}))
