"""
The controller's pieces.

Bezier polynomials, the correction term, the linearizing law checked against the real closed-loop
flow, state reconstruction and gait files.
"""
from dataclasses import replace

from biped_controller.core.bezier import bezier, Cubic
from biped_controller.core.correction import Correction
from biped_controller.core.gait import (fingerprint, Gait, gait_from_dict, GaitError, PullLean,
                                        with_measured)
from biped_controller.core.law import Gains, HZDController
from biped_controller.core.reconstruction import chart_state
from biped_controller.gait_file import load_gait, save_gait
from biped_description.joints import joint_states, joint_torque_limits, PHYSICAL_JOINTS
from biped_description.kinematics import link_poses, link_velocities
from biped_description.model import load_biped, MIRROR_SIGNS
from biped_sim.core.flow import acceleration
import numpy as np
import pytest

RNG = np.random.default_rng(7)


@pytest.fixture(scope="module")
def biped():
    return load_biped()


@pytest.fixture(scope="module")
def gait():
    leg = np.array([np.linspace(a, b, 4) for a, b in
                    [(0.0, 0.02), (-0.05, -0.15), (0.3, 0.0), (0.0, -0.02), (0.05, 0.0),
                     (0.0, -0.3), (0.15, 0.05)]])
    leg[6, 1:3] += 0.8
    arm = np.tile(np.array([[0.35], [0.0], [-0.15]]), (1, 4))
    return Gait("test", 0.19, -0.18, leg, arm)


def test_bezier_derivatives_and_ends():
    alpha = RNG.normal(size=(4, 4))
    cubic = Cubic(alpha)
    h = 1e-6
    for s in (0.0, 0.3, 0.77, 1.0):
        for mine, general in zip(cubic(s), bezier(alpha, s)):
            np.testing.assert_allclose(mine, general, atol=1e-14)
        value, first, second = bezier(alpha, s)
        plus, minus = bezier(alpha, s + h)[0], bezier(alpha, s - h)[0]
        np.testing.assert_allclose(first, (plus - minus) / (2 * h), atol=1e-7)
        np.testing.assert_allclose(second, (plus - 2 * value + minus) / h ** 2, atol=1e-3)
    np.testing.assert_allclose(bezier(alpha, 0.0)[0], alpha[:, 0])
    np.testing.assert_allclose(bezier(alpha, 1.0)[0], alpha[:, 3])
    np.testing.assert_allclose(bezier(alpha, 0.0)[1], 3 * (alpha[:, 1] - alpha[:, 0]))


def test_correction_cancels_the_error_and_vanishes_three_times_smoothly_from_mid_step():
    error, slope = RNG.normal(size=7), RNG.normal(size=7)
    correction = Correction.cancelling(0.19, 0.005, error, slope)
    value, first, _ = correction(0.19)
    np.testing.assert_allclose(value, error, atol=1e-15)
    np.testing.assert_allclose(first, slope, atol=1e-12)
    for theta in (0.005, -0.1):
        assert not np.any(np.concatenate(correction(theta)))
    # C^3 at theta_mid: approaching it, the value, slope and curvature vanish as d^4, d^3
    # and d^2 (so the curvature's rate vanishes as d), and they are zero beyond it.
    d = 1e-3
    near, far = correction(0.005 + d), correction(0.005 + 2 * d)
    for order, power in zip(range(3), (4, 3, 2)):
        ratio = np.abs(far[order]) / np.abs(near[order])
        np.testing.assert_allclose(ratio, 2.0 ** power, rtol=0.02)


def test_a_correction_given_a_curvature_has_it_at_the_impact_and_still_blends_out():
    error, slope, curvature = RNG.normal(size=7), RNG.normal(size=7), RNG.normal(size=7)
    paper = Correction.cancelling(0.19, 0.005, error, slope)
    held = Correction.cancelling(0.19, 0.005, error, slope, curvature)
    assert not paper.c.any()
    value, first, second = held(0.19)
    np.testing.assert_allclose(value, error, atol=1e-15)
    np.testing.assert_allclose(first, slope, atol=1e-12)
    np.testing.assert_allclose(second, curvature, atol=1e-9)
    assert not np.allclose(paper(0.19)[2], curvature)
    # Its derivatives are those of its values, and it is C^3 at theta_mid as before.
    h = 1e-6
    for theta in (0.15, 0.05):
        up, down = held(theta + h), held(theta - h)
        np.testing.assert_allclose(held(theta)[1], (up[0] - down[0]) / (2 * h), atol=1e-7)
        np.testing.assert_allclose(held(theta)[2], (up[1] - down[1]) / (2 * h), atol=1e-6)
    d = 1e-3
    near, far = held(0.005 + d), held(0.005 + 2 * d)
    for order, power in zip(range(3), (4, 3, 2)):
        np.testing.assert_allclose(np.abs(far[order]) / np.abs(near[order]), 2.0 ** power,
                                   rtol=0.02)
    assert not np.any(np.concatenate(held(-0.1)))


