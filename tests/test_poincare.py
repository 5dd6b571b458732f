"""The shipped gait at its fixed point: periodic, stable, within its limits (paper V-A)."""
import numpy as np
import pytest

from biped_controller.gait_file import load_gait
from biped_description.model import load_biped
from biped_gait.gaits import default_gait_path
from biped_gait.poincare import step_map, verify


@pytest.mark.slow
def test_the_shipped_gait_is_a_stable_cycle_within_its_limits():
    biped, gait = load_biped(), load_gait(default_gait_path())
    report = verify(biped, gait)
    assert report["residual"] < 1e-8
    # Yaw is neutral: the mirrored step map sends a heading change to minus itself.
    assert report["yaw_neutral_multiplier"] == pytest.approx(-1.0, abs=1e-5)
    assert report["largest_multiplier"] < 1.0
    assert report["speed"] == pytest.approx(0.577, abs=0.01)
    margins = report["margins"]
    for name in ("torque", "friction", "normal_force", "impulse", "theta_rate", "clearance"):
        assert margins[name] > 0, name


def test_the_step_map_is_yaw_equivariant():
    biped, gait = load_biped(), load_gait(default_gait_path())
    x = np.r_[gait.start["q"], gait.start["dq"]]
    turned = x.copy()
    turned[0] += 0.5
    image, turned_image = step_map(biped, gait, x), step_map(biped, gait, turned)
    np.testing.assert_allclose(turned_image[1:], image[1:], atol=1e-9)
    # The mirror flips yaw: a heading 0.5 rad to the left comes back 0.5 rad to the right.
    assert turned_image[0] - image[0] == pytest.approx(-0.5, abs=1e-9)
