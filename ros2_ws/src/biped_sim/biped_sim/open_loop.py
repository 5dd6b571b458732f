"""
A plant demonstration for before the walking controller exists.

The biped starts right after a hand-built foot strike; a joint-space PD (not the paper's
controller) swings the free leg forward with a knee bend until the next strike, and the
plant reports that strike's time and impulse and the first check that fails.
"""
from __future__ import annotations

from biped_description.joints import joint_torques
from biped_description.model import Biped
from biped_description.poses import double_support_pose, strike_state
from biped_sim.core.impact import impact_map
from biped_sim.core.integrator import PlantState
import numpy as np

SWING_DURATION = 0.35   # s, from the strike to the PD's target pose
PD_STIFFNESS = 300.0    # N m/rad
PD_DAMPING = 30.0       # N m s/rad
TORQUE_MARGIN = 0.93    # fraction of each motor's limit the PD may ask for


def initial_state(biped: Biped) -> PlantState:
    """Right after a strike of the right foot: the right leg is the new stance leg."""
    left, right = biped["left"], biped["right"]
    q, dq = strike_state(left)
    result = impact_map(left, right, left.model.createData(), left.model_ext.createData(),
                        q, dq, np.zeros(3))
    return PlantState(0.0, "right", result.q, result.dq, result.p_stance)


class SwingPD:
    """Joint torques [N m] that blend the post-strike pose into the next double-support pose."""

    def __init__(self, biped: Biped, start: PlantState):
        self.start = start.q.copy()
        self.target = double_support_pose(biped[start.stance])
        limits = biped.params.limits
        self.limit = TORQUE_MARGIN * np.r_[limits.foot_roll_torque, np.full(6, limits.leg_torque),
                                           np.full(3, limits.arm_torque)]

    def __call__(self, state: PlantState) -> np.ndarray:
        s = min(state.t / SWING_DURATION, 1.0)
        reference = (1 - s) * self.start + s * self.target
        reference[8] += 0.7 * np.sin(np.pi * s)   # swing knee flexes to clear the ground
        reference[7] -= 0.3 * np.sin(np.pi * s)   # and the swing hip lifts the thigh
        u = PD_STIFFNESS * (reference[2:] - state.q[2:]) - PD_DAMPING * state.dq[2:]
        return joint_torques(state.stance, np.clip(u, -self.limit, self.limit))
