"""The plant's sensors: encoders, floating-base odometry, the hand's pose, foot forces."""
from __future__ import annotations

from biped_description.joints import joint_states
from biped_description.kinematics import LWA
from biped_description.model import Biped
from biped_description.sensors import quaternion, Sensors
from biped_sim.core.integrator import PlantState
import numpy as np
import pinocchio as pin


def measure(biped: Biped, data, state: PlantState, ground_reaction) -> Sensors:
    """Sensors at ``state``; ``ground_reaction`` [N] acts on the stance foot (odom axes)."""
    chart = biped[state.stance]
    # joint_states' kinematic pass (with velocities) places every frame for the rest.
    positions, velocities = joint_states(chart, data, state.q, state.dq)
    offset = pin.SE3(np.eye(3), state.p_stance)
    base_id, hand_id = chart.frame["base_link"], chart.frame["hand"]
    base, hand = offset * data.oMf[base_id], offset * data.oMf[hand_id]
    twists = {"base_link": pin.getFrameVelocity(chart.model, data, base_id, LWA),
              "hand": pin.getFrameVelocity(chart.model, data, hand_id, LWA)}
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
