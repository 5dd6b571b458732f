"""
How near the last step came to the edges where a walk fails, for the people watching it.

Two margins give a failure away a step or more before it happens:

- the stance ankle roll's peak torque over its limit (``torque_limit``): turning sharply,
  being bumped sideways or asked for a speed far from the gait's raises it, the correction
  term's post-impact spike first;
- the smallest ``-dtheta/dt`` of the step (``theta_stalled``): a leader slowing down takes
  the energy the step needs to vault over the stance foot.

:class:`EdgeWatch` reads them every tick from the torques applied and the state, and at
each impact says whether the step came within ``NEAR`` of either edge.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

from biped_description.joints import ANKLE_ROLLS

#: A step is near the edge above this fraction of the ankle roll's limit [-] ...
NEAR_TORQUE = 0.85
#: ... or below this -dtheta/dt [rad/s] (the plant stops the walk at a stall, near 0).
NEAR_THETA_RATE = 0.25
_LEFT, _RIGHT = ANKLE_ROLLS


@dataclass(frozen=True)
class StepEdge:
    """One step's peak ankle roll torque over its limit [-] and smallest -dtheta/dt [rad/s]."""

    ankle_roll: float
    theta_rate: float

    @property
    def near(self) -> bool:
        return self.ankle_roll > NEAR_TORQUE or self.theta_rate < NEAR_THETA_RATE

    def warning(self) -> str:
        """Return what brought the step near the edge ('' if nothing did)."""
        parts = []
        if self.ankle_roll > NEAR_TORQUE:
            parts.append(f"stance ankle roll at {self.ankle_roll:.0%} of its limit")
        if self.theta_rate < NEAR_THETA_RATE:
            parts.append(f"-dtheta/dt down to {self.theta_rate:.2f} rad/s (a stall at 0)")
        return ("near the edge in the last step: " + ", ".join(parts)) if parts else ""


class EdgeWatch:
    """The margins of the step under way; ``ankle_roll_limit`` [N m]."""

    def __init__(self, ankle_roll_limit: float):
        if not ankle_roll_limit > 0.0:
            raise ValueError(f"ankle_roll_limit must be positive, got {ankle_roll_limit}")
        self.limit = float(ankle_roll_limit)
        self.last: StepEdge | None = None
        self._peak, self._slowest = 0.0, math.inf

    def tick(self, joint_torques, dq) -> None:
        """Take one tick's physical joint torques [N m] and chart velocity [rad/s]."""
        peak = max(abs(joint_torques[_LEFT]), abs(joint_torques[_RIGHT]))
        if peak > self._peak:
            self._peak = float(peak)
        rate = dq[1] + 0.5 * dq[3]          # -dtheta/dt: theta = -q2 - q4 / 2
        if rate < self._slowest:
            self._slowest = float(rate)

    def step_done(self) -> StepEdge:
        """Close the step at its impact; return its margins."""
        self.last = StepEdge(self._peak / self.limit, self._slowest)
        self._peak, self._slowest = 0.0, math.inf
        return self.last
