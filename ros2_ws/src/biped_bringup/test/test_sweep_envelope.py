"""
Test what a sweep says about its results, on synthetic rows (no case is walked).

The margin maps' colours keep their meaning whatever the map holds, and ``envelope.txt``
describes every kind of grid.
"""
import math

from biped_bringup.sweep import run as sweep
from biped_bringup.sweep import spec as sweep_spec
from biped_bringup.sweep.case import COLUMNS
from biped_bringup.sweep.figures import make_sweep_figures, MARGIN_COLOURS, margin_norm
import matplotlib
import numpy as np
import pytest


def colours(values):
    return matplotlib.colormaps[MARGIN_COLOURS](margin_norm(np.asarray(values))(values))


def redness(rgba):
    """Red minus blue: > 0 on the violation side of the map, < 0 on the margin side."""
    return rgba[..., 0] - rgba[..., 2]


def test_a_map_whose_every_cell_is_past_its_limit_is_red_and_palest_where_least_violated():
    violated = np.array([[-40.0, -12.0], [-3.0, -0.5]])
    rgba = colours(violated)
    assert np.all(redness(rgba) > 0.0)
    # The least violated cell is the palest (nearest to white) red, not a large margin.
    whiteness = rgba[..., :3].sum(axis=-1)
    assert np.argmax(whiteness) == np.argmax(violated)
    assert np.argmin(whiteness) == np.argmin(violated)


def test_a_map_with_every_cell_inside_its_limit_is_blue_and_palest_near_the_limit():
    inside = np.array([0.2, 5.0, 30.0])
    rgba = colours(inside)
    assert np.all(redness(rgba) < 0.0)
    assert np.all(np.diff(rgba[:, :3].sum(axis=-1)) < 0.0)


def test_a_margin_and_a_violation_of_the_same_size_are_equally_strong_on_a_mixed_map():
    values = np.array([-7.0, 7.0, 25.0, np.nan])
    rgba = colours(values)
    assert redness(rgba[0]) > 0.0 > redness(rgba[1])
    norm = margin_norm(values)
    assert norm(-7.0) - 0.5 == pytest.approx(0.5 - norm(7.0))
    # Zero margin is the middle of the map, whatever the map's range.
    assert margin_norm(values)(0.0) == pytest.approx(0.5)
    assert margin_norm(np.array([-100.0, -1.0]))(0.0) == pytest.approx(0.5)


# -- envelope.txt --------------------------------------------------------------------------

SPEC = {
    "sweep": "synthetic",
    "duration": 1.0,
    "grids": [
        {"name": "push", "grid": {"push_y": [-4.0, -2.0, 0.0, 2.0, 4.0]}},
        {"name": "turns", "grid": {"turn_angle": [15.0, 45.0, 90.0],
                                   "turn_radius": [1.0, 3.0]}},
        {"name": "speeds", "fixed": {"stiffness": 20.0},
         "grid": {"damping": [1.0, 2.0], "speed_ratio": [0.4, 0.8, 1.2, 1.6]}},
        {"name": "sampled", "latin_hypercube": {"samples": 6, "seed": 3, "ranges": {
            "speed_ratio": [0.5, 1.5], "damping": [1.0, 4.0]}}},
        {"name": "three", "grid": {"speed_ratio": [0.8, 1.2], "push_x": [0.0, 1.0],
                                   "damping": [2.0, 3.0]}},
    ],
}


def synthetic_row(case, followed: bool, reason: str = "", time: float = math.nan) -> dict:
    row = {column.name: column.missing for column in COLUMNS}
    row.update(case.parameters, case_id=case.case_id, followed=followed,
               outcome="completed" if followed or not reason else "failed",
               failure_reason=reason, failure_time=time,
               failure_message="l_ankle_roll torque 61 N m over its limit" if
               reason == "torque_limit" else "")
    return row


def would_follow(p) -> tuple:
    """Return (followed, reason, time) of a made-up envelope: |push| <= 2 N, no sharp turn."""
    if abs(p["push_y"]) > 2.0:
        return False, "friction_cone" if p["push_y"] > 0 else "torque_limit", 0.7
    if p["turn_radius"] < 2.0 and p["turn_angle"] > 30.0:
        return False, "torque_limit", 0.6
    if p["speed_ratio"] < 0.5:
        return False, "theta_stalled", 0.9
    if p["speed_ratio"] > 1.3:
        return False, "", math.nan           # completed, not following
    return True, "", math.nan


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    folder = tmp_path_factory.mktemp("synthetic")
    spec = sweep_spec.spec_from_dict(SPEC, str(folder / "synthetic.yaml"), folder)
    rows = [synthetic_row(case, *would_follow(case.parameters)) for case in spec.cases]
    return spec, rows, folder


def section(lines, name):
    start = next(i for i, line in enumerate(lines) if line.startswith(f"{name}: "))
    end = next((i for i in range(start + 1, len(lines)) if not lines[i].startswith("  ")),
               len(lines))
    return lines[start], lines[start + 1:end]


def test_every_grid_is_described(synthetic):
    spec, rows, _ = synthetic
    lines = sweep.describe_envelope(spec, rows)
    assert [line.split(":")[0] for line in lines if not line.startswith(" ")] == [
        "push", "turns", "speeds", "sampled", "three"]


