"""
The hybrid plant against the laws of mechanics.

Energy, momentum, impact conditions, event location, symmetry, and every failure check on a
state built to violate it.
"""
from biped_description import dynamics
from biped_description.joints import joint_torques, NJ, PHYSICAL_JOINTS
from biped_description.kinematics import hand_jacobian, LWA, mirror, mirror_vector, swing_foot
from biped_description.model import load_biped
from biped_description.poses import double_support_pose, strike_state
from biped_sim.core.checks import CheckLimits, FailureReason
from biped_sim.core.flow import generalized_forces, state_derivative
from biped_sim.core.ground import ground_reaction
from biped_sim.core.impact import extended, impact_map, impulse_solve
from biped_sim.core.integrator import HybridPlant, PlantState, simulate_step
import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp


@pytest.fixture(scope="module")
def biped():
    return load_biped()


@pytest.fixture(scope="module")
def after_strike(biped):
    """Return the post-impact state of a hand-built strike on the left foot: right stance next."""
    left, right = biped["left"], biped["right"]
    q, dq = strike_state(left)
    result = impact_map(left, right, left.model.createData(), left.model_ext.createData(),
                        q, dq, np.zeros(3))
    return PlantState(0.0, "right", result.q, result.dq, result.p_stance)


def flow_solution(chart, x0, u, force, duration):
    data = chart.model.createData()
    return solve_ivp(lambda _t, x: state_derivative(chart, data, x, u, force), (0, duration),
                     x0, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)


def test_unforced_swing_conserves_energy(biped, after_strike):
    chart = biped[after_strike.stance]
    data = chart.model.createData()
    solution = flow_solution(chart, after_strike.x, np.zeros(10), np.zeros(3), 0.3)
    energy = [dynamics.total_energy(chart, data, x[:12], x[12:]) for x in solution.y.T]
    drift = np.max(np.abs(np.array(energy) - energy[0])) / abs(energy[0])
    assert drift < 1e-6
    # The fixed-step plant integrator, tick by tick, conserves it too (less tightly).
    plant, state = HybridPlant(biped), after_strike
    for _ in range(300):
        state = PlantState(state.t + plant.dt, state.stance,
                           *np.split(plant.flow(state.stance, state.x, np.zeros(10),
                                                np.zeros(3), plant.dt), 2))
    final = dynamics.total_energy(chart, data, state.q, state.dq)
    assert abs(final - energy[0]) / energy[0] < 1e-6


def test_constant_hand_force_does_work_force_dot_hand_displacement(biped, after_strike):
    chart = biped[after_strike.stance]
    data = chart.model.createData()
    force = np.array([15.0, -8.0, 4.0])
    solution = flow_solution(chart, after_strike.x, np.zeros(10), force, 0.3)
    work_balance = []
    for x in solution.y.T:
        hand, _ = hand_jacobian(chart, data, x[:12])
        work_balance.append(dynamics.total_energy(chart, data, x[:12], x[12:]) - force @ hand)
    gain = dynamics.total_energy(chart, data, *np.split(solution.y[:, -1], 2)) \
        - dynamics.total_energy(chart, data, after_strike.q, after_strike.dq)
    assert abs(gain) > 0.1  # the force did real work
    assert np.ptp(work_balance) < 1e-6 * abs(work_balance[0])


def test_extended_inverse_dynamics_returns_the_applied_forces(biped, after_strike):
    """
    The pivot's yaw and pitch carry no torque; every other coordinate gets exactly B u + J_E^T F_e.

    The ground reaction balances the whole robot's momentum rate.
    """
    chart = biped[after_strike.stance]
    data, data_ext = chart.model.createData(), chart.model_ext.createData()
    u = np.linspace(-20, 20, 10)
    force = np.array([5.0, 3.0, -2.0])
    q, dq = after_strike.q, after_strike.dq
    ddq = state_derivative(chart, data, after_strike.x, u, force)[12:]
    q_e, dq_e = extended(q, dq)
    tau = pin.rnea(chart.model_ext, data_ext, q_e, dq_e, np.r_[np.zeros(3), ddq])
    np.testing.assert_allclose(tau[3:], generalized_forces(chart, data, q, u, force), atol=1e-9)
    grf = ground_reaction(chart, data_ext, q, dq, ddq, force)
    pin.computeCentroidalMomentumTimeVariation(chart.model_ext, data_ext, q_e, dq_e,
                                               np.r_[np.zeros(3), ddq])
    weight = np.array([0, 0, -biped.params.total_mass * biped.params.gravity])
    np.testing.assert_allclose(data_ext.dhg.linear, grf + force + weight, atol=1e-9)


def angular_momentum_about(model, data, q_e, dq_e, point):
    pin.computeCentroidalMomentum(model, data, q_e, dq_e)
    com = pin.centerOfMass(model, data, q_e)
    momentum = data.hg
    return momentum.angular + np.cross(com - point, momentum.linear), momentum.linear.copy()


