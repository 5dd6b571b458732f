"""
A gait file's ``measured`` block is trusted only for the numbers it was measured on.

The block carries a fingerprint of those numbers; a file whose numbers changed since is
refused wherever it is used, naming the file and the command that measures it again, and
that command (``biped gait verify --write``) refreshes it.
"""
from dataclasses import replace
import shutil

from biped_bringup.cli import main
from biped_bringup.scenario import scenario_from_dict, ScenarioError
from biped_bringup.sweep.spec import spec_from_dict, SweepSpecError
from biped_controller.core.gait import fingerprint, GaitError, with_measured
from biped_controller.gait_file import load_gait, save_gait
from biped_gait.gaits import FIRST_WALK, gait_path, NO_HEADING_TERM, NOMINAL
import numpy as np
import pytest
import yaml


def edited_copy(tmp_path, name=NOMINAL, change=1e-4):
    """Copy a shipped gait, its swing knee's a2 moved by ``change`` [rad], nothing else."""
    data = yaml.safe_load(gait_path(name).read_text())
    data["leg"]["swing_knee"][2] += change
    path = tmp_path / f"{name}_edited.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.mark.parametrize("name", [NOMINAL, NO_HEADING_TERM, FIRST_WALK])
def test_every_shipped_gait_carries_the_fingerprint_of_its_numbers(name):
    gait = load_gait(gait_path(name))
    assert gait.measured["fingerprint"] == fingerprint(gait)


def test_the_fingerprint_changes_with_any_number_that_sets_the_motion_and_not_the_name(gait):
    base = fingerprint(gait)
    leg, start = gait.leg.copy(), {**gait.start, "dq": gait.start["dq"].copy()}
    leg[3, 1] = np.nextafter(leg[3, 1], 1.0)          # one unit in the last place
    start["dq"][5] += 1e-12
    changed = [replace(gait, leg=leg), replace(gait, start=start),
               replace(gait, correction_blend=0.7), replace(gait, theta_minus=-0.181)]
    assert len({base, *map(fingerprint, changed)}) == 1 + len(changed)
    assert fingerprint(replace(gait, name="renamed", measured={"speed": 1.0})) == base


def test_the_fingerprint_survives_the_trip_through_the_file_for_any_floats(gait, tmp_path):
    generator = np.random.default_rng(11)
    # Values of every magnitude a gait file admits (|a| < 3.14 rad), with a subnormal,
    # negative zero and long mantissas.
    exponents = generator.integers(-300, 1, (10, 4))
    values = generator.uniform(-3.0, 3.0, (10, 4)) * 10.0 ** exponents
    values[0, :3] = (5e-324, -0.0, 0.1 + 0.2)
    odd = replace(gait, leg=values[:7], arm=values[7:])
    path = tmp_path / "odd.yaml"
    save_gait(with_measured(odd, {"speed": 0.5}), path)
    loaded = load_gait(path)
    np.testing.assert_array_equal(loaded.leg, odd.leg)
    assert fingerprint(loaded) == fingerprint(odd) == loaded.measured["fingerprint"]


def test_a_file_edited_after_it_was_measured_is_refused_naming_it_and_the_fix(tmp_path):
    path = edited_copy(tmp_path)
    with pytest.raises(GaitError) as refused:
        load_gait(path)
    message = str(refused.value)
    assert str(path) in message and "measured on other numbers" in message
    assert f"biped gait verify --write {path}" in message
    # Read for its numbers alone, it loads.
    assert load_gait(path, check_measured=False).leg[6, 2] == pytest.approx(
        load_gait(gait_path(NOMINAL)).leg[6, 2] + 1e-4)


def test_a_measured_block_without_a_fingerprint_is_refused(tmp_path):
    data = yaml.safe_load(gait_path(NOMINAL).read_text())
    del data["measured"]["fingerprint"]
    path = tmp_path / "unstamped.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(GaitError, match="has no fingerprint"):
        load_gait(path)
    # A gait with nothing measured claims nothing, and is read.
    data["measured"] = {}
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    assert load_gait(path).measured == {}


def test_walks_scenarios_and_sweeps_refuse_the_stale_file(tmp_path, capsys):
    path = edited_copy(tmp_path)
    assert main(["walk", "--gait", str(path), "--steps", "1"]) == 2
    assert f"biped walk: {path}: measured:" in capsys.readouterr().err
    scenario = {"gait": str(path), "duration": 1.0, "control_rate": 1000.0,
                "leader": {"stiffness": 10.0, "damping": 2.0,
                           "path": {"waypoints": [[0.0, 0.0], [1.0, 0.0]]},
                           "speed": [[0.0, 0.5]]}}
    with pytest.raises(ScenarioError, match="gait: .*verify --write"):
        scenario_from_dict(scenario)
    with pytest.raises(SweepSpecError, match="verify --write"):
        spec_from_dict({"gait": str(path), "duration": 1.0,
                        "grids": [{"grid": {"speed_ratio": [1.0]}}]})


def test_verify_write_measures_the_edited_gait_again_and_changes_no_other_number(
        tmp_path, capsys):
    path = edited_copy(tmp_path)
    before = load_gait(path, check_measured=False)
    assert main(["gait", "verify", str(path), "--write", "--json"]) == 0
    assert (f"wrote the measured block of {path}; dropped optimization, written for other "
            "numbers") in capsys.readouterr().err
    after = load_gait(path)
    assert after.measured["fingerprint"] == fingerprint(before)
    for name in ("leg", "arm"):
        np.testing.assert_array_equal(getattr(after, name), getattr(before, name))
    for name in ("q", "dq"):
        np.testing.assert_array_equal(after.start[name], before.start[name])
    assert (after.theta_plus, after.theta_minus, after.correction_blend) == (
        before.theta_plus, before.theta_minus, before.correction_blend)
    # The block is this gait's: its own fixed point, found afresh.
    assert after.measured["residual"] < 1e-8
    assert after.measured["fixed_point"]["dq"] != before.measured["fixed_point"]["dq"]
    assert "optimization" not in after.measured


def test_verify_write_on_a_gait_that_still_fits_its_block_keeps_how_it_was_made(
        tmp_path, capsys):
    path = tmp_path / "nominal.yaml"
    shutil.copy(gait_path(NOMINAL), path)
    shipped = load_gait(path)
    assert main(["gait", "verify", str(path), "--write", "--json"]) == 0
    assert "dropped" not in capsys.readouterr().err
    again = load_gait(path)
    assert again.measured["optimization"] == shipped.measured["optimization"]
    assert again.measured["fingerprint"] == shipped.measured["fingerprint"]
    assert again.measured["speed"] == pytest.approx(shipped.measured["speed"], abs=1e-6)
