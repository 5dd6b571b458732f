"""
The forced hybrid zero dynamics (paper 19, 27) against the full closed loop (3), (12)-(16).

The FHZD is only useful if it *is* the full model on the zero dynamics: same accelerations
at every lifted state, same step, same multipliers. Every check here compares with the
full model (the law plus Pinocchio's ABA, or ``FullModel.step``), or with a conservation
law the reduced equations must honour.
"""
from biped_controller.core.bezier import Cubic
from biped_controller.core.law import HZDController
from biped_gait import fhzd, poincare
from biped_gait.step_map import FullModel
from biped_sim.core.flow import acceleration
import numpy as np
import pinocchio as pin
import pytest


@pytest.fixture(scope="module")
def full(biped, gait):
    return FullModel(biped, gait)


@pytest.fixture(scope="module")
def reduced(biped, gait):
    return fhzd.Reduced(biped, gait)


@pytest.fixture(scope="module")
def start(gait):
    return np.r_[gait.start["q"], gait.start["dq"]]


@pytest.fixture(scope="module")
def right_start(full, start):
    """Return a right-stance post-impact state off the cycle, where a forced full step lands."""
    return full.step("left", start, np.array([1.0, 0.5, 0.0]))


def test_the_stacked_outputs_are_the_controllers_polynomials(biped, gait, start,
                                                             right_start):
    dynamics = fhzd.ForcedZeroDynamics(biped, gait)
    for side, x in (("left", start), ("right", right_start.x)):
        dynamics.start_step(side, x)
        leg, arm = Cubic(gait.leg_alpha(side)), Cubic(gait.arm_alpha(side))
        ds = 1.0 / (gait.theta_minus - gait.theta_plus)
        for th in np.linspace(gait.theta_plus + 0.05, gait.theta_minus - 0.05, 9):
            h_d, h_d_s, h_d_ss = leg(gait.phase(th))
            h_c, h_c_1, h_c_2 = dynamics.correction(th)
            h_m, h_m_s, h_m_ss = arm(gait.phase(th))
            expected = np.column_stack([
                np.r_[h_d + h_c, h_m], np.r_[h_d_s * ds + h_c_1, h_m_s * ds],
                np.r_[h_d_ss * ds * ds + h_c_2, h_m_ss * ds * ds]])
            np.testing.assert_allclose(dynamics._outputs[side](th), expected, rtol=0,
                                       atol=1e-12)


def test_the_lift_of_a_post_impact_state_is_that_state(biped, gait, start, right_start):
    dynamics = fhzd.ForcedZeroDynamics(biped, gait)
    for side, x in (("left", start), ("right", right_start.x)):
        z = dynamics.start_step(side, x)
        q, dq = dynamics.lift(z)
        np.testing.assert_allclose(q, x[:12], rtol=0, atol=1e-14)
        np.testing.assert_allclose(dq, x[12:], rtol=0, atol=1e-13)
        np.testing.assert_allclose(fhzd.reduce(np.r_[q, dq]), z, rtol=0, atol=1e-14)


@pytest.mark.parametrize("force", [(0.0, 0.0, 0.0), (1.0, 0.5, 0.0), (0.0, 1.0, 0.0),
                                   (3.0, -2.0, 1.0)])
@pytest.mark.parametrize("side", ["left", "right"])
def test_reduced_accelerations_are_the_full_closed_loops(biped, gait, start, right_start,
                                                         side, force):
    """At lifted states through a step: A z'' + b equals the law's torques through ABA."""
    force = np.array(force)
    x = start if side == "left" else right_start.x
    dynamics = fhzd.ForcedZeroDynamics(biped, gait)
    reduced = dynamics.step(side, x, force)
    controller = HZDController(biped, gait, condition_every=0)
    controller.start_step(side, x[:12], x[12:])
    chart, data = biped[side], biped[side].model.createData()
    worst = 0.0
    for z in reduced.z[::2]:
        q, dq = dynamics.lift(z)
        u = controller(side, q, dq, force).u
        full = acceleration(chart, data, q, dq, u, force)
        worst = max(worst, np.max(np.abs(dynamics.full_acceleration(z, force) - full)))
    assert worst < 1e-8


