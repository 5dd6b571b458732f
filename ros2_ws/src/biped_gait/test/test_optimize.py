"""The optimization problem (20): its map, constraints and cost agree with the full model."""
import subprocess
import sys

from biped_controller.core.law import HZDController
from biped_controller.gait_file import load_gait
from biped_description.kinematics import theta_rate
from biped_description.model import load_biped
from biped_gait.closed_loop import walk
from biped_gait.design import impact_poses, pose_design
from biped_gait.fhzd import ForcedZeroDynamics, Reduced
from biped_gait.gaits import FIRST_WALK, gait_path, NOMINAL
from biped_gait.margins import step_margins
from biped_gait.optimize import (FEASIBILITY_TOLERANCE, Freedom, GaitProblem,
                                 HEADING_ROW_SCALE, impact_ankle_rolls, OPTIMALITY_TOLERANCE,
                                 optimize_gait, PULL_MIN_THETA_RATE, PULL_STEPS)
from biped_gait.poincare import fixed_point, heading_sensitivity
from biped_gait.requirements import Requirements
from biped_gait.step_map import FullModel
from biped_sim.core.integrator import PlantState
import numpy as np
import pytest


@pytest.fixture(scope="module")
def setting():
    biped, gait = load_biped(), load_gait(gait_path(FIRST_WALK))
    x0 = np.r_[gait.start["q"], gait.start["dq"]]
    x, residual, _ = fixed_point(Reduced(biped, gait), x0)
    assert residual < 1e-10
    requirements = Requirements(speed=0.577, force_step=2.0, torque_margin=0.0,
                                friction_margin=0.0, min_normal_force=0.0,
                                min_clearance=0.0, min_theta_rate=0.0)
    problem = GaitProblem(biped, gait, requirements)
    v = problem.v0.copy()
    v[-23:] = x[1:]
    return biped, gait, x, problem, problem.evaluate(v)


def test_the_problem_is_solved_at_the_fixed_point_of_the_step_map(setting):
    *_, evaluation = setting
    assert evaluation.failed is None
    assert np.linalg.norm(evaluation.equality[:-1]) < 1e-9


def test_its_constraints_are_the_full_models_margins(setting):
    biped, gait, x, _, evaluation = setting
    full = step_margins(biped, gait, x)
    margins = evaluation.margins
    # Sampled at 41 instants instead of every solver step: equal to sampling error.
    assert margins["torque"].min() == pytest.approx(full.torque, abs=0.5)
    assert 100 * margins["friction"] == pytest.approx(full.friction, abs=2.0)
    assert 100 * margins["normal_force"] == pytest.approx(full.normal_force, abs=2.0)
    assert margins["impulse"] == pytest.approx(full.impulse, rel=1e-6)
    assert margins["clearance"] == pytest.approx(full.clearance, abs=2e-3)
    assert margins["theta_rate"] == pytest.approx(full.theta_rate, abs=1e-2)


def test_its_heading_sensitivity_is_that_of_the_full_model_on_the_symmetric_orbit(setting):
    biped, gait, x, _, evaluation = setting
    symmetric = x.copy()
    symmetric[0] = -evaluation.yaw / 2
    assert abs(evaluation.sensitivity) == pytest.approx(
        heading_sensitivity(FullModel(biped, gait), symmetric, delta=2.0), rel=1e-5)


def test_the_cost_gradient_is_the_costs_central_difference(biped, gait):
    """
    The chain rule through S (not a forward difference of S^2) gives the cost's row.

    Nominal is heading-neutral (S below 1e-6 rad/N), where the heading term's gradient is
    small and its curvature large: a forward difference of the cost is off by that
    curvature times the step, up to 6% of the gradient here.
    """
    problem = GaitProblem(biped, gait, Requirements(speed=0.577))
    v = problem.v0
    row = problem.jacobian(v)[0]
    step = 1e-5
    for i in (0, 5, 20, 30):
        ahead, behind = v.copy(), v.copy()
        ahead[i] += step
        behind[i] -= step
        central = (problem.evaluate(ahead).cost - problem.evaluate(behind).cost) / (2 * step)
        assert row[i] == pytest.approx(central, rel=1e-3), i


