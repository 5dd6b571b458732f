"""
Step length and step width: one definition, for every walk and for ``biped gait verify``.

They are measured as gait laboratories measure them, from footprints alone, against the
line of travel of the other foot: a step goes from footprint ``previous`` (the foot that
stays) to footprint ``landing``; the stance foot's next footprint ``following`` makes,
with ``previous``, one stride of that foot, whose direction is the line of travel. Step
length [m] is the step's displacement along that line; step width [m] is the distance of
``landing`` from it (never negative, whichever foot lands). Only the horizontal (x, y)
components of the footprints count.

On a straight periodic walk the line of travel is the walk's direction, so every step has
the length and the width of the cycle whatever the robot's heading does within a stride.
A step's numbers are known only once the next footprint is down: the last step of a walk
has none.
"""
from __future__ import annotations

import numpy as np


def step_length_and_width(previous, landing, following) -> tuple[float, float]:
    """
    Return (step length, step width) [m] of the step from ``previous`` to ``landing``.

    Footprints [m] in one horizontal frame (odom); ``following`` is the next footprint of
    the foot at ``previous``. NaN when ``following`` is at ``previous`` (no line of travel).
    """
    start = np.asarray(previous, dtype=float)[:2]
    stride = np.asarray(following, dtype=float)[:2] - start
    step = np.asarray(landing, dtype=float)[:2] - start
    norm = float(np.hypot(*stride))
    if not norm > 0.0:
        return float("nan"), float("nan")
    along = stride / norm
    return float(step @ along), float(abs(step[0] * along[1] - step[1] * along[0]))
