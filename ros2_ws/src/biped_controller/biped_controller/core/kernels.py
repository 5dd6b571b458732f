"""The law's arithmetic compiled (numba), so that a tick costs little more than its
Pinocchio calls.

``outputs`` evaluates everything of (8), (9), (14) and (15) that needs no dynamics: the
outputs y = (y_l, y_m), their rates and Jacobian, the drift L_f^2 h and the force-free
terms of v. ``right_hand_side`` adds the hand force's terms once the force is known. The
formulas are those of ``bezier.Cubic``, ``correction.Correction`` and
``biped_description.arm.hand_in_shoulder``; the tests compare them.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Compiled when this module is first imported on a machine (a few seconds; the signatures
#: make it eager, so a node is ready before it answers its first tick), then loaded from
#: __pycache__. Arrays of any layout are accepted.
_JIT = {"cache": True, "nogil": True, "error_model": "numpy"}
_VECTOR, _MATRIX = "float64[:]", "float64[:, :]"


def _signature(*types: str) -> str:
    return f"({', '.join(types)})"


@njit(_signature(_MATRIX, _VECTOR), **_JIT)
def _times(a, x):
    """a @ x, summed in index order (the arrays are small and of any layout)."""
    y = np.zeros(a.shape[0])
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            y[i] += a[i, j] * x[j]
    return y


@njit(_signature(_MATRIX, _MATRIX, _MATRIX, "float64", _VECTOR, _VECTOR, _VECTOR), **_JIT)
def _cubic(alpha, first, second, s, value, slope, curve):
    """A degree-3 Bezier polynomial and its two s-derivatives, written into the outputs."""
    r = 1.0 - s
    b0, b1, b2, b3 = r * r * r, 3.0 * s * r * r, 3.0 * s * s * r, s * s * s
    d0, d1, d2 = r * r, 2.0 * s * r, s * s
    for i in range(alpha.shape[0]):
        value[i] = alpha[i, 0] * b0 + alpha[i, 1] * b1 + alpha[i, 2] * b2 + alpha[i, 3] * b3
        slope[i] = first[i, 0] * d0 + first[i, 1] * d1 + first[i, 2] * d2
        curve[i] = second[i, 0] * r + second[i, 1] * s


@njit(_signature(_VECTOR, _VECTOR, "float64", "float64", _MATRIX, _MATRIX, _MATRIX, _MATRIX,
                _MATRIX, _MATRIX, _VECTOR, "float64", "float64", _VECTOR), **_JIT)
def outputs(q, dq, theta_plus, theta_minus, leg, leg_first, leg_second, arm, arm_first,
            arm_second, correction, upper_arm, forearm, gains):
    """(y, dy, jac, drift, v_force_free, theta, s) at the chart state (q, dq).

    leg, arm: Bezier coefficients (7, 4), (3, 4) with their derivative coefficients (n, 3)
    and (n, 2); correction: (theta_start, theta_mid, a (7), b (7)) packed in one (16,)
    array; upper_arm, forearm: link lengths [m]; gains: (eps_l, K_l, N_l, M_m, K_m, N_m,
    eps_m). v_force_free (10,): v of (14)/(15) with the hand force left out (its arm part
    is divided by M_m once the force is added).
    """
    th = -q[1] - 0.5 * q[3]
    dth = -dq[1] - 0.5 * dq[3]
    ds = 1.0 / (theta_minus - theta_plus)
    s = (th - theta_plus) * ds
    h_d, h_d_s, h_d_ss = np.empty(7), np.empty(7), np.empty(7)
    _cubic(leg, leg_first, leg_second, s, h_d, h_d_s, h_d_ss)
    h_m, h_m_s, h_m_ss = np.empty(3), np.empty(3), np.empty(3)
    _cubic(arm, arm_first, arm_second, s, h_m, h_m_s, h_m_ss)

    # The correction term (8): (a + b w) (1 - sigma)^4 until mid-step, zero after.
    span = correction[1] - correction[0]
    w = th - correction[0]
    sigma = w / span
    live = sigma < 1.0
    g = (1.0 - sigma) ** 4 if live else 0.0
    dg = -4.0 * (1.0 - sigma) ** 3 / span if live else 0.0
    ddg = 12.0 * (1.0 - sigma) ** 2 / (span * span) if live else 0.0

    # The hand relative to the shoulder, in torso axes (hand_in_shoulder).
    yaw, pitch, elbow = q[9], q[10], q[11]
    w_yaw, w1, w2 = dq[9], dq[10], dq[11]
    c_yaw, s_yaw = math.cos(yaw), math.sin(yaw)
    c1, s1 = math.cos(pitch), math.sin(pitch)
    c12, s12 = math.cos(pitch + elbow), math.sin(pitch + elbow)
    l1, l2 = upper_arm, forearm
    reach = l1 * c1 + l2 * c12
    height = -(l1 * s1 + l2 * s12)
    d_reach0, d_reach1 = -l1 * s1 - l2 * s12, -l2 * s12
    d_height0, d_height1 = -l1 * c1 - l2 * c12, -l2 * c12
    w12 = w1 + w2
    reach_rate = d_reach0 * w1 + d_reach1 * w2
    reach_curv = -l1 * c1 * w1 * w1 - l2 * c12 * w12 * w12
    height_curv = l1 * s1 * w1 * w1 + l2 * s12 * w12 * w12
    hand = (reach * c_yaw, reach * s_yaw, height)
    drift_hand = (
        reach_curv * c_yaw - 2.0 * reach_rate * s_yaw * w_yaw - reach * c_yaw * w_yaw * w_yaw,
        reach_curv * s_yaw + 2.0 * reach_rate * c_yaw * w_yaw - reach * s_yaw * w_yaw * w_yaw,
        height_curv)

    y, slopes, drift = np.empty(10), np.empty(10), np.empty(10)
    jac = np.zeros((10, 12))
    for i in range(7):
        a, b = correction[2 + i], correction[9 + i]
        line = a + b * w
        y[i] = q[2 + i] - h_d[i] - line * g
        slopes[i] = h_d_s[i] * ds + (b * g + line * dg)
        drift[i] = -(h_d_ss[i] * ds * ds + (2.0 * b * dg + line * ddg)) * dth * dth
        jac[i, 2 + i] = 1.0
    for i in range(3):
        y[7 + i] = hand[i] - h_m[i]
        slopes[7 + i] = h_m_s[i] * ds
        drift[7 + i] = drift_hand[i] - h_m_ss[i] * ds * ds * dth * dth
    jac[7, 9], jac[7, 10], jac[7, 11] = -reach * s_yaw, d_reach0 * c_yaw, d_reach1 * c_yaw
    jac[8, 9], jac[8, 10], jac[8, 11] = reach * c_yaw, d_reach0 * s_yaw, d_reach1 * s_yaw
    jac[9, 10], jac[9, 11] = d_height0, d_height1
    # theta = -q2 - q4/2 enters every output through h(theta).
    for i in range(10):
        jac[i, 1] += slopes[i]
        jac[i, 3] += 0.5 * slopes[i]
    dy = _times(jac, dq)

    eps_l, k_l, n_l, _, k_m, n_m, eps_m = gains
    v = np.empty(10)
    for i in range(7):
        v[i] = -(n_l / eps_l) * dy[i] - (k_l / (eps_l * eps_l)) * y[i]
    for i in range(7, 10):
        v[i] = -(n_m / eps_m) * dy[i] - (k_m / (eps_m * eps_m)) * y[i]
    return y, dy, jac, drift, v, th, s


@njit(_signature(_VECTOR, _VECTOR, _MATRIX, _VECTOR, _MATRIX, _MATRIX, _VECTOR, "float64"),
      **_JIT)
def right_hand_side(v_force_free, drift, jm, bias, hand_jacobian, torso, force, m_m):
    """v - L_f^2 h + J_h D^-1 (C dq + G - J_E^T F_e) of (12), with the hand force F_e [N,
    odom] added to v's arm part in torso axes, (10)/(15)."""
    generalized = bias - _times(hand_jacobian[:3].T, force)
    force_torso = _times(torso.T, force)
    v = v_force_free.copy()
    for i in range(3):
        v[7 + i] = (force_torso[i] + v_force_free[7 + i]) / m_m
    return v - drift + _times(jm, generalized)


@njit(_signature(_MATRIX, "float64", "float64", "float64"), **_JIT)
def shin_angles(base_rotation, hip_roll, hip_pitch, knee):
    """ZYX (yaw, pitch, roll) [rad] of the stance shin in odom from the base's rotation and
    the stance leg's physical hip roll, hip pitch and knee angles [rad] (torso -> hip roll
    about x -> hip pitch about y -> knee about y)."""
    cr, sr = math.cos(hip_roll), math.sin(hip_roll)
    pitch = hip_pitch + knee                # two rotations about the same y axis
    cp, sp = math.cos(pitch), math.sin(pitch)
    # roll about x, then pitch about y: R_x R_y
    leg = np.array([[cp, 0.0, sp], [sr * sp, cr, -sr * cp], [-cr * sp, sr, cr * cp]])
    r = np.empty((3, 3))
    for i in range(3):
        r[i] = _times(leg.T, base_rotation[i])
    return np.array([math.atan2(r[1, 0], r[0, 0]),
                     math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0])),
                     math.atan2(r[2, 1], r[2, 2])])
