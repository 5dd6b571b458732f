"""
The time owner's side of the lock-step protocol (the plant node uses it).

``handshake`` repeats the probe until every peer has answered on every output; then each
``exchange(ns, sensors)`` publishes one tick's sensors, waits for every reply of the tick,
re-requests them after ``reply_timeout`` and raises :class:`PeerSilent` after
``max_retries``, or :class:`Flooded` when a flood of unsigned messages on the plant's or a
peer's inputs (the peers report what they refuse on ``/biped/peer_status``) kept the replies
from coming for ``FLOOD_RETRIES`` re-requests more. Everything published and every reply
accepted is written to the recorder as the same bytes, while the peers compute (the sensors
right after they are published, the replies during the next tick's wait), so the record
holds every reply of every tick.
"""
from __future__ import annotations

from functools import partial
import time

from biped_lockstep.bus import LocalBus
from biped_lockstep.protocol import PEERS, silent_peers
from biped_lockstep.qos import LATCHED_QOS, QOS
from biped_lockstep.trust import Trust
from biped_record import topics
from biped_record.messages import stamp_of
from biped_record.refusals import read_refused, refused_text

#: Re-requests a tick may spend while unsigned messages arrive (a flood), on top of
#: ``max_retries``: 30 s at the default reply timeout.
FLOOD_RETRIES = 120
#: Refusals within one wait that make it a flood: a reader's history depth (qos.QOS).
FLOOD_MESSAGES = 50
#: With the peers in this process (a bus), the messages taken from each of its own DDS
#: subscriptions in a tick at most: a reader's history depth (qos.QOS).
TAKEN_PER_TICK = 50
#: With the peers in this process (a bus), the ticks between two spins of the executor for
#: its other work (services, timers): 10 ms at 1 kHz.
OTHERS_EVERY = 10


class PeerSilent(Exception):
    """Replies did not come; ``nodes`` names the peers to blame."""

    def __init__(self, nodes: list, text: str):
        super().__init__(text)
        self.nodes = nodes


