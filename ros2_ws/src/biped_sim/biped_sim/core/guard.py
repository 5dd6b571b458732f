"""The foot-strike guard (5): the swing foot reaches the ground moving down.

The ground is the plane z = 0 of odom and the stance foot stands on it, so the swing
foot's height above the stance foot is its height above the ground.
"""
from __future__ import annotations

import numpy as np

from biped_description.kinematics import swing_foot, swing_foot_height

__all__ = ["swing_foot_height", "crossed", "is_strike"]


def crossed(height_before: float, height_after: float) -> bool:
    """True if the swing foot went from above the ground to on or below it.

    Right after an impact the new swing foot is on the ground (height 0), so a step's first
    interval never counts: the foot must be above the ground first.
    """
    return height_before > 0.0 and height_after <= 0.0


def is_strike(chart, data, q, dq) -> bool:
    """State on the surface S of (5): p_v(q) = 0 (to 1e-9 m) and dp_v/dt < 0."""
    position, velocity = swing_foot(chart, data, q, dq)
    return bool(abs(position[2]) < 1e-9 and velocity[2] < 0.0 and np.all(np.isfinite(velocity)))
