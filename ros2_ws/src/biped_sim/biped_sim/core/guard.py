"""
The foot-strike guard (5): the swing foot reaches the ground moving down.

The ground is the plane z = 0 of odom and the stance foot stands on it, so the swing
foot's height above the stance foot is its height above the ground.
"""
from __future__ import annotations

from biped_description.kinematics import swing_foot_height

__all__ = ["swing_foot_height", "crossed"]


def crossed(height_before: float, height_after: float) -> bool:
    """
    Return True if the swing foot went from above the ground to on or below it.

    Right after an impact the new swing foot is on the ground (height 0), so a step's first
    interval never counts: the foot must be above the ground first.
    """
    return height_before > 0.0 and height_after <= 0.0