def test_on_its_own_cycle_the_cycle_form_is_the_papers_and_off_it_it_is_not(biped):
    """
    A gait's cycle form holds h_c'' at an impact to the one its own cycle has there.

    At the cycle's post-impact state the two forms give the same correction; off it, the
    cycle form's curvature at the impact stays the cycle's while the paper's follows the
    error. Both charts, the right mirroring the left.
    """
    from biped_gait.gaits import gait_path, NOMINAL

    nominal = load_gait(gait_path(NOMINAL))
    cycle = replace(nominal, correction_form="cycle")
    q, dq = nominal.start["q"], nominal.start["dq"]
    paper_law, cycle_law = HZDController(biped, nominal), HZDController(biped, cycle)
    on_cycle = cycle_law.start_step("left", q, dq)
    np.testing.assert_allclose(on_cycle.c, 0.0, atol=1e-9)
    np.testing.assert_allclose(on_cycle.a, paper_law.start_step("left", q, dq).a, atol=0)
    off = dq.copy()
    off[2] += 0.3                     # the stance roll's rate off the cycle
    for side, sign in (("left", 1.0), ("right", MIRROR_SIGNS)):
        q_side, dq_side = q * sign, off * sign
        paper_c, cycle_c = (law.start_step(side, q_side, dq_side) for law in
                            (paper_law, cycle_law))
        th = paper_c.theta_start
        np.testing.assert_allclose(cycle_c(th)[2], cycle.impact_curvature(side), atol=1e-9)
        assert np.abs(paper_c(th)[2] - cycle.impact_curvature(side)).max() > 1.0
    np.testing.assert_allclose(cycle.impact_curvature("right"),
                               MIRROR_SIGNS[2:9] * cycle.impact_curvature("left"))


@pytest.mark.parametrize("fast", [True, False])
def test_the_arm_torque_governor_yields_in_the_arm_and_keeps_the_legs_feedback(biped, fast):
    """
    A hand force the arm cannot hold: the governed law asks the arm for its share, no more.

    Its leg outputs still get the paper's v_l (the rows of L_g L_f h u + L_f^2 h - J D^-1
    (C + G - J^T F) are v_l's); without the governor the arm is asked past its limit; at a
    force it can hold the two laws are the same, bit for bit.
    """
    from biped_controller.core.law import ARM_TORQUE_SHARE
    from biped_gait.gaits import gait_path, NOMINAL

    nominal = load_gait(gait_path(NOMINAL))
    governed = replace(nominal, arm_torque_governor=True)
    q, dq = nominal.start["q"], nominal.start["dq"].copy()
    dq[9:12] += 6.0                   # the arm swinging fast: its impedance damps it hard
    limits = joint_torque_limits(biped.params)
    arm = [PHYSICAL_JOINTS.index(n) for n in ("shoulder_yaw", "shoulder_pitch", "elbow")]
    paper_law, governed_law = (HZDController(biped, g, fast=fast) for g in (nominal, governed))
    for law in (paper_law, governed_law):
        law.start_step("left", q, dq)
    held = np.array([0.0, 0.0, 5.0])
    dq_held = nominal.start["dq"]
    for law in (paper_law, governed_law):
        law.start_step("left", q, dq_held)
    np.testing.assert_array_equal(paper_law("left", q, dq_held, held).u,
                                  governed_law("left", q, dq_held, held).u)
    for law in (paper_law, governed_law):
        law.start_step("left", q, dq)
    heavy = np.array([60.0, 0.0, -40.0])
    paper, ours = paper_law("left", q, dq, heavy), governed_law("left", q, dq, heavy)
    assert np.abs(paper.joint_torques[arm]).max() > limits[arm].max()
    assert np.all(np.abs(ours.joint_torques[arm]) <= ARM_TORQUE_SHARE * limits[arm] + 1e-9)
    assert np.isclose(np.abs(ours.joint_torques[arm] / limits[arm]).max(), ARM_TORQUE_SHARE)
    prepared = governed_law.prepare("left", q, dq)

    def rhs(command):
        return prepared.decoupling @ command.u + prepared.drift - prepared.jm @ (
            prepared.bias - prepared.hand_force_map @ heavy)
    np.testing.assert_allclose(rhs(ours)[:7], prepared.v_legs, rtol=0, atol=1e-8)
    np.testing.assert_allclose(rhs(paper)[:7], prepared.v_legs, rtol=0, atol=1e-8)
    assert not np.allclose(rhs(ours)[7:], rhs(paper)[7:])


