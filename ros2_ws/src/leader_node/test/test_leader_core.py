"""The leader's intended trajectory and impedance."""
from leader_node.core.impedance import LeaderImpedance
from leader_node.core.leader import Leader
from leader_node.core.trajectory import IntendedTrajectory, TrajectoryError
import numpy as np
import pytest

WAYPOINTS = [[0, 0], [2, 0], [3, 1], [4, 3]]
PROFILE = [[0, 0.6], [2, 0.9], [4, 0.6]]


def test_velocity_and_acceleration_are_the_derivatives_and_continuous():
    trajectory = IntendedTrajectory(WAYPOINTS, PROFILE, 1.0)
    h = 1e-5
    times = np.linspace(0, 12, 241)
    samples = [trajectory(t) for t in times]
    for t, sample in zip(times, samples):
        ahead, behind = trajectory(t + h), trajectory(t - h)
        np.testing.assert_allclose((ahead.position - behind.position) / (2 * h),
                                   sample.velocity, atol=1e-6)
        np.testing.assert_allclose((ahead.velocity - behind.velocity) / (2 * h),
                                   sample.acceleration, atol=1e-5)
        assert sample.position[2] == 1.0
    # Speed along the path follows the profile, then holds its last value.
    assert np.linalg.norm(trajectory(2.0).velocity) == pytest.approx(0.9, abs=1e-9)
    assert np.linalg.norm(trajectory(9.0).velocity) == pytest.approx(0.6, abs=1e-9)
    # No jumps: neighbouring samples 50 ms apart differ little in acceleration.
    accelerations = np.array([s.acceleration for s in samples])
    assert np.abs(np.diff(accelerations, axis=0)).max() < 0.1
    # Past the path's end it goes straight on.
    end = trajectory(30.0)
    assert end.acceleration == pytest.approx(np.zeros(3))


def test_the_trajectory_equals_its_scipy_evaluation_to_rounding():
    trajectory = IntendedTrajectory(WAYPOINTS, PROFILE, 1.0)
    # Before the start, across every knot, at the profile's end and far past the path's end.
    times = np.r_[-0.5, np.linspace(0.0, 14.0, 2801), PROFILE[-1][0] + 1.0, 40.0]
    for t in times:
        fast, scipy = trajectory(t), trajectory.reference(t)
        for name in ("position", "velocity", "acceleration"):
            np.testing.assert_allclose(getattr(fast, name), getattr(scipy, name), rtol=0,
                                       atol=1e-13, err_msg=f"{name} at t = {t}")
        assert fast.heading == pytest.approx(scipy.heading, abs=1e-14)


def test_distance_along_the_path_is_the_integral_of_the_speed():
    trajectory = IntendedTrajectory([[0, 0], [10, 0]], [[0, 0.5], [4, 1.0]], 0.0)
    # Straight path: x(t) is the distance travelled.
    t = np.linspace(0, 4, 4001)
    speeds = np.array([np.linalg.norm(trajectory(s).velocity) for s in t])
    distance = np.sum(0.5 * (speeds[1:] + speeds[:-1]) * np.diff(t))
    assert trajectory(4.0).position[0] == pytest.approx(distance, abs=1e-6)


def test_the_leader_starts_at_the_hand_and_pulls_it_along_the_path():
    leader = Leader([[5, 5], [15, 5]], [[0, 1.0]], LeaderImpedance(10.0, 2.0))
    hand = np.array([0.4, -0.1, 1.1])
    assert np.allclose(leader.force(0.0, hand, np.array([1.0, 0, 0])), 0.0)
    force = leader.force(1.0, hand, np.zeros(3))
    np.testing.assert_allclose(force, [10.0 * 1.0 + 2.0 * 1.0, 0.0, 0.0], atol=1e-6)


@pytest.mark.parametrize("waypoints, profile, message", [
    ([[0, 0]], [[0, 1]], "at least two"),
    ([[0, 0], [0, 0]], [[0, 1]], "coincide"),
    ([[0, 0], [1, 0]], [[0, 1], [0, 2]], "increase"),
    ([[0, 0], [1, 0]], [[1, 1]], "first time must be 0"),
    ([[0, 0], [1, 0]], [[0, -1]], "negative"),
    ([[0, 0], [1, np.nan]], [[0, 1]], "not finite"),
])
def test_bad_trajectories_are_refused(waypoints, profile, message):
    with pytest.raises(TrajectoryError, match=message):
        IntendedTrajectory(waypoints, profile, 1.0)


def test_impedance_parameters_are_checked():
    with pytest.raises(ValueError, match="stiffness"):
        LeaderImpedance(-1.0, 2.0)
