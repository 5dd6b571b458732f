"""
Intra-process delivery between the nodes of one process, beside DDS.

When the plant, the controller and the leader run in one process (``biped run --compose``),
what one of them publishes to the others is handed over here, as a component container's
intra-process communication does: the message itself, without the run key's tag, since
nothing outside the process reaches the bus. It is still published on DDS, signed, for every
other process (a viewer, ``biped teleop``, a recorder). The nodes of the process then do not
also subscribe to each other over DDS.

Delivery is in order of publication and never inside ``publish``: ``deliver`` runs the queued
messages' callbacks, and the messages they publish, until the queue is empty. The one who
waits (the plant's tick exchange) calls it, so no callback runs inside another.
"""
from __future__ import annotations

from collections import defaultdict, deque


class LocalBus:
    """Topic -> the callbacks of the nodes of this process that take it, and a queue."""

    def __init__(self):
        self._callbacks = defaultdict(list)
        self._queue = deque()

    def subscribe(self, topic: str, callback) -> None:
        """Call ``callback(data)`` with every message published on ``topic`` in this process."""
        self._callbacks[topic].append(callback)

    def takes(self, topic: str) -> bool:
        """Whether a node of this process takes ``topic``."""
        return topic in self._callbacks

    def publish(self, topic: str, data: bytes) -> None:
        """Queue a message for the nodes of this process that take ``topic``."""
        if topic in self._callbacks:
            self._queue.append((topic, data))

    def deliver(self) -> int:
        """Run the callbacks of every queued message, in order; the number delivered."""
        delivered = 0
        queue, callbacks = self._queue, self._callbacks
        while queue:
            topic, data = queue.popleft()
            for callback in callbacks[topic]:
                callback(data)
            delivered += 1
        return delivered
