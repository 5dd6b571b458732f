"""
The hand relative to the shoulder, in torso axes, as a function of the arm's q_m alone.

This is ``p_E(q_m)`` of the arm outputs (9). Closed form: shoulder yaw ``q10`` about z, then
shoulder pitch ``q11`` and elbow ``q12`` about y, links along x at zero angles.
"""
from __future__ import annotations

import math

from biped_description.params import RobotParams
import numpy as np


def hand_in_shoulder(params: RobotParams, q_m, dq_m=None):
    """
    Hand position p [m], Jacobian dp/dq_m (3, 3) and, given dq_m, the drift (dJ/dt) dq_m.

    Returns ``(p, jacobian, drift)``; drift is None without dq_m.
    """
    l1, l2 = params.upper_arm.length, params.forearm.length
    yaw, pitch, elbow = (float(v) for v in q_m)
    c_yaw, s_yaw = math.cos(yaw), math.sin(yaw)
    c1, s1 = math.cos(pitch), math.sin(pitch)
    c12, s12 = math.cos(pitch + elbow), math.sin(pitch + elbow)
    reach = l1 * c1 + l2 * c12           # horizontal distance in the arm's plane
    height = -(l1 * s1 + l2 * s12)
    d_reach = (-l1 * s1 - l2 * s12, -l2 * s12)    # d reach / d(pitch, elbow)
    d_height = (-l1 * c1 - l2 * c12, -l2 * c12)
    p = np.array([reach * c_yaw, reach * s_yaw, height])
    jacobian = np.array([[-reach * s_yaw, d_reach[0] * c_yaw, d_reach[1] * c_yaw],
                         [reach * c_yaw, d_reach[0] * s_yaw, d_reach[1] * s_yaw],
                         [0.0, d_height[0], d_height[1]]])
    if dq_m is None:
        return p, jacobian, None
    w_yaw, w1, w2 = (float(v) for v in dq_m)
    w12 = w1 + w2
    reach_rate = d_reach[0] * w1 + d_reach[1] * w2
    reach_curv = -l1 * c1 * w1 ** 2 - l2 * c12 * w12 ** 2      # second derivative, no accel.
    height_curv = l1 * s1 * w1 ** 2 + l2 * s12 * w12 ** 2
    drift = np.array([
        reach_curv * c_yaw - 2 * reach_rate * s_yaw * w_yaw - reach * c_yaw * w_yaw ** 2,
        reach_curv * s_yaw + 2 * reach_rate * c_yaw * w_yaw - reach * s_yaw * w_yaw ** 2,
        height_curv,
    ])
    return p, jacobian, drift