def test_a_lean_pitches_the_torso_forward_and_leaves_the_step_where_it_was(biped, gait):
    """
    On the leaned constraints the torso is pitched forward by the lean.

    The swing foot, and so the step, stays where it was (to second order: the hip rolls lie
    between the two pitch joints).
    """
    from biped_description.kinematics import update_frames

    lean = 0.1
    for side in ("left", "right"):
        chart = biped[side]
        data = chart.model.createData()
        for s in (0.0, 0.5, 1.0):
            poses = []
            for alpha in (gait.leg_alpha(side), gait.leg_alpha(side, lean)):
                q = np.zeros(12)
                q[1] = -0.1
                q[2:9] = Cubic(alpha)(s)[0]
                update_frames(chart, data, q)
                torso = data.oMf[chart.frame["base_link"]].rotation
                poses.append((np.arctan2(-torso[2, 0], torso[0, 0]),
                              data.oMf[chart.swing_sole].translation.copy()))
            (pitch, foot), (leaned_pitch, leaned_foot) = poses
            assert np.isclose(leaned_pitch - pitch, lean, atol=2e-3)
            assert np.linalg.norm(leaned_foot - foot) < 3e-3


@pytest.mark.parametrize("fast", [True, False])
def test_the_pull_lean_leans_in_a_step_after_a_pull_and_not_without_one(biped, fast):
    """
    A gait with a pull lean leans in the step after a backward pull past its offset only.

    Under the offset the law is the paper's, bit for bit; past it the step starts on the
    leaned constraints, the outputs still cancelled at the impact; a forward pull (the
    robot towed) leans nothing.
    """
    from biped_gait.gaits import gait_path, NOMINAL

    nominal = load_gait(gait_path(NOMINAL))
    rule = PullLean(gain=0.02, offset=1.0, limit=0.3)
    q, dq = nominal.start["q"], nominal.start["dq"]
    laws = [HZDController(biped, g, fast=fast)
            for g in (nominal, replace(nominal, pull_lean=rule))]

    def step_after(pull):
        """Walk a left-stance tick under ``pull``, then start a right step; return the laws."""
        for law in laws:
            law.start_step("left", q, dq)
            law("left", q, dq, pull)
            law.start_step("right", q, dq)
        return laws

    paper, leaning = step_after(np.array([-0.9, 0.3, 0.0]))
    assert leaning.lean == 0.0
    np.testing.assert_array_equal(paper("right", q, dq, np.zeros(3)).u,
                                  leaning("right", q, dq, np.zeros(3)).u)
    paper, leaning = step_after(np.array([3.0, 0.0, 0.0]))
    assert leaning.lean == 0.0
    paper, leaning = step_after(np.array([-3.0, 0.0, 0.0]))
    forward = np.cos(q[0])          # the hip's forward axis is about the stance yaw's
    assert np.isclose(leaning.lean, rule.gain * (3.0 * forward - rule.offset), rtol=0.05)
    command = leaning("right", q, dq, np.zeros(3))
    np.testing.assert_allclose(command.y[:7], 0.0, atol=1e-12)
    np.testing.assert_allclose(command.dy[:7], 0.0, atol=1e-9)
    assert not np.allclose(command.u, paper("right", q, dq, np.zeros(3)).u)
    assert rule.angle(1e3) == rule.limit