def test_impact_stops_the_new_stance_foot_and_conserves_angular_momentum(biped):
    left, right = biped["left"], biped["right"]
    data, data_ext = left.model.createData(), left.model_ext.createData()
    q, dq = strike_state(left)
    foot, velocity = swing_foot(left, data, q, dq)
    assert velocity[2] < 0 and abs(foot[2]) < 1e-12  # a strike: on the ground, coming down
    dq_e_plus, impulse = impulse_solve(left, data_ext, q, dq)
    q_e, dq_e_minus = extended(q, dq)
    model = left.model_ext
    foot_frame = left.frame_ext["r_sole"]
    pin.forwardKinematics(model, data_ext, q_e, dq_e_plus)
    np.testing.assert_allclose(
        pin.getFrameVelocity(model, data_ext, foot_frame, LWA).linear, 0, atol=1e-12)
    l_minus, p_minus = angular_momentum_about(model, data_ext, q_e, dq_e_minus, foot)
    l_plus, p_plus = angular_momentum_about(model, data_ext, q_e, dq_e_plus, foot)
    np.testing.assert_allclose(l_plus, l_minus, atol=1e-10)
    np.testing.assert_allclose(p_plus - p_minus, impulse, atol=1e-10)
    energy_minus = pin.computeKineticEnergy(model, data_ext, q_e, dq_e_minus)
    energy_plus = pin.computeKineticEnergy(model, data_ext, q_e, dq_e_plus)
    assert energy_plus < energy_minus
    # A nominal strike's impulse pushes, inside the friction cone, and the old foot lifts.
    mu = biped.params.limits.friction_coefficient
    assert impulse[2] > 0 and np.hypot(*impulse[:2]) < mu * impulse[2]
    assert dq_e_plus[2] > 0
    # After relabelling, the new chart (rooted at the struck foot) has the same energy.
    result = impact_map(left, right, data, data_ext, q, dq, np.zeros(3))
    after = dynamics.kinetic_energy(right, right.model.createData(), result.q, result.dq)
    assert after == pytest.approx(energy_plus, rel=1e-12)


def test_tick_integrator_agrees_with_the_analysis_integrator(biped, after_strike):
    """With inputs that are constant anyway, ZOH ticks and one adaptive step coincide."""
    u = np.zeros(10)
    u[6] = 8.0
    step = simulate_step(biped, after_strike, lambda t, q, dq: (u, np.zeros(3)), t_max=0.2)
    plant, state = HybridPlant(biped), after_strike
    torques = joint_torques(after_strike.stance, u)
    for _ in range(200):
        result = plant.advance(state, torques, np.zeros(3))
        if result.impacts:
            break
        state = result.state  # the passive robot falls: flow checks may fire, flow goes on
    if step.impact is not None:
        assert result.impacts and abs(result.impacts[0].time - step.impact.time) < 1e-9
    else:
        np.testing.assert_allclose(state.x, step.x[-1], atol=1e-8)


def test_a_mirrored_state_evolves_as_the_mirror_image(biped, after_strike):
    rng = np.random.default_rng(3)
    u = rng.uniform(-10, 10, 10)
    force = np.array([6.0, 2.0, -1.0])
    mirrored_u = mirror(np.r_[0.0, 0.0, u])[2:]
    plant = HybridPlant(biped)
    x, x_mirror = after_strike.x, np.r_[mirror(after_strike.q), mirror(after_strike.dq)]
    for _ in range(200):
        x = plant.flow("right", x, u, force, plant.dt)
        x_mirror = plant.flow("left", x_mirror, mirrored_u, mirror_vector(force), plant.dt)
    np.testing.assert_allclose(x_mirror, np.r_[mirror(x[:12]), mirror(x[12:])], atol=1e-10)
    assert np.max(np.abs(x - after_strike.x)) > 0.1  # it did move


# -- every failure check fires, with its reason ------------------------------------------------
def first_failure(biped, state, torques=None, force=None, **limit_overrides):
    limits = CheckLimits.from_params(biped.params, **limit_overrides)
    result = HybridPlant(biped, limits=limits).advance(
        state, np.zeros(NJ) if torques is None else torques,
        np.zeros(3) if force is None else force)
    return result.failure


def test_a_healthy_tick_passes_every_check(biped, after_strike):
    assert first_failure(biped, after_strike) is None


def test_torque_limit_fires(biped, after_strike):
    torques = np.zeros(NJ)
    torques[PHYSICAL_JOINTS.index("r_knee")] = 151.0
    failure = first_failure(biped, after_strike, torques)
    assert failure.reason is FailureReason.TORQUE_LIMIT and "r_knee" in failure.message


def test_normal_force_fires_when_the_hip_vaults_too_fast(biped):
    """Faster than sqrt(g l) over the foot, gravity cannot hold the pivot down."""
    q, _ = strike_state(biped["left"])
    dq = np.zeros(12)
    dq[1], dq[4] = 4.5, -4.5
    failure = first_failure(biped, PlantState(0.0, "left", q, dq))
    assert failure.reason is FailureReason.NORMAL_FORCE


