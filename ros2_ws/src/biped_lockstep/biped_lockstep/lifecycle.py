"""
The plant's lifecycle as a file, for a runner that is no ROS node (``biped run``).

The plant's ``lifecycle_file`` parameter names the file. The plant writes a line for each
state it enters, the ``state`` of the ``/biped/status`` it publishes then: ``running`` once
the handshake is done (every peer answered, tick 0 next), then its final state
(``finished``, ``failed`` or ``aborted``). A plant whose handshake fails writes ``aborted``
alone. Each write replaces the whole file (a temporary file renamed over it), so that a
reader never sees part of a line, however loaded the machine; a log line, which the runner
read before, can sit in a buffer or be cut by the next.

``biped run`` reads it to know whether the plant got past the handshake: before, a peer
that dies is the runner's to notice and every node is stopped at once; after, the plant
notices a silent peer itself and finalizes its record. ROS-free.
"""
from __future__ import annotations

import os
from pathlib import Path

#: The state the plant enters when the handshake is done (``/biped/status`` key ``state``).
RUNNING = "running"


class LifecycleFile:
    """
    The plant's side: ``enter(state)`` adds a line; no file at all for path ''.

    ``states`` are those written.
    """

    def __init__(self, path: str):
        self.path = Path(path) if path else None
        self.states = []
        #: Why the file could not be written (then it is no longer written), or None.
        self.failure = None

    def enter(self, state: str) -> bool:
        """
        Add ``state`` to the file unless it is the last one already.

        Return False if the file could not be written (a full disk): the run goes on, and
        the runner takes the plant for one that never got past the handshake.
        """
        if self.path is None or self.failure is not None or self.states[-1:] == [state]:
            return self.failure is None
        fresh = self.path.with_name(f"{self.path.name}.new")
        try:
            fresh.write_text("".join(f"{entered}\n" for entered in (*self.states, state)))
            os.replace(fresh, self.path)
        except OSError as err:
            self.failure = f"cannot write {self.path} ({err.strerror or err})"
            return False
        self.states.append(state)
        return True


def read_states(path: Path) -> list:
    """
    Return the states the plant entered so far, in order.

    [] before the first, and for a file that cannot be read (the plant could not write it:
    the runner then takes the plant for one still in its handshake).
    """
    try:
        return Path(path).read_text().split()
    except OSError:
        return []


def handshake_done(path: Path) -> bool:
    """Return whether the plant that writes ``path`` got past the handshake."""
    return RUNNING in read_states(path)