def test_a_reference_pull_reads_the_theta_rate_of_the_pulled_closed_loop(biped, gait):
    """Three steps under a backward hand force: the FHZD's -dtheta/dt against the 1 kHz loop."""
    pull = 1.5
    problem = GaitProblem(biped, gait, Requirements(speed=0.577, reference_pull=pull,
                                                    heading_bound=1e-4))
    e = problem.evaluate(problem.v0)
    rates = (e.margins["pull_theta_rate"] + PULL_MIN_THETA_RATE).reshape(PULL_STEPS, -1)
    along = np.array([np.cos(e.yaw / 2), np.sin(e.yaw / 2)])
    force = -pull * np.r_[along, 0.0]
    x = problem.state(problem.v0)
    loop = walk(biped, gait, PULL_STEPS, force=lambda _t, _s: force, record=True,
                start=PlantState(0.0, "left", x[:12], x[12:]))
    stance = loop.series["stance"]
    starts = np.r_[0, np.flatnonzero(np.diff(stance) != 0) + 1, len(stance)]
    ticked = [min(-theta_rate(dq) for dq in loop.series["dq"][a:b])
              for a, b in zip(starts[:-1], starts[1:])]
    np.testing.assert_allclose(rates.min(axis=1), ticked[:PULL_STEPS], atol=0.02)
    assert rates.min(axis=1)[-1] < rates.min(axis=1)[0]     # the pull slows it, step on step
    # The heading bound's two rows are the bound less S either way.
    np.testing.assert_allclose(e.margins["heading"] * HEADING_ROW_SCALE,
                               1e-4 - np.array([e.sensitivity, -e.sensitivity]), rtol=1e-12)


def test_the_requirements_refuse_nonsense():
    with pytest.raises(ValueError, match="speed"):
        Requirements(speed=-1.0)
    with pytest.raises(ValueError, match="heading_weight"):
        Requirements(speed=0.5, heading_weight=float("nan"))
    with pytest.raises(ValueError, match="reference_pull"):
        Requirements(speed=0.5, reference_pull=-1.0)
    with pytest.raises(ValueError, match="heading_bound"):
        Requirements(speed=0.5, heading_bound=0.0)


def test_a_gaits_impact_poses_are_those_of_the_design_they_give_back():
    biped, gait = load_biped(), load_gait(gait_path(NOMINAL))
    design = pose_design(biped, gait)
    q_plus, q_minus = impact_poses(biped, design, xtol=1e-13)
    np.testing.assert_allclose(q_plus[2:9], gait.leg[:, 0], atol=1e-9)
    np.testing.assert_allclose(q_minus[2:9], gait.leg[:, 3], atol=1e-9)
    # A gait whose end coefficients are not a design's is refused.
    leg = gait.leg.copy()
    leg[0, 0] += 1e-3
    with pytest.raises(ValueError, match="not those of a design"):
        pose_design(biped, type(gait)(**{**gait.__dict__, "leg": leg}))


def test_freeing_the_blend_and_the_poses_changes_nothing_at_the_initial_guess():
    biped, gait = load_biped(), load_gait(gait_path(NOMINAL))
    requirements = Requirements(speed=0.577)
    fixed = GaitProblem(biped, gait, requirements)
    free = GaitProblem(biped, gait, Requirements(speed=0.577, reference_push=3.0),
                       Freedom(blend=True, poses=True))
    assert len(free.v0) == len(fixed.v0) + 1 + 4
    rebuilt = free.gait(free.v0)
    np.testing.assert_allclose(rebuilt.leg, gait.leg, atol=1e-9)
    assert rebuilt.theta_minus == pytest.approx(gait.theta_minus, abs=1e-12)
    assert rebuilt.correction_blend == gait.correction_blend
    ours, theirs = free.evaluate(free.v0), fixed.evaluate(fixed.v0)
    np.testing.assert_allclose(ours.equality, theirs.equality, atol=1e-8)
    # Eight more rows: each ankle roll either way after a 3 N push either way; nominal far
    # past them.
    assert len(ours.inequality) == len(theirs.inequality) + 8
    rows = ours.margins["impact_ankle_roll"].reshape(2, 2, 2)      # sign, push, ankle
    assert np.all(rows.min(axis=(0, 2)) < -2.0)                    # 10 N m a unit
    np.testing.assert_allclose(ours.margins["impact_ankle_roll_demand"],
                               45.0 - 10.0 * rows.min(axis=(0, 2)))


