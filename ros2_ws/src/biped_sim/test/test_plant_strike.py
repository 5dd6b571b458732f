"""
A whole swing of the plant, tick by tick under the demonstration PD.

The foot strike is located between control ticks to the accuracy of a reference integration.
"""
from biped_description.kinematics import swing_foot
from biped_sim.core.checks import FailureReason
from biped_sim.core.integrator import HybridPlant
from biped_sim.open_loop import initial_state, SwingPD
import numpy as np


def first_strike(biped, **plant_options):
    plant = HybridPlant(biped, **plant_options)
    state = initial_state(biped)
    torques = SwingPD(biped, state)
    while state.t < 1.0:
        result = plant.advance(state, torques(state), np.zeros(3))
        if result.impacts:
            return result
        assert result.failure is None, result.failure
        state = result.state
    raise AssertionError("no foot strike within 1 s")


def test_foot_strike_is_located_to_a_nanosecond_between_ticks(biped):
    fast = first_strike(biped)
    reference = first_strike(biped, method="reference")
    t_fast, t_reference = fast.impacts[0].time, reference.impacts[0].time
    assert abs(t_fast - t_reference) < 1e-9
    ticks = t_fast / 1e-3
    assert abs(ticks - round(ticks)) > 1e-3  # strictly between control ticks
    event = fast.impacts[0]
    chart = biped[event.stance_before]
    foot, velocity = swing_foot(chart, chart.model.createData(), event.q_minus, event.dq_minus)
    assert abs(foot[2]) < 1e-10 and velocity[2] < 0


def test_the_demonstration_strike_is_refused_for_its_impulse(biped):
    """The PD is no walking controller: its strike would need the ground to pull."""
    result = first_strike(biped)
    assert result.failure.reason is FailureReason.IMPACT_IMPULSE
    assert result.impacts[0].result.impulse[2] < 0
