"""
The commanded leader.

A unicycle within its limits, smooth, robust to bad and stopped commands.
"""
import math

from leader_node.core.commanded import CommandedLeader, CommandLimits
from leader_node.core.impedance import LeaderImpedance
import numpy as np
import pytest

DT = 1e-3
LIMITS = CommandLimits(max_speed=1.0, max_turn_rate=0.6, max_acceleration=0.5,
                       max_angular_acceleration=1.0, hold=1.0, fallback_speed=0.5)


def leader(limits=LIMITS):
    return CommandedLeader(limits, LeaderImpedance(10.0, 2.0))


def drive(lead, start, seconds, command=None, hand=(0.0, 0.0, 0.9)):
    """Sample every tick from ``start`` for ``seconds``, commanding each tick."""
    samples = []
    for k in range(round(seconds / DT)):
        t = start + k * DT
        if command is not None:
            lead.command(t, *command)
        samples.append((t, lead.intended(t, np.array(hand))))
    return samples


def test_it_starts_at_the_hand_walking_straight_at_the_fallback_speed():
    lead = leader()
    samples = drive(lead, 0.0, 0.5)
    first = samples[0][1]
    np.testing.assert_array_equal(first.position, [0.0, 0.0, 0.9])
    t, last = samples[-1]
    np.testing.assert_allclose(last.position, [0.5 * t, 0.0, 0.9], atol=1e-12)
    np.testing.assert_allclose(last.velocity, [0.5, 0.0, 0.0], atol=1e-12)


def test_a_constant_command_walks_a_circle_of_radius_v_over_w():
    lead = leader()
    drive(lead, 0.0, 3.0, (0.5, 0.4))            # settle speed and turn rate
    samples = drive(lead, 3.0, 6.0, (0.5, 0.4))
    assert lead.speed == pytest.approx(0.5) and lead.turn_rate == pytest.approx(0.4)
    points = np.array([s.position[:2] for _, s in samples])
    radius = 0.5 / 0.4
    heading = samples[0][1].heading
    center = points[0] + radius * np.array([-math.sin(heading), math.cos(heading)])
    distances = np.linalg.norm(points - center, axis=1)
    np.testing.assert_allclose(distances, radius, rtol=1e-6)
    # The heading turns at w: 0.4 rad/s over the 6 s.
    assert samples[-1][1].heading - heading == pytest.approx(0.4 * (6.0 - DT), rel=1e-9)


def test_commands_are_clipped_and_followed_at_the_acceleration_limits():
    lead = leader()
    samples = drive(lead, 0.0, 4.0, (5.0, -3.0))
    speeds = np.array([np.linalg.norm(s.velocity) for _, s in samples])
    assert speeds.max() == pytest.approx(1.0)             # max_speed
    assert np.abs(np.diff(speeds)).max() <= 0.5 * DT * (1 + 1e-9)
    assert lead.turn_rate == pytest.approx(-0.6)          # max_turn_rate
    headings = np.unwrap([s.heading for _, s in samples])
    rates = np.diff(headings) / DT
    assert np.abs(np.diff(rates)).max() <= 1.0 * DT * (1 + 1e-6)
    # p_L's velocity is continuous: the hand is never jerked.
    velocities = np.array([s.velocity for _, s in samples])
    assert np.linalg.norm(np.diff(velocities, axis=0), axis=1).max() < 2e-3


@pytest.mark.parametrize("bad", [(float("nan"), 0.0), (0.3, float("inf")), (11.0, 0.0),
                                 (0.3, -10.5)])
def test_a_bad_command_is_refused_and_the_last_good_one_stays(bad):
    lead = leader()
    assert lead.command(0.0, 0.8, 0.1)
    assert not lead.command(0.001, *bad)
    assert lead.refused == 1 and lead.commanded == (0.8, 0.1)


def test_after_the_commands_stop_it_holds_then_ramps_to_the_fallback_straight_ahead():
    lead = leader()
    drive(lead, 0.0, 3.0, (1.0, 0.3))
    assert not lead.stale(3.0)
    held = drive(lead, 3.0, 1.0)                          # within hold: still (1.0, 0.3)
    assert lead.speed == pytest.approx(1.0) and lead.turn_rate == pytest.approx(0.3)
    assert not lead.stale(held[-1][0])
    drive(lead, 4.0, 0.3)
    assert lead.stale(4.3) and lead.target(4.3) == (0.5, 0.0)
    drive(lead, 4.3, 3.0)                                 # 0.5 m/s at 0.5 m/s^2: 1 s
    assert lead.speed == pytest.approx(0.5) and lead.turn_rate == pytest.approx(0.0)


def test_limits_are_checked():
    with pytest.raises(ValueError, match="fallback_speed"):
        CommandLimits(max_speed=0.4, fallback_speed=0.5)
    with pytest.raises(ValueError, match="hold"):
        CommandLimits(hold=0.0)
    with pytest.raises(ValueError, match="max_turn_rate"):
        CommandLimits(max_turn_rate=float("nan"))
