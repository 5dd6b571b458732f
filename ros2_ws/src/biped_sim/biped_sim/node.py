"""The plant node: owns time, advances the hybrid plant in lock-step with its peers.

Each control tick k it publishes its sensors stamped t_k (and /clock), waits for the
controller's torques and the leader's wrench stamped t_k, holds them over [t_k, t_k+1) and
advances. Before tick 0 it repeats a probe (stamp -1 s) until both peers answered it. A
missing reply is re-requested (the tick's messages are published again); after
``max_retries`` re-requests the run aborts naming the silent peer. Every message it
publishes or accepts is recorded to MCAP (rosbag2 layout) when ``output`` is set.
"""
from __future__ import annotations

import signal
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
import yaml
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from biped_description.joints import PHYSICAL_JOINTS
from biped_description.model import load_biped
from biped_sim.core.integrator import HybridPlant, PlantState
from biped_sim.core.sensors import measure

PROBE_NS = -1_000_000_000
#: Torques [N m] no motor of this robot could mean: refused as bad input, not as a limit.
ABSURD_TORQUE = 1e4
QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)


def stamp(ns: int) -> Time:
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def stamp_ns(message_stamp: Time) -> int:
    return message_stamp.sec * 1_000_000_000 + message_stamp.nanosec


def tick_ns(k: int, period_ns: int) -> int:
    return k * period_ns


def load_start(path: str) -> PlantState:
    """The ``start`` block (stance, q, dq) of a gait file or a start-state YAML."""
    data = yaml.safe_load(Path(path).read_text())
    start = data.get("start") if isinstance(data, dict) else None
    if not isinstance(start, dict):
        raise ValueError(f"{path}: no 'start' block with stance, q and dq")
    return PlantState(0.0, start["stance"], np.array(start["q"], float),
                      np.array(start["dq"], float))


