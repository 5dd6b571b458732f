"""
The time owner's side of the lock-step protocol (the plant node uses it).

``handshake`` repeats the probe until every peer has answered on every output; then each
``exchange(ns, sensors)`` publishes one tick's sensors, waits for the awaited replies,
re-requests them after ``reply_timeout`` and raises :class:`PeerSilent` after
``max_retries``. Everything published and every reply accepted is written to the recorder
as the same bytes, while the peers compute (the sensors right after they are published,
the replies during the next tick's wait); the replies the plant does not wait for (the
intended pose) are recorded when they arrive, and ``drain`` collects the last of them and
writes what is still queued at the end of a run.
"""
from __future__ import annotations

from functools import partial
import time

from biped_lockstep import topics as t
from biped_lockstep.bus import LocalBus
from biped_lockstep.messages import stamp_of
from biped_lockstep.protocol import PEERS, silent_peers
from biped_lockstep.trust import Trust

#: Re-requests a tick may spend while unsigned messages arrive (a flood), on top of
#: ``max_retries``: 30 s at the default reply timeout.
FLOOD_RETRIES = 120
#: Refusals within one wait that make it a flood: a reader's history depth (topics.QOS).
FLOOD_MESSAGES = 50
#: With the peers in this process (a bus), the ticks between two spins of the executor for
#: its other work (services, timers): 10 ms at 1 kHz.
OTHERS_EVERY = 10


class PeerSilent(Exception):
    """Replies did not come; ``nodes`` names the peers to blame."""

    def __init__(self, nodes: list, text: str):
        super().__init__(text)
        self.nodes = nodes


