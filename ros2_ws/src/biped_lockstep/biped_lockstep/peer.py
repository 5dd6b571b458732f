"""
A base for the nodes that answer the plant's ticks (the controller and the leader).

A subclass declares its parameters, builds its core and implements ``answer(ns, inputs)``
(topic -> bytes in, topic -> bytes out), and ``prepare(ns, inputs)`` if its reply declares
``prepared_from``. The base subscribes to the inputs of its
:class:`~biped_lockstep.protocol.Reply` as raw CDR, gathers them by stamp, calls ``answer``
once per stamp, repeats the same reply to a re-request, ignores stale stamps, exits when
the plant reports the end of the run or has been silent for ``watchdog_timeout``, and
reports where its time went. It signs what it publishes and hears only what is signed
with the run's key (``biped_lockstep.trust``); what it refuses it reports to the plant on
``/biped/peer_status``, so that a flood on its inputs is known as one and not taken for
its silence.
"""
from __future__ import annotations

from functools import partial
import signal
import time

from biped_lockstep.bus import LocalBus
from biped_lockstep.declaration import declare
from biped_lockstep.memory import settle_memory
from biped_lockstep.network import restrict_shared_memory
from biped_lockstep.parameters import PEER_PARAMETERS
from biped_lockstep.protocol import Reply
from biped_lockstep.qos import QOS
from biped_lockstep.trust import Trust
from biped_record import topics
from biped_record.exit_codes import ExitCode
from biped_record.messages import stamp_of, status_message
from diagnostic_msgs.msg import DiagnosticArray
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.serialization import deserialize_message

#: Stamps whose inputs are gathered at once, at most.
MAX_PENDING = 8
#: The shortest time between two reports of a peer's refusals [s]: a few per reply timeout.
REPORT_PERIOD = 0.05


