"""
The physical joints (URDF names) and their relation to a chart's coordinates.

A real robot's encoders and motors speak of physical joints; the charts speak of q1..q12.
For the stance leg the chart traverses the leg from the foot up, so its knee and hip
angles are the physical ones negated (hip: in reverse order, see ``model.py``).
"""
from __future__ import annotations

from biped_description.kinematics import LWA, solve, update_frames, zyx_angles, zyx_rate_matrix
from biped_description.model import ACTUATED, Chart, check_side, LEFT
import numpy as np
import pinocchio as pin

PHYSICAL_JOINTS = (
    "l_ankle_roll", "l_hip_roll", "l_hip_pitch", "l_knee",
    "r_ankle_roll", "r_hip_roll", "r_hip_pitch", "r_knee",
    "shoulder_yaw", "shoulder_pitch", "elbow",
)
#: The number of physical joints: the length of every joint-space vector a motor or an
#: encoder speaks in (joint positions, velocities, torques).
NJ = len(PHYSICAL_JOINTS)
_INDEX = {name: i for i, name in enumerate(PHYSICAL_JOINTS)}
#: The two ankle rolls' indices in ``PHYSICAL_JOINTS``: the stance one's torque is what the
#: correction term's post-impact spike and the turns load.
ANKLE_ROLLS = [_INDEX["l_ankle_roll"], _INDEX["r_ankle_roll"]]


def joint_torque_limits(params) -> np.ndarray:
    """Torque limit [N m] of each physical joint, in ``PHYSICAL_JOINTS`` order."""
    lim = params.limits
    by_kind = {"ankle_roll": lim.foot_roll_torque, "hip_roll": lim.leg_torque,
               "hip_pitch": lim.leg_torque, "knee": lim.leg_torque}
    return np.array([by_kind.get(name[2:], lim.arm_torque) for name in PHYSICAL_JOINTS])


def _chart_to_physical_matrix(side: str) -> np.ndarray:
    """
    Return the matrix A (10, 11) with ``u = A @ tau``.

    It maps physical joint torques to chart generalized forces.
    """
    s, w = ("l", "r") if side == LEFT else ("r", "l")
    rows = [(f"{s}_ankle_roll", -1), (f"{s}_knee", -1), (f"{s}_hip_pitch", -1),
            (f"{s}_hip_roll", -1), (f"{w}_hip_roll", 1), (f"{w}_hip_pitch", 1),
            (f"{w}_knee", 1), ("shoulder_yaw", 1), ("shoulder_pitch", 1), ("elbow", 1)]
    matrix = np.zeros((len(ACTUATED), NJ))
    for row, (name, sign) in enumerate(rows):
        matrix[row, _INDEX[name]] = sign
    return matrix


PHYSICAL_TO_CHART = {side: _chart_to_physical_matrix(side) for side in ("left", "right")}


def chart_inputs(side: str, joint_torques: np.ndarray) -> np.ndarray:
    """
    Chart input u (10,) [N m] from physical joint torques (11,) [N m].

    The swing foot's roll motor drives a massless foot, so its torque does not enter.
    """
    return PHYSICAL_TO_CHART[check_side(side)] @ joint_torques


def joint_torques(side: str, u: np.ndarray) -> np.ndarray:
    """Physical joint torques (11,) [N m] that realise chart input u (10,); swing ankle 0."""
    return PHYSICAL_TO_CHART[check_side(side)].T @ u


def joint_states(chart: Chart, data: pin.Data, q, dq):
    """
    Physical joint positions [rad] and velocities [rad/s], in ``PHYSICAL_JOINTS`` order.

    The swing foot is held level in roll, so its ankle angle is minus its shin's roll.
    """
    matrix = PHYSICAL_TO_CHART[chart.side]
    position = matrix.T @ q[ACTUATED]
    velocity = matrix.T @ dq[ACTUATED]
    update_frames(chart, data, q, dq)
    shin = chart.swing_shin
    angles = zyx_angles(data.oMf[shin].rotation)
    omega = pin.getFrameVelocity(chart.model, data, shin, LWA).angular
    swing_ankle = _INDEX[f"{chart.swing}_ankle_roll"]
    position[swing_ankle] = -angles[2]
    velocity[swing_ankle] = -solve(zyx_rate_matrix(angles), omega)[2]
    return position, velocity
