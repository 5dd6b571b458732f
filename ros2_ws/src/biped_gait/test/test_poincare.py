"""
The shipped gaits at their fixed points (paper IV-B, V-A).

They are periodic, stable and within their limits; the tests also show what the heading
term (21) buys.
"""
from biped_controller.gait_file import load_gait
from biped_description.kinematics import swing_foot, swing_foot_height, update_frames
from biped_gait.closed_loop import walk
from biped_gait.fhzd import Reduced
from biped_gait.gaits import gait_path, SETTLING_LIMITS
from biped_gait.poincare import verify
from biped_gait.requirements import Requirements
from biped_gait.step_map import FullModel
from biped_sim.core.integrator import PlantState
import numpy as np
import pytest


@pytest.fixture(scope="module")
def nominal(biped):
    gait = load_gait(gait_path("nominal"))
    return gait, verify(biped, gait)


@pytest.fixture(scope="module")
def without_heading_term(biped):
    gait = load_gait(gait_path("no_heading_term"))
    return gait, verify(biped, gait)


def test_the_nominal_gait_is_a_stable_cycle_at_its_speed_within_its_limits(nominal):
    gait, report = nominal
    # Yaw is neutral: the mirrored step map sends a heading change to minus itself.
    assert report.yaw_neutral_multiplier == pytest.approx(-1.0, abs=1e-5)
    requirements = Requirements(**gait.measured["optimization"]["requirements"])
    assert requirements.unmet(report) == []


def test_the_gait_file_holds_its_fixed_point_and_what_was_measured_on_it(nominal):
    gait, report = nominal
    np.testing.assert_allclose(gait.start["q"][1:], report.fixed_point[1:12], atol=1e-8)
    np.testing.assert_allclose(gait.start["dq"], report.fixed_point[12:], atol=1e-8)
    assert gait.measured["largest_multiplier"] == pytest.approx(report.largest_multiplier,
                                                                abs=1e-6)
    assert gait.measured["heading_sensitivity"] == pytest.approx(
        report.heading_sensitivity, rel=1e-4)


def test_the_nominal_gait_is_symmetric_about_the_x_axis(biped, nominal):
    gait, _ = nominal
    result = walk(biped, gait, 6)
    feet = np.array([s.foot[:2] for s in result.steps])
    stride = feet[4] - feet[2]
    assert abs(np.arctan2(stride[1], stride[0])) < 1e-3
    # Left and right steps are mirror images: same duration, length and width, the swing
    # foot landing on the other side of the line of travel each time.
    left, right = result.steps[2], result.steps[3]
    assert left.duration == pytest.approx(right.duration, abs=2e-3)
    assert left.step_length == pytest.approx(right.step_length, abs=1e-4)
    assert left.step_width == pytest.approx(right.step_width, abs=1e-4)

    def side(k):
        """Return + if footprint k + 1 is left of the line from footprint k to k + 2."""
        step, stride = feet[k + 1] - feet[k], feet[k + 2] - feet[k]
        return np.sign(stride[0] * step[1] - stride[1] * step[0])
    assert side(1) == -side(2) != 0


def test_the_heading_term_makes_the_heading_at_least_three_times_less_sensitive(
        nominal, without_heading_term):
    _, with_term = nominal
    gait, without = without_heading_term
    assert without.residual < 1e-8 and without.largest_multiplier < 1.0
    assert gait.measured["optimization"]["requirements"]["heading_weight"] == 0.0
    assert without.heading_sensitivity > 3.0 * with_term.heading_sensitivity


def test_over_strides_a_forward_force_turns_both_gaits_alike(biped, nominal,
                                                             without_heading_term):
    """
    Mirror-image steps cancel (21)'s one-step yaw response over a stride.

    Under a constant forward push the heading stays put, under a pull it runs away, with or
    without the heading term.
    """
    def stride_headings(gait, force):
        steps = walk(biped, gait, 16, force=lambda t, state: np.array([force, 0.0, 0.0])).steps
        assert len(steps) == 16
        return np.array([(a.heading + b.heading) / 2 for a, b in zip(steps[::2], steps[1::2])])

    for force in (2.0, -2.0):
        with_term = stride_headings(nominal[0], force)
        without = stride_headings(without_heading_term[0], force)
        if force > 0:
            assert np.abs(with_term).max() < 0.01 and np.abs(with_term[-1]) < np.abs(with_term[0])
            assert np.abs(with_term - without).max() < 1e-3
        else:
            assert abs(with_term[-1]) > 3 * abs(with_term[0])
            assert abs(without[-1]) > 3 * abs(without[0])
            assert with_term[-1] == pytest.approx(without[-1], rel=0.2)


