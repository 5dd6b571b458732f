"""The plant's sensors: encoders, floating-base odometry, the hand's pose, foot forces."""
from __future__ import annotations

from biped_description.joints import joint_states, PHYSICAL_JOINTS
from biped_description.kernels import chart_kernels
from biped_description.kinematics import LWA
from biped_description.model import Biped, SIDES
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


class Measurement:
    """
    The plant's sensors at a state, as :func:`measure` gives them, on the chart kernels.

    ``Measurement(biped)(state, ground_reaction)``; fast=False runs :func:`measure` itself, the
    numpy reference.
    """

    def __init__(self, biped: Biped, fast: bool = True):
        self.biped = biped
        self._data = biped[SIDES[0]].model.createData()
        self._kernel = chart_kernels(biped) if fast else None
        self._swing_ankle = {side: PHYSICAL_JOINTS.index(f"{biped[side].swing}_ankle_roll")
                             for side in SIDES}

    def __call__(self, state: PlantState, ground_reaction) -> Sensors:
        if self._kernel is None:
            return measure(self.biped, self._data, state, ground_reaction)
        side = state.stance
        out = self._kernel[side].sensors(state.q, state.dq, state.p_stance,
                                         self._swing_ankle[side])
        nj = len(PHYSICAL_JOINTS)
        base, hand = 2 * nj, 2 * nj + 16
        force = np.asarray(ground_reaction, dtype=float)
        zero = np.zeros(3)
        return Sensors(
            t=state.t, joint_positions=out[:nj], joint_velocities=out[nj:base],
            base_position=out[base:base + 3], base_orientation=out[base + 3:base + 7],
            base_linear_velocity=out[base + 7:base + 10],
            base_angular_velocity=out[base + 10:base + 13],
            hand_position=out[hand:hand + 3], hand_orientation=out[hand + 3:hand + 7],
            hand_linear_velocity=out[hand + 7:hand + 10],
            hand_angular_velocity=out[hand + 10:hand + 13],
            left_sole_force=force if side == "left" else zero,
            right_sole_force=force if side == "right" else zero)
