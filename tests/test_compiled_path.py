"""
The compiled 1 kHz path (``biped_description.kernels``) against its numpy reference.

The two run the same operations; rounding differs only where a library sums in another order.
Per tick they agree to 1e-9 in the state over the main job's 60 steps, and every shipped
scenario and every failure mode of the plant's checks keeps its outcome, step count and
failure reason, failing within one tick.
"""
from __future__ import annotations

import dataclasses

from biped_bringup.in_process import walk_scenario
from biped_bringup.scenario import load_scenario
from biped_controller.core.law import HZDController
from biped_controller.core.reconstruction import Reconstruction
from biped_description.joints import chart_inputs
from biped_description.resources import share_path
from biped_gait.closed_loop import start_state, walk
from biped_sim.core.checks import CheckLimits
from biped_sim.core.flow import actuation
from biped_sim.core.integrator import HybridPlant
from biped_sim.core.sensors import Measurement
import numpy as np
import pytest

FORCE = np.array([3.0, -1.5, 0.5])        # N, odom axes: every term of the hand force


@pytest.fixture(scope="module")
def states(biped, gait):
    """States along a forced walk of 1.4 s: both stance sides, three impacts."""
    plant, law = HybridPlant(biped, fast=False), HZDController(biped, gait, fast=False)
    state, found = start_state(gait), []
    for k in range(1400):
        command = law(state.stance, state.q, state.dq, FORCE)
        if k % 20 == 0:
            found.append((state, command.joint_torques))
        result = plant.advance(state, command.joint_torques, FORCE)
        assert result.failure is None
        state = result.state
    assert {s.stance for s, _ in found} == {"left", "right"} and state.steps == 3
    return found


def _close(a, b):
    """Equal to rounding: the hand force's J^T F may be summed in another order."""
    np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13 * max(1.0, np.abs(b).max()))


def test_the_compiled_tick_agrees_with_the_reference_to_rounding(biped, states):
    fast, reference = HybridPlant(biped), HybridPlant(biped, fast=False)
    for state, torques in states:
        side, x = state.stance, state.x
        for force in (FORCE, np.zeros(3)):     # with and without the hand's Jacobian
            ends = [plant._tick(side, x, torques, force, plant.dt)
                    for plant in (fast, reference)]
            (x_fast, end_fast), (x_reference, end_reference) = ends
            _close(x_fast, x_reference)
            _close(end_fast.ground_reaction, end_reference.ground_reaction)
            _close(end_fast.swing_height, end_reference.swing_height)
            _close(end_fast.hip_height, end_reference.hip_height)
        u = chart_inputs(side, torques)
        for duration in (0.0, 3.7e-4):
            _close(fast._flow(side, x, u, actuation(u), FORCE, duration),
                   reference._flow(side, x, u, actuation(u), FORCE, duration))
        _close(fast._height(side, x), reference._height(side, x))


def test_the_compiled_law_agrees_with_the_reference_term_by_term(biped, gait, states):
    fast, reference = HZDController(biped, gait), HZDController(biped, gait, fast=False)
    names = ("y", "dy", "drift", "bias", "hand_force_map", "torso", "jm", "v_legs",
             "arm_damping", "arm_stiffness")
    for state, _ in states:
        ours, theirs = (law.prepare(state.stance, state.q, state.dq) for law in (fast, reference))
        assert (ours.theta, ours.s) == (theirs.theta, theirs.s)
        for name in names:
            a, b = getattr(ours, name), getattr(theirs, name)
            # D^-1 by Cholesky of the mass matrix instead of Pinocchio's computeMinverse; the
            # outputs are differences of terms of order one, so 1e-11 is absolute too.
            np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-11 * max(1.0, np.abs(b).max()),
                                       err_msg=name)
        assert ours.condition == pytest.approx(theirs.condition, rel=1e-9)
        for force in (FORCE, np.zeros(3), np.array([0.0, 80.0, 0.0])):
            a, b = fast.finish(ours, force), reference.finish(theirs, force)
            np.testing.assert_allclose(a.u, b.u, rtol=1e-10, atol=1e-10)
            np.testing.assert_allclose(a.joint_torques, b.joint_torques, rtol=1e-10, atol=1e-10)
            assert a.saturated == b.saturated
    assert any(fast.finish(ours, np.array([0.0, 80.0, 0.0])).saturated for ours in
               [fast.prepare(s.stance, s.q, s.dq) for s, _ in states])


def test_the_compiled_sensors_and_reconstruction_agree_with_the_reference(biped, states):
    plant = HybridPlant(biped)
    measures = Measurement(biped), Measurement(biped, fast=False)
    reconstructions = Reconstruction(biped), Reconstruction(biped, fast=False)
    for state, torques in states:
        ground = plant.ground_reaction(state, torques, FORCE)
        fast, reference = (measure(state, ground) for measure in measures)
        for name in reference.__dataclass_fields__:
            _close(getattr(fast, name), getattr(reference, name))
        (side, q, dq), (side_reference, q_reference, dq_reference) = (
            reconstruct(reference) for reconstruct in reconstructions)
        assert side == side_reference == state.stance
        _close(q, q_reference)
        _close(dq, dq_reference)
        _close(q, state.q)                  # and the chart state is what was measured
        np.testing.assert_allclose(dq, state.dq, atol=1e-10)


