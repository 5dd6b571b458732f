"""The closed loop's record of each step: made at the step's impact, finished at the next."""
from __future__ import annotations

from dataclasses import dataclass, replace
import math

from biped_description.kinematics import update_frames
from biped_description.model import Biped
from biped_record.step_measures import average_speed, step_length_and_width
from biped_sim.core.integrator import ImpactEvent, PlantState
import numpy as np


@dataclass(frozen=True)
class StepRecord:
    """
    One completed step (or the step that failed).

    step: index from 0; stance: the leg it stood on; start, duration [s]; step_length,
    step_width [m]: along and across the line of travel, from the footprints
    (``footsteps.step_length_and_width``; NaN for the walk's last step, whose next footprint
    is not down); heading [rad]: q1 at the impact; speed [m/s]:
    horizontal distance the hip moved during the step over its duration; foot [m]: where the
    swing foot struck, in odom; q_minus, dq_minus: the pre-impact state; max_condition: the
    largest condition number of L_g L_f h in the step; failure: a reason, or None; gait:
    the name of the gait the law ran the step on.
    """

    step: int
    stance: str
    start: float
    duration: float
    step_length: float
    step_width: float
    heading: float
    speed: float
    foot: np.ndarray
    q_minus: np.ndarray
    dq_minus: np.ndarray
    max_condition: float
    failure: str | None = None
    gait: str = ""

    def as_json(self) -> dict:
        """Return the step as JSON values; a length or width not yet known is null."""
        return {"step": self.step, "stance": self.stance, "start": self.start,
                "duration": self.duration, "step_length": _known(self.step_length),
                "step_width": _known(self.step_width), "heading": self.heading,
                "speed": self.speed,
                "foot": [float(v) for v in self.foot],
                "max_condition": self.max_condition, "failure": self.failure}


def _known(value: float) -> float | None:
    return None if math.isnan(value) else value


def hip_position(biped: Biped, state: PlantState) -> np.ndarray:
    """Return base_link's position [m] in odom in this state."""
    chart = biped[state.stance]
    data = chart.model.createData()
    update_frames(chart, data, state.q)
    return state.p_stance + data.oMf[chart.frame["base_link"]].translation


class StepLog:
    """
    The steps of a walk on ``biped`` (the plant's robot) from ``state``.

    A step is recorded at the impact that ends it; its length and width wait for the next
    footprint, which gives it its line of travel.
    """

    def __init__(self, biped: Biped, state: PlantState):
        self.records: list[StepRecord] = []
        self._biped = biped
        self._footprints = (None, state.p_stance.copy())       # the last two, oldest first
        self._start, self._hip_start = state.t, hip_position(biped, state)
        #: The largest condition number of L_g L_f h in the step so far.
        self.max_condition = 0.0

    def impact(self, event: ImpactEvent, failure: str | None,
               gait: str) -> StepRecord | None:
        """
        Record the step that ``event`` ends; return the step before it, now finished, if any.

        failure: the reason the tick of the impact failed, or None; gait: the name of the gait
        the law ran the step on.
        """
        finished = None
        if self.records:
            length, width = step_length_and_width(*self._footprints, event.result.p_stance)
            finished = replace(self.records[-1], step_length=length, step_width=width)
            self.records[-1] = finished
        duration = event.time - self._start
        hip = hip_position(self._biped, PlantState(event.time, event.stance_before,
                                                   event.q_minus, event.dq_minus,
                                                   event.p_stance_before))
        self.records.append(StepRecord(
            step=len(self.records), stance=event.stance_before, start=self._start,
            duration=duration, step_length=math.nan, step_width=math.nan,
            heading=float(event.q_minus[0]),
            speed=average_speed(self._hip_start, hip, self._start, event.time),
            foot=event.result.p_stance.copy(), q_minus=event.q_minus,
            dq_minus=event.dq_minus, max_condition=self.max_condition,
            failure=failure, gait=gait))
        self._footprints = (self._footprints[1], event.result.p_stance.copy())
        self._start, self._hip_start, self.max_condition = event.time, hip, 0.0
        return finished
