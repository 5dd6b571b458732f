"""
Gaits: Bezier coefficients of the virtual constraints, and the layout of their files.

Reading and writing the files is ``biped_controller.gait_file``. A gait file (YAML) has an
explicit coefficient layout, one entry per output, each the four
coefficients ``[a0, a1, a2, a3]`` of a degree-3 Bezier polynomial in
``s = (theta - theta_plus) / (theta_minus - theta_plus)``:

.. code-block:: yaml

    format: biped-gait/1
    name: nominal
    theta_plus: 0.19            # rad, theta right after an impact (s = 0)
    theta_minus: -0.19          # rad, theta at the next impact (s = 1)
    correction_blend: 0.5       # fraction of the step by which h_c has decayed to zero
    correction_form: cycle      # optional: paper (the default) or cycle (core/correction.py)
    arm_torque_governor: true   # optional (default false): the law holds the arm's torques
                                #   within their limits (core/law.py)
    pull_lean:                  # optional (default none): lean the torso into a hand force
      gain: 0.02                #   that holds the robot back (PullLean) [rad/N]
      offset: 1.0               #   [N]
      limit: 0.3                #   [rad]
    leg:                        # q_a = (q3..q9) in the LEFT-stance chart [rad]
      stance_roll: [a0, a1, a2, a3]
      stance_knee: ...
      stance_hip_pitch: ...
      stance_hip_roll: ...
      swing_hip_roll: ...
      swing_hip_pitch: ...
      swing_knee: ...
    arm:                        # hand relative to the shoulder, torso axes, LEFT stance [m]
      hand_x: [...]
      hand_y: [...]
      hand_z: [...]
    start:                      # optional: a post-impact state to start walking from
      stance: left
      q: [12 numbers]           # rad
      dq: [12 numbers]          # rad/s
    measured:                   # optional: what was measured on the gait
      fingerprint: sha256:...   # of the fields above but name: what it was measured on

Right-stance steps use the mirror image (y -> -y) of the left-stance constraints, so left
and right steps mirror each other.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from functools import cached_property
import hashlib
import json
import math

from biped_controller.core.bezier import Cubic
from biped_controller.core.correction import impact_curvature
from biped_description.fields import (FieldError, listed, mapping, number, number_field,
                                      required, shown, unknown, vector)
from biped_description.kinematics import theta, theta_rate
from biped_description.model import check_side, LEFT, LEG_ACTUATED, MIRROR_SIGNS
from biped_description.params import PLAUSIBLE
from biped_description.urdf import JOINT_VELOCITY_LIMIT
import numpy as np

FORMAT = "biped-gait/1"
#: How h_c's curvature at an impact is set (``Gait.correction_form``, core/correction.py).
CORRECTION_FORMS = ("paper", "cycle")
LEG_OUTPUTS = ("stance_roll", "stance_knee", "stance_hip_pitch", "stance_hip_roll",
               "swing_hip_roll", "swing_hip_pitch", "swing_knee")
ARM_OUTPUTS = ("hand_x", "hand_y", "hand_z")
LEG_MIRROR = MIRROR_SIGNS[2:9]
ARM_MIRROR = np.array([1.0, -1.0, 1.0])


class GaitError(ValueError):
    """A gait file is malformed; the message names the field."""


#: The leg outputs a torso lean moves (left stance): the torso pitches forward about the
#: stance hip by the lean, and the swing hip pitches back by as much, so that the swing
#: thigh, and with it the step, stays where it was in the world.
LEAN_DIRECTION = np.array([0.0, 0.0, 1.0, 0.0, 0.0, -1.0, 0.0])
#: Each PullLean field's largest value and unit (the least is 0).
PULL_LEAN_FIELDS = {"gain": (0.1, "rad/N"), "offset": (50.0, "N"), "limit": (0.5, "rad")}


@dataclass(frozen=True)
class PullLean:
    """
    Beyond the paper: a torso lean [rad] into a hand force that holds the robot back.

    A backward hand force ``pull`` [N] at the hand's height (about 1.05 m) tips the robot
    back about its stance foot; a torso pitched forward by ``lean`` moves the centre of mass
    forward by about 0.092 m/rad (the shipped robot), which balances ``0.034 pull`` rad. The
    lean is ``gain (pull - offset)``, 0 below ``offset`` (the pull the gait stands by itself)
    and at most ``limit``, set at each impact from the pull over the step before: so the
    robot still slows under a pull, as the paper's does, but does not stall under one its
    gait would not stand. gain [rad/N], offset [N], limit [rad].
    """

    gain: float
    offset: float
    limit: float

    def __post_init__(self):
        for name, (high, unit) in PULL_LEAN_FIELDS.items():
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value <= high):
                raise GaitError(f"pull_lean.{name}: expected a number in [0, {high}] {unit}, "
                                f"got {value!r}")

    def angle(self, pull: float) -> float:
        """Return the lean [rad] for a backward hand force ``pull`` [N] (negative: towed)."""
        return min(max(self.gain * (pull - self.offset), 0.0), self.limit)


@dataclass(frozen=True)
class Gait:
    """
    Virtual constraints of one gait, for left stance (right stance mirrors them).

    leg: (7, 4) Bezier coefficients of q3..q9 [rad]; arm: (3, 4) of the hand relative to the
    shoulder in torso axes [m]; theta_plus, theta_minus [rad]; correction_blend [-];
    correction_form: ``paper`` (h_c's curvature at the impact is what the error gives) or
    ``cycle`` (it is held at the one the gait's own cycle has there, which needs a start
    state: ``impact_curvature``); cycle_curvature: that curvature (7,) [rad/rad^2], left
    stance, when it is not the start state's (``between`` two gaits mixes theirs);
    arm_torque_governor: the law of this gait holds the arm's torques within a share of
    their limits (``law.ARM_TORQUE_SHARE``) by yielding in the arm's impedance;
    pull_lean: the law leans the torso into a hand force that holds the robot back
    (:class:`PullLean`), or None.
    """

    name: str
    theta_plus: float
    theta_minus: float
    leg: np.ndarray
    arm: np.ndarray
    correction_blend: float = 0.5
    start: dict | None = None
    measured: dict = field(default_factory=dict)
    correction_form: str = "paper"
    cycle_curvature: np.ndarray | None = None
    arm_torque_governor: bool = False
    pull_lean: PullLean | None = None

    def __post_init__(self):
        if not self.theta_plus > self.theta_minus:
            raise GaitError(f"theta_plus ({self.theta_plus}) must exceed theta_minus "
                            f"({self.theta_minus}): theta decreases through a forward step")
        if not 0.0 < self.correction_blend < 1.0:
            raise GaitError(f"correction_blend must lie in (0, 1), got {self.correction_blend}")
        if self.correction_form not in CORRECTION_FORMS:
            raise GaitError(f"correction_form must be one of {', '.join(CORRECTION_FORMS)}, "
                            f"got {self.correction_form!r}")
        if self.correction_form == "cycle" and self.start is None \
                and self.cycle_curvature is None:
            raise GaitError("correction_form cycle needs a start state (the cycle's "
                            "post-impact state)")
        for name, array, rows in (("leg", self.leg, 7), ("arm", self.arm, 3)):
            if array.shape != (rows, 4) or not np.all(np.isfinite(array)):
                raise GaitError(f"{name}: expected {rows} outputs of 4 finite coefficients")

    @property
    def theta_mid(self) -> float:
        return self.theta_plus + self.correction_blend * (self.theta_minus - self.theta_plus)

    def phase(self, theta: float) -> float:
        """Return s = (theta - theta_plus) / (theta_minus - theta_plus)."""
        return (theta - self.theta_plus) / (self.theta_minus - self.theta_plus)

    def leg_alpha(self, side: str, lean: float = 0.0) -> np.ndarray:
        """Return the leg coefficients in ``side``'s chart, the torso leaned by ``lean`` [rad]."""
        leg = self.leg + lean * LEAN_DIRECTION[:, None] if lean else self.leg
        return leg if check_side(side) == LEFT else LEG_MIRROR[:, None] * leg

    def arm_alpha(self, side: str) -> np.ndarray:
        return self.arm if check_side(side) == LEFT else ARM_MIRROR[:, None] * self.arm

    def impact_curvature(self, side: str) -> np.ndarray | None:
        """
        Return the h_c'' [rad/rad^2] the law gives the leg outputs at an impact (7,).

        None for the paper's form; for ``cycle``, the curvature at the impact of the paper's
        correction on the gait's own cycle (its start state), in ``side``'s chart.
        """
        if self.correction_form == "paper":
            return None
        curvature = self.cycle_curvature if self.cycle_curvature is not None \
            else self._start_curvature
        return curvature if check_side(side) == LEFT else LEG_MIRROR * curvature

    @cached_property
    def _start_curvature(self) -> np.ndarray:
        """Compute the paper's h_c'' at the start state's impact, left stance (7,) [rad/rad^2]."""
        start = self.start
        q, dq = np.asarray(start["q"]), np.asarray(start["dq"])
        th, dth = theta(q), theta_rate(dq)
        h, h_s, _ = Cubic(self.leg_alpha(start["stance"]))(self.phase(th))
        error = q[LEG_ACTUATED] - h
        slope = dq[LEG_ACTUATED] / dth - h_s / (self.theta_minus - self.theta_plus)
        curvature = impact_curvature(error, slope, self.theta_mid - th)
        return curvature if check_side(start["stance"]) == LEFT else LEG_MIRROR * curvature

    def to_dict(self) -> dict:
        data = {
            "format": FORMAT, "name": self.name,
            "theta_plus": float(self.theta_plus), "theta_minus": float(self.theta_minus),
            "correction_blend": float(self.correction_blend),
            **({} if self.correction_form == "paper" else
               {"correction_form": self.correction_form}),
            **({"arm_torque_governor": True} if self.arm_torque_governor else {}),
            **({} if self.pull_lean is None else
               {"pull_lean": {k: float(v) for k, v in asdict(self.pull_lean).items()}}),
            "leg": {n: [float(v) for v in row] for n, row in zip(LEG_OUTPUTS, self.leg)},
            "arm": {n: [float(v) for v in row] for n, row in zip(ARM_OUTPUTS, self.arm)},
        }
        if self.start is not None:
            data["start"] = {"stance": self.start["stance"],
                             "q": [float(v) for v in self.start["q"]],
                             "dq": [float(v) for v in self.start["dq"]]}
        data["measured"] = _plain(self.measured)
        return data


def fingerprint(gait: Gait) -> str:
    """
    Return a digest of what sets a gait's motion: every field of its file but the name.

    That is the thetas, the blend, the coefficients and the start state (and any field a
    later format adds). It is taken over the numbers as ``to_dict`` gives them, whose text
    (Python's shortest round-tripping repr, which PyYAML writes too) reads back to the
    same floats: a gait read from its file has the fingerprint it had when written.
    """
    data = {key: value for key, value in gait.to_dict().items()
            if key not in ("name", "measured")}
    return "sha256:" + hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


def with_measured(gait: Gait, measured: dict) -> Gait:
    """Return ``gait`` with ``measured``, stamped as measured on this gait's numbers."""
    return replace(gait, measured={**measured, "fingerprint": fingerprint(gait)})


def measured_matches(gait: Gait) -> bool:
    """Return whether the gait's measured block (if any) was measured on its numbers."""
    return not gait.measured or gait.measured.get("fingerprint") == fingerprint(gait)


def _plain(value):
    """``value`` with numpy scalars and arrays turned into Python numbers and lists."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


#: Plausibility bounds of what a gait file may hold, past which no walker of this robot's
#: kind could be meant. Leg coefficients are joint angles and stay within half a turn (a
#: bound for any robot file, wider than this robot's joint_range); the hand stays within the
#: reach of the longest arm a robot file may give (``biped_description.params``); theta, the
#: stance leg's angle from the vertical, stays above the ground; a step spans at least
#: MIN_STEP_SPAN, since the phase divides by the span; the start state's velocities stay
#: within a few times the joints' velocity limit.
THETA_RANGE = (-math.pi / 2, math.pi / 2)
MIN_STEP_SPAN = 0.01
LEG_RANGE = (-3.14, 3.14)
ARM_RANGE = (-2 * PLAUSIBLE["length"][1], 2 * PLAUSIBLE["length"][1])
START_ANGLE_RANGE = (-2 * math.pi, 2 * math.pi)
START_RATE_RANGE = (-5 * JOINT_VELOCITY_LIMIT, 5 * JOINT_VELOCITY_LIMIT)
#: A measured speed [m/s] past this is no walk's.
MEASURED_SPEED_RANGE = (0.0, 10.0)
MAX_NAME_LENGTH = 100
KNOWN_FIELDS = ("format", "name", "theta_plus", "theta_minus", "correction_blend",
                "correction_form", "arm_torque_governor", "pull_lean", "leg", "arm", "start",
                "measured")


def _coefficients(data: dict, section: str, names: tuple, limits: tuple,
                  unit: str) -> np.ndarray:
    if section not in data:
        raise FieldError(f"{section}: missing (a mapping of output name -> 4 coefficients)")
    block = mapping(data[section], section)
    unknown_outputs = [name for name in block if name not in names]
    if unknown_outputs:
        raise FieldError(f"{section}: unknown output(s) {listed(map(str, unknown_outputs))}")
    return np.array([vector(required(block, name, f"{section}."), f"{section}.{name}", 4,
                            *limits, unit) for name in names])


def _start(value) -> dict:
    start = mapping(value, "start")
    unknown(start, ("stance", "q", "dq"), "start")
    stance = required(start, "stance", "start.")
    if stance not in ("left", "right"):
        raise FieldError(f"start.stance: expected left or right, got {shown(stance)}")
    return {"stance": stance,
            "q": np.array(vector(required(start, "q", "start."), "start.q", 12,
                                 *START_ANGLE_RANGE, "rad")),
            "dq": np.array(vector(required(start, "dq", "start."), "start.dq", 12,
                                  *START_RATE_RANGE, "rad/s"))}


def _gait(data) -> Gait:
    if not isinstance(data, dict):
        raise FieldError(f"top level: expected a mapping of fields, got {shown(data)}")
    if data.get("format") != FORMAT:
        raise FieldError(f"format: expected {FORMAT!r}, got {shown(data.get('format'))}")
    unknown(data, KNOWN_FIELDS, "")
    name = data.get("name", "unnamed")
    if not isinstance(name, str) or not 0 < len(name) <= MAX_NAME_LENGTH \
            or not name.isprintable():
        raise FieldError(f"name: expected a name of 1 to {MAX_NAME_LENGTH} printable "
                         f"characters, got {shown(name)}")
    theta_plus, theta_minus = (number_field(data, key, "", *THETA_RANGE, "rad")
                               for key in ("theta_plus", "theta_minus"))
    if not theta_plus - theta_minus >= MIN_STEP_SPAN:
        raise FieldError(f"theta_minus: {theta_minus:g} rad is not at least {MIN_STEP_SPAN:g} "
                         f"rad below theta_plus ({theta_plus:g} rad): theta decreases "
                         "through a forward step")
    blend = number(data.get("correction_blend", 0.5), "correction_blend", 0.0, 1.0,
                   low_open=True)
    if blend == 1.0:
        raise FieldError("correction_blend: expected a fraction in (0, 1), got 1")
    form = data.get("correction_form", "paper")
    if form not in CORRECTION_FORMS:
        raise FieldError(f"correction_form: expected one of {', '.join(CORRECTION_FORMS)}, "
                         f"got {shown(form)}")
    if form == "cycle" and data.get("start") is None:
        raise FieldError("correction_form: cycle needs the start block (the cycle's "
                         "post-impact state, whose correction it keeps the curvature of)")
    governor = data.get("arm_torque_governor", False)
    if not isinstance(governor, bool):
        raise FieldError(f"arm_torque_governor: expected true or false, got {shown(governor)}")
    pull_lean = _pull_lean(data["pull_lean"]) if data.get("pull_lean") is not None else None
    measured = mapping(data.get("measured") or {}, "measured")
    if "speed" in measured:
        number(measured["speed"], "measured.speed", *MEASURED_SPEED_RANGE, "m/s",
               low_open=True)
    return Gait(name=name, theta_plus=theta_plus, theta_minus=theta_minus,
                leg=_coefficients(data, "leg", LEG_OUTPUTS, LEG_RANGE, "rad"),
                arm=_coefficients(data, "arm", ARM_OUTPUTS, ARM_RANGE, "m"),
                correction_blend=blend,
                start=_start(data["start"]) if data.get("start") is not None else None,
                measured=dict(measured), correction_form=form, arm_torque_governor=governor,
                pull_lean=pull_lean)


def _pull_lean(value) -> PullLean:
    block = mapping(value, "pull_lean")
    unknown(block, tuple(PULL_LEAN_FIELDS), "pull_lean")
    return PullLean(**{name: number(required(block, name, "pull_lean."), f"pull_lean.{name}",
                                    0.0, high, unit)
                       for name, (high, unit) in PULL_LEAN_FIELDS.items()})


def gait_from_dict(data) -> Gait:
    """
    Check a parsed gait file and return its gait.

    Every number is range-checked with its unit (the bounds above); GaitError names the
    field and the problem.
    """
    try:
        return _gait(data)
    except FieldError as err:
        raise GaitError(str(err)) from None


def between(first: Gait, second: Gait, weight: float) -> Gait:
    """
    Return the gait ``weight`` [0, 1] of the way from ``first`` to ``second``.

    Coefficients, thetas, blend and (for the ``cycle`` form, which both must have) the
    cycles' curvature at the impact move linearly; the start state and measured block are
    dropped, since neither describes the blend of two cycles.
    """
    if not 0.0 <= weight <= 1.0:
        raise ValueError(f"between: weight must lie in [0, 1], got {weight}")
    if weight == 0.0 or weight == 1.0:
        return first if weight == 0.0 else second

    def mix(a, b):
        return (1.0 - weight) * a + weight * b

    for field_name in ("correction_form", "arm_torque_governor", "pull_lean"):
        if getattr(first, field_name) != getattr(second, field_name):
            raise ValueError(f"between: {first.name} and {second.name} differ in "
                             f"{field_name}")
    curvature = None
    if first.correction_form == "cycle":
        curvature = mix(first.impact_curvature("left"), second.impact_curvature("left"))
    return Gait(name=f"{first.name}..{second.name}@{weight:.2f}",
                theta_plus=mix(first.theta_plus, second.theta_plus),
                theta_minus=mix(first.theta_minus, second.theta_minus),
                leg=mix(first.leg, second.leg), arm=mix(first.arm, second.arm),
                correction_blend=mix(first.correction_blend, second.correction_blend),
                correction_form=first.correction_form, cycle_curvature=curvature,
                arm_torque_governor=first.arm_torque_governor, pull_lean=first.pull_lean)