def test_the_post_impact_ankle_roll_of_the_constraint_is_the_full_closed_loops(biped, gait):
    """The FHZD step and the law at the impact against the 1 kHz closed loop, pushed."""
    x = np.r_[gait.start["q"], gait.start["dq"]]
    for push in (np.array([0.0, 3.0, 0.0]), np.array([0.0, -3.0, 0.0])):
        demand = np.abs(impact_ankle_rolls(ForcedZeroDynamics(biped, gait),
                                           HZDController(biped, gait), x, push)).max()
        loop = walk(biped, gait, 2, force=lambda _t, _s: push, record=True)
        first = np.flatnonzero(np.diff(loop.series["stance"]) != 0)[0] + 1
        ticked = np.abs(loop.series["joint_torques"][first][[0, 4]]).max()
        # Held torques over 1 ms ticks move the impact state: 2.5-4% seen.
        assert demand == pytest.approx(ticked, rel=0.06)
        assert demand > 50.0       # nominal: the push the paper's gait does not stand


@pytest.mark.slow
def test_the_documented_command_regenerates_a_gait_that_walks_as_the_shipped_nominal(tmp_path):
    """
    Run the recipe of docs/results.md, and walk what it makes.

    ``biped gait optimize --speed 0.577 --solver slsqp --max-iterations 40 --out nominal.yaml``,
    from first_walk, the default initial gait.

    The optimizer stops at its iteration limit, not at an optimum, so its coefficients depend on
    rounding (the compiled law's and the reference's differ in the last bits, and the gait by
    some 0.05 in its coefficients). What it regenerates is checked by what the gait does: a fixed
    point of the full model, the speed asked for, a stable orbit with the shipped multiplier,
    the shipped margins and the shipped cost, each to a stated tolerance.
    """
    out = tmp_path / "nominal.yaml"
    done = subprocess.run([sys.executable, "-m", "biped_bringup.cli", "gait", "optimize",
                           "--speed", "0.577", "--solver", "slsqp", "--max-iterations", "40",
                           "--out", str(out)],
                          capture_output=True, text=True, timeout=1800)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "iteration  10:" in done.stderr        # progress while it runs
    regenerated, shipped = load_gait(out), load_gait(gait_path(NOMINAL))
    assert regenerated.name == shipped.name == NOMINAL
    ours, theirs = regenerated.measured, shipped.measured
    assert ours["residual"] < 1e-10                                   # full model, |P(x) - x|
    assert ours["speed"] == pytest.approx(0.577, abs=1e-3)            # m/s
    assert ours["largest_multiplier"] < 1.0
    assert ours["largest_multiplier"] == pytest.approx(theirs["largest_multiplier"], abs=0.01)
    assert abs(ours["heading_sensitivity"]) < 1e-5                    # rad/N: heading-neutral
    for name, value in theirs["margins"].items():
        assert ours["margins"][name] == pytest.approx(value, rel=0.05), name
    assert ours["optimization"]["cost"] == pytest.approx(theirs["optimization"]["cost"],
                                                         rel=0.02)


@pytest.mark.slow
def test_ipopt_converges_to_the_stated_tolerances_within_two_minutes(biped):
    """
    From the shipped nominal, the heading term as a bound (so the cost is the effort).

    The paper's recipe (SLSQP, 40 iterations) stops short of an optimum; IPOPT ends where the
    KKT residual and the constraint violation are inside the stated tolerances, and the gait
    it gives is a stable cycle at the speed asked.
    """
    gait = load_gait(gait_path(NOMINAL))
    requirements = Requirements(speed=0.577, heading_weight=0.0, heading_bound=1e-6)
    found, solve = optimize_gait(biped, gait, requirements, "converged", max_iterations=100)
    assert solve["solver"] == "ipopt" and solve["converged"], solve["message"]
    assert solve["feasibility"] <= FEASIBILITY_TOLERANCE
    assert solve["optimality"] <= OPTIMALITY_TOLERANCE
    assert solve["cost"] < 1.0                 # less effort than nominal, its initial guess
    # The bound's rows, (1e-6 - |S|) / HEADING_ROW_SCALE, are met to the stated feasibility.
    assert abs(solve["heading_sensitivity"]) <= 1e-6 + FEASIBILITY_TOLERANCE * HEADING_ROW_SCALE
    x, residual, _ = fixed_point(Reduced(biped, found), np.r_[found.start["q"],
                                                              found.start["dq"]])
    assert residual < 1e-9
