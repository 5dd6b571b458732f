"""The optimization problem (20): its map, constraints and cost agree with the full model."""
import subprocess
import sys

from biped_controller.gait_file import load_gait
from biped_description.model import load_biped
from biped_gait.fhzd import Reduced
from biped_gait.gaits import FIRST_WALK, gait_path, NOMINAL
from biped_gait.margins import step_margins
from biped_gait.optimize import GaitProblem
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


@pytest.mark.slow
def test_the_documented_command_regenerates_a_gait_that_walks_as_the_shipped_nominal(tmp_path):
    """
    README: ``biped gait optimize --speed 0.577 --max-iterations 40 --out nominal.yaml``.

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
