"""
A live leader's commands as the plant hears them: the latest of each tick, and whether they stop.

The plant records every tick's latest command (``/cmd_vel``) and tells in its status whether
the leader's input is live or stale; the leader judges and follows the commands itself.
"""
from __future__ import annotations

import math

from biped_record.messages import read_twist_command

#: A live leader's commands beyond these (|linear.x| [m/s], |angular.z| [rad/s]) are the
#: leader's to refuse (leader_node.core.commanded.ABSURD; a test keeps the two equal).
ABSURD_COMMAND = (10.0, 10.0)


class LiveCommands:
    """
    The commands heard on a live leader's topic.

    hold [s]: the input is stale when no live command came for this long (the plant's
    ``command_hold``).
    """

    def __init__(self, hold: float):
        self.hold = hold
        #: The stamp [ns] of the tick that took the last live command, None before one.
        self.last_live_ns = None
        self.heard, self.recorded = 0, 0
        self._latest = None

    def hear(self, data: bytes) -> None:
        """Keep a command as it comes (serialized Twist)."""
        # The latest command of a tick is the one that counts (the leader takes it so too):
        # a flood costs the tick one assignment per message, and the record one command.
        self.heard += 1
        self._latest = data

    def take(self, now_ns: int) -> bytes | None:
        """Return the latest command heard since the last tick (None: none), to record."""
        data, self._latest = self._latest, None
        if data is None:
            return None
        # The leader's own test (finite, not absurd) decides what counts as a live command.
        speed, turn_rate = read_twist_command(data)
        if (math.isfinite(speed) and math.isfinite(turn_rate) and abs(speed) <= ABSURD_COMMAND[0]
                and abs(turn_rate) <= ABSURD_COMMAND[1]):
            self.last_live_ns = now_ns
        self.recorded += 1
        return data

    def stale(self, now_ns: int) -> bool:
        """Return whether the live commands have stopped at tick ``now_ns``."""
        return self.last_live_ns is None or now_ns - self.last_live_ns > self.hold * 1e9