def test_a_one_axis_push_grid_gives_its_band_and_what_ended_it_either_side(synthetic):
    spec, rows, _ = synthetic
    heading, body = section(sweep.describe_envelope(spec, rows), "push")
    assert heading == "push: push_y (5 cases): 3 followed, 1 friction_cone, 1 torque_limit"
    assert body == ["  followed for push_y -2 N to 2 N; below, -4: torque_limit "
                    "(l_ankle_roll) at 0.70 s; above, 4: friction_cone at 0.70 s"]


def test_a_two_axis_grid_without_speed_gives_the_band_along_its_first_axis(synthetic):
    spec, rows, _ = synthetic
    heading, body = section(sweep.describe_envelope(spec, rows), "turns")
    assert heading.startswith("turns: turn_angle x turn_radius (6 cases)")
    assert body == [
        "  turn_radius = 1 m: followed at turn_angle 15 deg only; above, 45: torque_limit "
        "(l_ankle_roll) at 0.60 s",
        "  turn_radius = 3 m: followed for turn_angle 15 deg to 90 deg"]


def test_a_speed_grid_gives_the_band_of_speed_ratios_in_metres_per_second(synthetic):
    spec, rows, _ = synthetic
    heading, body = section(sweep.describe_envelope(spec, rows), "speeds")
    assert "stiffness = 20 N/m" in heading
    low, high = 0.8 * spec.gait_speed, 1.2 * spec.gait_speed
    assert body == [f"  damping = {d:g} N s/m: followed for speed_ratio 0.8 to 1.2 ({low:.3f} "
                    f"to {high:.3f} m/s); below, 0.4: theta_stalled at 0.90 s; above, 1.6: "
                    "not following" for d in (1.0, 2.0)]


def test_a_hypercube_and_a_three_axis_grid_give_each_axis_range_over_the_followed_cases(
        synthetic):
    spec, rows, _ = synthetic
    lines = sweep.describe_envelope(spec, rows)
    heading, body = section(lines, "sampled")
    assert "latin_hypercube, 6 cases" in heading
    cases = [case for case in spec.cases if "sampled" in case.grids]
    followed = [c.parameters["speed_ratio"] for c in cases if would_follow(c.parameters)[0]]
    assert body[0] == (f"  speed_ratio: followed from {min(followed):g} to "
                       f"{max(followed):g} (sampled "
                       f"{min(c.parameters['speed_ratio'] for c in cases):g} to "
                       f"{max(c.parameters['speed_ratio'] for c in cases):g})")
    heading, body = section(lines, "three")
    assert heading.startswith("three: speed_ratio x push_x x damping (8 cases): 8 followed")
    assert body[1] == "  push_x: followed from 0 N to 1 N (sampled 0 N to 1 N)"


def test_cases_not_yet_run_are_counted_and_the_figures_are_drawn_for_every_grid(synthetic):
    spec, rows, folder = synthetic
    push_ids = set(next(g for g in spec.grids if g.name == "push").case_ids)
    partial = [row for row in rows if row["case_id"] not in push_ids
               or row["push_y"] != 4.0]
    heading, _ = section(sweep.describe_envelope(spec, partial), "push")
    assert heading.endswith("; 1 not run")
    paths = make_sweep_figures(spec, partial, folder)
    assert len(paths) == len(spec.grids) and all(p.stat().st_size > 10000 for p in paths)


# -- two envelopes overlaid ------------------------------------------------------------------

def test_two_sweeps_of_one_spec_are_matched_by_the_leader_and_overlaid(synthetic, tmp_path):
    """The second follows one push further each way; the counts and figures say so."""
    from biped_bringup.sweep.compare import compare_figures, followed_counts
    import yaml

    spec, rows, _ = synthetic
    text = yaml.safe_dump(SPEC)
    folders = []
    for name, wider in (("first", False), ("second", True)):
        folder = tmp_path / name
        folder.mkdir()
        (folder / "spec.yaml").write_text(text)
        journal = sweep.Journal(folder / "cases.csv")
        for case, row in zip(spec.cases, rows):
            row = dict(row)
            if wider and abs(case.parameters["push_y"]) == 4.0 and "push" in case.grids:
                row.update(followed=True, outcome="completed", failure_reason="")
            # The case ids digest the gait: the two sweeps' differ.
            row["case_id"] = f"{name}-{row['case_id']}"
            journal.append(row)
        journal.close()
        folders.append(folder)
    counts = followed_counts(*folders)
    assert counts["push"] == (3, 5, 5)
    assert counts["turns"] == (4, 4, 6)
    paths = compare_figures(*folders, ("paper", "new"), tmp_path / "overlay")
    # Every grid of up to two axes, not the hypercube or the three-axis grid.
    assert [p.name for p in paths] == ["overlay_push.png", "overlay_turns.png",
                                       "overlay_speeds.png"]
    assert all(p.stat().st_size > 5000 for p in paths)
    (folders[1] / "spec.yaml").write_text(text + "# another spec\n")
    with pytest.raises(sweep.SweepError, match="different specs"):
        followed_counts(*folders)
