"""The leader's impedance (2): the force it applies to the biped's hand."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LeaderImpedance:
    """F_e = K_L (p_L - p_E) + N_L (dp_L - dp_E); stiffness [N/m], damping [N s/m]."""

    stiffness: float = 10.0
    damping: float = 2.0

    def __post_init__(self):
        for name in ("stiffness", "damping"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"leader {name} must be a non-negative number, got {value}")

    def force(self, intended_position, intended_velocity, hand_position, hand_velocity):
        """F_e [N] in odom."""
        return (self.stiffness * (np.asarray(intended_position) - hand_position)
                + self.damping * (np.asarray(intended_velocity) - hand_velocity))
