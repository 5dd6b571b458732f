"""
A gait library, and the law that walks between its gaits.

A library holds stable cycles of one robot at several speeds. At each impact the
:class:`ScheduledController` reads one cue from the robot's own post-impact state, the
hip's horizontal speed over the new stance foot, compares it with each cycle's own
post-impact cue, and moves at most one gait up or down, with hysteresis. The hand force
stays the only thing the robot knows of the leader: a leader who walks faster pulls the
hip faster, and the cue follows.

The correction term makes the switch continuous: the new gait's ``start_step`` cancels the
difference between its constraints and the state the old gait left (positions and rates),
so the outputs start at zero on the new gait as after any impact.
"""
from __future__ import annotations

from dataclasses import dataclass

from biped_controller.core.gait import Gait
from biped_controller.core.law import as_vector, Command, Gains, HZDController, Prepared
from biped_description.model import Biped, check_side, NQ
import numpy as np
import pinocchio as pin

LIBRARY_FORMAT = "biped-gait-library/1"
#: Default hysteresis [-]: a switch needs the cue past the midpoint between two cycles' cues
#: by this fraction of their gap.
HYSTERESIS = 0.2


@dataclass(frozen=True)
class GaitLibrary:
    """
    Gaits of one robot, ordered by speed, and the one a walk starts with.

    name; gaits: each with a start state (its verified post-impact fixed point, left
    stance); start: index of the gait whose start state begins a walk; hysteresis [-].
    """

    name: str
    gaits: tuple
    start: int = 0
    hysteresis: float = HYSTERESIS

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

    @property
    def start_gait(self) -> Gait:
        return self.gaits[self.start]

    @classmethod
    def of(cls, gait: Gait) -> GaitLibrary:
        """Return a library of one gait."""
        return cls(gait.name, (gait,), 0)


def hip_speed(biped: Biped, side: str, q, dq, data=None) -> float:
    """Return the hip's (base_link's) horizontal speed [m/s] at chart state (q, dq) of ``side``."""
    chart = biped[check_side(side)]
    data = data if data is not None else chart.model.createData()
    pin.forwardKinematics(chart.model, data, np.asarray(q, float), np.asarray(dq, float))
    velocity = pin.getFrameVelocity(chart.model, data, chart.frame["base_link"],
                                    pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return float(np.hypot(*velocity.linear[:2]))


class ScheduledController:
    """
    The law of ``HZDController`` on a library's gaits, switching between them at impacts.

    The same interface as ``HZDController`` (``prepare``/``finish``, call, ``start_step``),
    so nodes and loops take either. ``switches`` lists (time-ordered) the gait indices
    entered after the first.
    """

    def __init__(self, biped: Biped, library: GaitLibrary, gains: Gains = Gains(),
                 condition_every: int = 10, fast: bool = True):
        self.biped, self.library = biped, library
        self.laws = [HZDController(biped, gait, gains, condition_every, fast)
                     for gait in library.gaits]
        self._data = {side: biped[side].model.createData() for side in ("left", "right")}
        self.cues = np.array([hip_speed(biped, g.start["stance"], g.start["q"], g.start["dq"],
                                        self._data[g.start["stance"]])
                              for g in library.gaits])
        if np.any(np.diff(self.cues) <= 0.0):
            raise ValueError(f"gait library {library.name}: the gaits' post-impact hip "
                             f"speeds {np.round(self.cues, 4).tolist()} m/s must increase "
                             "with their order")
        self.active = library.start
        self.side = None
        self.switches = []

    @property
    def law(self) -> HZDController:
        return self.laws[self.active]

    @property
    def gait(self) -> Gait:
        return self.law.gait

    @property
    def correction(self):
        return self.law.correction

    def choose(self, side: str, q, dq) -> int:
        """Return the gait index for the step that starts at (q, dq): at most one move."""
        cue = hip_speed(self.biped, side, q, dq, self._data[check_side(side)])
        i, cues, h = self.active, self.cues, self.library.hysteresis
        if i + 1 < len(cues) and cue > cues[i] + (0.5 + h) * (cues[i + 1] - cues[i]):
            return i + 1
        if i > 0 and cue < cues[i] - (0.5 + h) * (cues[i] - cues[i - 1]):
            return i - 1
        return i

    def start_step(self, side: str, q, dq):
        """Choose the step's gait (not on the first step), then set its correction term."""
        if self.side is not None:
            chosen = self.choose(side, q, dq)
            if chosen != self.active:
                self.active = chosen
                self.switches.append(chosen)
        self.side = side
        return self.law.start_step(side, q, dq)

    def prepare(self, side: str, q, dq) -> Prepared:
        if side != self.side:         # checked first, so that no choice is made on bad input
            self.start_step(side, as_vector("q", q, NQ), as_vector("dq", dq, NQ))
        return self.law.prepare(side, q, dq)

    def finish(self, prepared: Prepared, force) -> Command:
        return self.law.finish(prepared, force)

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
