"""The optimization problem (20): its map, constraints and cost agree with the full model."""
import subprocess
import sys

from biped_controller.core.law import HZDController
from biped_controller.gait_file import load_gait
from biped_description.model import load_biped
from biped_gait.closed_loop import walk
from biped_gait.design import impact_poses, pose_design
from biped_gait.fhzd import ForcedZeroDynamics, Reduced
from biped_gait.gaits import FIRST_WALK, gait_path, NOMINAL
from biped_gait.margins import step_margins
from biped_gait.optimize import Freedom, GaitProblem, impact_ankle_roll
from biped_gait.poincare import fixed_point, heading_sensitivity
from biped_gait.requirements import Requirements
from biped_gait.step_map import FullModel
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


def test_the_requirements_refuse_nonsense():
    with pytest.raises(ValueError, match="speed"):
        Requirements(speed=-1.0)
    with pytest.raises(ValueError, match="heading_weight"):
        Requirements(speed=0.5, heading_weight=float("nan"))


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
    # Two more rows: the ankle roll after a 3 N push either way, nominal far past them.
    assert len(ours.inequality) == len(theirs.inequality) + 2
    assert np.all(ours.margins["impact_ankle_roll"] < -2.0)       # 10 N m a unit


def test_the_post_impact_ankle_roll_of_the_constraint_is_the_full_closed_loops(biped, gait):
    """The FHZD step and the law at the impact against the 1 kHz closed loop, pushed."""
    x = np.r_[gait.start["q"], gait.start["dq"]]
    for push in (np.array([0.0, 3.0, 0.0]), np.array([0.0, -3.0, 0.0])):
        demand = impact_ankle_roll(ForcedZeroDynamics(biped, gait), HZDController(biped, gait),
                                   x, push)
        loop = walk(biped, gait, 2, force=lambda _t, _s: push, record=True)
        first = np.flatnonzero(np.diff(loop.series["stance"]) != 0)[0] + 1
        ticked = np.abs(loop.series["joint_torques"][first][[0, 4]]).max()
        # Held torques over 1 ms ticks move the impact state: 2.5-4% seen.
        assert demand == pytest.approx(ticked, rel=0.06)
        assert demand > 50.0       # nominal: the push the paper's gait does not stand


@pytest.mark.slow
def test_the_documented_command_regenerates_a_gait_that_walks_as_the_shipped_nominal(tmp_path):
    """
    docs/results.md: ``biped gait optimize --speed 0.577 --max-iterations 40 --out nominal.yaml``.

    From first_walk, the default initial gait.

    The optimizer stops at its iteration limit, not at an optimum, so its coefficients depend on
    rounding (the compiled law's and the reference's differ in the last bits, and the gait by
    some 0.05 in its coefficients). What it regenerates is checked by what the gait does: a fixed
    point of the full model, the speed asked for, a stable orbit with the shipped multiplier,
    the shipped margins and the shipped cost, each to a stated tolerance.
    """
    out = tmp_path / "nominal.yaml"
    done = subprocess.run([sys.executable, "-m", "biped_bringup.cli", "gait", "optimize",
                           "--speed", "0.577", "--max-iterations", "40", "--out", str(out)],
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
