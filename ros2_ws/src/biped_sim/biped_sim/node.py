"""
The plant node: owns time, advances the hybrid plant in lock-step with its peers.

Each control tick k it publishes its sensors stamped t_k (and /clock), waits for the
controller's torques and the leader's wrench stamped t_k (``biped_lockstep.exchange``),
holds them over [t_k, t_k+1) and advances. Every message it publishes or accepts is
recorded to MCAP (rosbag2 layout) when ``output`` is set, by a writer process beside it
(``biped_record.writer_process``). With ``realtime`` it paces the
ticks to the wall clock and counts the ticks that end late.
"""
from __future__ import annotations

import signal
import sys
import time

from biped_description.joints import NJ
from biped_description.kinematics import theta, theta_rate
from biped_description.model import load_biped
from biped_description.obstacles import read_obstacles
from biped_description.params import load_params
from biped_description.tf_tree import TransformTree
from biped_description.urdf import generate_urdf
from biped_lockstep.bus import LocalBus
from biped_lockstep.declaration import declare
from biped_lockstep.exchange import Flooded, PeerSilent, TickExchange
from biped_lockstep.lifecycle import LifecycleFile, RUNNING
from biped_lockstep.live_view import open_live_view
from biped_lockstep.memory import settle_memory
from biped_lockstep.network import restrict_shared_memory
from biped_lockstep.pacing import Pacer
from biped_lockstep.protocol import EXTERNAL_PEERS, PEERS
from biped_lockstep.scene_broadcaster import SceneBroadcaster
from biped_lockstep.trust import Trust
from biped_record import messages, topics
from biped_record.exit_codes import ExitCode
from biped_record.refusals import refused_text
from biped_record.writer import RecordWriteError
from biped_record.writer_process import RecordWriterProcess
from biped_sim.core.edge import EdgeWatch
from biped_sim.core.integrator import HybridPlant
from biped_sim.core.sensors import Measurement
from biped_sim.live_commands import LiveCommands
from biped_sim.log_lines import behind_text, lag_text, progress_text, timing_texts
from biped_sim.parameters import PLANT_PARAMETERS
from biped_sim.replies import read_inputs
from biped_sim.start_state import load_start
from biped_sim.stop_request import StopRequest
import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node


class RunEnded(Exception):
    """The run ends before its duration: exit code, status state, failure, message."""

    def __init__(self, code: ExitCode, state: str, failure: str, text: str):
        super().__init__(text)
        self.code, self.state, self.failure = code, state, failure


