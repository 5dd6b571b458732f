"""
The controller node: answers each tick's sensors with joint torques.

Once it holds every measurement stamped t_k (joint states, base odometry, both sole
wrenches and the wrist force, i.e. the leader's wrench), it rebuilds the stance-chart
state, evaluates the HZD + impedance law and publishes ``/joint_commands`` stamped t_k
(``biped_lockstep.protocol.CONTROLLER``). The probe is answered with zero torques.
"""
from __future__ import annotations

import sys

from biped_controller.core.law import Gains
from biped_controller.core.reconstruction import Reconstruction
from biped_controller.core.schedule import controller_for
from biped_controller.gait_file import default_gait_file, load_library
from biped_controller.parameters import CONTROLLER_PARAMETERS, GAIN_NAMES
from biped_description.joints import NJ
from biped_description.model import load_biped
from biped_lockstep import peer
from biped_lockstep.declaration import declare
from biped_lockstep.protocol import CONTROLLER
from biped_record import messages
from biped_record import topics
import numpy as np

COMPUTE_ERRORS = (ValueError, ArithmeticError, np.linalg.LinAlgError)


class ControllerNode(peer.ReplyingNode):

    def __init__(self, **kwargs):
        super().__init__(CONTROLLER, **kwargs)
        p = declare(self, CONTROLLER_PARAMETERS)
        self.biped = load_biped(p.robot or None)
        self.gaits = load_library(p.gait or default_gait_file())
        self.law = controller_for(self.biped, self.gaits,
                                  Gains(**{name: getattr(p, name) for name in GAIN_NAMES}))
        self.reconstruct = Reconstruction(self.biped)

    def _prepare_law(self, inputs: dict):
        side, q, dq = self.reconstruct(messages.robot_sensors(inputs))
        return self.law.prepare(side, q, dq)

    def prepare(self, ns: int, inputs: dict):
        """
        Compute the law's force-free part from the robot's sensors.

        Return it, or the error that kept it from being computed.
        """
        if ns == topics.PROBE_NS:
            return None
        try:
            return self.compute(self._prepare_law, inputs)
        except COMPUTE_ERRORS as err:
            return err

    def answer(self, ns: int, inputs: dict, prepared=None) -> dict:
        if ns == topics.PROBE_NS:
            return {topics.JOINT_COMMANDS: messages.command_message(ns, np.zeros(NJ))}
        try:
            if isinstance(prepared, Exception):
                raise prepared
            _, force = messages.read_wrench(inputs[topics.LEADER_WRENCH])
            torques = self.compute(self.law.finish, prepared, force).joint_torques
        except COMPUTE_ERRORS as err:
            # Answer anyway, with torques the plant refuses: the run ends as bad input
            # naming this node, not as a silent peer.
            self.get_logger().error(f"cannot compute torques for t = {ns * 1e-9:.3f} s: {err}")
            torques = np.full(NJ, np.nan)
        return {topics.JOINT_COMMANDS: messages.command_message(ns, torques)}


def main(args=None) -> int:
    return peer.run(ControllerNode, args)


if __name__ == "__main__":
    sys.exit(main())