def test_bad_input_is_named_on_the_compiled_path_as_on_the_reference(biped, gait):
    law, plant = HZDController(biped, gait), HybridPlant(biped)
    state = start_state(gait)
    dq = state.dq.copy()
    dq[4] = np.nan
    with pytest.raises(ValueError, match=r"dq: not finite at index \[4\]"):
        law.prepare(state.stance, state.q, dq)
    with pytest.raises(ValueError, match=r"q: expected shape \(12,\)"):
        law.prepare(state.stance, state.q[:11], state.dq)
    with pytest.raises(ValueError, match="side"):
        law.prepare("middle", state.q, state.dq)
    prepared = law.prepare(state.stance, state.q, state.dq)
    with pytest.raises(ValueError, match=r"force: expected shape \(3,\)"):
        law.finish(prepared, [1.0, 2.0])
    with pytest.raises(ValueError, match=r"force: not finite at index \[1\]"):
        law.finish(prepared, [1.0, np.inf, 0.0])
    with pytest.raises(ValueError, match=r"hand_force: not finite"):
        plant.advance(state, np.zeros(11), [np.nan, 0.0, 0.0])
    sensors = Measurement(biped)(state, plant.ground_reaction(state, np.zeros(11), np.zeros(3)))
    sensors.joint_velocities[2] = np.inf
    with pytest.raises(ValueError, match=r"joint_velocities: not finite at index \[2\]"):
        Reconstruction(biped)(sensors)


@pytest.fixture(scope="module")
def steering(biped):
    scenario = load_scenario()
    return [walk_scenario(scenario, biped, fast=fast)[0] for fast in (True, False)]


@pytest.mark.slow
def test_on_the_main_job_the_two_paths_agree_per_tick_to_1e_9(steering):
    fast, reference = steering
    assert fast.failure is None and reference.failure is None
    assert len(fast.steps) == len(reference.steps) >= 60
    assert fast.series["t"].shape == reference.series["t"].shape
    for key in ("q", "dq"):
        assert np.abs(fast.series[key] - reference.series[key]).max() < 1e-9, key
    np.testing.assert_array_equal(fast.series["stance"], reference.series["stance"])


@pytest.mark.slow
@pytest.mark.parametrize("name", ["straight", "slow_leader", "sharp_turn"])
def test_every_shipped_scenario_keeps_its_outcome_on_the_compiled_path(biped, name):
    scenario = load_scenario(share_path("biped_bringup", f"config/scenarios/{name}.yaml"))
    fast, reference = (walk_scenario(scenario, biped, record=False, fast=fast)[0]
                       for fast in (True, False))
    assert len(fast.steps) == len(reference.steps)
    if reference.failure is None:
        assert fast.failure is None
        return
    assert fast.failure is not None and fast.failure.reason == reference.failure.reason
    assert abs(fast.failure.time - reference.failure.time) <= 1.0 / scenario.control_rate


def _limits(biped, **changes):
    return dataclasses.replace(CheckLimits.from_params(biped.params), **changes)


FAILURES = {    # name -> (what makes the walk fail, the reason expected)
    "a slippery floor at once": (lambda b: {"limits": _limits(b, friction_coefficient=0.12)},
                                 "friction_cone"),
    "a slippery floor at the first strike": (
        lambda b: {"limits": _limits(b, friction_coefficient=0.4)}, "impact_impulse"),
    "a hip held higher than it walks": (lambda b: {"limits": _limits(b, min_hip_height=0.79)},
                                        "fall"),
    "steps that may not last": (lambda b: {"limits": _limits(b, max_step_duration=0.3)},
                                "theta_stalled"),
    "weak motors": (lambda b: {"limits": _limits(b, torque=tuple(
        0.4 * np.asarray(CheckLimits.from_params(b.params).torque)))}, "torque_limit"),
    "a sideways push after 1 s": (lambda b: {"force": lambda t, _s: np.array(
        [0.0, 8.0, 0.0]) * (t > 1.0)}, "torque_limit"),
}


@pytest.mark.parametrize("name", FAILURES)
def test_every_failure_mode_keeps_its_reason_steps_and_time_on_the_compiled_path(
        biped, gait, name):
    make, reason = FAILURES[name]
    fast, reference = (walk(biped, gait, 8, fast=fast, **make(biped)) for fast in (True, False))
    assert reference.failure is not None and reference.failure.reason.value == reason
    assert fast.failure is not None and fast.failure.reason == reference.failure.reason
    assert len(fast.steps) == len(reference.steps)
    assert abs(fast.failure.time - reference.failure.time) <= 1e-3      # one tick
