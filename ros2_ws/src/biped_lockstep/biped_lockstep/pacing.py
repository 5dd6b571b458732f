"""Pacing ticks to the wall clock, for runs with a person or hardware in the loop."""
from __future__ import annotations

import time


class Pacer:
    """
    Holds tick k until ``k * period`` [s] of wall time after ``start``.

    Counts the ticks that end after their deadline ``(k + 1) * period`` and the worst lateness [s].
    Without ``realtime`` it never waits but still counts nothing.
    """

    def __init__(self, period: float, realtime: bool):
        self.period, self.realtime = period, realtime
        self.overruns, self.worst_lateness = 0, 0.0
        self._start = None

    def start(self) -> None:
        self._start = time.perf_counter()

    def wait(self, k: int) -> None:
        """Sleep until tick k may begin."""
        if self.realtime:
            delay = self._start + k * self.period - time.perf_counter()
            if delay > 0:
                time.sleep(delay)

    def done(self, k: int) -> float:
        """Tick k has ended: its lateness [s] (negative when on time)."""
        if not self.realtime:
            return 0.0
        lateness = time.perf_counter() - (self._start + (k + 1) * self.period)
        if lateness > 0:
            self.overruns += 1
            self.worst_lateness = max(self.worst_lateness, lateness)
        return lateness
