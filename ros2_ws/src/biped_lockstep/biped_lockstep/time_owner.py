"""
A base for the node that owns time (the plant): the handshake, the ticks, the status, the record.

A subclass loads its world, then calls :meth:`TimeOwnerNode.open_exchange`, and implements
``probe()`` (the messages of the handshake's probe), ``sense(k, ns)`` (what tick k
publishes), ``advance(k, ns, replies)`` (step the world on the replies; return a
:class:`RunEnded` to end the run after this tick), ``status_values(state, failure, text)``
and ``margin_values(values, state, text)`` (the status's first values, and what it tells
of its margins after the refusals) and ``progress()``; ``begin()`` and ``finished()`` if it
has something to do then. The base runs the handshake, paces the ticks (``--realtime``), exchanges
each tick's messages with the peers (``biped_lockstep.exchange``), publishes the status and
tells the runner its lifecycle, says when the run falls behind the wall clock, and reports
where the time went. :func:`run_time_owner` is the process around it: signals, the peers
composed into this process, and every way out finalizing the record.
"""
from __future__ import annotations

import signal
import time

from biped_lockstep.bus import LocalBus
from biped_lockstep.exchange import Flooded, PeerSilent, TickExchange
from biped_lockstep.lifecycle import LifecycleFile, RUNNING
from biped_lockstep.live_view import open_live_view
from biped_lockstep.memory import settle_memory
from biped_lockstep.network import restrict_shared_memory
from biped_lockstep.pacing import behind_text, lag_text, Pacer
from biped_lockstep.protocol import EXTERNAL_PEERS, PEERS
from biped_lockstep.stop_request import StopRequest
from biped_lockstep.trust import Trust
from biped_record import messages, topics
from biped_record.exit_codes import ExitCode
from biped_record.refusals import refused_text
from biped_record.writer import RecordWriteError
from biped_record.writer_process import RecordWriterProcess
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node


class RunEnded(Exception):
    """The run ends before its duration: exit code, status state, failure, message."""

    def __init__(self, code: ExitCode, state: str, failure: str, text: str):
        super().__init__(text)
        self.code, self.state, self.failure = code, state, failure


