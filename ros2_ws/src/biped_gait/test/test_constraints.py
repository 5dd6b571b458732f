"""
One definition of every constraint.

The plant's checks, ``verify`` and the gait optimizer read the same margins
(``biped_sim.core.constraints``), and each margin's sign says whether its constraint holds.
"""
from dataclasses import replace

from biped_description.joints import NJ, PHYSICAL_JOINTS
from biped_description.kinematics import theta_rate
from biped_gait.margins import full_model_samples, Margins
from biped_gait.optimize import GaitProblem
from biped_gait.poincare import GaitReport
from biped_gait.requirements import Requirements
from biped_sim.core import checks, constraints
from biped_sim.core.checks import CheckLimits, FailureReason
from biped_sim.core.integrator import HybridPlant, PlantState
import numpy as np
import pytest

NO_FORCE = np.zeros(3)


@pytest.fixture(scope="module")
def start(gait):
    return np.r_[gait.start["q"], gait.start["dq"]]


@pytest.fixture(scope="module")
def plant(biped):
    return HybridPlant(biped)


def plant_margins(plant, t, x, joint_torques):
    """
    Return the margins the plant's checks compare with zero, at the end of a tick.

    In state x under held torques, from the plant's own ground reaction (ABA and inverse
    dynamics); no check fires there.
    """
    limits = plant.limits
    grf = plant.ground_reaction(PlantState(t, "left", x[:12], x[12:]), joint_torques,
                                NO_FORCE)
    assert checks.check_torques(joint_torques, limits, t) is None
    assert checks.check_ground_reaction(grf, limits, t) is None
    assert checks.check_progress(theta_rate(x[12:]), 0.0, limits, t) is None
    return (constraints.torque(joint_torques, np.asarray(limits.torque)),
            constraints.friction(grf, limits.friction_coefficient),
            constraints.normal_force(grf), constraints.theta_rate(theta_rate(x[12:])))


def test_the_plant_and_verify_read_the_same_margins_along_a_step(biped, gait, start, plant):
    samples = full_model_samples(biped, gait, start)
    mu = biped.params.limits.friction_coefficient
    limits = np.asarray(plant.limits.torque)
    per_sample = (samples.torque(limits), samples.friction(mu), samples.normal_force(),
                  samples.theta_rate())
    assert len(samples.t) > 100
    for k, (t, x) in enumerate(zip(samples.t, samples.x)):
        ours = plant_margins(plant, t, x, samples.joint_torques[k])
        for name, plants, verifys in zip(("torque", "friction", "normal_force", "theta_rate"),
                                         ours, per_sample):
            # The same definitions; the plant's ground reaction comes from its compiled tick,
            # whose ABA (Pinocchio's world convention) rounds otherwise than verify's.
            np.testing.assert_allclose(plants, verifys[k], rtol=1e-12, atol=1e-12,
                                       err_msg=f"{name}, sample {k}")
    worst = Margins.of(samples, limits, mu)
    assert worst.torque == np.min(per_sample[0]) and worst.friction == np.min(per_sample[1])
    assert worst.impulse == constraints.impulse(samples.strike_impulse, mu) > 0
    # Mid-step clearance is interpolated at s = 1/2, between the two samples around it.
    after = int(np.searchsorted(samples.phase, 0.5))
    assert samples.phase[after - 1] < 0.5 <= samples.phase[after]
    assert min(samples.swing_height[after - 1:after + 1]) <= worst.clearance \
        <= max(samples.swing_height[after - 1:after + 1])