class PlantNode(Node):
    """
    The biped plant: publishes sensors, applies torques and the hand force.

    ``kwargs`` go to ``rclpy.node.Node`` (e.g. ``parameter_overrides``).
    """

    def __init__(self, stop=None, bus: LocalBus | None = None, opening_record=None,
                 **kwargs):
        """
        Declare the parameters, load the robot, open the record, set up the exchange.

        stop: called between ticks and between waits; raises to end the run (Ctrl-C). bus: the
        peers run in this process and exchange the tick's messages through it
        (``biped_lockstep.bus``). opening_record: called just before the record is opened.
        """
        super().__init__("biped_sim", **kwargs)
        restrict_shared_memory()
        self.check_stop = stop or (lambda: None)
        p = declare(self, PLANT_PARAMETERS)
        self.period, self.duration = p.control_period, p.duration
        self.reply_timeout, self.max_retries = p.reply_timeout, p.max_retries
        self.handshake_timeout, self.max_hand_force = p.handshake_timeout, p.max_hand_force
        self.realtime, self.command_topic = p.realtime, p.command_topic
        robot, start, output, scenario = p.robot, p.start_state, p.output, p.scenario_file
        self.period_ns = round(self.period * 1e9)
        self.tf_every = max(1, round(p.tf_period / self.period))
        self.biped = load_biped(robot or None)
        urdf = generate_urdf(load_params(robot or None))
        tree = TransformTree(urdf)
        obstacles = read_obstacles(scenario) if scenario else ()
        self.state = load_start(start)
        self.plant = HybridPlant(self.biped, dt=self.period)
        self.measure = Measurement(self.biped)
        embed = {"gait": start, **({"scenario": scenario} if scenario else {})}
        # What can fail comes before the record is opened, so that no record is left open.
        self.trust = Trust.from_environment(self._refusing)
        self.view = (open_live_view(self, p.viz_port, self.tf_every * self.period_ns,
                                    self.command_topic) if p.viz_port >= 0 and output else None)
        self.lifecycle = LifecycleFile(p.lifecycle_file)
        if opening_record is not None:
            opening_record()
        self.recorder = RecordWriterProcess(output, embed) if output else None
        if self.view is not None:
            self.recorder.mirror = self.view.log
        if not self.trust.enabled:
            self.get_logger().warning("no run key (BIPED_RUN_KEY): hearing every process on "
                                      "this ROS domain")
        self.events = EventsExecutor()
        self.events.add_node(self)
        self.tick_exchange = TickExchange(
            self, self.events, self.recorder, self.reply_timeout, self.max_retries,
            stop=self.check_stop, trust=self.trust, bus=bus,
            peers=EXTERNAL_PEERS if p.leader == "external" else PEERS)
        self.scene = SceneBroadcaster(self.tick_exchange.publish, tree, urdf, obstacles)
        self.pacer = Pacer(self.period, self.realtime)
        self.edge = EdgeWatch(self.biped.params.limits.foot_roll_torque)
        #: A live leader's commands (None: the leader follows its path).
        self.commands = LiveCommands(p.command_hold) if self.command_topic else None
        if self.commands is not None:
            from geometry_msgs.msg import Twist
            self.create_subscription(Twist, self.command_topic, self.commands.hear, 10,
                                     raw=True)
        self.current_ns = 0
        self.compute_time = 0.0

    # -- status ----------------------------------------------------------------------------
    def _refusing(self, topic: str, why: str) -> None:
        self.get_logger().warning(f"refusing messages on {topic} {why}")

    def _take_command(self) -> None:
        """Record the latest command heard since the last tick."""
        data = self.commands.take(self.current_ns) if self.commands is not None else None
        if data is not None and self.recorder is not None:
            self.recorder.write_serialized(topics.CMD_VEL, data, self.current_ns)

    def input_stale(self) -> bool | None:
        """Return whether a live leader's commands have stopped (None: no live leader)."""
        return None if self.commands is None else self.commands.stale(self.current_ns)

    def status(self, ns: int, state: str, failure: str = "", text: str = "") -> None:
        values = {"state": state, "phase": f"{self.state.stance}_stance",
                  "steps": self.state.steps, "sim_time": f"{self.state.t:.6f}",
                  "failure": failure}
        stale = self.input_stale()
        if stale is not None:
            values.update(leader_input="stale" if stale else "live",
                          commands_heard=self.commands.heard,
                          commands_recorded=self.commands.recorded)
            if stale and state == "running" and not text:
                text = "leader input stale"
        if self.trust.refused:
            values["refused"] = self.trust.refused_text()
        for peer, refused in sorted(self.tick_exchange.peer_refused.items()):
            if refused:
                values[f"refused_by_{peer}"] = refused_text(refused)
        edge = self.edge.last
        if edge is not None:
            values.update(last_step_ankle_roll=f"{edge.ankle_roll:.3f}",
                          last_step_min_theta_rate=f"{edge.theta_rate:.3f}")
            if edge.near and state == "running" and not text:
                text = edge.warning()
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

    def _enter(self, state: str) -> None:
        """Tell the runner the plant's new state (``biped_lockstep.lifecycle``)."""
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

    # -- one tick --------------------------------------------------------------------------
    def _inputs(self, k: int, ns: int, replies: dict):
        """(torques [N m], hand force [N]) from the replies; RunEnded if unusable."""
        torques, hand_force, problem = read_inputs(replies, self.max_hand_force)
        if problem is not None:
            raise RunEnded(ExitCode.BAD_INPUT, "aborted", "bad_input",
                           f"bad reply at tick {k} (t = {ns * 1e-9:.3f} s) from {problem}")
        return torques, hand_force

    def _footstep(self, event, ns: int) -> None:
        # Stamped with the next tick: the impact happened inside this one.
        self.tick_exchange.publish(topics.FOOTSTEP, messages.pose_message(
            ns, event.result.p_stance, float(event.result.q[0])), ns)
        # The impulse at the exact instant, where it acts: the new stance sole.
        sole = "r_sole_contact" if event.stance_before == "left" else "l_sole_contact"
        self.scene.footstep(ns, round(event.time * 1e9), event.result.p_stance,
                            event.result.impulse, sole)

    def run(self) -> ExitCode:
        """Run the handshake, then the ticks; return how the run ended."""
        ground = self.plant.ground_reaction(self.state, np.zeros(NJ), np.zeros(3))
        sensors = self.measure(self.state, ground)
        silent = self.tick_exchange.handshake(
            messages.sensor_messages(sensors, topics.PROBE_NS), self.handshake_timeout)
        if silent:
            text = f"no handshake from {', '.join(silent)}"
            self.get_logger().error(f"handshake failed: {text}")
            self.status(0, "aborted", "peer_silent", text)
            return ExitCode.PEER_SILENT
        self.get_logger().info("handshake done: controller and leader answer")
        self._enter(RUNNING)
        self.scene.static()
        settle_memory()
        ticks = round(self.duration / self.period)
        last_status_steps, was_stale, was_behind = -1, None, False
        wall_start = time.perf_counter()
        self.pacer.start()
        try:
            for k in range(ticks):
                ns = self.current_ns = topics.tick_ns(k, self.period_ns)
                self.check_stop()
                self.pacer.wait(k)
                self._take_command()
                started = time.perf_counter()
                sensors = self.measure(self.state, ground)
                self.compute_time += time.perf_counter() - started
                stale = self.input_stale()
                if self.state.steps != last_status_steps or k % 100 == 0 or stale != was_stale:
                    self.status(ns, "running")
                    last_status_steps, was_stale = self.state.steps, stale
                try:
                    replies = self.tick_exchange.exchange(ns,
                                                          messages.sensor_messages(sensors, ns))
                except Flooded as flood:
                    raise RunEnded(ExitCode.PEER_SILENT, "aborted", "flooded",
                                   str(flood)) from None
                except PeerSilent as silence:
                    raise RunEnded(ExitCode.PEER_SILENT, "aborted", "peer_silent",
                                   str(silence)) from None
                torques, hand_force = self._inputs(k, ns, replies)
                if ns == self.scene.step_end_ns:
                    self.scene.step_boundary(ns, sensors.base_position,
                                             replies.get(topics.INTENDED_POSE))
                if k % self.tf_every == 0:
                    q, dq = self.state.q, self.state.dq
                    self.scene.tick(ns, sensors, (theta(q), q[0], theta_rate(dq), dq[0]),
                                    hand_force, replies.get(topics.INTENDED_POSE))
                started = time.perf_counter()
                self.edge.tick(torques, self.state.dq)
                result = self.plant.advance(self.state, torques, hand_force)
                self.compute_time += time.perf_counter() - started
                for event in result.impacts:
                    self._footstep(event, ns + self.period_ns)
                    if self.edge.step_done().near:
                        self.get_logger().warning(
                            f"{self.edge.last.warning()} (t = {event.time:.2f} s)")
                self.state, ground = result.state, result.ground_reaction
                self.pacer.done(k)
                if self.pacer.is_behind != was_behind:
                    was_behind = self.pacer.is_behind
                    self._tell_lag(ns)
                if (k + 1) % round(1.0 / self.period) == 0:
                    self._progress(sensors, self.scene.last_step_speed, hand_force)
                if result.failure is not None:
                    self.current_ns = ns + self.period_ns
                    raise RunEnded(ExitCode.FAILED, "failed", result.failure.reason.value,
                                   str(result.failure))
        except RunEnded as end:
            self.get_logger().error(f"{end.state}: {end}")
            self.status(self.current_ns, end.state, end.failure, str(end))
            return end.code
        finally:
            self.tick_exchange.record_queued()
        self.current_ns = topics.tick_ns(ticks, self.period_ns)
        self.status(self.current_ns, "finished")
        self.get_logger().info(f"finished: {self.state.steps} steps in {self.duration} s")
        self._timing(ticks, time.perf_counter() - wall_start)
        return ExitCode.FINISHED

    def _tell_lag(self, ns: int) -> None:
        """Say at once that the run fell behind the wall clock, or caught up again."""
        # One call site per severity: rclpy refuses a call site whose severity changes.
        if self.pacer.is_behind:
            self.get_logger().warning(lag_text(self.pacer, ns))
        else:
            self.get_logger().info(lag_text(self.pacer, ns))
        self.status(ns, "running")

    def _progress(self, sensors, step_speed: float, hand_force) -> None:
        self.get_logger().info(progress_text(self.state, step_speed, hand_force,
                                             sensors.base_position,
                                             self.pacer if self.realtime else None))

    def _timing(self, ticks: int, wall: float) -> None:
        for line in timing_texts(ticks, wall, self.compute_time, self.tick_exchange.wait_time,
                                 self.pacer if self.realtime else None):
            self.get_logger().info(line)
        if self.tick_exchange.refused_by_node():
            self.get_logger().warning(f"refused messages not signed with this run's key: "
                                      f"{self.tick_exchange.refused_by_node_text()}")


def main(args=None, peers=()) -> ExitCode:
    """
    Run the plant node.

    ``peers``: node classes (the controller's and the leader's) to run in this same process
    on the plant's executor, a composition of the three.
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
        node = PlantNode(stop=stop.check, bus=bus, opening_record=stop.defer)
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


if __name__ == "__main__":
    sys.exit(main())
