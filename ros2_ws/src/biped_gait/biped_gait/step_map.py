"""
The step map of the closed loop on the impact surface: one interface, two models.

States are post-impact states ``x = (q, dq)`` (24,) in a stance chart. One step of the
continuous-time closed loop (the law evaluated at every instant) from a left-stance ``x``
ends in a right-stance post-impact state; mirrored into the left chart it is the *step
map* P. Two steps without mirroring make the *stride map*. Under the mirror, yaw changes
sign, so the step map sends the yaw-neutral direction to -1; the stride map keeps it at +1.

:class:`StepMap` defines both maps from one :meth:`StepMap.step` (called on a state, it
is P); :class:`FullModel` integrates the full model for it, ``fhzd.Reduced`` the forced
hybrid zero dynamics.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

from biped_controller.core.gait import Gait
from biped_controller.core.law import Gains, HZDController
from biped_description.kinematics import mirror
from biped_description.model import Biped, NQ
from biped_sim.core.integrator import PlantState, simulate_step
import numpy as np

#: Tolerance of the step integration (relative and absolute).
STEP_TOLERANCE = 1e-10


@dataclass(frozen=True)
class StepOutcome:
    """
    Where one step ends.

    x: the next post-impact state, in the chart it lands in (side); duration [s];
    displacement [m]: the new stance foot's, in odom.
    """

    x: np.ndarray
    side: str
    duration: float
    displacement: np.ndarray


class StepMap(ABC):
    """
    One step of the closed loop, and the step and stride maps made of it.

    The law is ``HZDController(biped, gait, gains)``; a step starts at a post-impact state.
    """

    def __init__(self, biped: Biped, gait: Gait, gains: Gains = Gains()):
        self.biped, self.gait, self.gains = biped, gait, gains

    @abstractmethod
    def step(self, side: str, x: np.ndarray, force=np.zeros(3),
             t_max: float = 3.0) -> StepOutcome:
        """
        Walk one step, to the foot strike, and apply the impact map.

        From post-impact state x (24,) in ``side``'s chart, with a constant hand force (3,)
        [N, odom]; ``ValueError`` if no strike comes within t_max [s].
        """

    def __call__(self, x: np.ndarray, force=np.zeros(3)) -> np.ndarray:
        """Apply P: one step, left chart to left chart (the landing state mirrored)."""
        outcome = self.step("left", x, force)
        return np.r_[mirror(outcome.x[:NQ]), mirror(outcome.x[NQ:])]

    def stride(self, x: np.ndarray, force=np.zeros(3)) -> np.ndarray:
        """Apply the stride map: two steps, left to left, without mirroring."""
        first = self.step("left", x, force)
        return self.step(first.side, first.x, force).x


class FullModel(StepMap):
    """
    The step of the full closed loop.

    24 states, the law at every instant, DOP853 at ``STEP_TOLERANCE`` to the strike, then
    the impact map (``simulate_step``).
    """

    def __init__(self, biped: Biped, gait: Gait, gains: Gains = Gains()):
        super().__init__(biped, gait, gains)
        self._controller = HZDController(biped, gait, gains, condition_every=0)

    def step(self, side: str, x: np.ndarray, force=np.zeros(3),
             t_max: float = 3.0) -> StepOutcome:
        controller = self._controller
        force = np.asarray(force, dtype=float)
        controller.start_step(side, x[:NQ], x[NQ:])

        def law(_t, q, dq):
            return controller(side, q, dq, force).u, force

        state = PlantState(0.0, side, x[:NQ], x[NQ:])
        solution = simulate_step(self.biped, state, law, t_max, rtol=STEP_TOLERANCE,
                                 atol=STEP_TOLERANCE)
        if solution.impact is None:
            raise ValueError(f"no foot strike within {t_max} s")
        after = solution.after
        return StepOutcome(np.r_[after.q, after.dq], after.stance, solution.impact.time,
                           after.p_stance - state.p_stance)
