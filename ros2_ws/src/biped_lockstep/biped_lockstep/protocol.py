"""
The reply protocol, declared as data: who answers what, and what the plant waits for.

At tick k the plant publishes ``topics.SENSOR_TOPICS`` stamped t_k. Each peer, once it
holds every one of its ``inputs`` stamped t_k, publishes its ``outputs`` stamped t_k; a
repeat of its ``trigger`` input for a tick it already answered (a re-request) gets the same
reply again. A peer with ``prepared_from`` inputs starts its work once those are in (the
controller evaluates everything of its law but the hand force's terms while the leader
computes the force), and finishes it when the rest arrive. The plant waits for every
output of the tick (a missing one is re-requested, so the record holds every tick) and holds
them over [t_k, t_k+1).
Peers are listed in the order the replies flow: a peer whose inputs include an earlier
peer's output waits for it, so when both are silent the earlier one is named.
"""
from __future__ import annotations

from dataclasses import dataclass

from biped_record import topics


@dataclass(frozen=True)
class Reply:
    """What one peer node answers each tick."""

    node: str
    inputs: tuple
    outputs: tuple
    prepared_from: tuple = ()

    @property
    def trigger(self) -> str:
        return self.inputs[0]


LEADER = Reply("leader", inputs=(topics.HAND_ODOM,),
               outputs=(topics.LEADER_WRENCH, topics.INTENDED_POSE))
CONTROLLER = Reply("biped_controller",
                   inputs=(topics.JOINT_STATES, topics.ODOM, topics.LEFT_SOLE_WRENCH,
                           topics.RIGHT_SOLE_WRENCH, topics.LEADER_WRENCH),
                   outputs=(topics.JOINT_COMMANDS,),
                   prepared_from=(topics.JOINT_STATES, topics.ODOM, topics.LEFT_SOLE_WRENCH,
                                  topics.RIGHT_SOLE_WRENCH))
PEERS = (LEADER, CONTROLLER)
#: A leader outside the project (a haptic device, a force-torque sensor): it owes the
#: wrench only (docs/interfaces.md, "An external leader").
EXTERNAL_LEADER = Reply("external leader", inputs=(topics.HAND_ODOM,),
                        outputs=(topics.LEADER_WRENCH,))
EXTERNAL_PEERS = (EXTERNAL_LEADER, CONTROLLER)


def silent_peers(missing_topics, peers=PEERS) -> list:
    """
    Return the peers to blame for replies that did not come.

    The first in the flow whose outputs are missing (the later ones may only be waiting for it).
    """
    missing = set(missing_topics)
    for peer in peers:
        if missing & set(peer.outputs):
            return [peer.node]
    return []
