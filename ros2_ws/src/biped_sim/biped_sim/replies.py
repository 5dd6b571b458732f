"""A tick's replies as the plant uses them: the torques and the hand force, or what is wrong."""
from __future__ import annotations

from biped_description.joints import NJ, PHYSICAL_JOINTS
from biped_record import messages, topics
import numpy as np

#: Torques [N m] no motor of this robot could mean: refused as bad input, not as a limit.
ABSURD_TORQUE = 1e4


def read_inputs(replies: dict, max_hand_force: float):
    """
    Return (torques [N m], hand force [N], problem) of a tick's replies (topic -> bytes).

    problem is None for inputs the plant can apply, else the node to blame and what it sent:
    wrong joint names, non-finite values, torques over ``ABSURD_TORQUE``, a hand force over
    ``max_hand_force`` [N].
    """
    _, names, torques = messages.read_command(replies[topics.JOINT_COMMANDS])
    _, hand_force = messages.read_wrench(replies[topics.LEADER_WRENCH])
    bad_torques = (tuple(names) != PHYSICAL_JOINTS or torques.shape != (NJ,)
                   or not np.all(np.isfinite(torques))
                   or np.abs(torques).max() > ABSURD_TORQUE)
    bad_force = (not np.all(np.isfinite(hand_force))
                 or np.linalg.norm(hand_force) > max_hand_force)
    problem = None
    # The controller's torques follow from the leader's force: a bad force is the leader's,
    # whatever the torques made of it.
    if bad_force:
        problem = f"leader: hand force {hand_force.tolist()} N"
    elif bad_torques:
        problem = f"biped_controller: torques {torques.tolist()} for joints {list(names)}"
    return torques, hand_force, problem
