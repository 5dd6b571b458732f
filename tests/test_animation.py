"""
Test walk.gif from a short real record.

Its frames, its size, and that the robot it draws is where the recorded odometry says it is.
"""
from __future__ import annotations

from biped_bringup.commands import plot as plot_command
from biped_bringup.figures import animation
from biped_bringup.figures.plots import read_figure_series
from biped_bringup.runner import run_scenario
from biped_bringup.scenario import load_scenario
from biped_description.model import load_biped
import numpy as np
from PIL import Image
import pytest

DURATION = 1.5


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """Record a real run of 1.5 s (the three nodes in one process), about three steps."""
    out = tmp_path_factory.mktemp("walk")
    result = run_scenario(load_scenario(), out, duration=DURATION, compose=True)
    assert result.plant_code == 0, (out / "logs" / "biped_sim.log").read_text()
    return result


@pytest.fixture(scope="module")
def recording(short_run):
    return read_figure_series(short_run.bag)


def test_walk_gif_has_the_stated_frames_and_size(recording, tmp_path):
    # `biped plot` writes it through make_figures (tests/test_ros_system.py runs that).
    path = animation.write_animation(recording, tmp_path / "walk.gif")
    span = recording.t[-1] - recording.t[0]
    expected = int(np.floor(span * animation.FRAME_RATE + 1e-9)) + 1
    assert expected == int(DURATION * animation.FRAME_RATE)   # ticks 0 .. 1.499 s
    with Image.open(path) as gif:
        assert gif.format == "GIF"
        assert gif.n_frames == expected
        assert gif.size == animation.FRAME_SIZE
        assert gif.info["loop"] == 0
        delays = []
        for k in range(gif.n_frames):
            gif.seek(k)
            assert gif.size == animation.FRAME_SIZE
            delays.append(gif.info["duration"])
    assert set(delays) == {1000 / animation.FRAME_RATE}   # real time


def test_the_frames_are_the_ticks_at_the_frame_rate(recording):
    ticks = animation.frame_ticks(recording.t)
    assert len(ticks) == int(DURATION * animation.FRAME_RATE)
    np.testing.assert_allclose(recording.t[ticks] - recording.t[0],
                               np.arange(len(ticks)) / animation.FRAME_RATE, atol=1e-9)


def test_the_drawn_links_agree_with_the_recorded_odometry_at_every_tick(recording):
    """
    Check that q is relative to the stance foot in odom's axes.

    Placed by the recorded base, the model's hand must be the recorded /hand/odom, and the stance
    foot must sit on the ground at the last recorded footstep.
    """
    biped = load_biped()
    data = {side: biped[side].model.createData() for side in ("left", "right")}
    worst = {"base": 0.0, "hand": 0.0, "sole height": 0.0, "sole at footstep": 0.0}
    checked_feet = 0
    for i in range(len(recording.t)):
        side = "left" if recording.stance[i] > 0 else "right"
        points = animation.link_positions(biped, data, side, recording.q[i],
                                          recording.base_position[i])
        sole = points["l_sole" if side == "left" else "r_sole"]
        worst["base"] = max(worst["base"], np.abs(
            points["base_link"] - recording.base_position[i]).max())
        worst["hand"] = max(worst["hand"], np.abs(
            points["hand"] - recording.hand_position[i]).max())
        worst["sole height"] = max(worst["sole height"], abs(sole[2]))
        taken = np.searchsorted(recording.footsteps[:, 0], recording.t[i], side="right")
        if taken:
            checked_feet += 1
            worst["sole at footstep"] = max(worst["sole at footstep"], np.abs(
                sole[:2] - recording.footsteps[taken - 1, 1:3]).max())
    assert len(recording.footsteps) >= 2 and checked_feet > len(recording.t) // 2
    assert max(worst.values()) < 1e-9, worst


def test_the_force_scale_is_round_and_keeps_the_arrows_short():
    assert animation.force_scale(np.array([[2.1, 0.0, 0.0]])) == 5.0
    assert animation.force_scale(np.array([[0.0, 30.0, 40.0]])) == 100.0
    assert animation.force_scale(np.array([[0.5, 0.0, 0.0]])) == 1.0
    assert animation.force_scale(np.array([[0.0, 0.0, 8.0]])) == 20.0
    assert animation.force_scale(np.zeros((3, 3))) == 1.0


def test_the_help_states_the_animation_as_made():
    width, height = animation.FRAME_SIZE
    assert f"{width} x {height} px" in plot_command.PLOT_DESCRIPTION
    assert f"{animation.FRAME_RATE:g} frames per second" in plot_command.PLOT_DESCRIPTION