class TickExchange:
    """
    Publishers of the sensors, ``/footstep`` and ``/biped/status``; raw subscriptions to the peers.

    The subscriptions take every peer's outputs. What it publishes is signed, and it hears only
    what is signed, with the run's key (``trust``; see ``biped_lockstep.trust``).
    """

    def __init__(self, node, executor, recorder=None, reply_timeout: float = 0.25,
                 max_retries: int = 8, peers=PEERS, stop=None, trust: Trust | None = None,
                 bus: LocalBus | None = None):
        """
        Make the publishers and subscriptions of a run on ``node``.

        stop: called between two spins of every wait, to end a run at a safe point (it raises).
        bus: the peers run in this process (``biped_lockstep.bus``): their replies come from it,
        and what the plant publishes goes to it as well as to DDS.
        """
        self.executor, self.recorder, self.bus = executor, recorder, bus
        self.trust = trust or Trust(None)
        self.reply_timeout, self.max_retries, self.peers = reply_timeout, max_retries, peers
        self.stop = stop or (lambda: None)
        self._publishers = {topic: node.create_publisher(t.message_class(topic), topic, t.QOS)
                            for topic in (*t.SENSOR_TOPICS, t.FOOTSTEP, t.STATUS)}
        for topic in t.SCENE_TOPICS:
            try:
                kind = t.message_class(topic)
            except ImportError as error:
                # A virtualenv made before scripts/setup generated tf2_msgs: record only.
                node.get_logger().warning(
                    f"{topic} is recorded but not published: {error} (scripts/setup "
                    "generates tf2_msgs for a pip install; a ROS install has it)")
                continue
            self._publishers[topic] = node.create_publisher(
                kind, topic, t.LATCHED_QOS if topic in t.LATCHED else t.QOS)
        self.awaited = tuple(topic for peer in peers for topic in peer.awaited)
        self.arriving = tuple(topic for peer in peers for topic in peer.outputs
                              if topic not in peer.awaited)
        self._replies = {topic: {} for topic in self.awaited}
        self._last_arrived = {topic: t.PROBE_NS - 1 for topic in self.arriving}
        self.arrived = dict.fromkeys(self.arriving, 0)
        #: topic -> the latest reply of a tick (ns >= 0) the plant does not wait for.
        self.latest = {}
        #: on_arrival(topic, data, ns): called with each of those replies as it comes.
        self.on_arrival = None
        for topic in (*self.awaited, *self.arriving):
            if bus is not None:     # from this process: no tag to check
                bus.subscribe(topic, partial(self._take, topic))
            else:
                node.create_subscription(t.message_class(topic), topic, partial(self._on, topic),
                                         t.ARRIVING_QOS if topic in self.arriving else t.QOS,
                                         raw=True)
        self.current_ns = t.PROBE_NS
        #: The last tick whose awaited replies all came.
        self.completed_ns = t.PROBE_NS
        self.wait_time = 0.0
        self._waits = 0
        self._subscriptions = None                      # served without the executor (a bus)
        self._unrecorded = []                           # (topic, bytes, ns)

    # -- replies ---------------------------------------------------------------------------
    def _on(self, topic: str, data: bytes) -> None:
        payload = self.trust.accept(topic, data)
        if payload is not None:
            self._take(topic, payload)

    def _take(self, topic: str, data: bytes) -> None:
        ns = stamp_of(data)
        if topic in self._last_arrived:
            # Delivery is in order per writer: a stamp not above the last is a repeat.
            if ns > self._last_arrived[topic]:
                self._last_arrived[topic] = ns
                if ns >= 0:
                    self.arrived[topic] += 1
                    self.latest[topic] = data
                    if self.recorder is not None:
                        self.recorder.write_serialized(topic, data, ns)
                    if self.on_arrival is not None:
                        self.on_arrival(topic, data, ns)
            return
        box = self._replies[topic]
        if ns >= self.current_ns and ns not in box:     # stale and duplicate ignored
            box[ns] = data

    def _missing(self, ns: int, topics) -> list:
        return [topic for topic in topics
                if (self._last_arrived[topic] < ns if topic in self._last_arrived
                    else ns not in self._replies[topic])]

    def _wait(self, ns: int, topics, timeout: float, stoppable: bool = True) -> list:
        """Spin until every topic has its reply stamped ``ns``; the topics still missing."""
        started = time.perf_counter()
        deadline = time.monotonic() + timeout
        spin_once = self.executor.spin_once
        try:
            while True:
                if self.bus is not None:
                    self.bus.deliver()
                missing = self._missing(ns, topics)
                remaining = deadline - time.monotonic()
                if not missing:
                    if self.bus is not None:
                        self._serve_others()
                    return missing
                if remaining <= 0:
                    return missing
                if stoppable:
                    self.stop()
                spin_once(timeout_sec=min(remaining, 0.05))
        finally:
            self.wait_time += time.perf_counter() - started

    def _serve_others(self) -> None:
        """
        Take what other processes sent (a person's commands) every tick; spin now and then.

        With the peers on the bus no reply waits on the executor, and one spin of it costs a
        tenth of a tick and runs one callback. So each tick takes every message waiting on the
        process's own DDS subscriptions and calls their callbacks, as an executor does, and
        the executor spins every ``OTHERS_EVERY`` ticks for the rest.
        """
        if self._subscriptions is None:          # the composed peers are added after us
            self._subscriptions = [subscription for node in self.executor.get_nodes()
                                   for subscription in node.subscriptions]
        for subscription in self._subscriptions:
            with subscription.handle:
                while (taken := subscription.handle.take_message(
                        subscription.msg_type, subscription.raw)) is not None:
                    subscription.callback(taken[0])
        self._waits += 1
        if self._waits % OTHERS_EVERY == 0:
            self.executor.spin_once(timeout_sec=0.0)

    # -- publishing ------------------------------------------------------------------------
    def publish(self, topic: str, data: bytes, ns: int) -> None:
        """
        Publish a message and, for a tick of the run (ns >= 0), record it.

        It is published where the topic's type imports.
        """
        if topic in self._publishers:
            self._send(topic, data, self.trust.sign(topic, data))
        if self.recorder is not None and ns >= 0:
            self.recorder.write_serialized(topic, data, ns)

    def _send(self, topic: str, payload: bytes, signed: bytes) -> None:
        self._publishers[topic].publish(signed)
        if self.bus is not None:
            self.bus.publish(topic, payload)

    def record_queued(self) -> None:
        """Write the replies accepted but not yet recorded."""
        if self.recorder is not None:
            for topic, data, ns in self._unrecorded:
                self.recorder.write_serialized(topic, data, ns)
        self._unrecorded.clear()

    def handshake(self, probe: dict, timeout: float) -> list:
        """
        Repeat the probe's sensors every 50 ms until every peer answered every output.

        Returns the silent peers ([] when done).
        """
        self._replies = {topic: {} for topic in self.awaited}
        everything = (*self.awaited, *self.arriving)
        signed = {topic: self.trust.sign(topic, data) for topic, data in probe.items()}
        deadline = time.monotonic() + timeout
        try:
            while time.monotonic() < deadline:
                for topic, data in signed.items():
                    self._send(topic, probe[topic], data)
                if not self._wait(t.PROBE_NS, everything, 0.05):
                    return []
            return silent_peers(self._wait(t.PROBE_NS, everything, 0.0), self.peers)
        finally:
            self.wait_time = 0.0            # the ticks' waiting, not the handshake's

    def exchange(self, ns: int, sensors: dict) -> dict:
        """
        Publish (and record) one tick's sensors; return the awaited replies (topic -> bytes).

        Raises PeerSilent when they do not come after ``max_retries`` re-requests.
        """
        self.current_ns = ns
        for box in self._replies.values():
            for old in [n for n in box if n < ns]:
                del box[old]
        signed = {topic: self.trust.sign(topic, data) for topic, data in sensors.items()}
        for topic, data in signed.items():
            self._send(topic, sensors[topic], data)
        self._unrecorded.extend((topic, data, ns) for topic, data in sensors.items())
        self.record_queued()
        missing = self._wait(ns, self.awaited, self.reply_timeout)
        retries = flooded = 0
        while missing and retries < self.max_retries:
            refused = sum(self.trust.refused.values())
            for topic, data in signed.items():         # replies are idempotent
                self._send(topic, sensors[topic], data)
            missing = self._wait(ns, self.awaited, self.reply_timeout)
            # Under a flood of unsigned messages a reply can be pushed out of a reader's
            # history (keep last FLOOD_MESSAGES): while the plant refuses that many in a
            # wait, a re-request is not a sign of silence, up to FLOOD_RETRIES of them.
            if (sum(self.trust.refused.values()) - refused >= FLOOD_MESSAGES
                    and flooded < FLOOD_RETRIES):
                flooded += 1
            else:
                retries += 1
        if missing:
            nodes = silent_peers(missing, self.peers)
            attempts = retries + flooded
            raise PeerSilent(nodes, (
                f"no reply from {', '.join(nodes)} for t = {ns * 1e-9:.3f} s after "
                f"{attempts} re-requests, {self.reply_timeout * (attempts + 1):.2f} s"
                + (f", {flooded} of them while refusing unsigned messages "
                   f"({self.trust.refused_text()})" if flooded else "")))
        replies = {topic: self._replies[topic].pop(ns) for topic in self.awaited}
        self._unrecorded.extend((topic, data, ns) for topic, data in replies.items())
        self.completed_ns = ns
        return replies

    def drain(self, timeout: float) -> list:
        """
        Wait up to ``timeout`` [s] for the unawaited replies of every completed tick.

        Returns the topics whose last replies never came (``arrived`` counts what did).
        """
        self.record_queued()
        if self.completed_ns < 0:
            return []
        return self._wait(self.completed_ns, self.arriving, timeout, stoppable=False)