def _on_the_impact_surface(biped, q, dq, dq_star):
    """Correct q so the swing foot is on the ground, and dq so it leaves at x*'s rate."""
    chart = biped["left"]
    data = chart.model.createData()
    for _ in range(5):
        height = swing_foot_height(chart, data, q)
        gradient = np.array([(swing_foot_height(chart, data, q + 1e-7 * e) - height) / 1e-7
                             for e in np.eye(12)])
        q = q - height * gradient / (gradient @ gradient)
    lift = swing_foot(chart, data, q, dq_star)[1][2]
    rows = np.array([swing_foot(chart, data, q, e)[1][2] for e in np.eye(12)])
    dq = dq - (rows @ dq - lift) * rows / (rows @ rows)
    assert abs(swing_foot_height(chart, data, q)) < 1e-12
    return q, dq


def _reduced(record):
    return np.r_[record.q_minus[1:], record.dq_minus]


def _hip(biped, q):
    chart = biped["left"]
    data = chart.model.createData()
    update_frames(chart, data, q)
    return data.oMf[chart.frame["base_link"]].translation.copy()


@pytest.mark.parametrize("kind", ["velocity", "position"])
def test_perturbed_fixed_points_return_to_the_cycle(biped, nominal, kind):
    """
    From 0.1 rad/s or 1 cm off x* along the impact surface, the unforced walk comes back.

    The perturbation is 0.1 rad/s (norm) or 1 cm (of the hip, by the joints), in random
    directions along the impact surface. On the continuous closed loop
    (the FHZD step map, exact after each impact) to 1e-3 of the perturbation in 30 steps;
    in the 1 kHz plant down to the scatter that the control ticks' phase at each impact
    leaves on the walk from x* itself. A 1 cm joint error needs more than the stance ankle roll's
    50 N m in the first tick (the correction term cancels it within half a step), so that
    walk runs with only the fall checks.
    """
    gait, report = nominal
    x_star = report.fixed_point
    q_star, dq_star = x_star[:12], x_star[12:]
    reduced = Reduced(biped, gait)
    cycle = walk(biped, gait, 30, start=PlantState(0.0, "left", q_star, dq_star)).steps
    reference = {s.stance: _reduced(s) for s in cycle[-2:]}
    # The walk from x* itself scatters about its last steps by the ticks' phase at impact.
    scatter = max(np.linalg.norm(_reduced(s) - reference[s.stance]) for s in cycle[5:])
    assert scatter < 5e-3
    rng = np.random.default_rng(7)
    for _ in range(3):
        direction = rng.normal(size=12)
        direction[0] = 0.0                       # a heading change is neutral
        if kind == "velocity":
            q, dq = q_star, dq_star + 0.1 * direction / np.linalg.norm(direction)
        else:
            moved = np.linalg.norm(_hip(biped, q_star + 1e-6 * direction) - _hip(biped, q_star))
            q, dq = q_star + 0.01 * 1e-6 * direction / moved, dq_star
        q, dq = _on_the_impact_surface(biped, q, dq, dq_star)
        x = np.r_[q, dq]
        start = np.linalg.norm((x - x_star)[1:])
        for _ in range(30):
            x = reduced(x)
        assert np.linalg.norm((x - x_star)[1:]) < 1e-3 * start

        result = walk(biped, gait, 30, start=PlantState(0.0, "left", q, dq),
                      limits=None if kind == "velocity" else SETTLING_LIMITS)
        assert result.failure is None
        distance = [np.linalg.norm(_reduced(s) - reference[s.stance]) for s in result.steps]
        assert distance[0] > 30 * scatter
        # At the rate of the largest multiplier (0.75 a step) while above the scatter.
        assert distance[10] < 2.0 * 0.75 ** 10 * distance[0]
        assert max(distance[-5:]) < 2 * scatter


def test_the_step_map_is_yaw_equivariant(biped, nominal):
    gait, _ = nominal
    x = np.r_[gait.start["q"], gait.start["dq"]]
    turned = x.copy()
    turned[0] += 0.5
    full = FullModel(biped, gait)
    image, turned_image = full(x), full(turned)
    np.testing.assert_allclose(turned_image[1:], image[1:], atol=1e-9)
    # The mirror flips yaw: a heading 0.5 rad to the left comes back 0.5 rad to the right.
    assert turned_image[0] - image[0] == pytest.approx(-0.5, abs=1e-9)
