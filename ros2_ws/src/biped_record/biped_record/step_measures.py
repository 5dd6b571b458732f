"""
The measures of a step, one definition each, for every walk, record, figure and gait report.

A step runs from one footstep to the next: in a walk from one impact to the next (at the
impacts' exact times), in a record from one ``/footstep`` stamp t0 to the next one's t1.

- **Speed** [m/s]: the horizontal distance a track moved over the step, over its duration:
  :func:`average_speed` between the track's samples at the step's two ends. The biped's
  track is its hip (base_link; ``/odom`` in a record), the leader's its intended position
  (``/leader/intended_pose``). The plant's ``/biped/step_speed``, the summary, ``speed.png``
  (Fig. 2 (c)), ``biped walk`` and the sweep all use it.
- **Step length and step width** [m]: as gait laboratories measure them, from footprints
  alone, against the line of travel of the other foot (:func:`step_length_and_width`), for
  ``biped walk`` and ``biped gait verify`` alike.

ROS-free.
"""
from __future__ import annotations

import math

import numpy as np


def average_speed(start, end, t0: float, t1: float) -> float:
    """Horizontal distance from ``start`` to ``end`` (x, y, ... [m]) over ``t1 - t0`` [s]."""
    return math.hypot(end[0] - start[0], end[1] - start[1]) / (t1 - t0)


def per_step_speeds(footsteps: np.ndarray, track: np.ndarray) -> list:
    """
    Return (t0, t1, speed) of each step between consecutive footsteps, from a record.

    ``footsteps``: rows (t, ...) of the footsteps' stamps [s]; ``track``: rows (t, x, y, ...),
    a sample at every tick (a record's). The speed is :func:`average_speed` between the
    track's first and last samples within [t0, t1]; a step with fewer than two is left out.
    """
    steps = []
    for (t0, *_), (t1, *_) in zip(footsteps[:-1], footsteps[1:]):
        inside = (track[:, 0] >= t0) & (track[:, 0] <= t1)
        if inside.sum() >= 2:
            first, last = track[inside][[0, -1]]
            steps.append((first[0], last[0],
                          average_speed(first[1:3], last[1:3], first[0], last[0])))
    return steps


def step_length_and_width(previous, landing, following) -> tuple[float, float]:
    """
    Return (step length, step width) [m] of the step from footprint ``previous`` to ``landing``.

    A step goes from ``previous`` (the foot that stays) to ``landing``; ``following``, the
    stance foot's next footprint, makes with ``previous`` one stride of that foot, whose
    direction is the line of travel. Step length is the step's displacement along that line;
    step width is the distance of ``landing`` from it (never negative, whichever foot lands).
    Footprints [m] in one horizontal frame (odom), only their (x, y) counting. On a straight
    periodic walk the line of travel is the walk's direction, so every step has the cycle's
    length and width whatever the heading does within a stride. A step's numbers are known
    only once the next footprint is down: the last step of a walk has none. NaN when
    ``following`` is at ``previous`` (no line of travel).
    """
    start = np.asarray(previous, dtype=float)[:2]
    stride = np.asarray(following, dtype=float)[:2] - start
    step = np.asarray(landing, dtype=float)[:2] - start
    norm = float(np.hypot(*stride))
    if not norm > 0.0:
        return float("nan"), float("nan")
    along = stride / norm
    return float(step @ along), float(abs(step[0] * along[1] - step[1] * along[0]))
