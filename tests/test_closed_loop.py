"""The controller and the plant in closed loop, walking the shipped gait (paper III, IV)."""
import math

from biped_description.kinematics import theta
from biped_gait.closed_loop import start_state, walk
from biped_sim.core.integrator import PlantState
import numpy as np
import pytest


@pytest.fixture(scope="module")
def unforced(biped, gait):
    return walk(biped, gait, 8, record=True)


def test_walks_twenty_steps_with_every_check_passing(biped, gait):
    result = walk(biped, gait, 20)
    assert result.failure is None, result.failure
    assert len(result.steps) == 20
    assert all(step.failure is None for step in result.steps)
    # It goes somewhere (the last step's length waits for a footprint that is not down).
    assert min(step.step_length for step in result.steps[:-1]) > 0.2
    assert np.isnan(result.steps[-1].step_length)


def test_leg_outputs_vanish_from_mid_step_to_impact(unforced, gait):
    series = unforced.series
    thetas = np.array([theta(q) for q in series["q"]])
    past_mid = (thetas - gait.theta_mid) * np.sign(gait.theta_minus - gait.theta_plus) >= 0
    assert past_mid.sum() > 500
    assert np.abs(series["y"][past_mid, :7]).max() < 1e-4


def test_each_step_starts_on_the_corrected_constraints(unforced):
    """The correction beta is set at the first tick of a step (up to one tick after the impact)."""
    stance = unforced.series["stance"]
    first_ticks = np.flatnonzero(np.diff(stance) != 0) + 1
    assert len(first_ticks) >= 7
    y, dy = unforced.series["y"][first_ticks, :7], unforced.series["dy"][first_ticks, :7]
    assert np.abs(y).max() < 1e-9 and np.abs(dy).max() < 1e-9


def in_stance_frame(steps):
    """Return each footprint's displacement from the previous one, in its heading's axes."""
    return np.array([[[math.cos(b.heading), math.sin(b.heading)],
                      [-math.sin(b.heading), math.cos(b.heading)]] @ (b.foot - a.foot)[:2]
                     for a, b in zip(steps, steps[1:])])


def test_a_hand_force_changes_stride_frequency_not_where_the_foot_lands(biped, gait, unforced):
    """
    Paper IV-A: q_l at impact is fixed by the constraints, so only timing changes.

    Where the swing foot lands relative to the stance foot, in the frame of the stance
    foot's heading, stays; the line of travel, which the heading's drift under the force
    turns, may move the step length and width measured along it by a millimetre.
    """
    pushed = walk(biped, gait, 8, force=lambda t, state: np.array([2.0, 0.0, 0.0]))
    assert pushed.failure is None, pushed.failure
    free, forced = in_stance_frame(unforced.steps[1:]), in_stance_frame(pushed.steps[1:])
    assert np.abs(forced - free).max() < 1e-4
    durations = np.array([[a.duration, b.duration] for a, b in zip(unforced.steps[2:],
                                                                   pushed.steps[2:])])
    assert np.all(np.abs(durations[:, 1] - durations[:, 0]) > 1e-3)


def test_yaw_rotation_of_the_start_rotates_the_whole_walk(biped, gait, unforced):
    """Paper IV-B: unforced, the closed loop is equivariant under yaw."""
    angle = 0.7
    start = start_state(gait)
    q = start.q.copy()
    q[0] += angle
    rotated = walk(biped, gait, 8, start=PlantState(0.0, start.stance, q, start.dq))
    turn = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    for a, b in zip(unforced.steps, rotated.steps):
        np.testing.assert_allclose(b.foot[:2], turn @ a.foot[:2], atol=1e-9)
        assert b.heading == pytest.approx(a.heading + angle, abs=1e-9)
        assert b.duration == pytest.approx(a.duration, abs=1e-9)
