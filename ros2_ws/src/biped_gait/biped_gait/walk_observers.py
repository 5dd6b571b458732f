"""
What watches a closed-loop walk without steering it: the series recorder, the step printer.

A :class:`WalkObserver` hears each tick (before the plant advances), each step once its
record is finished, and the walk's end. The loop calls only the observers it is given, so a
walk with none pays nothing for them.
"""
from __future__ import annotations

import math
import sys

from biped_controller.core.law import Command
from biped_gait.hand_force import TickInput
from biped_gait.step_records import StepRecord
import numpy as np

#: The series a :class:`SeriesRecorder` keeps, in ``WalkResult.series`` order.
SERIES = ("t", "q", "dq", "y", "dy", "force", "joint_torques", "stance", "joint_positions",
          "base_position")


class WalkObserver:
    """Does nothing on any event: an observer overrides those it watches."""

    def on_tick(self, tick: TickInput, command: Command, hand_force: np.ndarray) -> None:
        """Hear a tick: what it started from, the law's command and the hand force [N]."""

    def on_step(self, record: StepRecord) -> None:
        """Hear a step whose record is finished (its length and width known)."""

    def on_end(self, records: list[StepRecord]) -> None:
        """Hear the walk end with these steps (the last one's length and width unknown)."""


class SeriesRecorder(WalkObserver):
    """
    Keeps every tick's values, as arrays on request (``series``).

    ``t`` [s], ``q`` [rad], ``dq`` [rad/s]: the plant's state; ``y``, ``dy``: the law's
    outputs and rates; ``force`` [N]: the hand force; ``joint_torques`` [N m]; ``stance``: +1
    left, -1 right; ``joint_positions`` [rad] and ``base_position`` [m]: measured, on the ticks
    the loop measured its sensors (none when it did not).
    """

    def __init__(self):
        self._series = {key: [] for key in SERIES}

    def on_tick(self, tick: TickInput, command: Command, hand_force: np.ndarray) -> None:
        state, series = tick.state, self._series
        for key, value in (("t", state.t), ("q", state.q), ("dq", state.dq),
                           ("y", command.y), ("dy", command.dy), ("force", hand_force),
                           ("joint_torques", command.joint_torques),
                           ("stance", 1.0 if state.stance == "left" else -1.0)):
            series[key].append(value)
        if tick.sensors is not None:
            series["joint_positions"].append(tick.sensors.joint_positions)
            series["base_position"].append(tick.sensors.base_position)

    def series(self) -> dict:
        """Return the series so far, each an array whose first axis is the tick."""
        return {key: np.array(values) for key, values in self._series.items()}


class StepPrinter(WalkObserver):
    """Prints each step to stderr when its record is finished, and the last at the end."""

    def on_step(self, record: StepRecord) -> None:
        _print_step(record)

    def on_end(self, records: list[StepRecord]) -> None:
        if records:
            _print_step(records[-1])


def _print_step(r: StepRecord) -> None:
    geometry = (f"L = {r.step_length:.3f} m  W = {r.step_width:.3f} m" if not
                math.isnan(r.step_length) else "L, W: no next footprint")
    print(f"  step {r.step:3d}  {r.stance:5s}  T = {r.duration:.3f} s  {geometry}  "
          f"heading = {r.heading:+.4f} rad  v = {r.speed:.3f} m/s", file=sys.stderr)