class PlantNode(Node):
    """The biped plant: publishes sensors, applies torques and the hand force."""

    def __init__(self):
        super().__init__("biped_sim")
        declare = self.declare_parameter
        self.period = declare("control_period", 0.001, ParameterDescriptor(
            description="control period [s]", read_only=True,
            floating_point_range=[FloatingPointRange(from_value=1e-5, to_value=0.1)])).value
        self.duration = declare("duration", 10.0, ParameterDescriptor(
            description="sim time to run [s]", read_only=True,
            floating_point_range=[FloatingPointRange(from_value=1e-3, to_value=1e5)])).value
        robot = declare("robot", "", ParameterDescriptor(
            description="robot parameter YAML ('' = the shipped one)", read_only=True)).value
        start = declare("start_state", "", ParameterDescriptor(
            description="YAML with a 'start' block (a gait file); '' = the shipped gait",
            read_only=True)).value
        self.reply_timeout = declare("reply_timeout", 0.25, ParameterDescriptor(
            description="wait for a reply before re-requesting it [s]", read_only=True,
            floating_point_range=[FloatingPointRange(from_value=1e-3, to_value=60.0)])).value
        self.max_retries = declare("max_retries", 8, ParameterDescriptor(
            description="re-requests before the run aborts", read_only=True,
            integer_range=[IntegerRange(from_value=0, to_value=1000)])).value
        self.handshake_timeout = declare("handshake_timeout", 60.0, ParameterDescriptor(
            description="wait for both peers before tick 0 [s]", read_only=True,
            floating_point_range=[FloatingPointRange(from_value=0.1, to_value=3600.0)])).value
        self.max_hand_force = declare("max_hand_force", 1000.0, ParameterDescriptor(
            description="a hand force above this [N] is refused as bad input",
            read_only=True,
            floating_point_range=[FloatingPointRange(from_value=1.0, to_value=1e6)])).value
        output = declare("output", "", ParameterDescriptor(
            description="rosbag2 directory to record to ('' = no recording)",
            read_only=True)).value
        scenario = declare("scenario_file", "", ParameterDescriptor(
            description="scenario YAML to embed in the recording ('' = none)",
            read_only=True)).value
        if not (self.period > 0 and self.duration > 0):
            raise ValueError("control_period and duration must be positive")
        self.period_ns = round(self.period * 1e9)
        self.biped = load_biped(robot or None)
        if not start:
            from biped_controller.gait_file import default_gait_file
            start = str(default_gait_file())
        self.state = load_start(start)
        self.plant = HybridPlant(self.biped, dt=self.period)
        self.data = self.biped[self.state.stance].model.createData()

        pub = self.create_publisher
        self.pub = {
            "/clock": pub(Clock, "/clock", QOS),
            "/joint_states": pub(JointState, "/joint_states", QOS),
            "/odom": pub(Odometry, "/odom", QOS),
            "/hand/odom": pub(Odometry, "/hand/odom", QOS),
            "/l_sole/wrench": pub(WrenchStamped, "/l_sole/wrench", QOS),
            "/r_sole/wrench": pub(WrenchStamped, "/r_sole/wrench", QOS),
            "/footstep": pub(PoseStamped, "/footstep", QOS),
            "/biped/status": pub(DiagnosticArray, "/biped/status", QOS),
        }
        self.commands, self.wrenches, self.intended = {}, {}, {}
        self.current_ns = PROBE_NS
        self.create_subscription(JointState, "/joint_commands", self._on_command, QOS)
        self.create_subscription(WrenchStamped, "/leader/wrench", self._on_wrench, QOS)
        self.create_subscription(PoseStamped, "/leader/intended_pose", self._on_intended, QOS)
        from biped_sim.recorder import Recorder
        embed = {"gait": start, **({"scenario": scenario} if scenario else {})}
        self.recorder = Recorder(output, embed) if output else None

    # -- replies ---------------------------------------------------------------------------
    def _on_command(self, message: JointState):
        ns = stamp_ns(message.header.stamp)
        if ns >= self.current_ns and ns not in self.commands:  # stale and duplicate ignored
            self.commands[ns] = message

    def _on_wrench(self, message: WrenchStamped):
        ns = stamp_ns(message.header.stamp)
        if ns >= self.current_ns and ns not in self.wrenches:
            self.wrenches[ns] = message

    def _on_intended(self, message: PoseStamped):
        ns = stamp_ns(message.header.stamp)
        if ns >= self.current_ns and ns not in self.intended:
            self.intended[ns] = message

    # -- publishing ------------------------------------------------------------------------
    def _publish(self, topic: str, message, ns: int):
        # Serialize once: the same CDR bytes go on the wire and into the record.
        data = serialize_message(message)
        self.pub[topic].publish(data)
        if self.recorder is not None and ns >= 0:
            self.recorder.write_serialized(topic, data, ns)

    def sensor_messages(self, sensors, ns: int) -> dict:
        header_stamp = stamp(ns)
        joints = JointState()
        joints.header.stamp = header_stamp
        joints.name = list(PHYSICAL_JOINTS)
        joints.position = sensors.joint_positions.tolist()
        joints.velocity = sensors.joint_velocities.tolist()
        messages = {"/clock": Clock(clock=header_stamp), "/joint_states": joints}
        for topic, child, p, o, v, w in (
                ("/odom", "base_link", sensors.base_position, sensors.base_orientation,
                 sensors.base_linear_velocity, sensors.base_angular_velocity),
                ("/hand/odom", "hand", sensors.hand_position, sensors.hand_orientation,
                 sensors.hand_linear_velocity, sensors.hand_angular_velocity)):
            odom = Odometry()
            odom.header.stamp, odom.header.frame_id, odom.child_frame_id = header_stamp, \
                "odom", child
            pose = odom.pose.pose
            pose.position.x, pose.position.y, pose.position.z = (float(c) for c in p)
            pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = (
                float(c) for c in o)
            twist = odom.twist.twist
            twist.linear.x, twist.linear.y, twist.linear.z = (float(c) for c in v)
            twist.angular.x, twist.angular.y, twist.angular.z = (float(c) for c in w)
            messages[topic] = odom
        for topic, frame, force in (("/l_sole/wrench", "l_sole", sensors.left_sole_force),
                                    ("/r_sole/wrench", "r_sole", sensors.right_sole_force)):
            wrench = WrenchStamped()
            # Expressed in odom axes at the sole: the contact point.
            wrench.header.stamp, wrench.header.frame_id = header_stamp, "odom"
            wrench.wrench.force.x, wrench.wrench.force.y, wrench.wrench.force.z = (
                float(c) for c in force)
            messages[topic] = wrench
        return messages

    def status(self, ns: int, state: str, failure=None, message: str = ""):
        array = DiagnosticArray()
        array.header.stamp = stamp(max(ns, 0))
        entry = DiagnosticStatus(name="biped_sim", hardware_id="biped",
                                 level=DiagnosticStatus.ERROR if failure else DiagnosticStatus.OK,
                                 message=message or state)
        entry.values = [KeyValue(key="state", value=state),
                        KeyValue(key="phase", value=f"{self.state.stance}_stance"),
                        KeyValue(key="steps", value=str(self.state.steps)),
                        KeyValue(key="sim_time", value=f"{self.state.t:.6f}"),
                        KeyValue(key="failure", value=failure or "")]
        array.status = [entry]
        self._publish("/biped/status", array, max(ns, 0))

    def final_status(self, state: str, failure: str, message: str) -> None:
        """Tell the peers the run is over, where a status can still be sent."""
        try:
            if rclpy.ok():
                self.status(max(self.current_ns, 0), state, failure, message)
        except Exception:  # noqa: BLE001 - the context may already be shut down
            pass

    # -- the lock-step loop -------------------------------------------------------------------
    def _wait(self, executor, ns: int, timeout: float) -> list:
        """Spin until both replies to tick ``ns`` are in; the leader's reply is its wrench
        and (after the probe) its intended pose, which the record needs too."""
        deadline = time.monotonic() + timeout
        while True:
            leader_done = ns in self.wrenches and ns in self.intended
            # The controller answers only after the leader's wrench: if the leader is
            # silent, the controller's silence follows from it.
            if not leader_done:
                missing = ["leader"]
            else:
                missing = [] if ns in self.commands else ["biped_controller"]
            if not missing:
                return []
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return missing
            executor.spin_once(timeout_sec=min(remaining, 0.05))

    def handshake(self, executor, probe_messages) -> list:
        deadline = time.monotonic() + self.handshake_timeout
        while time.monotonic() < deadline:
            for topic, message in probe_messages.items():
                self.pub[topic].publish(message)
            if not self._wait(executor, PROBE_NS, 0.05):
                return []
        return self._wait(executor, PROBE_NS, 0.0)

    def run(self, executor) -> int:
        zero = np.zeros(3)
        ground = self.plant.ground_reaction(self.state, np.zeros(11), zero)
        sensors = measure(self.biped, self.data, self.state, ground)
        missing = self.handshake(executor, self.sensor_messages(sensors, PROBE_NS))
        if missing:
            self.get_logger().error(f"handshake failed: no answer from {', '.join(missing)}")
            self.status(0, "aborted", "peer_silent", f"no handshake from {', '.join(missing)}")
            return 3
        self.get_logger().info("handshake done: controller and leader answer")
        ticks = round(self.duration / self.period)
        last_status_steps = -1
        step_start, step_speed = (self.state.t, sensors.base_position[:2]), float("nan")
        self.compute_time, self.wall_start = 0.0, time.perf_counter()
        for k in range(ticks):
            ns = tick_ns(k, self.period_ns)
            self.current_ns = ns
            started = time.perf_counter()
            sensors = measure(self.biped, self.data, self.state, ground)
            messages = self.sensor_messages(sensors, ns)
            for topic, message in messages.items():
                self._publish(topic, message, ns)
            if self.state.steps != last_status_steps or k % 100 == 0:
                self.status(ns, "running")
                last_status_steps = self.state.steps
            self.compute_time += time.perf_counter() - started
            missing = self._wait(executor, ns, self.reply_timeout)
            retries = 0
            while missing and retries < self.max_retries:
                retries += 1
                for topic, message in messages.items():
                    self.pub[topic].publish(message)   # re-request: replies are idempotent
                missing = self._wait(executor, ns, self.reply_timeout)
            if missing:
                waited = self.reply_timeout * (retries + 1)
                text = (f"no reply from {', '.join(missing)} for tick {k} "
                        f"(t = {ns * 1e-9:.3f} s) after {retries} re-requests, {waited:.2f} s")
                self.get_logger().error(text)
                self.status(ns, "aborted", "peer_silent", text)
                return 3
            started = time.perf_counter()
            command, wrench = self.commands.pop(ns), self.wrenches.pop(ns)
            intended = self.intended.pop(ns)
            for box in (self.commands, self.wrenches, self.intended):
                for old in [n for n in box if n < ns]:
                    del box[old]
            if self.recorder is not None:
                self.recorder.write("/joint_commands", command, ns)
                self.recorder.write("/leader/wrench", wrench, ns)
                self.recorder.write("/leader/intended_pose", intended, ns)
            torques = np.array(command.effort, dtype=float)
            force = wrench.wrench.force
            hand_force = np.array([force.x, force.y, force.z])
            bad_torques = (list(command.name) != list(PHYSICAL_JOINTS) or torques.shape != (11,)
                           or not np.all(np.isfinite(torques))
                           or np.abs(torques).max() > ABSURD_TORQUE)
            bad_force = (not np.all(np.isfinite(hand_force))
                         or np.linalg.norm(hand_force) > self.max_hand_force)
            if bad_torques or bad_force:
                text = (f"bad reply at tick {k} (t = {ns * 1e-9:.3f} s) from "
                        f"{'biped_controller' if bad_torques else 'leader'}: "
                        + (f"torques {command.effort!r} for joints {list(command.name)}"
                           if bad_torques else f"hand force {hand_force.tolist()} N"))
                self.get_logger().error(text)
                self.status(ns, "aborted", "bad_input", text)
                return 4
            result = self.plant.advance(self.state, torques, hand_force)
            for event in result.impacts:
                pose = PoseStamped()
                pose.header.stamp, pose.header.frame_id = stamp(ns + self.period_ns), "odom"
                p = event.result.p_stance
                pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (
                    float(c) for c in p)
                heading = float(event.result.q[0])
                pose.pose.orientation.z, pose.pose.orientation.w = (np.sin(heading / 2),
                                                                    np.cos(heading / 2))
                self._publish("/footstep", pose, ns + self.period_ns)
                step_speed = (np.linalg.norm(sensors.base_position[:2] - step_start[1])
                              / max(event.time - step_start[0], 1e-9))
                step_start = (event.time, sensors.base_position[:2])
            self.state = result.state
            ground = result.ground_reaction
            self.compute_time += time.perf_counter() - started
            if (k + 1) % round(1.0 / self.period) == 0:
                hip = sensors.base_position
                self.get_logger().info(
                    f"t = {self.state.t:6.2f} s  steps = {self.state.steps:3d}  "
                    f"last step {step_speed:5.3f} m/s  "
                    f"F_hand = ({hand_force[0]:+5.2f}, {hand_force[1]:+5.2f}) N  "
                    f"hip = ({hip[0]:6.2f}, {hip[1]:+5.2f}) m")
            if result.failure is not None:
                self.get_logger().error(f"failure: {result.failure}")
                self.status(ns + self.period_ns, "failed", result.failure.reason.value,
                            str(result.failure))
                return 2
        self.status(tick_ns(ticks, self.period_ns), "finished")
        wall = time.perf_counter() - self.wall_start
        self.get_logger().info(f"finished: {self.state.steps} steps in {self.duration} s")
        self.get_logger().info(f"timing: {ticks} ticks, {1e6 * wall / ticks:.0f} us wall per "
                               f"tick, compute {1e6 * self.compute_time / ticks:.0f} us per "
                               "tick")
        return 0


def main(args=None) -> int:
    rclpy.init(args=args)
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    node = None
    code = 1
    executor = SingleThreadedExecutor()
    try:
        node = PlantNode()
        executor.add_node(node)
        code = node.run(executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 130
        if node is not None:
            node.get_logger().warning("interrupted")
            node.final_status("aborted", "interrupted", "interrupted by a signal")
    except Exception as err:  # noqa: BLE001 - any error must still end the run cleanly
        code = 5
        if node is None:
            raise
        node.get_logger().error(f"internal error: {err!r}")
        node.final_status("aborted", "internal_error", f"internal error: {err!r}")
    finally:
        # A second signal must not cut the recording's finalization short.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if node is not None and node.recorder is not None:
            node.recorder.close()
        executor.shutdown()
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