def test_the_optimizer_reads_the_margins_the_plant_and_verify_read(biped, gait, start, plant):
    """
    With no reserves asked for, the optimizer's inequalities are the constraints' margins.

    They are read at its samples (the FHZD's states) and only scaled to order one.
    """
    bare = Requirements(speed=0.577, torque_margin=0.0, friction_margin=0.0,
                        min_normal_force=0.0, min_clearance=0.0, min_theta_rate=0.0)
    problem = GaitProblem(biped, gait, bare)
    evaluation = problem.evaluate(problem.v0)
    samples, margins = evaluation.samples, evaluation.margins
    assert len(samples.t) == bare.samples
    mu, limits = biped.params.limits.friction_coefficient, np.asarray(plant.limits.torque)
    for k, (t, x) in enumerate(zip(samples.t, samples.x)):
        torque, *_ = plant_margins(plant, t, x, samples.joint_torques[k])
        np.testing.assert_array_equal(torque, samples.torque(limits)[k])
    worst = Margins.of(samples, limits, mu)       # as verify reduces them
    np.testing.assert_array_equal(margins["torque"], np.min(samples.torque(limits), axis=0))
    assert margins["torque"].min() == worst.torque
    assert margins["friction"] == worst.friction / 100.0
    assert margins["normal_force"] == worst.normal_force / 100.0
    assert margins["impulse"] == worst.impulse
    assert margins["clearance"] == worst.clearance
    assert margins["theta_rate"] == worst.theta_rate
    assert margins["condition"] == constraints.condition(worst.condition, bare.max_condition)
    # Reserves are offsets on the same margins.
    reserved = GaitProblem(biped, gait, Requirements(speed=0.577)).evaluate(problem.v0)
    required = reserved.margins
    np.testing.assert_array_equal(required["torque"], margins["torque"] - 5.0)
    assert required["normal_force"] == (worst.normal_force - 50.0) / 100.0
    assert required["friction"] == np.min(reserved.samples.friction((1 - 0.2) * mu)) / 100.0
    assert required["clearance"] == worst.clearance - 0.02


# -- each margin's sign against a state that violates it, and the check that fires ------------
@pytest.fixture(scope="module")
def limits(biped):
    return CheckLimits.from_params(biped.params)


def test_a_force_outside_the_cone_has_a_negative_friction_margin(limits):
    mu = limits.friction_coefficient
    inside, outside = np.array([0.5 * mu * 100.0, 0.0, 100.0]), np.array([60.0, 30.0, 100.0])
    assert constraints.friction(inside, mu) == pytest.approx(50.0 * mu)
    assert constraints.friction(outside, mu) == pytest.approx(mu * 100.0 - np.hypot(60, 30))
    assert constraints.friction(outside, mu) < 0 < constraints.friction(inside, mu)
    assert checks.check_ground_reaction(inside, limits, 0.0) is None
    assert checks.check_ground_reaction(outside, limits, 0.0).reason \
        is FailureReason.FRICTION_CONE


def test_a_pulling_ground_has_a_negative_normal_force_margin(limits):
    for pulling in (np.array([0.0, 0.0, -10.0]), np.array([0.0, 0.0, np.nan])):
        assert not constraints.normal_force(pulling) >= 0
        assert checks.check_ground_reaction(pulling, limits, 0.0).reason \
            is FailureReason.NORMAL_FORCE


def test_a_strike_that_slips_has_a_negative_impulse_margin(limits):
    mu = limits.friction_coefficient
    slipping = np.array([-3.0, 0.0, 2.0])
    assert constraints.impulse(slipping, mu) == pytest.approx(2.0 * mu - 3.0)
    assert checks.check_impulse(slipping, limits, 0.0).reason is FailureReason.IMPACT_IMPULSE
    assert checks.check_impulse(np.array([0.5, 0.5, 2.0]), limits, 0.0) is None


def test_a_torque_beyond_its_limit_has_a_negative_margin_at_that_joint(limits):
    torques = 0.5 * np.asarray(limits.torque)
    knee = PHYSICAL_JOINTS.index("l_knee")
    torques[knee] = -(limits.torque[knee] + 1.0)
    margin = constraints.torque(torques, np.asarray(limits.torque))
    assert margin.shape == (NJ,) and margin[knee] == pytest.approx(-1.0)
    assert np.all(np.delete(margin, knee) > 0)
    failure = checks.check_torques(torques, limits, 0.0)
    assert failure.reason is FailureReason.TORQUE_LIMIT and "l_knee" in failure.message


