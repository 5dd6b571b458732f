"""
Obstacles of a scenario (``biped_description.obstacles``) in the plane of odom.

Signed distances to their boundaries, positive outside an obstacle and negative inside it.
"""
from __future__ import annotations

from biped_description.obstacles import Circle, Obstacle
import numpy as np


def obstacle_distance(points, obstacle: Obstacle) -> np.ndarray:
    """Signed distance [m] from each point ``(N, 2)`` to the obstacle's boundary."""
    points = np.atleast_2d(np.asarray(points, dtype=float))[:, :2]
    if isinstance(obstacle, Circle):
        return np.linalg.norm(points - np.asarray(obstacle.center, float), axis=1) \
            - float(obstacle.radius)
    yaw = float(obstacle.yaw)
    c, s = np.cos(yaw), np.sin(yaw)
    relative = points - np.asarray(obstacle.center, float)
    local = np.abs(relative @ np.array([[c, -s], [s, c]]))   # into the box's axes
    excess = local - 0.5 * np.asarray(obstacle.size, float)
    outside = np.linalg.norm(np.maximum(excess, 0.0), axis=1)
    inside = np.minimum(excess.max(axis=1), 0.0)
    return outside + inside


def clearance(points, obstacles) -> np.ndarray:
    """Signed distance [m] from each point to the nearest obstacle (inf without any)."""
    points = np.atleast_2d(np.asarray(points, dtype=float))
    distances = [obstacle_distance(points, obstacle) for obstacle in obstacles]
    if not distances:
        return np.full(len(points), np.inf)
    return np.min(distances, axis=0)
