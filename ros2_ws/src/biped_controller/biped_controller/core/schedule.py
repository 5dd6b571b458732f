"""
A gait library, and the law that walks along it.

A library holds stable cycles of one robot at several speeds, slowest first. At each impact
the :class:`ScheduledController` reads one cue, the hip's horizontal speed over the new
stance foot right after the impact, plus ``force_cue`` times the hand force along the hip's
motion on the tick before it (a leader who slows pulls back before the hip has slowed), plus
``force_change_cue`` times that force's change since the last impact (a pull that grows
step by step is a leader slower than the robot), and places it among the cycles' own
post-impact cues (their hand force is zero): that gives a target position along the
library (2.5: half way from the third gait to the fourth). The law's position moves
towards it by at most ``max_move`` a step, on the gait ``between`` its two neighbours
(coefficients, thetas and blend mixed linearly). The hand force stays the only thing the
robot knows of the leader: a leader who walks faster pulls the hip faster, and the cue
follows.

Moving is made continuous by the correction term: the step's ``start_step`` cancels the
difference between the new gait's constraints and the state the old one left, so the
outputs start at zero as after any impact. That cancelling costs a post-impact spike of the
stance ankle roll, which grows with the move: a move is made only where the moved law,
evaluated at the post-impact state, asks the ankle rolls for at most ``SAFE_ANKLE_ROLL`` of
their limit, or for no more than staying would (else a half move is tried, a quarter,
then none).
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from biped_controller.core.gait import between, Gait
from biped_controller.core.law import as_vector, Command, Gains, HZDController, Prepared
from biped_description.joints import ANKLE_ROLLS
from biped_description.kinematics import hip_forward
from biped_description.model import Biped, check_side, NQ
import numpy as np
import pinocchio as pin

LIBRARY_FORMAT = "biped-gait-library/1"
#: Default hysteresis [gaits]: the law moves only when the target is farther than this from
#: its position, so that a cue that wavers step to step does not move it back and forth.
HYSTERESIS = 0.1
#: The largest fraction [-] of the ankle rolls' torque limit a move may ask for at once.
SAFE_ANKLE_ROLL = 0.7
#: Default largest move along the library in one step [gaits].
MAX_MOVE = 0.25
#: Default weight of the hand force in the cue [m/s per N]: none, the hip speed alone.
FORCE_CUE = 0.0
#: Default weight of the hand force's change over a step in the cue [m/s per N]: none.
FORCE_CHANGE_CUE = 0.0
#: How many of the latest positions and refused moves a law keeps [entries]: a live run
#: can walk for hours.
HISTORY = 1000


@dataclass(frozen=True)
class GaitLibrary:
    """
    Gaits of one robot, ordered by speed, and the one a walk starts with.

    name; gaits: each with a start state (its verified post-impact fixed point, left
    stance); start: index of the gait whose start state begins a walk; hysteresis [gaits];
    force_cue [m/s per N]: the weight of the hand force along the hip's motion in the cue;
    max_move [gaits]: the largest move in one step; force_change_cue [m/s per N]: the weight
    of that force's change since the last impact in the cue.
    """

    name: str
    gaits: tuple
    start: int = 0
    hysteresis: float = HYSTERESIS
    force_cue: float = FORCE_CUE
    max_move: float = MAX_MOVE
    force_change_cue: float = FORCE_CHANGE_CUE

    def __post_init__(self):
        if not self.gaits:
            raise ValueError(f"gait library {self.name}: no gaits")
        for gait in self.gaits:
            if gait.start is None:
                raise ValueError(f"gait library {self.name}: gait {gait.name} has no start "
                                 "state (its cycle's post-impact state)")
        if not 0 <= self.start < len(self.gaits):
            raise ValueError(f"gait library {self.name}: start {self.start} is not the index "
                             f"of one of its {len(self.gaits)} gaits")
        if not 0.0 <= self.hysteresis < 0.5:
            raise ValueError(f"gait library {self.name}: hysteresis must lie in [0, 0.5), "
                             f"got {self.hysteresis}")
        if not (np.isfinite(self.force_cue) and 0.0 <= self.force_cue <= 1.0):
            raise ValueError(f"gait library {self.name}: force_cue must lie in [0, 1] m/s per "
                             f"N, got {self.force_cue}")
        if not (np.isfinite(self.force_change_cue) and 0.0 <= self.force_change_cue <= 1.0):
            raise ValueError(f"gait library {self.name}: force_change_cue must lie in [0, 1] "
                             f"m/s per N, got {self.force_change_cue}")
        if not (np.isfinite(self.max_move) and 0.0 < self.max_move <= 4.0):
            raise ValueError(f"gait library {self.name}: max_move must lie in (0, 4] gaits, "
                             f"got {self.max_move}")

    @property
    def start_gait(self) -> Gait:
        return self.gaits[self.start]

    @classmethod
    def of(cls, gait: Gait) -> GaitLibrary:
        """Return a library of one gait."""
        return cls(gait.name, (gait,), 0)


def hip_motion(biped: Biped, side: str, q, dq, data=None) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the hip's (base_link's) horizontal velocity [m/s] and its forward axis (unit).

    At chart state (q, dq) of ``side``, odom axes.
    """
    chart = biped[check_side(side)]
    data = data if data is not None else chart.model.createData()
    pin.forwardKinematics(chart.model, data, np.asarray(q, float), np.asarray(dq, float))
    velocity = pin.getFrameVelocity(chart.model, data, chart.frame["base_link"],
                                    pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return velocity.linear[:2].copy(), hip_forward(chart, data)


def hip_speed(biped: Biped, side: str, q, dq, data=None) -> float:
    """
    Return the hip's (base_link's) horizontal speed [m/s] at chart state (q, dq) of ``side``.

    Negative where the hip moves backward (against base_link's forward axis): a robot
    pulled into walking backward is not read as walking forward.
    """
    velocity, forward = hip_motion(biped, side, q, dq, data)
    return float(np.copysign(np.hypot(*velocity), velocity @ forward))


class ScheduledController:
    """
    The law of ``HZDController`` along a library's gaits, moved at impacts.

    The same interface as ``HZDController`` (``prepare``/``finish``, call, ``start_step``),
    so nodes and loops take either. ``positions`` holds each step's position along the
    library (0: the slowest gait), ``refused`` the moves the ankle check turned down (the
    latest ``HISTORY`` of each).
    """

    def __init__(self, biped: Biped, library: GaitLibrary, gains: Gains = Gains(),
                 condition_every: int = 10, fast: bool = True):
        self.biped, self.library = biped, library
        self.law = HZDController(biped, library.start_gait, gains, condition_every, fast)
        self._data = {side: biped[side].model.createData() for side in ("left", "right")}
        self.cues = np.array([hip_speed(biped, g.start["stance"], g.start["q"], g.start["dq"],
                                        self._data[g.start["stance"]])
                              for g in library.gaits])
        if np.any(np.diff(self.cues) <= 0.0):
            raise ValueError(f"gait library {library.name}: the gaits' post-impact hip "
                             f"speeds {np.round(self.cues, 4).tolist()} m/s must increase "
                             "with their order")
        self.position = float(library.start)
        self.side = None
        self._last_force = None
        self._last_force_along = None
        self.positions, self.refused = deque(maxlen=HISTORY), deque(maxlen=HISTORY)
        self._ankle_limit = biped.params.limits.foot_roll_torque

    @property
    def gait(self) -> Gait:
        return self.law.gait

    @property
    def gains(self):
        return self.law.gains

    @property
    def correction(self):
        return self.law.correction

    def target(self, side: str, q, dq) -> float:
        """
        Return the position along the library whose cue the post-impact state has.

        With ``force_cue``, the hand force along the hip's motion on the last tick before
        the impact is part of it; with ``force_change_cue``, that force's change since the
        last impact: a leader who walks slower than the robot pulls back harder at every
        step, by about K_L T (v_hip - v_leader) over a step of T s.
        """
        velocity, forward = hip_motion(self.biped, side, q, dq, self._data[check_side(side)])
        speed = float(np.hypot(*velocity))
        cue = float(np.copysign(speed, velocity @ forward))
        if self._last_force is not None and speed > 0.0:
            along = float(self._last_force @ velocity) / speed
            if self.library.force_cue:
                cue += self.library.force_cue * along
            if self.library.force_change_cue and self._last_force_along is not None:
                cue += self.library.force_change_cue * (along - self._last_force_along)
            self._last_force_along = along
        if not np.isfinite(cue):
            return self.position
        return float(np.interp(cue, self.cues, np.arange(len(self.cues))))

    def gait_at(self, position: float) -> Gait:
        gaits = self.library.gaits
        low = min(int(np.floor(position)), len(gaits) - 1)
        if low == len(gaits) - 1:
            return gaits[low]
        return between(gaits[low], gaits[low + 1], position - low)

    def start_step(self, side: str, q, dq):
        """Move along the library (not on the first step), then set the correction term."""
        if self.side is not None:
            off = self.target(side, q, dq) - self.position
            move = float(np.clip(off, -self.library.max_move, self.library.max_move))
            if abs(off) > self.library.hysteresis:
                current = self.law.gait
                # A move may ask what staying asks, where that is more than the safe share.
                allowed = max(SAFE_ANKLE_ROLL * self._ankle_limit,
                              self._ankle_demand(current, side, q, dq))
                for trial in (move, 0.5 * move, 0.25 * move):
                    if self._ankle_demand(self.gait_at(self.position + trial), side, q,
                                          dq) <= allowed:
                        self.position += trial
                        break
                    self.refused.append(self.position + trial)
                else:
                    self.law.set_gait(current)
        self.side = side
        self.positions.append(self.position)
        return self.law.start_step(side, q, dq)

    def _ankle_demand(self, gait: Gait, side: str, q, dq) -> float:
        """Set ``gait``; return the larger ankle roll torque [N m] its law asks at (q, dq)."""
        self.law.set_gait(gait)
        try:
            self.law.start_step(side, q, dq)
            torques = self.law(side, q, dq, np.zeros(3)).joint_torques
        except (ValueError, np.linalg.LinAlgError):
            return np.inf
        return float(np.abs(torques[ANKLE_ROLLS]).max())

    def prepare(self, side: str, q, dq) -> Prepared:
        if side != self.side:         # checked first, so that no move is made on bad input
            self.start_step(side, as_vector("q", q, NQ), as_vector("dq", dq, NQ))
        return self.law.prepare(side, q, dq)

    def finish(self, prepared: Prepared, force) -> Command:
        command = self.law.finish(prepared, force)
        self._last_force = np.asarray(force, dtype=float)[:2]
        return command

    def __call__(self, side: str, q, dq, force) -> Command:
        return self.finish(self.prepare(side, q, dq), force)


def controller_for(biped: Biped, gaits, gains: Gains = Gains(), condition_every: int = 10,
                   fast: bool = True):
    """Return the law for a Gait (``HZDController``) or a library (``ScheduledController``)."""
    if isinstance(gaits, GaitLibrary):
        if len(gaits.gaits) == 1:
            return HZDController(biped, gaits.gaits[0], gains, condition_every, fast)
        return ScheduledController(biped, gaits, gains, condition_every, fast)
    return HZDController(biped, gaits, gains, condition_every, fast)
