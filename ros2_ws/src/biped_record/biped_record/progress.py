"""
What a long step says while it works: a line at most every ``INTERVAL`` seconds.

Reading a 30 s record and drawing its animation take tens of seconds; a command that goes
quiet that long looks hung. A ``Progress`` is handed a ``say(text)`` (None: silent) and asked
often; it says something only when ``INTERVAL`` has passed since it last did.
"""
from __future__ import annotations

import time

#: The longest a long step goes without a line [s] (a user gives up on a silent command
#: after about two).
INTERVAL = 1.0


class Progress:
    """Say a line now, or every ``interval`` [s] of wall time at most (default ``INTERVAL``)."""

    def __init__(self, say=None, interval: float | None = None):
        self.say = say
        self.interval = INTERVAL if interval is None else interval
        self._next = time.monotonic() + self.interval

    def now(self, text: str) -> None:
        """Say ``text`` (a step begins or ends)."""
        if self.say is not None:
            self.say(text)
            self._next = time.monotonic() + self.interval

    def every(self, text) -> None:
        """Say ``text()`` if ``interval`` has passed since the last line (cheap otherwise)."""
        if self.say is not None and time.monotonic() >= self._next:
            self.now(text())
