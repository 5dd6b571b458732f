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

from dataclasses import dataclass, field, replace
import hashlib
import json

from biped_description.model import check_side, LEFT, MIRROR_SIGNS
import numpy as np

FORMAT = "biped-gait/1"
LEG_OUTPUTS = ("stance_roll", "stance_knee", "stance_hip_pitch", "stance_hip_roll",
               "swing_hip_roll", "swing_hip_pitch", "swing_knee")
ARM_OUTPUTS = ("hand_x", "hand_y", "hand_z")
LEG_MIRROR = MIRROR_SIGNS[2:9]
ARM_MIRROR = np.array([1.0, -1.0, 1.0])


class GaitError(ValueError):
    """A gait file is malformed; the message names the field."""


@dataclass(frozen=True)
class Gait:
    """
    Virtual constraints of one gait, for left stance (right stance mirrors them).

    leg: (7, 4) Bezier coefficients of q3..q9 [rad]; arm: (3, 4) of the hand relative to the
    shoulder in torso axes [m]; theta_plus, theta_minus [rad]; correction_blend [-].
    """

    name: str
    theta_plus: float
    theta_minus: float
    leg: np.ndarray
    arm: np.ndarray
    correction_blend: float = 0.5
    start: dict | None = None
    measured: dict = field(default_factory=dict)

    def __post_init__(self):
        if not self.theta_plus > self.theta_minus:
            raise GaitError(f"theta_plus ({self.theta_plus}) must exceed theta_minus "
                            f"({self.theta_minus}): theta decreases through a forward step")
        if not 0.0 < self.correction_blend < 1.0:
            raise GaitError(f"correction_blend must lie in (0, 1), got {self.correction_blend}")
        for name, array, rows in (("leg", self.leg, 7), ("arm", self.arm, 3)):
            if array.shape != (rows, 4) or not np.all(np.isfinite(array)):
                raise GaitError(f"{name}: expected {rows} outputs of 4 finite coefficients")

    @property
    def theta_mid(self) -> float:
        return self.theta_plus + self.correction_blend * (self.theta_minus - self.theta_plus)

    def phase(self, theta: float) -> float:
        """Return s = (theta - theta_plus) / (theta_minus - theta_plus)."""
        return (theta - self.theta_plus) / (self.theta_minus - self.theta_plus)

    def leg_alpha(self, side: str) -> np.ndarray:
        return self.leg if check_side(side) == LEFT else LEG_MIRROR[:, None] * self.leg

    def arm_alpha(self, side: str) -> np.ndarray:
        return self.arm if check_side(side) == LEFT else ARM_MIRROR[:, None] * self.arm

    def to_dict(self) -> dict:
        data = {
            "format": FORMAT, "name": self.name,
            "theta_plus": float(self.theta_plus), "theta_minus": float(self.theta_minus),
            "correction_blend": float(self.correction_blend),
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


def _number(data: dict, key: str) -> float:
    if key not in data:
        raise GaitError(f"{key}: missing")
    value = data[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
        raise GaitError(f"{key}: expected a finite number, got {value!r}")
    return float(value)


def _coefficients(data: dict, section: str, names: tuple) -> np.ndarray:
    block = data.get(section)
    if not isinstance(block, dict):
        raise GaitError(f"{section}: missing or not a mapping of output name -> 4 coefficients")
    unknown = sorted(set(block) - set(names))
    if unknown:
        raise GaitError(f"{section}: unknown output(s) {', '.join(map(str, unknown))}")
    rows = []
    for name in names:
        row = block.get(name)
        if (not isinstance(row, list) or len(row) != 4
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in row)):
            raise GaitError(f"{section}.{name}: expected 4 numbers [a0, a1, a2, a3], got {row!r}")
        rows.append(row)
    return np.array(rows, dtype=float)


def gait_from_dict(data) -> Gait:
    if not isinstance(data, dict):
        raise GaitError("expected a mapping at the top level")
    if data.get("format") != FORMAT:
        raise GaitError(f"format: expected {FORMAT!r}, got {data.get('format')!r}")
    known = {"format", "name", "theta_plus", "theta_minus", "correction_blend", "leg", "arm",
             "start", "measured"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise GaitError(f"unknown field(s) {', '.join(map(str, unknown))}")
    start = data.get("start")
    if start is not None:
        if (not isinstance(start, dict) or start.get("stance") not in ("left", "right")
                or len(start.get("q", [])) != 12 or len(start.get("dq", [])) != 12):
            raise GaitError("start: expected {stance: left|right, q: [12], dq: [12]}")
        try:
            start = {"stance": start["stance"], "q": np.array(start["q"], dtype=float),
                     "dq": np.array(start["dq"], dtype=float)}
        except (TypeError, ValueError) as err:
            raise GaitError(f"start: q and dq must be numbers ({err})") from err
        if not (np.all(np.isfinite(start["q"])) and np.all(np.isfinite(start["dq"]))):
            raise GaitError("start: q and dq must be finite")
    return Gait(name=str(data.get("name", "unnamed")),
                theta_plus=_number(data, "theta_plus"), theta_minus=_number(data, "theta_minus"),
                leg=_coefficients(data, "leg", LEG_OUTPUTS),
                arm=_coefficients(data, "arm", ARM_OUTPUTS),
                correction_blend=_number(data, "correction_blend")
                if "correction_blend" in data else 0.5,
                start=start, measured=dict(data.get("measured") or {}))