class Flooded(PeerSilent):
    """Replies did not get through a flood of unsigned messages: no peer is to blame."""

    def __init__(self, text: str):
        super().__init__([], text)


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
        self.node_name = node.get_name()
        self.trust = trust or Trust(None)
        self.reply_timeout, self.max_retries, self.peers = reply_timeout, max_retries, peers
        self.stop = stop or (lambda: None)
        self._publishers = {topic: node.create_publisher(topics.message_class(topic), topic, QOS)
                            for topic in (*topics.SENSOR_TOPICS, topics.FOOTSTEP, topics.STATUS)}
        for topic in topics.SCENE_TOPICS:
            try:
                kind = topics.message_class(topic)
            except ImportError as error:
                # A virtualenv made before scripts/setup generated tf2_msgs: record only.
                node.get_logger().warning(
                    f"{topic} is recorded but not published: {error} (scripts/setup "
                    "generates tf2_msgs for a pip install; a ROS install has it)")
                continue
            self._publishers[topic] = node.create_publisher(
                kind, topic, LATCHED_QOS if topic in topics.LATCHED else QOS)
        self.awaited = tuple(topic for peer in peers for topic in peer.outputs)
        self._replies = {topic: {} for topic in self.awaited}
        for topic in self.awaited:
            if bus is not None:     # from this process: no tag to check
                bus.subscribe(topic, partial(self._take, topic))
            else:
                node.create_subscription(topics.message_class(topic), topic,
                                         partial(self._on, topic), QOS, raw=True)
        #: peer node -> {topic: messages it refused}, as it last reported.
        self.peer_refused = {}
        if bus is not None:
            bus.subscribe(topics.PEER_STATUS, self._take_peer_status)
        else:
            node.create_subscription(topics.message_class(topics.PEER_STATUS), topics.PEER_STATUS,
                                     self._on_peer_status, QOS, raw=True)
        self.current_ns = topics.PROBE_NS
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
        box = self._replies[topic]
        # Only the tick in flight is answered: a stale, future or repeated stamp (a flood on an
        # open topic) is dropped, so that a box never holds more than one reply.
        if ns == self.current_ns and ns not in box:
            box[ns] = data

    def _on_peer_status(self, data: bytes) -> None:
        payload = self.trust.accept(topics.PEER_STATUS, data)
        if payload is not None:
            self._take_peer_status(payload)

    def _take_peer_status(self, data: bytes) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.serialization import deserialize_message
        for status in deserialize_message(data, DiagnosticArray).status:
            values = {kv.key: kv.value for kv in status.values}
            self.peer_refused[status.name] = read_refused(values.get("refused", ""))

    def refused_total(self) -> int:
        """Every message refused so far, by the plant and (as last reported) by its peers."""
        return self.trust.refused_total + sum(sum(counts.values())
                                              for counts in self.peer_refused.values())

    def _missing(self, ns: int, wanted) -> list:
        return [topic for topic in wanted if ns not in self._replies[topic]]

    def _wait(self, ns: int, wanted, timeout: float) -> list:
        """
        Spin until every wanted topic has its reply stamped ``ns``; those still missing.

        It spins at least once, so that a wait the scheduler cut short still looks.
        """
        started = time.perf_counter()
        deadline = time.monotonic() + timeout
        spin_once = self.executor.spin_once
        looked = False
        try:
            while True:
                if self.bus is not None:
                    self.bus.deliver()
                missing = self._missing(ns, wanted)
                remaining = deadline - time.monotonic()
                if not missing:
                    if self.bus is not None:
                        self._serve_others()
                    return missing
                if remaining <= 0 and looked:
                    return missing
                self.stop()
                spin_once(timeout_sec=min(max(remaining, 0.0), 0.05))
                looked = True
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
                for _ in range(TAKEN_PER_TICK):         # a flood waits for the next tick
                    taken = subscription.handle.take_message(subscription.msg_type,
                                                             subscription.raw)
                    if taken is None:
                        break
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
        signed = {topic: self.trust.sign(topic, data) for topic, data in probe.items()}
        deadline = time.monotonic() + timeout
        try:
            while time.monotonic() < deadline:
                for topic, data in signed.items():
                    self._send(topic, probe[topic], data)
                if not self._wait(topics.PROBE_NS, self.awaited, 0.05):
                    return []
            return silent_peers(self._wait(topics.PROBE_NS, self.awaited, 0.0), self.peers)
        finally:
            self.wait_time = 0.0            # the ticks' waiting, not the handshake's

    def exchange(self, ns: int, sensors: dict) -> dict:
        """
        Publish (and record) one tick's sensors; return the awaited replies (topic -> bytes).

        Raises PeerSilent when they do not come after ``max_retries`` re-requests.
        """
        self.current_ns = ns
        for box in self._replies.values():
            box.clear()
        signed = {topic: self.trust.sign(topic, data) for topic, data in sensors.items()}
        for topic, data in signed.items():
            self._send(topic, sensors[topic], data)
        self._unrecorded.extend((topic, data, ns) for topic, data in sensors.items())
        self.record_queued()
        missing = self._wait(ns, self.awaited, self.reply_timeout)
        retries = flooded = 0
        while missing and retries < self.max_retries and flooded < FLOOD_RETRIES:
            refused = self.refused_total()
            for topic, data in signed.items():         # replies are idempotent
                self._send(topic, sensors[topic], data)
            missing = self._wait(ns, self.awaited, self.reply_timeout)
            # Under a flood of unsigned messages a message can be pushed out of a reader's
            # history before it is read, the plant's or a peer's: while the nodes refuse
            # FLOOD_MESSAGES in a wait, a re-request is not a sign of silence.
            if self.refused_total() - refused >= FLOOD_MESSAGES:
                flooded += 1
            else:
                retries += 1
        if missing:
            attempts = retries + flooded
            waited = f"{attempts} re-requests, {self.reply_timeout * (attempts + 1):.2f} s"
            if flooded >= FLOOD_RETRIES:
                raise Flooded(f"the replies for t = {ns * 1e-9:.3f} s did not get through a "
                              f"flood of unsigned messages after {waited} (refused: "
                              f"{self.refused_by_node_text()})")
            nodes = silent_peers(missing, self.peers)
            raise PeerSilent(nodes, (
                f"no reply from {', '.join(nodes)} for t = {ns * 1e-9:.3f} s after {waited}"
                + (f", {flooded} of them while the nodes refused unsigned messages "
                   f"({self.refused_by_node_text()})" if flooded else "")))
        replies = {topic: self._replies[topic].pop(ns) for topic in self.awaited}
        self._unrecorded.extend((topic, data, ns) for topic, data in replies.items())
        return replies

    def refused_by_node(self) -> dict:
        """Node -> {topic: messages refused}: the plant's own count and its peers' reports."""
        counts = {node: refused for node, refused in self.peer_refused.items() if refused}
        if self.trust.refused:
            counts[self.node_name] = dict(self.trust.refused)
        return counts

    def refused_by_node_text(self) -> str:
        return "; ".join(f"{node}: {refused_text(refused)}"
                         for node, refused in sorted(self.refused_by_node().items()))