class TimeOwnerNode(Node):
    """The node whose ticks the peers answer; ``kwargs`` go to ``rclpy.node.Node``."""

    def __init__(self, name: str, **kwargs):
        super().__init__(name, **kwargs)
        # At once: the shared memory segments its participant just made are the user's alone.
        restrict_shared_memory()

    def open_exchange(self, p, embed: dict, view_every_ns: int, stop=None,
                      bus: LocalBus | None = None, opening_record=None) -> None:
        """
        Take the run's key, open the live view, the lifecycle file, the record, the exchange.

        p: the declared parameters (``biped_sim.parameters``); embed: name -> file, embedded
        in the record; view_every_ns: the live view's period [ns]. stop: called between
        ticks and between waits; raises to end the run (Ctrl-C). bus: the peers run in this
        process and exchange the tick's messages through it. opening_record: called just
        before the record is opened.
        """
        self.check_stop = stop or (lambda: None)
        self.period, self.duration, self.realtime = p.control_period, p.duration, p.realtime
        self.period_ns = round(self.period * 1e9)
        self.handshake_timeout = p.handshake_timeout
        # What can fail comes before the record is opened, so that no record is left open.
        self.trust = Trust.from_environment(self._refusing)
        self.view = (open_live_view(self, p.viz_port, view_every_ns,
                                    p.command_topic) if p.viz_port >= 0 and p.output else None)
        self.lifecycle = LifecycleFile(p.lifecycle_file)
        if opening_record is not None:
            opening_record()
        self.recorder = RecordWriterProcess(p.output, embed) if p.output else None
        if self.view is not None:
            self.recorder.mirror = self.view.log
        if not self.trust.enabled:
            self.get_logger().warning("no run key (BIPED_RUN_KEY): hearing every process on "
                                      "this ROS domain")
        self.events = EventsExecutor()
        self.events.add_node(self)
        self.tick_exchange = TickExchange(
            self, self.events, self.recorder, p.reply_timeout, p.max_retries,
            stop=self.check_stop, trust=self.trust, bus=bus,
            peers=EXTERNAL_PEERS if p.leader == "external" else PEERS)
        self.pacer = Pacer(self.period, self.realtime)
        self.current_ns = 0
        self.compute_time = 0.0

    def _refusing(self, topic: str, why: str) -> None:
        self.get_logger().warning(f"refusing messages on {topic} {why}")

    # -- status ----------------------------------------------------------------------------
    def status(self, ns: int, state: str, failure: str = "", text: str = "") -> None:
        """Publish the status: the subclass's values, then the refusals and the pace."""
        values, text = self.status_values(state, failure, text)
        if self.trust.refused:
            values["refused"] = self.trust.refused_text()
        for peer, refused in sorted(self.tick_exchange.peer_refused.items()):
            if refused:
                values[f"refused_by_{peer}"] = refused_text(refused)
        text = self.margin_values(values, state, text)
        if self.realtime:
            values.update(overruns=self.pacer.overruns,
                          worst_lateness=f"{self.pacer.worst_lateness:.6f}",
                          behind=f"{self.pacer.behind:.6f}")
            if state in topics.FINAL_STATES:
                values.update({key: f"{value:.6f}" for key, value in self.pacer.report().items()
                               if key.startswith("lateness_") or key == "drift"})
            if self.pacer.is_behind and state == "running" and not text:
                text = behind_text(self.pacer.behind)
        self.tick_exchange.publish(topics.STATUS, messages.status_message(
            max(ns, 0), values, bool(failure), text or state), max(ns, 0))
        if state in topics.FINAL_STATES:
            self._enter(state)

    def status_values(self, state: str, failure: str, text: str) -> tuple[dict, str]:
        """Return the status's first values and its text (the subclass's world)."""
        return {"state": state, "failure": failure}, text

    def margin_values(self, values: dict, state: str, text: str) -> str:
        """Add what the subclass tells of its margins to ``values``; return the text."""
        return text

    def _enter(self, state: str) -> None:
        """Tell the runner the run's new state (``biped_lockstep.lifecycle``)."""
        told = self.lifecycle.failure is not None
        if not self.lifecycle.enter(state) and not told:
            self.get_logger().warning(f"lifecycle: {self.lifecycle.failure}")

    def final_status(self, state: str, failure: str, text: str) -> None:
        """Tell the peers the run is over, where a status can still be sent."""
        try:
            if rclpy.ok():
                self.status(self.current_ns, state, failure, text)
        except Exception:  # noqa: BLE001 - the context may already be shut down
            pass

    # -- the ticks -------------------------------------------------------------------------
    def run(self) -> ExitCode:
        """Run the handshake, then the ticks; return how the run ended."""
        silent = self.tick_exchange.handshake(self.probe(), self.handshake_timeout)
        if silent:
            text = f"no handshake from {', '.join(silent)}"
            self.get_logger().error(f"handshake failed: {text}")
            self.status(0, "aborted", "peer_silent", text)
            return ExitCode.PEER_SILENT
        self.get_logger().info("handshake done: controller and leader answer")
        # Discovery is done: the segments the participant made after the node was are
        # narrowed too.
        restrict_shared_memory()
        self._enter(RUNNING)
        self.begin()
        settle_memory()
        ticks = round(self.duration / self.period)
        was_behind = False
        wall_start = time.perf_counter()
        self.pacer.start()
        try:
            for k in range(ticks):
                ns = self.current_ns = topics.tick_ns(k, self.period_ns)
                self.check_stop()
                self.pacer.wait(k)
                outputs = self.sense(k, ns)
                try:
                    replies = self.tick_exchange.exchange(ns, outputs)
                except Flooded as flood:
                    raise RunEnded(ExitCode.PEER_SILENT, "aborted", "flooded",
                                   str(flood)) from None
                except PeerSilent as silence:
                    raise RunEnded(ExitCode.PEER_SILENT, "aborted", "peer_silent",
                                   str(silence)) from None
                end = self.advance(k, ns, replies)
                self.pacer.done(k)
                if self.pacer.is_behind != was_behind:
                    was_behind = self.pacer.is_behind
                    self._tell_lag(ns)
                if (k + 1) % round(1.0 / self.period) == 0:
                    self.progress()
                if end is not None:
                    raise end
        except RunEnded as end:
            self.get_logger().error(f"{end.state}: {end}")
            self.status(self.current_ns, end.state, end.failure, str(end))
            return end.code
        finally:
            self.tick_exchange.record_queued()
        self.current_ns = topics.tick_ns(ticks, self.period_ns)
        self.status(self.current_ns, "finished")
        self.finished()
        self._timing(ticks, time.perf_counter() - wall_start)
        return ExitCode.FINISHED

    def begin(self) -> None:
        """Start the world once the peers answer, before the first tick (nothing here)."""

    def finished(self) -> None:
        """Say the run is over once it has its duration, after the final status (nothing here)."""

    def _tell_lag(self, ns: int) -> None:
        """Say at once that the run fell behind the wall clock, or caught up again."""
        # One call site per severity: rclpy refuses a call site whose severity changes.
        if self.pacer.is_behind:
            self.get_logger().warning(lag_text(self.pacer, ns))
        else:
            self.get_logger().info(lag_text(self.pacer, ns))
        self.status(ns, "running")

    def _timing(self, ticks: int, wall: float) -> None:
        for line in timing_texts(ticks, wall, self.compute_time, self.tick_exchange.wait_time,
                                 self.pacer if self.realtime else None):
            self.get_logger().info(line)
        if self.tick_exchange.refused_by_node():
            self.get_logger().warning(f"refused messages not signed with this run's key: "
                                      f"{self.tick_exchange.refused_by_node_text()}")


