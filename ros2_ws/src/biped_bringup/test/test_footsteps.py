"""
Step length and width have one meaning: along and across the line of travel, from footprints.

``biped walk`` and ``biped gait verify`` both measure them with
``biped_record.step_measures.step_length_and_width``, so they report the same numbers for a gait.
"""
import json
import math

from biped_bringup.cli import main
from biped_record.step_measures import step_length_and_width
import numpy as np
import pytest


def footprints(length, width, direction, count=6, origin=(0.3, -1.2)):
    """Return the footprints [m] of a straight walk along ``direction`` [rad], left first."""
    along = np.array([math.cos(direction), math.sin(direction)])
    across = np.array([-along[1], along[0]])
    return [np.array(origin) + k * length * along + (0.5 if k % 2 == 0 else -0.5) * width
            * across for k in range(count)]


@pytest.mark.parametrize("direction", [0.0, 0.7, -2.5])
def test_a_straight_walk_gives_its_length_and_width_at_every_step_whatever_its_direction(
        direction):
    feet = footprints(0.31, 0.05, direction)
    for previous, landing, following in zip(feet, feet[1:], feet[2:]):
        length, width = step_length_and_width(previous, landing, following)
        assert length == pytest.approx(0.31, abs=1e-12)
        assert width == pytest.approx(0.05, abs=1e-12)


def test_the_line_of_travel_is_the_other_foots_stride_not_the_steps_own_direction():
    # The swing foot lands 0.3 m ahead and 0.1 m to the side of a stride along +x.
    length, width = step_length_and_width([0.0, 0.0, 0.0], [0.3, 0.1, 0.02], [0.6, 0.0, 0.0])
    assert (length, width) == pytest.approx((0.3, 0.1))
    # A stride that turns by 0.2 rad: the same footprint is measured against the new line.
    stride = 0.6 * np.array([math.cos(0.2), math.sin(0.2), 0.0])
    length, width = step_length_and_width(np.zeros(3), [0.3, 0.1, 0.0], stride)
    assert length == pytest.approx(0.3 * math.cos(0.2) + 0.1 * math.sin(0.2))
    assert width == pytest.approx(abs(0.1 * math.cos(0.2) - 0.3 * math.sin(0.2)))
    assert all(map(math.isnan, step_length_and_width(np.zeros(3), [0.3, 0.1], np.zeros(3))))


def test_walk_and_verify_report_the_same_step_length_and_width_for_the_same_gait(capsys):
    """
    On the paper's gait, started at its fixed point, every step of the walk is the cycle's.

    The walk holds torques over 1 ms ticks and verify integrates the law at every instant,
    which moves the footprints by some 1e-5 m: hence the tolerance.
    """
    assert main(["walk", "--gait", "nominal", "--steps", "7", "--json"]) == 0
    steps = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert main(["gait", "verify", "nominal", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert steps[-1]["step_length"] is None and steps[-1]["step_width"] is None
    for step in steps[:-1]:
        assert step["step_length"] == pytest.approx(report["step_length"], abs=1e-4)
        assert step["step_width"] == pytest.approx(report["step_width"], abs=1e-4)
    # Along the stance foot's heading (which swings +-0.02 rad within a stride), the width
    # would read some 5 mm more: the two definitions are far apart at this tolerance.
    assert report["step_width"] < 0.045