def test_friction_cone_fires_when_leaning_far(biped):
    """A body leaning 0.75 rad at rest needs tangential/normal near tan(0.75) > 0.6."""
    q = double_support_pose(biped["left"], step_length=0.3)
    q[1], q[4] = 0.75, -0.75 - q[3]
    failure = first_failure(biped, PlantState(0.0, "left", q, np.zeros(12)))
    assert failure.reason is FailureReason.FRICTION_CONE


def test_fall_fires_below_the_minimum_hip_height(biped):
    q = np.zeros(12)
    q[1], q[3], q[4] = 1.1, -2.2, 1.1   # a deep crouch, torso upright: hip at 0.36 m
    failure = first_failure(biped, PlantState(0.0, "left", q, np.zeros(12)))
    assert failure.reason is FailureReason.FALL


def test_theta_stalled_fires_when_the_hip_moves_back(biped):
    q = double_support_pose(biped["left"])
    dq = np.zeros(12)
    dq[1], dq[4] = -0.5, 0.5   # the stance leg rotates backwards: theta grows
    failure = first_failure(biped, PlantState(0.0, "left", q, dq))
    assert failure.reason is FailureReason.THETA_STALLED


def test_theta_stalled_fires_on_a_step_that_never_ends(biped, after_strike):
    late = PlantState(10.0, after_strike.stance, after_strike.q, after_strike.dq,
                      after_strike.p_stance, step_start=0.0)
    failure = first_failure(biped, late)
    assert failure.reason is FailureReason.THETA_STALLED and "lasted" in failure.message


def test_ground_penetration_fires_on_a_foot_that_sinks_without_striking(biped):
    """Starting on the ground and moving down, the swing foot never crosses it from above."""
    q, dq = strike_state(biped["left"])
    plant, state = HybridPlant(biped), PlantState(0.0, "left", q, dq)
    for _ in range(20):
        result = plant.advance(state, np.zeros(NJ), np.zeros(3))
        if result.failure is not None:
            break
        state = result.state
    assert not result.impacts and result.failure.reason is FailureReason.GROUND_PENETRATION


def test_impact_impulse_fires_on_a_strike_that_would_pull_the_ground(biped):
    q, dq = strike_state(biped["left"])
    dq = dq.copy()
    dq[3] = -4.0   # the stance knee buckles at touchdown
    event, failure = HybridPlant(biped).strike("left", np.r_[q, dq], np.zeros(3), 0.0)
    assert event.result.impulse[2] < 0
    assert failure.reason is FailureReason.IMPACT_IMPULSE


def test_no_liftoff_fires_when_the_old_stance_foot_is_pressed_down(biped):
    # Found by a random search over strike velocities: the impulse is valid, the old stance
    # foot would move into the ground.
    q, _ = strike_state(biped["left"], step_length=0.6, stance_knee=1.0)
    dq = np.array([-6.228, -1.28, 1.251, 6.39, 3.913, 4.632, 3.038, 4.007, 4.579, -2.433,
                   1.566, 2.23])
    chart = biped["left"]
    dq_e, impulse = impulse_solve(chart, chart.model_ext.createData(), q, dq)
    assert impulse[2] > 0 and np.hypot(*impulse[:2]) < 0.6 * impulse[2] and dq_e[2] < 0
    plant = HybridPlant(biped)
    failure = plant.strike("left", np.r_[q, dq], np.zeros(3), 0.0)[1]
    assert failure.reason is FailureReason.NO_LIFTOFF


# -- bad input -------------------------------------------------------------------------------
def test_bad_input_is_refused_with_what_was_wrong(biped, after_strike):
    plant = HybridPlant(biped)
    with pytest.raises(ValueError, match=r"joint_torques: expected shape \(11,\)"):
        plant.advance(after_strike, np.zeros(10), np.zeros(3))
    with pytest.raises(ValueError, match=r"hand_force: not finite at index \[1\]"):
        plant.advance(after_strike, np.zeros(NJ), np.array([0.0, np.nan, 0.0]))
    with pytest.raises(ValueError, match="q: expected shape"):
        PlantState(0.0, "left", np.zeros(11), np.zeros(12))
    with pytest.raises(ValueError, match="stance side"):
        PlantState(0.0, "middle", np.zeros(12), np.zeros(12))
    with pytest.raises(ValueError, match="dt must be"):
        HybridPlant(biped, dt=0.0)
    with pytest.raises(ValueError, match="dq: not finite"):
        impact_map(biped["left"], biped["right"], biped["left"].model.createData(),
                   biped["left"].model_ext.createData(), np.zeros(12), np.full(12, np.nan),
                   np.zeros(3))
    with pytest.raises(ValueError, match=r"input_fn: u: expected shape \(10,\)"):
        simulate_step(biped, after_strike, lambda t, q, dq: (np.zeros(12), np.zeros(3)), 0.1)
