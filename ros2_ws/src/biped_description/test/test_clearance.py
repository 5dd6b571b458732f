from biped_description.clearance import clearance, obstacle_distance
from biped_description.obstacles import Box, Circle
import numpy as np
import pytest

CIRCLE = Circle(center=(1.0, 2.0), radius=0.5)
BOX = Box(center=(0.0, 0.0), size=(2.0, 1.0), yaw=np.pi / 2)


def test_circle_distance_is_signed():
    d = obstacle_distance([[1.0, 3.0], [1.0, 2.25], [4.0, 6.0]], CIRCLE)
    np.testing.assert_allclose(d, [0.5, -0.25, 4.5])


def test_box_distance_follows_its_yaw():
    # Turned by 90 degrees, the box is 1 m wide along x and 2 m long along y.
    d = obstacle_distance([[0.0, 1.5], [1.0, 0.0], [0.0, 0.0], [1.5, 2.0]], BOX)
    np.testing.assert_allclose(d, [0.5, 0.5, -0.5, np.hypot(1.0, 1.0)])


def test_box_distance_equals_the_nearest_sampled_boundary_point():
    box = Box(center=(0.3, -0.2), size=(1.2, 0.4), yaw=0.7)
    u = np.linspace(-0.5, 0.5, 2001)
    edges = np.concatenate([np.c_[u * 1.2, np.full_like(u, 0.2)],
                            np.c_[u * 1.2, np.full_like(u, -0.2)],
                            np.c_[np.full_like(u, 0.6), u * 0.4],
                            np.c_[np.full_like(u, -0.6), u * 0.4]])
    c, s = np.cos(0.7), np.sin(0.7)
    boundary = edges @ np.array([[c, s], [-s, c]]) + [0.3, -0.2]
    points = np.random.default_rng(1).uniform(-2, 2, (50, 2))
    nearest = np.min(np.linalg.norm(points[:, None] - boundary[None], axis=2), axis=1)
    np.testing.assert_allclose(np.abs(obstacle_distance(points, box)), nearest, atol=1e-3)


def test_clearance_is_the_nearest_obstacle_and_infinite_without_any():
    assert clearance([[0.0, 1.0]], [CIRCLE, BOX])[0] == pytest.approx(0.0)
    assert clearance([[0.0, 0.0]], []) == pytest.approx(np.inf)
