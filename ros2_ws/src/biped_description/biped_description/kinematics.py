"""
Kinematics of a chart: theta, swing foot, hand, link poses in odom, relabelling, mirror.

Functions follow Pinocchio's ``algorithm(chart, data, q, ...)`` style; ``data`` belongs to
``chart.model`` and is overwritten. Positions are relative to the stance foot in odom's
axes unless a ``p_stance`` (the stance foot's position in odom, m) is given.
"""
from __future__ import annotations

import math

from biped_description.model import Chart, MIRROR_SIGNS, NQ, other_side
import numpy as np
from numpy.linalg import _umath_linalg
import pinocchio as pin

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: d theta / d q: theta = -q2 - q4/2 (the stance foot-to-hip line, for equal thigh and shin).
THETA_GRADIENT = np.zeros(NQ)
THETA_GRADIENT[1] = -1.0
THETA_GRADIENT[3] = -0.5


def as_vector(name: str, value, size: int) -> np.ndarray:
    """``value`` as a finite float vector of ``size``; a ValueError names what is wrong."""
    array = np.asarray(value, dtype=float)
    if array.shape != (size,):
        raise ValueError(f"{name}: expected shape ({size},), got {array.shape}")
    if not all_finite(array):
        bad = np.flatnonzero(~np.isfinite(array)).tolist()
        raise ValueError(f"{name}: not finite at index {bad}")
    return array


def all_finite(array: np.ndarray) -> bool:
    """
    Return whether every element of a float vector is finite.

    A finite sum of squares proves it, cheaper than ``np.isfinite(array).all()``
    (docs/performance.md, "Choices measured"); only a NaN, an infinity or an element beyond
    1e154 takes the elementwise test.
    """
    return math.isfinite(array @ array) or bool(np.isfinite(array).all())


def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """
    Solve a x = b for one vector b, returning x.

    LAPACK gesv, the routine of np.linalg.solve, without its per-call overhead (a few microseconds,
    which matter every tick); LinAlgError if a is singular.
    """
    with np.errstate(invalid="ignore"):
        x = _umath_linalg.solve1(a, b, signature="dd->d")
    if not np.isfinite(x).all():
        raise np.linalg.LinAlgError("singular matrix")
    return x


def theta(q: np.ndarray) -> float:
    """
    Angle of the stance foot-to-hip line [rad], ``-q2 - q4/2``.

    With REP 103 axes it decreases as the hip passes over the stance foot walking forward.
    """
    return float(-q[1] - 0.5 * q[3])


def theta_rate(dq: np.ndarray) -> float:
    return float(-dq[1] - 0.5 * dq[3])


def update_frames(chart: Chart, data: pin.Data, q: np.ndarray, dq=None) -> None:
    if dq is None:
        pin.framesForwardKinematics(chart.model, data, q)
    else:
        pin.forwardKinematics(chart.model, data, q, dq)
        pin.updateFramePlacements(chart.model, data)


def hip_forward(chart: Chart, data: pin.Data) -> np.ndarray:
    """
    Return base_link's forward axis in the horizontal plane (unit, odom axes).

    From the joint placements of the last kinematic pass (``update_frames``).
    """
    placement = pin.updateFramePlacement(chart.model, data, chart.frame["base_link"])
    forward = placement.rotation[:2, 0]
    return forward / np.linalg.norm(forward)


def swing_foot(chart: Chart, data: pin.Data, q, dq):
    """Swing foot position [m] and velocity [m/s] relative to the stance foot, odom axes."""
    update_frames(chart, data, q, dq)
    fid = chart.swing_sole
    position = data.oMf[fid].translation.copy()
    velocity = pin.getFrameVelocity(chart.model, data, fid, LWA).linear.copy()
    return position, velocity


def swing_foot_height(chart: Chart, data: pin.Data, q) -> float:
    """p_v(q) of guard (5): the swing foot's height above the stance foot [m]."""
    update_frames(chart, data, q)
    return float(data.oMf[chart.swing_sole].translation[2])


def hand_jacobian(chart: Chart, data: pin.Data, q):
    """Hand position p_E [m] (relative to the stance foot) and J_E = dp_E/dq, shape (3, 12)."""
    fid = chart.frame["hand"]
    jac = pin.computeFrameJacobian(chart.model, data, q, fid, LWA)
    return data.oMf[fid].translation.copy(), jac[:3].copy()