def test_theta_moving_back_has_a_negative_theta_rate_margin(limits):
    assert constraints.theta_rate(-0.5) == 0.5 and constraints.theta_rate(0.5) == -0.5
    assert checks.check_progress(-0.5, 0.1, limits, 0.0) is None
    for stalled in (0.5, 0.0, np.nan):
        assert checks.check_progress(stalled, 0.1, limits, 0.0).reason \
            is FailureReason.THETA_STALLED


def test_a_foot_that_scuffs_at_mid_step_has_a_negative_clearance():
    phases = np.array([0.0, 0.25, 0.4, 0.6, 0.75, 1.0])
    assert constraints.clearance(phases, [0.0, 0.03, 0.04, 0.02, 0.01, 0.0]) \
        == pytest.approx(0.03)
    assert constraints.clearance(phases, [0.0, 0.01, -0.01, -0.005, 0.01, 0.0]) \
        == pytest.approx(-0.0075)


def test_a_near_singular_decoupling_matrix_has_a_negative_condition_margin():
    assert constraints.condition(500.0, 2000.0) == 0.75
    assert constraints.condition(3000.0, 2000.0) == -0.5


def test_the_plant_fires_the_check_of_the_margin_that_turns_negative(biped, gait, start):
    """
    A walking state under a friction coefficient below the one it needs slips.

    The state is under the gait's own law: the tick's ground reaction has a negative
    friction margin for that coefficient only, and the plant stops on the friction cone.
    """
    from biped_controller.core.law import HZDController

    state = PlantState(0.0, "left", start[:12], start[12:])
    command = HZDController(biped, gait)("left", state.q, state.dq, NO_FORCE)
    healthy = HybridPlant(biped).advance(state, command.joint_torques, NO_FORCE)
    grf = healthy.ground_reaction
    assert healthy.failure is None
    ratio = np.hypot(grf[0], grf[1]) / grf[2]
    slippery = CheckLimits.from_params(biped.params)
    slippery = replace(slippery, friction_coefficient=0.9 * ratio)
    slipped = HybridPlant(biped, limits=slippery).advance(state, command.joint_torques,
                                                          NO_FORCE)
    np.testing.assert_array_equal(slipped.ground_reaction, grf)
    assert constraints.friction(grf, 0.9 * ratio) < 0 < constraints.friction(
        grf, biped.params.limits.friction_coefficient)
    assert slipped.failure.reason is FailureReason.FRICTION_CONE


# -- the usable-gait rule -------------------------------------------------------------------
def report(**changes):
    margins = Margins(torque=20.0, friction=90.0, normal_force=200.0, impulse=1.5,
                      theta_rate=0.5, clearance=0.06, condition=700.0)
    usable = GaitReport(
        gait="g", residual=1e-12, yaw_neutral_multiplier=-1.0,
        step_multipliers=np.array([0.75 + 0.0j, 0.1 + 0.05j]), step_period=0.52,
        step_length=0.3, step_width=0.04, speed=0.577, heading_sensitivity=1e-6,
        heading_force_step=0.25, margins=replace(margins, **changes.pop("margins", {})),
        fixed_point=np.zeros(24))
    return replace(usable, **changes)


def test_a_stable_cycle_at_the_asked_speed_within_the_limits_is_usable():
    assert Requirements(speed=0.577).unmet(report()) == []
    # The optimizer's reserves are what it aims for, not what a usable gait needs.
    assert Requirements(speed=0.577).unmet(report(margins={"torque": 1.0})) == []


@pytest.mark.parametrize("changes, named", [
    ({"residual": 1e-7}, "residual"),
    ({"step_multipliers": np.array([1.01 + 0.0j])}, "multiplier 1.0100"),
    ({"speed": 0.55}, "speed 0.5500 m/s is -4.7%"),
    ({"margins": {"torque": -2.5}}, "torque margin -2.5 N m"),
    ({"margins": {"clearance": 0.0}}, "clearance margin 0 m"),
    ({"margins": {"friction": np.nan}}, "friction margin nan N"),
    ({"margins": {"condition": 2500.0}}, "condition number 2500.0 is not below 2000"),
])
def test_each_unmet_condition_is_named_with_its_value(changes, named):
    unmet = Requirements(speed=0.577).unmet(report(**changes))
    assert len(unmet) == 1 and named in unmet[0]
