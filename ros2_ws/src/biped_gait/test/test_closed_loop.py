"""The controller and the plant in closed loop, walking the shipped gait (paper III, IV)."""
import math

from biped_description.kinematics import theta
from biped_gait.closed_loop import ClosedLoop, start_state, walk
from biped_gait.hand_force import ConstantForce, TickInput
from biped_gait.walk_observers import WalkObserver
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


class CountingObserver(WalkObserver):
    """Hears everything; keeps what it heard."""

    def __init__(self):
        self.ticks, self.steps, self.ended = [], [], None

    def on_tick(self, tick, command, hand_force):
        self.ticks.append((tick.stamp, tick.state.t, tick.sensors is not None))

    def on_step(self, record):
        self.steps.append(record)

    def on_end(self, records):
        self.ended = list(records)


def test_an_observer_hears_every_tick_and_each_step_once_it_is_finished(biped, gait):
    observer = CountingObserver()
    loop = ClosedLoop(biped, gait, observers=(observer,))
    result = loop.run(3)
    assert len(observer.ticks) == loop.ticks == round(result.final.t / 1e-3)
    # Nothing read the sensors, so the loop did not measure them.
    assert not any(sensed for _, _, sensed in observer.ticks)
    assert observer.ticks[10][0] == pytest.approx(observer.ticks[10][1], abs=1e-12)
    # Each step is heard once its next footprint gives it a length; the last one is not.
    assert [r.step for r in observer.steps] == [0, 1]
    assert all(not math.isnan(r.step_length) for r in observer.steps)
    assert observer.ended == result.steps and math.isnan(result.steps[-1].step_length)


class SensedPush:
    """A push [N] along +x while the measured hand is below 1 m: a force that reads sensors."""

    needs_sensors = True

    def __init__(self):
        self.heard = 0

    def force(self, tick: TickInput):
        self.heard += 1
        return np.array([2.0 if tick.sensors.hand_position[2] < 1.0 else 0.0, 0.0, 0.0])


def test_a_hand_force_that_reads_the_sensors_is_given_them(biped, gait):
    push = SensedPush()
    sensed = ClosedLoop(biped, gait, hand_force=push).run(2)
    assert push.heard > 500 and sensed.failure is None


def test_a_constant_force_walks_as_the_same_force_given_as_a_function(biped, gait):
    constant = ClosedLoop(biped, gait, hand_force=ConstantForce((2.0, 0.0, 0.0))).run(2)
    as_function = walk(biped, gait, 2, force=lambda t, state: np.array([2.0, 0.0, 0.0]))
    assert [s.foot.tolist() for s in constant.steps] == [s.foot.tolist()
                                                         for s in as_function.steps]
    assert constant.final.t == as_function.final.t


def test_the_loop_ticks_on_its_own_from_where_it_was_left(biped, gait):
    loop = ClosedLoop(biped, gait)
    for _ in range(250):
        loop.tick()
    assert loop.ticks == 250 and loop.state.t == pytest.approx(0.25)
    assert len(loop.run(1).steps) == 1


def test_the_hand_takes_one_force_and_says_which_was_wrong(biped, gait):
    with pytest.raises(ValueError, match="a force or a leader, not both"):
        walk(biped, gait, 1, force=lambda t, state: np.zeros(3), leader=object())
    with pytest.raises(ValueError, match="ConstantForce: expected 3 finite numbers"):
        ConstantForce((1.0, float("nan"), 0.0))
    with pytest.raises(ValueError, match="ConstantForce: expected 3 finite numbers"):
        ConstantForce((1.0, 0.0))
