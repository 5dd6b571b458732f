"""The plant's sensors: encoders, floating-base odometry, the hand's pose, foot forces."""
from __future__ import annotations

import numpy as np

from biped_description.joints import joint_states
from biped_description.kinematics import link_poses, link_velocities
from biped_description.model import Biped
from biped_description.sensors import Sensors, quaternion
from biped_sim.core.integrator import PlantState


def measure(biped: Biped, data, state: PlantState, ground_reaction) -> Sensors:
    """Sensors at ``state``; ``ground_reaction`` [N] acts on the stance foot (odom axes)."""
    chart = biped[state.stance]
    positions, velocities = joint_states(chart, data, state.q, state.dq)
    poses = link_poses(chart, data, state.q, state.p_stance)
    twists = link_velocities(chart, data, state.q, state.dq)
    base, hand = poses["base_link"], poses["hand"]
    force = np.asarray(ground_reaction, dtype=float)
    zero = np.zeros(3)
    return Sensors(
        t=state.t, joint_positions=positions, joint_velocities=velocities,
        base_position=base.translation.copy(), base_orientation=quaternion(base.rotation),
        base_linear_velocity=base.rotation.T @ twists["base_link"].linear,
        base_angular_velocity=base.rotation.T @ twists["base_link"].angular,
        hand_position=hand.translation.copy(), hand_orientation=quaternion(hand.rotation),
        hand_linear_velocity=hand.rotation.T @ twists["hand"].linear,
        hand_angular_velocity=hand.rotation.T @ twists["hand"].angular,
        left_sole_force=force if state.stance == "left" else zero,
        right_sole_force=force if state.stance == "right" else zero)
