"""
The plant node: owns time, advances the hybrid plant in lock-step with its peers.

Each control tick k it publishes its sensors stamped t_k (and /clock), waits for the
controller's torques and the leader's wrench stamped t_k, holds them over [t_k, t_k+1) and
advances (the ticks, the status, the pace and the record: ``biped_lockstep.time_owner``).
Every message it publishes or accepts is recorded to MCAP (rosbag2 layout) when ``output``
is set, by a writer process beside it (``biped_record.writer_process``).
"""
from __future__ import annotations

import sys
import time

from biped_description.joints import NJ
from biped_description.kinematics import theta, theta_rate
from biped_description.model import load_biped
from biped_description.obstacles import read_obstacles
from biped_description.params import load_params
from biped_description.tf_tree import TransformTree
from biped_description.urdf import generate_urdf
from biped_lockstep.declaration import declare
from biped_lockstep.scene_broadcaster import SceneBroadcaster
from biped_lockstep.time_owner import run_time_owner, RunEnded, TimeOwnerNode
from biped_record import messages, topics
from biped_record.exit_codes import ExitCode
from biped_sim.core.edge import EdgeWatch
from biped_sim.core.integrator import HybridPlant
from biped_sim.core.sensors import Measurement
from biped_sim.live_commands import LiveCommands
from biped_sim.log_lines import progress_text
from biped_sim.parameters import PLANT_PARAMETERS
from biped_sim.replies import read_inputs
from biped_sim.start_state import load_start
import numpy as np


class PlantNode(TimeOwnerNode):
    """The biped plant: publishes sensors, applies torques and the hand force."""

    def __init__(self, stop=None, bus=None, opening_record=None, **kwargs):
        """Declare the parameters, load the robot, open the record and the exchange."""
        super().__init__("biped_sim", **kwargs)
        p = declare(self, PLANT_PARAMETERS)
        self.max_hand_force = p.max_hand_force
        self.tf_every = max(1, round(p.tf_period / p.control_period))
        self.biped = load_biped(p.robot or None)
        urdf = generate_urdf(load_params(p.robot or None))
        obstacles = read_obstacles(p.scenario_file) if p.scenario_file else ()
        self.state = load_start(p.start_state)
        self.plant = HybridPlant(self.biped, dt=p.control_period)
        self.measure = Measurement(self.biped)
        self.ground = self.plant.ground_reaction(self.state, np.zeros(NJ), np.zeros(3))
        tree = TransformTree(urdf)
        # What can fail comes before the record is opened, so that no record is left open.
        self.open_exchange(p, {"gait": p.start_state,
                               **({"scenario": p.scenario_file} if p.scenario_file else {})},
                           self.tf_every * round(p.control_period * 1e9), stop, bus,
                           opening_record)
        self.scene = SceneBroadcaster(self.tick_exchange.publish, tree, urdf, obstacles)
        self.edge = EdgeWatch(self.biped.params.limits.foot_roll_torque)
        #: A live leader's commands (None: the leader follows its path).
        self.commands = LiveCommands(p.command_hold) if p.command_topic else None
        if self.commands is not None:
            from geometry_msgs.msg import Twist
            self.create_subscription(Twist, p.command_topic, self.commands.hear, 10, raw=True)
        self._last_status = (-1, None)

    # -- status ----------------------------------------------------------------------------
    def input_stale(self) -> bool | None:
        """Return whether a live leader's commands have stopped (None: no live leader)."""
        return None if self.commands is None else self.commands.stale(self.current_ns)

    def status_values(self, state: str, failure: str, text: str) -> tuple[dict, str]:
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
        return values, text

    def margin_values(self, values: dict, state: str, text: str) -> str:
        edge = self.edge.last
        if edge is not None:
            values.update(last_step_ankle_roll=f"{edge.ankle_roll:.3f}",
                          last_step_min_theta_rate=f"{edge.theta_rate:.3f}")
            if edge.near and state == "running" and not text:
                text = edge.warning()
        return text

    # -- the ticks -------------------------------------------------------------------------
    def probe(self) -> dict:
        return messages.sensor_messages(self.measure(self.state, self.ground), topics.PROBE_NS)

    def begin(self) -> None:
        self.scene.static()

    def sense(self, k: int, ns: int) -> dict:
        """Record the latest live command, measure, and tell the status when it changed."""
        data = self.commands.take(ns) if self.commands is not None else None
        if data is not None and self.recorder is not None:
            self.recorder.write_serialized(topics.CMD_VEL, data, ns)
        started = time.perf_counter()
        self.sensors = self.measure(self.state, self.ground)
        self.compute_time += time.perf_counter() - started
        now = (self.state.steps, self.input_stale())
        if now != self._last_status or k % 100 == 0:
            self.status(ns, "running")
            self._last_status = now
        return messages.sensor_messages(self.sensors, ns)

    def _inputs(self, k: int, ns: int, replies: dict):
        """(torques [N m], hand force [N]) from the replies; RunEnded if unusable."""
        torques, hand_force, problem = read_inputs(replies, self.max_hand_force)
        if problem is not None:
            raise RunEnded(ExitCode.BAD_INPUT, "aborted", "bad_input",
                           f"bad reply at tick {k} (t = {ns * 1e-9:.3f} s) from {problem}")
        return torques, hand_force

    def advance(self, k: int, ns: int, replies: dict) -> RunEnded | None:
        torques, self.hand_force = self._inputs(k, ns, replies)
        intended = replies.get(topics.INTENDED_POSE)
        if ns == self.scene.step_end_ns:
            self.scene.step_boundary(ns, self.sensors.base_position, intended)
        if k % self.tf_every == 0:
            q, dq = self.state.q, self.state.dq
            self.scene.tick(ns, self.sensors, (theta(q), q[0], theta_rate(dq), dq[0]),
                            self.hand_force, intended)
        started = time.perf_counter()
        self.edge.tick(torques, self.state.dq)
        result = self.plant.advance(self.state, torques, self.hand_force)
        self.compute_time += time.perf_counter() - started
        for event in result.impacts:
            self._footstep(event, ns + self.period_ns)
        self.state, self.ground = result.state, result.ground_reaction
        if result.failure is None:
            return None
        self.current_ns = ns + self.period_ns
        return RunEnded(ExitCode.FAILED, "failed", result.failure.reason.value,
                        str(result.failure))

    def _footstep(self, event, ns: int) -> None:
        # Stamped with the next tick: the impact happened inside this one.
        self.tick_exchange.publish(topics.FOOTSTEP, messages.pose_message(
            ns, event.result.p_stance, float(event.result.q[0])), ns)
        # The impulse at the exact instant, where it acts: the new stance sole.
        sole = "r_sole_contact" if event.stance_before == "left" else "l_sole_contact"
        self.scene.footstep(ns, round(event.time * 1e9), event.result.p_stance,
                            event.result.impulse, sole)
        if self.edge.step_done().near:
            self.get_logger().warning(f"{self.edge.last.warning()} (t = {event.time:.2f} s)")

    def progress(self) -> None:
        self.get_logger().info(progress_text(self.state, self.scene.last_step_speed,
                                             self.hand_force, self.sensors.base_position,
                                             self.pacer if self.realtime else None))

    def finished(self) -> None:
        self.get_logger().info(f"finished: {self.state.steps} steps in {self.duration} s")


def main(args=None, peers=()) -> ExitCode:
    """Run the plant node; ``peers``: node classes to compose into this process."""
    return run_time_owner(PlantNode, peers, args)


if __name__ == "__main__":
    sys.exit(main())