def timing_texts(ticks: int, wall: float, compute: float, waiting: float,
                 pacer=None) -> list:
    """
    Return the lines of where a run's time went, per tick [us]; with a ``pacer``, lateness.

    wall, compute, waiting: the whole run's [s].
    """
    us = 1e6 / ticks
    lines = [f"timing: {ticks} ticks, {wall * us:.0f} us wall per tick, compute "
             f"{compute * us:.0f} us per tick, messages "
             f"{(wall - compute - waiting) * us:.0f} us per tick, waiting "
             f"{waiting * us:.0f} us per tick"]
    if pacer is not None:
        report = pacer.report()
        lines.append(
            f"realtime: {pacer.overruns} overruns in {report['ticks']} ticks; lateness "
            + ", ".join(f"{key[9:].replace('999', '99.9')} {1e3 * report[key]:.3f} ms"
                        for key in ("lateness_p50", "lateness_p90", "lateness_p99",
                                    "lateness_p999"))
            + f", worst {1e3 * report['worst_lateness']:.3f} ms; drift at the end "
            f"{1e3 * report['drift']:.3f} ms")
    return lines


def run_time_owner(make_node, peers=(), args=None) -> ExitCode:
    """
    Run a time owner's process: ``make_node(stop, bus, opening_record)`` makes the node.

    ``peers``: node classes (the controller's and the leader's) to run in this same process
    on its executor, a composition of the three.
    """
    rclpy.init(args=args)
    stop = StopRequest()
    node = None
    code = ExitCode.STARTUP_FAILED
    composed = []
    try:
        signal.signal(signal.SIGINT, stop)
        signal.signal(signal.SIGTERM, stop)
        # Past the file size limit, a write fails (the record says so) instead of killing us.
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        # Composed, the nodes hand each other the tick's messages within the process.
        bus = LocalBus() if peers else None
        node = make_node(stop=stop.check, bus=bus, opening_record=stop.defer)
        for peer in peers:
            composed.append(peer(bus=bus))
            node.events.add_node(composed[-1])
        code = node.run()
    except RecordWriteError as err:
        # The recorder drops every message from now on: the final status still reaches
        # the peers, so that they exit; what was flushed before stays recoverable.
        code = ExitCode.RECORD_WRITE_FAILED
        if node is None:
            raise
        node.get_logger().error(f"aborted: {err}")
        node.final_status("aborted", "record_write_failed", str(err))
    except (KeyboardInterrupt, ExternalShutdownException):
        code = ExitCode.INTERRUPTED
        if node is not None:
            node.get_logger().warning("interrupted")
            node.final_status("aborted", "interrupted", "interrupted by a signal")
    except Exception as err:  # noqa: BLE001 - any error must still end the run cleanly
        code = ExitCode.INTERNAL_ERROR
        if node is None:
            raise
        node.get_logger().error(f"internal error: {err!r}")
        node.final_status("aborted", "internal_error", f"internal error: {err!r}")
    finally:
        # A second signal must not cut the recording's finalization short.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if node is not None:
            if (node.recorder is not None and not node.recorder.close()
                    and code == ExitCode.FINISHED):
                node.get_logger().error(f"the record was not finalized: "
                                        f"{node.recorder.failure}")
                code = ExitCode.RECORD_WRITE_FAILED
            if node.view is not None:
                node.view.close()
                if node.view.commands is not None:
                    node.get_logger().info(f"live view: {node.view.commands.summary()}")
            for peer in composed:
                if peer.ticks:
                    peer.get_logger().info(peer.timing())
            node.events.shutdown()
            for peer in composed:
                peer.destroy_node()
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return code