@pytest.mark.parametrize("force", [(0.0, 0.0, 0.0), (1.0, 0.5, 0.0)])
def test_the_lifted_trajectory_keeps_the_leg_outputs_at_zero(biped, gait, start, force):
    force = np.array(force)
    dynamics = fhzd.ForcedZeroDynamics(biped, gait)
    reduced = dynamics.step("left", start, force)
    controller = HZDController(biped, gait, condition_every=0)
    controller.start_step("left", start[:12], start[12:])
    for z in np.vstack([reduced.z, reduced.z_minus]):
        command = controller("left", *dynamics.lift(z), force)
        assert np.max(np.abs(command.y[:7])) < 1e-9
        assert np.max(np.abs(command.dy[:7])) < 1e-9
    # ... and the step ends on the guard: the lifted swing foot is on the ground.
    assert dynamics.swing_height(reduced.z_minus) == pytest.approx(0.0, abs=1e-12)


def test_unforced_the_vertical_angular_momentum_about_the_pivot_is_conserved(biped, gait,
                                                                             start):
    """
    Along an unforced step, q1's generalized momentum (D dq)[0] is constant.

    No actuator and no gravity moment act about the vertical through the stance pivot.
    """
    dynamics = fhzd.ForcedZeroDynamics(biped, gait)
    reduced = dynamics.step("left", start)
    model, data = biped["left"].model, biped["left"].model.createData()
    momenta = []
    for z in np.vstack([reduced.z, reduced.z_minus]):
        q, dq = dynamics.lift(z)
        momenta.append((pin.crba(model, data, q) @ dq)[0])
    assert np.ptp(momenta) < 1e-8
    assert abs(momenta[0]) > 1e-2        # not trivially zero


def test_a_hand_force_changes_the_vertical_angular_momentum_by_its_moment(biped, gait,
                                                                          start):
    """d/dt (D dq)[0] = (p_E x F)_z: checked on the step's own acceleration field."""
    force = np.array([0.0, 1.0, 0.0])
    dynamics = fhzd.ForcedZeroDynamics(biped, gait)
    reduced = dynamics.step("left", start, force)
    chart = biped["left"]
    model, data = chart.model, chart.model.createData()
    for z in reduced.z[1:-1:3]:
        q, dq = dynamics.lift(z)
        ddq = dynamics.full_acceleration(z, force)
        # d/dt (D dq) = D ddq + dD/dt dq; dD/dt from the Coriolis matrix (D' = C + C^T).
        coriolis = pin.computeCoriolisMatrix(model, data, q, dq)
        rate = (pin.crba(model, data, q) @ ddq + (coriolis + coriolis.T) @ dq)[0]
        pin.framesForwardKinematics(model, data, q)
        hand = data.oMf[chart.frame["hand"]].translation
        assert rate == pytest.approx(np.cross(hand, force)[2], abs=1e-9)


@pytest.mark.parametrize("case", ["start, unforced", "start, F = (1, 0.5, 0) N",
                                  "right stance off the cycle, F = (0, 1, 0) N"])
def test_the_fhzd_step_is_the_full_models_step(full, reduced, start, right_start, case):
    side, x, force = {
        "start, unforced": ("left", start, np.zeros(3)),
        "start, F = (1, 0.5, 0) N": ("left", start, np.array([1.0, 0.5, 0.0])),
        "right stance off the cycle, F = (0, 1, 0) N":
            ("right", right_start.x, np.array([0.0, 1.0, 0.0])),
    }[case]
    theirs, ours = full.step(side, x, force), reduced.step(side, x, force)
    assert ours.side == theirs.side
    np.testing.assert_allclose(ours.x, theirs.x, rtol=0, atol=1e-6)
    assert ours.duration == pytest.approx(theirs.duration, abs=1e-6)
    np.testing.assert_allclose(ours.displacement, theirs.displacement, rtol=0, atol=1e-6)


def test_the_fhzd_step_map_is_yaw_equivariant_and_forces_break_it(reduced, start):
    turned = start.copy()
    turned[0] += 0.5
    image, turned_image = reduced(start), reduced(turned)
    np.testing.assert_allclose(turned_image[1:], image[1:], rtol=0, atol=1e-9)
    assert turned_image[0] - image[0] == pytest.approx(-0.5, abs=1e-9)
    # J_E depends on q1, so a hand force makes the step depend on the heading (paper IV-B).
    force = np.array([5.0, 0.0, 0.0])
    pushed = reduced(start, force)
    turned_pushed = reduced(turned, force)
    assert np.max(np.abs(turned_pushed[1:] - pushed[1:])) > 1e-4


def test_the_stride_map_is_two_steps(reduced, start):
    first = reduced.step("left", start)
    second = reduced.step(first.side, first.x)
    np.testing.assert_array_equal(reduced.stride(start), second.x)
    assert first.side == "right" and second.side == "left"