def closed_loop_flow(biped, controller, side, x, force, h):
    """One RK4 step of the continuous-time closed loop (the law re-evaluated every stage)."""
    chart = biped[side]
    data = chart.model.createData()

    def f(state):
        u = controller(side, state[:12], state[12:], force).u
        return np.r_[state[12:], acceleration(chart, data, state[:12], state[12:], u, force)]
    k1 = f(x)
    k2 = f(x + h / 2 * k1)
    k3 = f(x + h / 2 * k2)
    k4 = f(x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


@pytest.mark.parametrize("side", ["left", "right"])
def test_law_makes_leg_outputs_obey_the_feedback_and_the_arm_the_impedance(biped, gait, side):
    """
    Second derivatives measured along the real flow.

    y_l'' = v_l, and M_m y_m'' + N_m/eps_m y_m' + K_m/eps_m^2 y_m equals the force in torso axes.
    """
    gains = Gains(eps_l=0.1)   # soft enough that finite differences resolve y''
    controller = HZDController(biped, gait, gains)
    chart = biped[side]
    data = chart.model.createData()
    mirror = MIRROR_SIGNS if side == "right" else np.ones(12)
    force = np.array([8.0, -5.0, 3.0])
    for _ in range(3):
        q = mirror * np.r_[0.0, -0.15, 0.0, -0.1, 0.2, 0.0, 0.02, -0.1, 0.5, 0.0, 1.29, -1.77]
        q = q + RNG.normal(0, 0.03, 12)
        dq = mirror * np.r_[0.1, 1.1, 0.0, -0.1, -1.0, 0.0, 0.0, -2.0, 1.0, 0.0, 0.0, 0.0]
        dq = dq + RNG.normal(0, 0.2, 12)
        controller.start_step(side, q - 0.01, dq)          # some correction is active
        command = controller(side, q, dq, force)
        h = 1e-5
        x = np.r_[q, dq]
        ahead = controller(side, *np.split(closed_loop_flow(biped, controller, side, x, force,
                                                            h), 2), force)
        behind = controller(side, *np.split(closed_loop_flow(biped, controller, side, x, force,
                                                             -h), 2), force)
        ddy = (ahead.dy - behind.dy) / (2 * h)
        np.testing.assert_allclose((ahead.y - behind.y) / (2 * h), command.dy, atol=1e-6)
        v_l = (-(gains.N_l / gains.eps_l) * command.dy[:7]
               - (gains.K_l / gains.eps_l ** 2) * command.y[:7])
        np.testing.assert_allclose(ddy[:7], v_l, atol=1e-4 * max(1.0, np.abs(v_l).max()))
        torso = link_poses(chart, data, q, np.zeros(3))["base_link"].rotation
        impedance = (gains.M_m * ddy[7:] + gains.N_m / gains.eps_m * command.dy[7:]
                     + gains.K_m / gains.eps_m ** 2 * command.y[7:])
        np.testing.assert_allclose(impedance, torso.T @ force, atol=1e-4)
        assert np.isfinite(command.condition) and command.condition > 1


def test_a_step_starting_past_mid_step_still_blends_out(biped, gait):
    controller = HZDController(biped, gait)
    q = np.r_[0.0, 0.02, 0.0, -0.1, 0.2, 0.0, 0.02, -0.1, 0.5, 0.0, 1.29, -1.77]
    controller.start_step("left", q, np.r_[0.0, 1.0, np.zeros(10)])   # theta < theta_mid
    correction = controller.correction
    assert (correction.theta_mid - correction.theta_start) * (
        gait.theta_minus - gait.theta_plus) > 0
    end = correction(gait.theta_minus)
    assert not np.any(np.concatenate(end))


def test_saturation_is_flagged_not_clipped(biped, gait):
    controller = HZDController(biped, gait)
    q = np.r_[0.0, -0.15, 0.0, -0.1, 0.2, 0.0, 0.02, -0.1, 0.5, 0.0, 1.29, -1.77]
    dq = np.r_[0.0, 1.0, np.zeros(10)]
    controller.start_step("left", q, dq)
    command = controller("left", q + 0.05, dq, np.zeros(3))   # far off the constraints
    limits = joint_torque_limits(biped.params)
    over = tuple(n for n, t, lim in zip(PHYSICAL_JOINTS, command.joint_torques, limits)
                 if abs(t) > lim)
    assert over and command.saturated == over


@pytest.mark.parametrize("side", ["left", "right"])
def test_reconstruction_from_sensors_reproduces_the_chart_state(biped, side):
    chart = biped[side]
    data = chart.model.createData()
    p_stance = np.array([2.0, -1.0, 0.0])
    for _ in range(5):
        q, dq = RNG.uniform(-0.5, 0.5, 12), RNG.uniform(-2, 2, 12)
        positions, velocities = joint_states(chart, data, q, dq)
        base = link_poses(chart, data, q, p_stance)["base_link"]
        twist = link_velocities(chart, data, q, dq)["base_link"]
        q_r, dq_r, p_r = chart_state(chart, chart.model.createData(), positions, velocities,
                                     base.translation, base.rotation, twist.linear,
                                     twist.angular)
        np.testing.assert_allclose(q_r, q, atol=1e-12)
        np.testing.assert_allclose(dq_r, dq, atol=1e-10)
        np.testing.assert_allclose(p_r, p_stance, atol=1e-12)


def test_gait_file_round_trip_and_errors(gait, tmp_path):
    path = tmp_path / "gait.yaml"
    gait = with_measured(gait, {"speed": np.float64(0.9), "multipliers": np.array([0.5, 0.1])})
    save_gait(gait, path)
    loaded = load_gait(path)
    np.testing.assert_array_equal(loaded.leg, gait.leg)
    np.testing.assert_array_equal(loaded.arm, gait.arm)
    assert loaded.theta_plus == gait.theta_plus
    assert loaded.measured == {"speed": 0.9, "multipliers": [0.5, 0.1],
                               "fingerprint": gait.measured["fingerprint"]}
    good = gait.to_dict()
    for broken, message in [
        ({**good, "format": "other"}, "format"),
        ({k: v for k, v in good.items() if k != "theta_plus"}, "theta_plus: missing"),
        ({**good, "leg": {**good["leg"], "stance_knee": [1, 2, 3]}}, "leg.stance_knee"),
        ({**good, "arm": {**good["arm"], "elbow": [0, 0, 0, 0]}}, "unknown output"),
        ({**good, "theta_minus": "x"}, "theta_minus: expected a number"),
        ({**good, "extra": 1}, "unknown field"),
    ]:
        with pytest.raises(GaitError, match=message):
            gait_from_dict(broken)
    # The correction form: written only when it is not the paper's (so that the fingerprints
    # of files written before it existed still match), read back, and checked.
    assert "correction_form" not in good
    started = replace(gait, start={"stance": "left", "q": np.full(12, 0.1),
                                   "dq": np.full(12, -0.5)}, correction_form="cycle",
                      measured={})
    save_gait(started, path)
    assert load_gait(path).correction_form == "cycle"
    assert "correction_form: cycle" in path.read_text()
    assert fingerprint(started) != fingerprint(replace(started, correction_form="paper"))
    with pytest.raises(GaitError, match="correction_form: expected one of paper, cycle"):
        gait_from_dict({**good, "correction_form": "smooth"})
    with pytest.raises(GaitError, match="correction_form: cycle needs the start block"):
        gait_from_dict({**good, "correction_form": "cycle"})
    # The pull lean: read back, in the fingerprint, its fields checked by name.
    leaning = replace(gait, pull_lean=PullLean(0.02, 1.0, 0.3), measured={})
    save_gait(leaning, path)
    assert load_gait(path).pull_lean == PullLean(0.02, 1.0, 0.3)
    assert fingerprint(leaning) != fingerprint(gait)
    for block, message in [({"gain": 0.02, "offset": 1.0}, "pull_lean.limit: missing"),
                           ({"gain": -0.1, "offset": 1.0, "limit": 0.3}, "pull_lean.gain"),
                           ({"gain": 0.02, "offset": 1.0, "limit": 0.3, "rate": 1},
                            "unknown field")]:
        with pytest.raises(GaitError, match=message):
            gait_from_dict({**good, "pull_lean": block})
    (tmp_path / "bad.yaml").write_text("format: [unclosed")
    with pytest.raises(GaitError, match="bad.yaml"):
        load_gait(tmp_path / "bad.yaml")


def test_prepare_then_finish_is_the_law(biped, gait):
    controller = HZDController(biped, gait)
    q, dq = RNG.normal(scale=0.1, size=12), RNG.normal(scale=0.5, size=12)
    q[1], dq[1] = -0.1, -1.0
    force = np.array([3.0, -1.0, 0.5])
    whole = controller("left", q, dq, force)
    parts = controller.finish(controller.prepare("left", q, dq), force)
    np.testing.assert_array_equal(whole.joint_torques, parts.joint_torques)
    # The force enters only through finish: a different force, the same prepared part.
    prepared = controller.prepare("left", q, dq)
    other = controller.finish(prepared, np.zeros(3))
    assert np.abs(other.joint_torques - whole.joint_torques).max() > 1e-3
