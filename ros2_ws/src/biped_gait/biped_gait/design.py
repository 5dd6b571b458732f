"""A gait designed by hand from a few physical choices (DESIGN.md section 7).

The pre-impact pose is built from the step's final stance-leg angle, the knee flexions, the
torso's forward lean and the hip width; the post-impact pose is the same configuration seen
from the other leg (relabelled, then mirrored into the left chart), so the constraints are
impact-consistent in position. Between the two, the outputs move linearly in s, the swing
hip and knee follow the Bezier coefficients that give the swing foot a chosen clearance and
a clean, vertical strike. The hand is held still.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import brentq, fsolve

from biped_controller.core.bezier import bezier
from biped_controller.core.gait import Gait
from biped_description.kinematics import (mirror, relabel, swing_foot_height, theta,
                                          update_frames)
from biped_description.model import ARM, LEG_ACTUATED, NQ, Biped


@dataclass(frozen=True)
class GaitDesign:
    """theta_minus [rad]: theta at impact (negative, the hip ahead of the stance foot);
    stance_knee, swing_knee_impact [rad]: knee flexions; clearance [m]: swing foot height at
    s = 1/3 and 2/3; descent [m]: the swing foot's fall per unit of s at impact (it meets
    the ground moving down, with no horizontal velocity); torso_lean
    [rad]: forward pitch of the torso; stance_roll [rad]: inward lean of the stance leg;
    hand [m]: hand relative to the shoulder in torso axes; theta_rate [rad/s]: the start
    state's dtheta/dt (negative walking forward); yaw_rate [rad/s]: its dq1/dt."""

    theta_minus: float = -0.18
    stance_knee: float = 0.15
    swing_knee_impact: float = 0.05
    clearance: float = 0.05
    descent: float = 0.08
    torso_lean: float = 0.10
    stance_roll: float = 0.0
    hand: tuple = (0.35, 0.0, -0.15)
    theta_rate: float = -1.2
    yaw_rate: float = 0.0


def arm_pose(biped: Biped, hand) -> np.ndarray:
    """Shoulder yaw, pitch and elbow (elbow down) that put the hand at ``hand`` [m]."""
    l1, l2 = biped.params.upper_arm.length, biped.params.forearm.length
    x, y, z = hand
    yaw = np.arctan2(y, x)
    reach, drop = np.hypot(x, y), -z
    cos_elbow = (reach ** 2 + drop ** 2 - l1 ** 2 - l2 ** 2) / (2 * l1 * l2)
    if abs(cos_elbow) > 1:
        raise ValueError(f"hand {hand} is out of the arm's reach")
    elbow = -np.arccos(cos_elbow)                  # negative: the elbow hangs below the line
    pitch = np.arctan2(drop, reach) - np.arctan2(l2 * np.sin(elbow), l1 + l2 * np.cos(elbow))
    return np.array([yaw, pitch, elbow])


def pre_impact_pose(biped: Biped, design: GaitDesign) -> np.ndarray:
    chart = biped["left"]
    data = chart.model.createData()
    q = np.zeros(NQ)
    q[2] = design.stance_roll
    q[3] = -design.stance_knee
    q[1] = -design.theta_minus - q[3] / 2
    q[4] = design.torso_lean - q[1] - q[3]      # torso pitch = q2 + q4 + q5
    q[5] = -design.stance_roll                  # torso level in roll
    q[8] = design.swing_knee_impact
    q[ARM] = arm_pose(biped, design.hand)

    def height(swing_hip_pitch):
        trial = q.copy()
        trial[7] = swing_hip_pitch
        return swing_foot_height(chart, data, trial)

    # The swing leg reaches forward (negative pitch) until its foot touches the ground.
    q[7] = brentq(height, -1.2, 0.0)
    return q


def zero_dynamics_pose(alpha, theta_plus, theta_minus, arm, s: float) -> np.ndarray:
    """The configuration (q1 = 0) where the leg outputs (7) are zero at phase s."""
    h, _, _ = bezier(alpha, s)
    q = np.zeros(NQ)
    q[LEG_ACTUATED] = h
    q[ARM] = arm
    q[1] = -(theta_plus + s * (theta_minus - theta_plus)) - h[1] / 2
    return q


def _swing_shape(biped, alpha, theta_plus, theta_minus, arm, design):
    """Solve the swing hip pitch's middle coefficients and one flexion shared by the swing
    knee's middle coefficients for the swing foot's clearance at s = 1/3 and 2/3 and its
    descent at s = 1."""
    chart = biped["left"]
    data = chart.model.createData()
    h = 1e-6

    def shaped(unknowns):
        a = alpha.copy()
        a[5, 1:3] = unknowns[:2]
        a[6, 1:3] = unknowns[2]
        return a

    def height(a, s):
        update_frames(chart, data, zero_dynamics_pose(a, theta_plus, theta_minus, arm, s))
        return data.oMf[chart.swing_sole].translation[2]

    def residual(unknowns):
        a = shaped(unknowns)
        return [height(a, 1 / 3) - design.clearance, height(a, 2 / 3) - design.clearance,
                (height(a, 1.0) - height(a, 1.0 - h)) / h + design.descent]

    guess = np.r_[alpha[5, 1:3] - 0.2, alpha[6, 1] + 0.7]
    solution, _, ok, message = fsolve(residual, guess, full_output=True)
    if ok != 1 or solution[2] < 0:
        raise ValueError(f"no swing shape for clearance {design.clearance} m and descent "
                         f"{design.descent} m: {message}")
    return shaped(solution)


def design_gait(biped: Biped, design: GaitDesign = GaitDesign(), name: str = "hand-designed"):
    """The Gait and its start state (left stance, on the zero dynamics)."""
    q_minus = pre_impact_pose(biped, design)
    left, right = biped["left"], biped["right"]
    q_right, _, _ = relabel(left, right, left.model.createData(), q_minus, np.zeros(NQ),
                            np.zeros(3))
    q_plus = mirror(q_right)                    # the same pose, seen from the left leg
    alpha = np.linspace(q_plus[LEG_ACTUATED], q_minus[LEG_ACTUATED], 4).T.copy()
    theta_plus, theta_minus = theta(q_plus), theta(q_minus)
    alpha = _swing_shape(biped, alpha, theta_plus, theta_minus, q_minus[ARM], design)
    arm = np.tile(np.asarray(design.hand, dtype=float)[:, None], (1, 4))
    gait = Gait(name=name, theta_plus=theta_plus, theta_minus=theta_minus, leg=alpha, arm=arm,
                measured={"design": {k: list(v) if isinstance(v, tuple) else v
                                     for k, v in asdict(design).items()}})
    # Start on the zero dynamics: every output and its rate zero.
    _, slope, _ = bezier(alpha, 0.0)
    dq = np.zeros(NQ)
    dq[LEG_ACTUATED] = slope / (theta_minus - theta_plus) * design.theta_rate
    dq[1] = -design.theta_rate - dq[3] / 2
    dq[0] = design.yaw_rate
    start = {"stance": "left", "q": q_plus, "dq": dq}
    return Gait(**{**gait.__dict__, "start": start})
