"""Pacing ticks to the wall clock, for runs with a person or hardware in the loop."""
from __future__ import annotations

import math
import time

import numpy as np

#: Behind the wall clock by more than this [s], a paced run says so: a person steering it
#: feels a lag of a quarter of a second.
BEHIND_THRESHOLD = 0.25
#: The lateness histogram's resolution [s] and range (later ticks count in its last bin).
LATENESS_BIN = 1e-4
LATENESS_RANGE = 10.0


class Pacer:
    """
    Holds tick k until ``k * period`` [s] of wall time after ``start``.

    Measures each tick's lateness: how long after its deadline ``(k + 1) * period`` it ended (0
    when on time). Counts the late ticks, the worst lateness [s] and a histogram of them for
    percentiles; ``behind`` [s] is the last tick's lateness, which at the end of a run is its
    drift behind the wall clock. Without ``realtime`` it never waits and measures nothing.
    """

    def __init__(self, period: float, realtime: bool):
        self.period, self.realtime = period, realtime
        self.overruns, self.worst_lateness, self.behind = 0, 0.0, 0.0
        self.ticks = 0
        self._histogram = np.zeros(round(LATENESS_RANGE / LATENESS_BIN) + 1, dtype=np.int64)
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
        self.ticks += 1
        self.behind = max(lateness, 0.0)
        if lateness > 0:
            self.overruns += 1
            self.worst_lateness = max(self.worst_lateness, lateness)
            self._histogram[min(int(lateness / LATENESS_BIN), len(self._histogram) - 1)] += 1
        else:
            self._histogram[0] += 1
        return lateness

    @property
    def is_behind(self) -> bool:
        """Whether the last tick ended more than ``BEHIND_THRESHOLD`` after its deadline."""
        return self.behind > BEHIND_THRESHOLD

    def percentile(self, q: float) -> float:
        """Return the lateness [s] that q percent of the ticks stay within (bin resolution)."""
        if not self.ticks:
            return 0.0
        # The smallest count of ticks that is at least q percent of them (rounding aside).
        count = max(1, math.ceil(q * self.ticks / 100.0 - 1e-9))
        index = np.searchsorted(np.cumsum(self._histogram), count)
        return min(float(index) * LATENESS_BIN, self.worst_lateness)

    def report(self) -> dict:
        """Lateness figures [s]: percentiles 50, 90, 99, 99.9, the worst, the final drift."""
        return {"ticks": self.ticks, "overruns": self.overruns,
                "lateness_p50": self.percentile(50), "lateness_p90": self.percentile(90),
                "lateness_p99": self.percentile(99), "lateness_p999": self.percentile(99.9),
                "worst_lateness": self.worst_lateness, "drift": self.behind}


def behind_text(behind: float) -> str:
    """How a paced run says it lags the wall clock by ``behind`` [s]."""
    return f"behind real time by {behind:.1f} s"


def lag_text(pacer, ns: int) -> str:
    """Return the line that says the run fell behind the wall clock at ``ns``, or caught up."""
    if pacer.is_behind:
        return (f"{behind_text(pacer.behind)} (sim t = {ns * 1e-9:.3f} s): this machine does "
                "not keep pace; what the leader commands now acts that much later")
    return f"back in real time (sim t = {ns * 1e-9:.3f} s)"
