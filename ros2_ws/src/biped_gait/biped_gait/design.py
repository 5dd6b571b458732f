"""
A gait designed by hand from a few physical choices (docs/design.md section 7).

The pre-impact pose is built from the step's final stance-leg angle, the knee flexions, the
torso's forward lean and the step width (the hips stay half way between the feet, so the
body's weight acts close to the stance foot and the free yaw is little excited); the
post-impact pose is the same configuration seen
from the other leg (relabelled, then mirrored into the left chart), so the constraints are
impact-consistent in position. Between the two, the outputs move linearly in s, the swing
hip and knee bend to give the swing foot a chosen clearance and a clean downward strike. The
hand is held still. :func:`impact_consistent` then matches the constraints' initial slopes to
the post-impact velocities of the walk they produce, so that on the resulting cycle the
correction term has (almost) nothing to correct.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
import sys

from biped_controller.core.bezier import bezier
from biped_controller.core.gait import Gait
from biped_description.kinematics import mirror, relabel, theta, theta_rate, update_frames
from biped_description.model import ARM, Biped, LEG_ACTUATED, NQ
from biped_gait.closed_loop import walk
from biped_sim.core.impact import impact_map
import numpy as np
from scipy.optimize import fsolve


@dataclass(frozen=True)
class GaitDesign:
    """
    The physical choices a hand-designed gait is built from.

    theta_minus [rad]: theta at impact (negative, the hip ahead of the stance foot);
    stance_knee, swing_knee_impact [rad]: knee flexions; clearance [m]: swing foot height at
    s = 1/3 and 2/3; descent [m]: the swing foot's fall per unit of s at impact (it meets
    the ground moving down, with no horizontal velocity); torso_lean
    [rad]: forward pitch of the torso; step_width [m]: lateral distance between the feet;
    hand [m]: hand relative to the shoulder in torso axes; theta_rate [rad/s]: the start
    state's dtheta/dt (negative walking forward); yaw_rate [rad/s]: its dq1/dt.
    """

    theta_minus: float = -0.18
    stance_knee: float = 0.15
    swing_knee_impact: float = 0.05
    clearance: float = 0.05
    descent: float = 0.08
    torso_lean: float = 0.10
    step_width: float = 0.05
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


def pre_impact_pose(biped: Biped, design: GaitDesign, xtol: float = 1.49012e-08) -> np.ndarray:
    """
    Return the pose at impact (left stance).

    The swing foot is on the ground ``step_width`` to the right of the stance foot, the hip
    midpoint half way between the feet and the torso level.
    """
    chart = biped["left"]
    data = chart.model.createData()
    q = np.zeros(NQ)
    q[3] = -design.stance_knee
    q[1] = -design.theta_minus - q[3] / 2
    q[8] = design.swing_knee_impact
    q[ARM] = arm_pose(biped, design.hand)

    def pose(unknowns):
        roll, swing_roll, swing_pitch = unknowns
        trial = q.copy()
        trial[2], trial[5] = roll, -roll          # lean the stance leg; keep the torso level
        trial[4] = design.torso_lean - trial[1] - trial[3]  # torso pitch = q2 + q4 + q5
        trial[6], trial[7] = swing_roll, swing_pitch
        return trial

    def residual(unknowns):
        update_frames(chart, data, pose(unknowns))
        foot = data.oMf[chart.swing_sole].translation
        middle = data.oMf[chart.frame["base_link"]].translation
        return [middle[1] + design.step_width / 2, foot[1] + design.step_width, foot[2]]

    solution, _, ok, message = fsolve(residual, [0.0, 0.0, -0.3], full_output=True, xtol=xtol)
    if ok != 1:
        raise ValueError(f"no pre-impact pose for {design}: {message}")
    return pose(solution)


def impact_poses(biped: Biped, design: GaitDesign,
                 xtol: float = 1.49012e-08) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the post- and pre-impact poses (q_plus, q_minus) of ``design`` (left chart).

    q_plus is q_minus seen from the other leg (relabelled, then mirrored into the left
    chart), so the constraints they end are impact-consistent in position.
    """
    q_minus = pre_impact_pose(biped, design, xtol)
    left, right = biped["left"], biped["right"]
    q_right, _, _ = relabel(left, right, left.model.createData(), q_minus, np.zeros(NQ),
                            np.zeros(3))
    return mirror(q_right), q_minus


