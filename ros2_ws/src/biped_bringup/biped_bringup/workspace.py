"""Obstacles of a scenario in the plane of odom: signed distances to their boundaries.

An obstacle is ``{"circle": {"center": [x, y], "radius": r}}`` or
``{"box": {"center": [x, y], "size": [sx, sy], "yaw": psi}}`` (m, rad), as in a scenario
file. Distances are positive outside an obstacle and negative inside it.
"""
from __future__ import annotations

import numpy as np


def obstacle_distance(points, obstacle: dict) -> np.ndarray:
    """Signed distance [m] from each point ``(N, 2)`` to the obstacle's boundary."""
    points = np.atleast_2d(np.asarray(points, dtype=float))[:, :2]
    if "circle" in obstacle:
        circle = obstacle["circle"]
        return np.linalg.norm(points - np.asarray(circle["center"], float), axis=1) \
            - float(circle["radius"])
    box = obstacle["box"]
    yaw = float(box.get("yaw", 0.0))
    c, s = np.cos(yaw), np.sin(yaw)
    relative = points - np.asarray(box["center"], float)
    local = np.abs(relative @ np.array([[c, -s], [s, c]]))   # into the box's axes
    excess = local - 0.5 * np.asarray(box["size"], float)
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
