"""
The stance-chart state from what a real robot measures.

Measured: physical joint angles and rates (encoders, ``PHYSICAL_JOINTS`` order), the
floating base's pose and twist in odom (``base_link``; linear and angular velocity in odom
axes), and which foot is in contact (from the foot force sensors).
"""
from __future__ import annotations

from biped_description.joints import NJ, PHYSICAL_TO_CHART
from biped_description.kernels import chart_kernels
from biped_description.kinematics import as_vector, LWA, solve, update_frames, zyx_angles
from biped_description.model import Biped, Chart, NQ, SIDES
import numpy as np
import pinocchio as pin


def _rotation(axis: str, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    if axis == "x":
        return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def chart_state(chart: Chart, data: pin.Data, joint_positions, joint_velocities,
                base_position, base_rotation, base_linear_velocity, base_angular_velocity,
                with_position: bool = True):
    """
    Return (q, dq, p_stance) in the chart of the foot in contact (``chart.side``).

    p_stance is None unless ``with_position``.

    Valid while that foot is at rest on the ground; the base's linear velocity is then
    implied by the rest, and is not used.
    """
    positions = as_vector("joint_positions", joint_positions, NJ)
    velocities = as_vector("joint_velocities", joint_velocities, NJ)
    base_position = as_vector("base_position", base_position, 3)
    omega = as_vector("base_angular_velocity", base_angular_velocity, 3)
    as_vector("base_linear_velocity", base_linear_velocity, 3)
    to_chart = PHYSICAL_TO_CHART[chart.side]
    q, dq = np.zeros(NQ), np.zeros(NQ)
    q[2:] = to_chart @ positions
    dq[2:] = to_chart @ velocities
    # The stance shin's orientation: torso -> hip roll -> hip pitch -> knee (physical order).
    hip_roll, hip_pitch, knee = -q[5], -q[4], -q[3]
    shin = (np.asarray(base_rotation) @ _rotation("x", hip_roll) @ _rotation("y", hip_pitch)
            @ _rotation("y", knee))
    q[:3] = zyx_angles(shin)
    # The base's angular velocity fixes the pivot's three rates given the joint rates.
    jac = pin.computeFrameJacobian(chart.model, data, q, chart.frame["base_link"], LWA)[3:]
    dq[:3] = solve(jac[:, :3], omega - jac[:, 3:] @ dq[3:])
    if not with_position:
        return q, dq, None
    update_frames(chart, data, q)
    p_stance = base_position - data.oMf[chart.frame["base_link"]].translation
    return q, dq, p_stance


def contact_side(left_normal_force: float, right_normal_force: float) -> str:
    """Return the foot in contact: the one whose sole pushes harder on the ground [N]."""
    return "left" if left_normal_force >= right_normal_force else "right"


def state_from_sensors(biped, data: dict, sensors):
    """
    Return (stance side, q, dq) from one tick's ``Sensors``.

    ``data`` maps each side to a ``pin.Data`` of its chart. The stance foot is the one the ground
    pushes harder.
    """
    side = contact_side(float(np.linalg.norm(sensors.left_sole_force)),
                        float(np.linalg.norm(sensors.right_sole_force)))
    rotation = sensors.base_rotation
    q, dq, _ = chart_state(
        biped[side], data[side], sensors.joint_positions, sensors.joint_velocities,
        sensors.base_position, rotation, rotation @ sensors.base_linear_velocity,
        rotation @ sensors.base_angular_velocity, with_position=False)
    return side, q, dq


class Reconstruction:
    """
    ``state_from_sensors`` on the chart kernels: ``Reconstruction(biped)(sensors)``.

    Returns (stance side, q, dq) as the reference does; fast=False runs the reference itself.
    Input it refuses is named by the reference's checks.
    """

    def __init__(self, biped: Biped, fast: bool = True):
        self.biped = biped
        self._data = {side: biped[side].model.createData() for side in SIDES}
        self._kernel = chart_kernels(biped) if fast else None

    def __call__(self, sensors):
        if self._kernel is None:
            return state_from_sensors(self.biped, self._data, sensors)
        left, right = sensors.left_sole_force, sensors.right_sole_force
        # The squared norms decide as the norms do, at a third of their cost.
        side = contact_side(float(left @ left), float(right @ right))
        try:
            x = self._kernel[side].chart_state(
                sensors.joint_positions, sensors.joint_velocities, sensors.base_position,
                sensors.base_rotation, sensors.base_linear_velocity,
                sensors.base_angular_velocity)
        except (TypeError, ValueError):
            state_from_sensors(self.biped, self._data, sensors)     # names what is wrong
            raise
        return side, x[:NQ], x[NQ:]