def pose_design(biped: Biped, gait: Gait, tolerance: float = 1e-9) -> GaitDesign:
    """
    Return the design whose impact poses are the gait's (a0, a3, theta+/-), for its hand.

    ValueError if the gait's poses are not of this family (``impact_poses``) to
    ``tolerance`` [rad].
    """
    q_minus = np.zeros(NQ)
    q_minus[LEG_ACTUATED] = gait.leg[:, 3]
    q_minus[1] = -gait.theta_minus - q_minus[3] / 2
    chart = biped["left"]
    data = chart.model.createData()
    update_frames(chart, data, q_minus)
    design = GaitDesign(theta_minus=float(gait.theta_minus), stance_knee=float(-q_minus[3]),
                        swing_knee_impact=float(q_minus[8]),
                        torso_lean=float(q_minus[1] + q_minus[3] + q_minus[4]),
                        step_width=float(-data.oMf[chart.swing_sole].translation[1]),
                        hand=tuple(float(v) for v in gait.arm[:, 3]))
    q_plus, q_minus_again = impact_poses(biped, design, xtol=1e-13)
    off = max(np.abs(q_plus[LEG_ACTUATED] - gait.leg[:, 0]).max(),
              np.abs(q_minus_again[LEG_ACTUATED] - gait.leg[:, 3]).max(),
              abs(theta(q_plus) - gait.theta_plus))
    if not off < tolerance:
        raise ValueError(f"gait {gait.name}: its impact poses are not those of a design "
                         f"(off by {off:.2e} rad)")
    return design


def zero_dynamics_pose(alpha, theta_plus, theta_minus, arm, s: float) -> np.ndarray:
    """Return the configuration (q1 = 0) where the leg outputs (7) are zero at phase s."""
    h, _, _ = bezier(alpha, s)
    q = np.zeros(NQ)
    q[LEG_ACTUATED] = h
    q[ARM] = arm
    q[1] = -(theta_plus + s * (theta_minus - theta_plus)) - h[1] / 2
    return q


def shape_swing(biped, alpha, theta_plus, theta_minus, arm, design) -> np.ndarray:
    """
    Shape the swing leg's outputs for the swing foot's clearance and descent.

    Solve the swing hip pitch's middle coefficients and one flexion shared by the swing
    knee's middle coefficients for the swing foot's clearance at s = 1/3 and 2/3 and its
    descent rate at s = 1.
    """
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
    """Return the Gait and its start state (left stance, on the zero dynamics)."""
    q_plus, q_minus = impact_poses(biped, design)
    alpha = np.linspace(q_plus[LEG_ACTUATED], q_minus[LEG_ACTUATED], 4).T.copy()
    theta_plus, theta_minus = theta(q_plus), theta(q_minus)
    alpha = shape_swing(biped, alpha, theta_plus, theta_minus, q_minus[ARM], design)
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


def impact_consistent(biped: Biped, gait: Gait, iterations: int = 5,
                      steps: int = 10, limits=None, rows=range(7),
                      progress: bool = False) -> Gait:
    """
    Make the gait's post-impact slopes and start state consistent with its own impacts.

    Walk, then set a[1] of the leg outputs ``rows`` (default: all) so that h_d'(theta+)
    equals the slope dq_a/dtheta right after the last impact (mirrored into the left
    chart), start from that post-impact state, and repeat. ``limits`` are the checks used
    while iterating (the first walks may be far from the cycle).
    """
    for iteration in range(iterations):
        result = walk(biped, gait, steps, limits=limits)
        done = [r for r in result.steps if r.failure is None]
        if not done:
            raise ValueError(f"impact_consistent: iteration {iteration}: no step completed "
                             f"({result.failure})")
        last = done[-1]
        chart, other = biped[last.stance], biped["left" if last.stance == "right" else "right"]
        after = impact_map(chart, other, chart.model.createData(), chart.model_ext.createData(),
                           last.q_minus, last.dq_minus, np.zeros(3))
        q_plus, dq_plus = after.q, after.dq
        if other.side == "right":                 # seen from the left leg by symmetry
            q_plus, dq_plus = mirror(q_plus), mirror(dq_plus)
        slope = dq_plus[LEG_ACTUATED] / theta_rate(dq_plus)
        alpha = gait.leg.copy()
        rows = list(rows)
        alpha[rows, 1] = alpha[rows, 0] + (gait.theta_minus - gait.theta_plus) / 3 * slope[rows]
        if progress:
            print(f"  consistency {iteration}: step {last.duration:.3f} s, "
                  f"{last.speed:.3f} m/s, |d alpha| = {np.abs(alpha - gait.leg).max():.2e}",
                  file=sys.stderr)
        gait = Gait(**{**gait.__dict__, "leg": alpha,
                       "start": {"stance": "left", "q": q_plus, "dq": dq_plus}})
    return gait
