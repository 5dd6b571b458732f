"""The last step's margins to the ankle-roll limit and to a stall, and the warning."""
from biped_sim.core.edge import EdgeWatch, NEAR_THETA_RATE, NEAR_TORQUE
import numpy as np
import pytest


def test_a_step_takes_its_peak_ankle_roll_and_its_slowest_theta_rate():
    watch = EdgeWatch(50.0)
    torques = np.zeros(11)
    dq = np.zeros(12)
    for roll, other_roll, pitch_rate in ((10.0, -5.0, 1.0), (-30.0, 2.0, 0.6), (5.0, 40.0, 0.8)):
        torques[0], torques[4] = roll, other_roll
        dq[1], dq[3] = pitch_rate, 0.2              # -dtheta/dt = dq2 + dq4 / 2
        watch.tick(torques, dq)
    edge = watch.step_done()
    assert edge.ankle_roll == pytest.approx(40.0 / 50.0)
    assert edge.theta_rate == pytest.approx(0.7)
    assert not edge.near and edge.warning() == ""
    # The next step starts afresh.
    torques[:] = 0.0
    dq[1], dq[3] = 1.0, 0.0
    watch.tick(torques, dq)
    assert watch.step_done().ankle_roll == 0.0


def test_a_step_near_either_edge_says_which():
    torque = EdgeWatch(50.0)
    torque.tick(np.r_[0.0, 0.0, 0.0, 0.0, -(NEAR_TORQUE + 0.05) * 50.0, np.zeros(6)],
                np.r_[0.0, 1.0, np.zeros(10)])
    edge = torque.step_done()
    assert edge.near and "ankle roll at 90% of its limit" in edge.warning()
    stall = EdgeWatch(50.0)
    stall.tick(np.zeros(11), np.r_[0.0, NEAR_THETA_RATE / 2, np.zeros(10)])
    assert "-dtheta/dt down to 0.12 rad/s" in stall.step_done().warning()


def test_a_limit_must_be_positive():
    with pytest.raises(ValueError, match="ankle_roll_limit"):
        EdgeWatch(0.0)
