"""
The average speed of a step, one definition for the plant's ``/biped/step_speed`` and the summary.

A step runs from one footstep's stamp t0 to the next one's t1; a track (the hip's, from
``/odom``; the leader's intended position, from ``/leader/intended_pose``) has a sample at
every tick, so at both. Its average speed over the step is the horizontal distance between
the two samples over t1 - t0 [m/s]. ROS-free.
"""
from __future__ import annotations

import math


def average_speed(start, end, t0: float, t1: float) -> float:
    """Horizontal distance from ``start`` to ``end`` (x, y, ... [m]) over ``t1 - t0`` [s]."""
    return math.hypot(end[0] - start[0], end[1] - start[1]) / (t1 - t0)
