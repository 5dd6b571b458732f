"""
Hand-built reference states: a double-support pose and a plausible foot strike.

Used by tests, benchmarks and the plant demo before optimized gaits exist. Angles in rad,
lengths in m, rates in rad/s.
"""
from __future__ import annotations

from biped_description.kinematics import swing_foot, update_frames
from biped_description.model import Chart, check_side, LEFT, NQ
import numpy as np
from scipy.optimize import fsolve

#: Arm holding the hand about 0.35 m ahead of and 0.15 m below the shoulder, elbow down.
ARM_POSE = np.array([0.0, 1.29, -1.77])


def double_support_pose(chart: Chart, step_length: float = 0.35, stance_knee: float = 0.15,
                        swing_knee: float = 0.05) -> np.ndarray:
    """
    Return q with both feet on the ground, the swing foot ``step_length`` ahead at hip width.

    The torso is upright, hips do not roll, knees are flexed by the given angles.
    """
    side = check_side(chart.side)
    data = chart.model.createData()
    q = np.zeros(NQ)
    q[3] = -stance_knee
    q[8] = swing_knee
    q[9:] = ARM_POSE if side == LEFT else ARM_POSE * np.array([-1.0, 1.0, 1.0])

    def pose(unknowns):
        pitch, swing_hip_pitch = unknowns
        trial = q.copy()
        trial[1] = pitch
        trial[4] = -pitch - trial[3]  # torso upright
        trial[7] = swing_hip_pitch
        return trial

    def residual(unknowns):
        update_frames(chart, data, pose(unknowns))
        foot = data.oMf[chart.swing_sole].translation
        return [foot[0] - step_length, foot[2]]

    solution, info, ok, message = fsolve(residual, [0.2, -0.4], full_output=True, xtol=1e-12)
    if ok != 1:
        raise ValueError(f"no double-support pose for step length {step_length} m: {message}")
    return pose(solution)


def strike_state(chart: Chart, hip_speed: float = 0.8, **pose_kwargs):
    """
    Return a foot strike: the double-support pose with the stance leg rotating forward.

    The torso does not rotate, the hip moves forward at ``hip_speed`` [m/s] on its arc
    about the stance foot, and the swing leg swings back so the swing foot does not move
    horizontally; it comes down. Returns ``(q, dq)``.
    """
    q = double_support_pose(chart, **pose_kwargs)
    data = chart.model.createData()
    update_frames(chart, data, q)
    hip_height = data.oMf[chart.frame["base_link"]].translation[2]
    dq = np.zeros(NQ)
    dq[1] = hip_speed / hip_height
    dq[4] = -dq[1]
    # Solve the swing hip pitch rate that cancels the swing foot's forward velocity.
    _, v0 = swing_foot(chart, data, q, dq)
    probe = dq.copy()
    probe[7] += 1.0
    _, v1 = swing_foot(chart, data, q, probe)
    dq[7] = -v0[0] / (v1[0] - v0[0])
    return q, dq
