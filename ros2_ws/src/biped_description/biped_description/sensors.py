"""
What the robot's sensors report at one control tick, as plain arrays.

The plant fills it (``biped_sim.core.sensors.measure``), the ROS nodes carry it in standard
messages, and the controller rebuilds its chart state from it. Keeping one representation
makes a run over DDS and a run in one process do the same arithmetic.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
import pinocchio as pin


@dataclass(frozen=True)
class Sensors:
    """
    One tick's measurements.

    t [s]; joint_positions [rad], joint_velocities [rad/s] (11, ``PHYSICAL_JOINTS`` order);
    base_position [m] and base_orientation (quaternion x, y, z, w) of base_link in odom;
    base_linear_velocity [m/s] and base_angular_velocity [rad/s] in base_link axes (as in
    nav_msgs/Odometry); hand_position [m], hand_orientation, hand_linear_velocity [m/s] and
    hand_angular_velocity [rad/s] of the hand frame, likewise; left_sole_force,
    right_sole_force [N]: the ground's force on each foot in odom axes (zero in swing).
    """

    t: float
    joint_positions: np.ndarray
    joint_velocities: np.ndarray
    base_position: np.ndarray
    base_orientation: np.ndarray
    base_linear_velocity: np.ndarray
    base_angular_velocity: np.ndarray
    hand_position: np.ndarray
    hand_orientation: np.ndarray
    hand_linear_velocity: np.ndarray
    hand_angular_velocity: np.ndarray
    left_sole_force: np.ndarray
    right_sole_force: np.ndarray

    @property
    def base_rotation(self) -> np.ndarray:
        return rotation(self.base_orientation)

    @property
    def hand_rotation(self) -> np.ndarray:
        return rotation(self.hand_orientation)

    def hand_velocity_odom(self) -> np.ndarray:
        """Return the hand's linear velocity [m/s] in odom axes."""
        return self.hand_rotation @ self.hand_linear_velocity


def quaternion(rotation_matrix: np.ndarray) -> np.ndarray:
    """(x, y, z, w) of a rotation matrix, w >= 0."""
    q = pin.Quaternion(rotation_matrix).coeffs().copy()
    return -q if q[3] < 0 else q


def rotation(xyzw) -> np.ndarray:
    """
    Return the rotation matrix of a quaternion (x, y, z, w), normalized first.

    Eigen's ``normalized().toRotationMatrix()`` in Python floats: a tenth of its cost through the
    bindings, which the controller and the leader pay every tick.
    """
    x, y, z, w = (float(v) for v in xyzw)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    tx, ty, tz = 2.0 * x, 2.0 * y, 2.0 * z
    twx, twy, twz = tx * w, ty * w, tz * w
    txx, txy, txz = tx * x, ty * x, tz * x
    tyy, tyz, tzz = ty * y, tz * y, tz * z
    return np.array([[1.0 - (tyy + tzz), txy - twz, txz + twy],
                     [txy + twz, 1.0 - (txx + tzz), tyz - twx],
                     [txz - twy, tyz + twx, 1.0 - (txx + tyy)]])