def test_no_strike_in_time_is_an_error(full, reduced, start):
    for step_map in (full, reduced):
        with pytest.raises(ValueError, match="no foot strike"):
            step_map.step("left", start, t_max=0.1)


def test_fhzd_multipliers_at_the_shipped_fixed_point(gait, reduced, start):
    """
    Newton on the FHZD step map finds the fixed point; its multipliers are the recorded ones.

    Newton (poincare.fixed_point) starts from the shipped start state; the multipliers of its
    Jacobian are -1 (yaw-neutral), then those the gait file records (full-model Jacobian
    comparison in the slow test below).
    """
    x, residual, jac = poincare.fixed_point(reduced, start)
    assert residual < 1e-9
    values = poincare.multipliers(jac)
    assert values[0] == pytest.approx(-1.0, abs=1e-6)
    recorded = [abs(complex(*v)) for v in gait.measured["step_multipliers"]]
    np.testing.assert_allclose(np.abs(values[1:4]), recorded[:3], atol=1e-5)
    assert np.all(np.abs(values[1:]) < 0.76)


@pytest.mark.slow
def test_fhzd_and_full_model_step_jacobians_agree_at_the_fixed_point(full, reduced, start):
    x, _, jac = poincare.fixed_point(reduced, start)
    full_jac = poincare.jacobian(full, x)
    np.testing.assert_allclose(jac, full_jac, rtol=0, atol=1e-4)
    # The nine nonzero multipliers, matched as a set (a conjugate pair sorts either way).
    ours, theirs = poincare.multipliers(jac)[:9], poincare.multipliers(full_jac)
    for value in ours:
        assert np.min(np.abs(theirs - value)) < 1e-5, value


def test_the_compiled_vector_field_is_the_numpy_reference_on_both_charts(biped, gait, start,
                                                                         right_start):
    # The compiled field reorders sums and solves by another LU: rounding, bounded per
    # evaluation at 1e-12 rad/s^2 and over a step at 1e-11 in the post-impact state.
    fast, reference = fhzd.ForcedZeroDynamics(biped, gait), fhzd.ForcedZeroDynamics(
        biped, gait, fast=False)
    for side, x in (("left", start), ("right", right_start.x)):
        for force in (np.zeros(3), np.array([3.0, -5.0, 1.5])):
            ours, theirs = fast.step(side, x, force, dense=True), reference.step(
                side, x, force, dense=True)
            np.testing.assert_allclose(ours.outcome.x, theirs.outcome.x, rtol=0, atol=1e-11)
            assert ours.outcome.side == theirs.outcome.side
            assert ours.t_impact == pytest.approx(theirs.t_impact, abs=1e-12)
            for t in np.linspace(0.0, theirs.t_impact, 9):
                z = theirs.dense(t)
                np.testing.assert_allclose(fast.acceleration(z, force),
                                           reference.acceleration(z, force), rtol=0,
                                           atol=1e-12)


def test_with_the_cycle_form_the_compiled_law_and_field_are_the_numpy_references(
        biped, gait, right_start):
    """Off the cycle the cycle form's c is not zero: both paths carry it the same way."""
    from dataclasses import replace

    cycle = replace(gait, correction_form="cycle")
    fast, reference = fhzd.ForcedZeroDynamics(biped, cycle), fhzd.ForcedZeroDynamics(
        biped, cycle, fast=False)
    x = right_start.x
    force = np.array([2.0, -3.0, 0.5])
    ours, theirs = fast.step("right", x, force), reference.step("right", x, force)
    assert np.abs(theirs.correction.c).max() > 1e-3
    np.testing.assert_allclose(ours.outcome.x, theirs.outcome.x, rtol=0, atol=1e-11)
    laws = HZDController(biped, cycle), HZDController(biped, cycle, fast=False)
    torques = [law("right", x[:12], x[12:], force).joint_torques for law in laws]
    np.testing.assert_allclose(torques[0], torques[1], rtol=0, atol=1e-9)
    # The reduced field is the full closed loop's with it too (the lift stays on y = 0).
    z = reference.start_step("right", x)
    q, dq = reference.lift(z)
    command = laws[1]("right", q, dq, force)
    full = acceleration(biped["right"], biped["right"].model.createData(), q, dq, command.u,
                        force)
    np.testing.assert_allclose(reference.full_acceleration(z, force), full, rtol=0, atol=1e-8)
