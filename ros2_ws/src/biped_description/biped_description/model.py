"""
Pinocchio models of the biped's two single-support charts, rooted at the stance foot.

In single support on the ``left`` leg the configuration is the paper's ``q = (q1 .. q12)``:

====  ===================  ===========================================================
q1    stance yaw           Z of the stance shin's ZYX angles w.r.t. odom (free)
q2    stance pitch         Y of the same (free)
q3    stance roll          X of the same (actuated by the stance foot's roll motor)
q4    stance knee          shin -> thigh, about y
q5    stance hip pitch     thigh -> torso, about y
q6    stance hip roll      then about x (the exact inverse of the hip's roll-then-pitch)
q7    swing hip roll       torso -> thigh, about x
q8    swing hip pitch      then about y
q9    swing knee           thigh -> shin, about y
q10   shoulder yaw         torso -> upper arm, about z
q11   shoulder pitch       then about y
q12   elbow                upper arm -> forearm, about y
====  ===================  ===========================================================

The ``right`` chart is the same chain with every lateral offset mirrored (y -> -y), so a
state of one chart maps to the other by :data:`MIRROR_SIGNS`. Both share the axes of odom
(REP 103), so ``q1`` is the heading in either chart.

The *extended* model adds the stance-pivot position as a translation joint at the root
(15 coordinates, ``q_e = (p_stance, q)``); it is used for the impact map and the ground
reaction. Frames named after the physical links (``base_link``, ``torso``, ``l_thigh``,
``l_shin``, ``r_thigh``, ``r_shin``, ``upper_arm``, ``forearm``, ``hand``) sit where the
URDF's links do; ``l_sole`` and ``r_sole`` mark the point feet with their shin's orientation.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from biped_description.params import Link, load_params, RobotParams
import numpy as np
import pinocchio as pin

LEFT = "left"
RIGHT = "right"
SIDES = (LEFT, RIGHT)

NQ = 12
COORDINATE_NAMES = (
    "stance_yaw", "stance_pitch", "stance_roll", "stance_knee", "stance_hip_pitch",
    "stance_hip_roll", "swing_hip_roll", "swing_hip_pitch", "swing_knee",
    "shoulder_yaw", "shoulder_pitch", "elbow",
)
#: Indices (0-based) of the actuated coordinates q3..q12, in the order of the input u.
ACTUATED = np.arange(2, 12)
#: q_a = (q3..q9): the legs' controlled coordinates; q_m = (q10..q12): the arm's.
LEG_ACTUATED = np.arange(2, 9)
ARM = np.arange(9, 12)
#: Reflection y -> -y maps a left-chart state to a right-chart state by these signs.
MIRROR_SIGNS = np.array([-1, 1, -1, 1, 1, -1, -1, 1, 1, -1, 1, 1], dtype=float)

LINK_FRAMES = ("base_link", "torso", "l_thigh", "l_shin", "r_thigh", "r_shin",
               "upper_arm", "forearm", "hand", "l_sole", "r_sole")


def other_side(side: str) -> str:
    return RIGHT if side == LEFT else LEFT


def check_side(side: str) -> str:
    if side not in SIDES:
        raise ValueError(f"stance side must be 'left' or 'right', got {side!r}")
    return side


def _translation(x: float, y: float, z: float) -> pin.SE3:
    return pin.SE3(np.eye(3), np.array([x, y, z], dtype=float))


def _link_inertia(link: Link, axis: str, direction: float) -> pin.Inertia:
    """
    Inertia of ``link`` lying along its joint frame's ``axis`` (``'z'`` or ``'x'``).

    ``direction`` is +1 if the link extends along +axis from its proximal joint, -1 if
    along -axis.
    """
    ixx, iyy, izz = link.inertia
    if axis == "z":
        com = np.array([0.0, 0.0, direction * link.com_from_proximal])
        rotational = np.diag([ixx, iyy, izz])
    else:  # long axis along x: the long-axis moment izz goes to x
        com = np.array([direction * link.com_from_proximal, 0.0, 0.0])
        rotational = np.diag([izz, iyy, ixx])
    return pin.Inertia(link.mass, com, rotational)


def torso_inertia(params: RobotParams, com_in_frame: np.ndarray) -> pin.Inertia:
    return pin.Inertia(params.torso_mass, com_in_frame, np.diag(params.torso_inertia))


def _build(params: RobotParams, side: str, extended: bool) -> pin.Model:
    check_side(side)
    model = pin.Model()
    model.name = f"biped_{side}_stance" + ("_extended" if extended else "")
    model.gravity = pin.Motion(np.array([0.0, 0.0, -params.gravity, 0.0, 0.0, 0.0]))
    lateral = 1.0 if side == LEFT else -1.0  # y of the stance hip from the hip midpoint / (w/2)
    stance = "l" if side == LEFT else "r"
    swing = "r" if side == LEFT else "l"
    half_width = params.hip_width / 2.0
    shin, thigh = params.shin, params.thigh

    def joint(parent, joint_model, name, placement):
        return model.addJoint(parent, joint_model, placement, name)

    def body(joint_id, inertia):
        model.appendBodyToJoint(joint_id, inertia, pin.SE3.Identity())

    def frame(name, joint_id, placement):
        model.addFrame(pin.Frame(name, joint_id, placement, pin.FrameType.OP_FRAME))

    parent = 0
    if extended:
        parent = joint(0, pin.JointModelTranslation(), "stance_foot_position",
                       pin.SE3.Identity())
    j1 = joint(parent, pin.JointModelRZ(), "q1_stance_yaw", pin.SE3.Identity())
    j2 = joint(j1, pin.JointModelRY(), "q2_stance_pitch", pin.SE3.Identity())
    j3 = joint(j2, pin.JointModelRX(), "q3_stance_roll", pin.SE3.Identity())
    # The stance shin runs from the foot (its joint frame) up to the knee.
    model.appendBodyToJoint(j3, pin.Inertia(
        shin.mass, np.array([0.0, 0.0, shin.length - shin.com_from_proximal]),
        np.diag(shin.inertia)), pin.SE3.Identity())
    frame(f"{stance}_sole", j3, pin.SE3.Identity())
    frame(f"{stance}_shin", j3, _translation(0, 0, shin.length))
    j4 = joint(j3, pin.JointModelRY(), "q4_stance_knee", _translation(0, 0, shin.length))
    model.appendBodyToJoint(j4, pin.Inertia(
        thigh.mass, np.array([0.0, 0.0, thigh.length - thigh.com_from_proximal]),
        np.diag(thigh.inertia)), pin.SE3.Identity())
    frame(f"{stance}_thigh", j4, _translation(0, 0, thigh.length))
    j5 = joint(j4, pin.JointModelRY(), "q5_stance_hip_pitch", _translation(0, 0, thigh.length))
    j6 = joint(j5, pin.JointModelRX(), "q6_stance_hip_roll", pin.SE3.Identity())
    # j6's frame is the torso's orientation at the stance hip.
    hip_mid = np.array([0.0, -lateral * half_width, 0.0])
    body(j6, torso_inertia(params, hip_mid + np.array([0.0, 0.0, params.torso_com_height])))
    frame("base_link", j6, _translation(*hip_mid))
    frame("torso", j6, _translation(hip_mid[0], hip_mid[1], params.torso_com_height))
    j7 = joint(j6, pin.JointModelRX(), "q7_swing_hip_roll",
               _translation(0, -2 * lateral * half_width, 0))
    j8 = joint(j7, pin.JointModelRY(), "q8_swing_hip_pitch", pin.SE3.Identity())
    body(j8, _link_inertia(thigh, "z", -1.0))
    frame(f"{swing}_thigh", j8, pin.SE3.Identity())
    j9 = joint(j8, pin.JointModelRY(), "q9_swing_knee", _translation(0, 0, -thigh.length))
    body(j9, _link_inertia(shin, "z", -1.0))
    frame(f"{swing}_shin", j9, pin.SE3.Identity())
    frame(f"{swing}_sole", j9, _translation(0, 0, -shin.length))
    shoulder = hip_mid + np.asarray(params.shoulder_position)
    j10 = joint(j6, pin.JointModelRZ(), "q10_shoulder_yaw", _translation(*shoulder))
    j11 = joint(j10, pin.JointModelRY(), "q11_shoulder_pitch", pin.SE3.Identity())
    body(j11, _link_inertia(params.upper_arm, "x", 1.0))
    frame("shoulder", j10, pin.SE3.Identity())
    frame("upper_arm", j11, pin.SE3.Identity())
    j12 = joint(j11, pin.JointModelRY(), "q12_elbow",
                _translation(params.upper_arm.length, 0, 0))
    body(j12, _link_inertia(params.forearm, "x", 1.0))
    frame("forearm", j12, pin.SE3.Identity())
    frame("hand", j12, _translation(params.forearm.length, 0, 0))
    assert model.nq == NQ + (3 if extended else 0)
    return model


@dataclass
class Chart:
    """
    One single-support chart: the 12-DOF model and its 15-DOF extended twin.

    Each user makes its own ``pin.Data`` (``chart.model.createData()``).
    """

    side: str
    params: RobotParams
    model: pin.Model
    model_ext: pin.Model
    frame: dict = field(default_factory=dict)
    frame_ext: dict = field(default_factory=dict)

    @property
    def stance(self) -> str:
        return "l" if self.side == LEFT else "r"

    @property
    def swing(self) -> str:
        return "r" if self.side == LEFT else "l"

    @property
    def swing_sole(self) -> int:
        return self.frame[f"{self.swing}_sole"]

    @property
    def swing_shin(self) -> int:
        return self.frame[f"{self.swing}_shin"]


def build_chart(params: RobotParams, side: str) -> Chart:
    model = _build(params, side, extended=False)
    model_ext = _build(params, side, extended=True)
    frames = {f.name: i for i, f in enumerate(model.frames) if f.type == pin.FrameType.OP_FRAME}
    frames_ext = {f.name: i for i, f in enumerate(model_ext.frames)
                  if f.type == pin.FrameType.OP_FRAME}
    return Chart(side, params, model, model_ext, frames, frames_ext)


@dataclass
class Biped:
    """Both charts of one robot, built from one parameter set."""

    params: RobotParams
    charts: dict

    def __getitem__(self, side: str) -> Chart:
        return self.charts[check_side(side)]


def load_biped(path=None) -> Biped:
    """Build both charts from a parameter file (default: the shipped one)."""
    return biped_from_params(load_params(path))


def biped_from_params(params: RobotParams) -> Biped:
    return Biped(params, {side: build_chart(params, side) for side in SIDES})