class ReplyingNode(Node):
    """
    One peer of the lock-step protocol.

    ``kwargs`` go to ``rclpy.node.Node`` (e.g. ``parameter_overrides`` in a test).
    """

    def __init__(self, reply: Reply, trust: Trust | None = None, bus: LocalBus | None = None,
                 **kwargs):
        """
        Make the node's publishers and subscriptions.

        trust: the run's key (default: from the environment); bus: the nodes of this process
        (``biped_lockstep.bus``), which then deliver its inputs and take its outputs instead of
        DDS (every other process still hears its outputs over DDS).
        """
        super().__init__(reply.node, **kwargs)
        restrict_shared_memory()
        self.bus = bus
        self.reply = reply
        self.trust = trust if trust is not None else Trust.from_environment(
            self.refusing)
        if not self.trust.enabled:
            self.get_logger().warning("no run key (BIPED_RUN_KEY): hearing every process "
                                      "on this ROS domain")
        self.watchdog_timeout = declare(self, PEER_PARAMETERS).watchdog_timeout
        self._outputs = {topic: self.create_publisher(topics.message_class(topic), topic, QOS)
                         for topic in (*reply.outputs, topics.PEER_STATUS)}
        for topic in reply.inputs:
            self._subscribe(topic, partial(self._on, topic))
        self._subscribe(topics.STATUS, self._on_status)
        self._pending, self._prepared = {}, {}
        self._answered_ns, self._answer = None, {}
        self.finished = False
        self._settled = False
        self.last_heard = None
        self.ticks, self.compute_time, self.busy_time = 0, 0.0, 0.0
        self._reported, self._reported_at = 0, -REPORT_PERIOD

    def refusing(self, topic: str, why: str) -> None:
        self.get_logger().warning(f"refusing messages on {topic} {why}")

    def answer(self, ns: int, inputs: dict, prepared=None) -> dict:
        """
        Return the reply (output topic -> bytes) to one tick's inputs (topic -> bytes).

        ``prepared`` is what ``prepare`` returned. For ``ns == topics.PROBE_NS`` the reply
        proves the path, computed from nothing.
        """
        raise NotImplementedError

    def prepare(self, ns: int, inputs: dict):
        """Work that needs only the reply's ``prepared_from`` inputs; passed to ``answer``."""
        return None

    def compute(self, function, *args):
        """Call a core function, counting its time as compute rather than overhead."""
        started = time.perf_counter()
        try:
            return function(*args)
        finally:
            self.compute_time += time.perf_counter() - started

    def _subscribe(self, topic: str, take) -> None:
        """Call ``take(payload)`` with each message on ``topic``: from the bus, or over DDS."""
        if self.bus is not None:
            self.bus.subscribe(topic, take)     # this process's own messages: no tag to check
        else:
            self.create_subscription(topics.message_class(topic), topic,
                                     partial(self._accept, topic, take), QOS, raw=True)

    def _accept(self, topic: str, take, data: bytes) -> None:
        payload = self.trust.accept(topic, data)
        if payload is not None:
            take(payload)

    def report_refusals(self, final: bool = False) -> None:
        """
        Tell the plant what this node refused, when it changed, at most every REPORT_PERIOD.

        ``final``: at the end of the run, whatever the time since the last report.
        """
        total = self.trust.refused_total
        now = time.monotonic()
        if total == self._reported or (not final and now - self._reported_at < REPORT_PERIOD):
            return
        self._reported, self._reported_at = total, now
        self._publish({topics.PEER_STATUS: status_message(
            max(self._answered_ns or 0, 0), {"refused": self.trust.refused_text()}, False,
            "refusing messages not signed with the run's key", name=self.reply.node)})

    def _publish(self, replies: dict) -> None:
        for topic, data in replies.items():
            self._outputs[topic].publish(self.trust.sign(topic, data))
            if self.bus is not None:
                self.bus.publish(topic, data)

    def _on(self, topic: str, data: bytes) -> None:
        started = time.perf_counter()
        ns = stamp_of(data)
        if ns >= 0:
            self.last_heard = time.monotonic()
        if ns == self._answered_ns:
            if topic == self.reply.trigger:          # a re-request: the same reply again
                self._publish(self._answer)
            return
        if self._answered_ns is not None and ns < self._answered_ns:
            return                                    # stale
        box = self._pending.get(ns)
        if box is None:
            # Honest inputs span a tick or two; more stamps are a flood on an open topic. The
            # earliest are kept: the tick in flight is always among them.
            if len(self._pending) >= MAX_PENDING:
                latest = max(self._pending)
                if ns > latest:
                    return
                del self._pending[latest]
                self._prepared.pop(latest, None)
            box = self._pending[ns] = {}
        if topic in box:
            return                                    # a re-request before the answer
        box[topic] = data
        early = self.reply.prepared_from
        if early and topic in early and all(name in box for name in early):
            self._prepared[ns] = self.prepare(ns, box)
        if len(box) < len(self.reply.inputs):
            if ns >= 0:
                self.busy_time += time.perf_counter() - started
            return
        del self._pending[ns]
        for old in [n for n in self._pending if n < ns]:
            del self._pending[old]
        prepared = self._prepared.pop(ns, None)
        self._prepared.clear()
        self._answered_ns, self._answer = ns, self.answer(ns, box, prepared)
        self._publish(self._answer)
        if ns >= 0:
            self.ticks += 1
            self.busy_time += time.perf_counter() - started
        elif not self._settled:
            # The handshake's probe answered, start-up is over: every shared-memory segment
            # the participant listens on exists now, some made after the node was, and later
            # collections leave start-up's objects out (a long pause in a tick otherwise;
            # composed, the plant does that).
            self._settled = True
            restrict_shared_memory()
            if self.bus is None:
                settle_memory()

    def _on_status(self, data: bytes) -> None:
        for status in deserialize_message(data, DiagnosticArray).status:
            if {kv.key: kv.value for kv in status.values}.get("state") in topics.FINAL_STATES:
                self.finished = True

    def timing(self) -> str:
        """
        Return a timing line: compute and message handling per tick [us].

        The rest of a tick is the executor, transport and waiting for the next tick.
        """
        n = max(self.ticks, 1)
        refused = self.trust.refused_text()
        return (f"timing: {self.ticks} ticks, compute {1e6 * self.compute_time / n:.0f} us "
                f"per tick, messages {1e6 * (self.busy_time - self.compute_time) / n:.0f} us "
                "per tick" + (f"; refused unsigned messages: {refused}" if refused else ""))

    def spin(self) -> ExitCode:
        """
        Answer ticks until the run ends, the plant falls silent or a signal arrives.

        Return ExitCode.FINISHED when the plant reports the end of the run, PEER_SILENT
        when it falls silent past the watchdog, INTERRUPTED when a signal arrives.
        """
        executor = EventsExecutor()
        executor.add_node(self)
        try:
            while rclpy.ok() and not self.finished:
                executor.spin_once(timeout_sec=0.1)
                self.report_refusals()
                if (self.last_heard is not None
                        and time.monotonic() - self.last_heard > self.watchdog_timeout):
                    self.get_logger().error(f"the plant has been silent for "
                                            f"{self.watchdog_timeout} s: exiting")
                    return ExitCode.PEER_SILENT
            self.report_refusals(final=True)
            if self.ticks:
                self.get_logger().info(self.timing())
            return ExitCode.FINISHED
        except (KeyboardInterrupt, ExternalShutdownException):
            return ExitCode.INTERRUPTED
        finally:
            executor.shutdown()


def _interrupt(*_):
    raise KeyboardInterrupt


def run(node_class, args=None) -> int:
    """
    Run a replying node as its ``main``: init, construct, spin, shut down.

    SIGTERM acts as Ctrl-C.
    """
    rclpy.init(args=args)
    signal.signal(signal.SIGTERM, _interrupt)
    node = None
    try:
        node = node_class()
        return node.spin()
    except KeyboardInterrupt:
        return ExitCode.INTERRUPTED
    finally:
        # The runner's stop signal may come while the node is already on its way out.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