def zyx_angles(rotation: np.ndarray) -> np.ndarray:
    """(yaw, pitch, roll) [rad] with ``rotation = Rz(yaw) Ry(pitch) Rx(roll)``."""
    r = rotation
    yaw = np.arctan2(r[1, 0], r[0, 0])
    pitch = np.arctan2(-r[2, 0], np.hypot(r[0, 0], r[1, 0]))
    roll = np.arctan2(r[2, 1], r[2, 2])
    return np.array([yaw, pitch, roll])


def zyx_rate_matrix(angles: np.ndarray) -> np.ndarray:
    """E with world angular velocity ``omega = E @ d(yaw, pitch, roll)/dt``."""
    yaw, pitch, _ = angles
    cy, sy, cp, sp = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch)
    return np.array([[0.0, -sy, cy * cp],
                     [0.0, cy, sy * cp],
                     [1.0, 0.0, -sp]])


def sole_rotation(shin_rotation: np.ndarray) -> np.ndarray:
    """
    Return a point foot's frame: its shin's yaw and pitch, level in roll.

    The ankle takes the roll.
    """
    yaw, pitch, _ = zyx_angles(shin_rotation)
    return pin.rpy.rpyToMatrix(0.0, pitch, yaw)


def link_poses(chart: Chart, data: pin.Data, q, p_stance) -> dict:
    """World poses (``pin.SE3`` in odom) of every named link frame."""
    update_frames(chart, data, q)
    offset = pin.SE3(np.eye(3), np.asarray(p_stance, dtype=float))
    poses = {}
    for name, fid in chart.frame.items():
        pose = offset * data.oMf[fid]
        if name.endswith("_sole"):
            pose = pin.SE3(sole_rotation(pose.rotation), pose.translation)
        poses[name] = pose
    return poses


def link_velocities(chart: Chart, data: pin.Data, q, dq) -> dict:
    """Spatial velocities (linear, angular) in odom axes at every named frame's origin."""
    update_frames(chart, data, q, dq)
    return {name: pin.getFrameVelocity(chart.model, data, fid, LWA)
            for name, fid in chart.frame.items()}


def _wrap_near(angle: float, reference: float) -> float:
    return reference + (angle - reference + np.pi) % (2 * np.pi) - np.pi


# Relabelling swaps the legs' roles. The stance hip is coded pitch-then-roll from the thigh,
# the exact inverse of the physical roll-then-pitch joint, so its angles are the physical
# ones negated and in reverse order; the same holds for the knee.
_RELABEL_SOURCE = np.array([8, 7, 6, 5, 4, 3])   # new q4..q9 from old q9..q4
_RELABEL_SIGN = -1.0


def relabel(chart_from: Chart, chart_to: Chart, data_from: pin.Data, q, dq, p_stance):
    """
    Re-express a state in the other chart, rooted at the current swing foot.

    Valid when the swing foot is at rest (right after an impact): then every link's world
    position and velocity are unchanged. Returns ``(q_new, dq_new, p_stance_new)``.
    """
    if chart_to.side != other_side(chart_from.side):
        raise ValueError("relabel goes to the other stance side")
    update_frames(chart_from, data_from, q, dq)
    shin = chart_from.swing_shin
    rotation = data_from.oMf[shin].rotation
    omega = pin.getFrameVelocity(chart_from.model, data_from, shin, LWA).angular
    q_new = np.empty(NQ)
    dq_new = np.empty(NQ)
    q_new[:3] = zyx_angles(rotation)
    q_new[0] = _wrap_near(q_new[0], q[0])
    dq_new[:3] = np.linalg.solve(zyx_rate_matrix(q_new[:3]), omega)
    q_new[3:9] = _RELABEL_SIGN * q[_RELABEL_SOURCE]
    dq_new[3:9] = _RELABEL_SIGN * dq[_RELABEL_SOURCE]
    q_new[9:] = q[9:]
    dq_new[9:] = dq[9:]
    p_new = np.asarray(p_stance, dtype=float) + data_from.oMf[chart_from.swing_sole].translation
    return q_new, dq_new, p_new


def mirror(x: np.ndarray) -> np.ndarray:
    """Mirror image (y -> -y) of a chart configuration, velocity or generalized force."""
    return MIRROR_SIGNS * x


def mirror_vector(v: np.ndarray) -> np.ndarray:
    """Mirror image of a polar vector in odom (a force or a position)."""
    return np.array([v[0], -v[1], v[2]])
