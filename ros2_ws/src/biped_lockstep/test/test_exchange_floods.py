"""
The time owner's exchange under a flood: who is blamed, and when a run may end.

The exchange runs against a stand-in node and executor (no DDS): each spin of the executor
plays what the peers and an outsider send, so that every case is exact and immediate.
"""
from biped_description.joints import NJ
from biped_lockstep import exchange
from biped_lockstep.exchange import Flooded, PeerSilent, TickExchange
from biped_lockstep.trust import Trust
from biped_record import messages
from biped_record import topics
import numpy as np
import pytest

TICK = 5_000_000


class Publisher:
    """Counts what is published, by topic."""

    def __init__(self, sent, topic):
        self.sent, self.topic = sent, topic

    def publish(self, data):
        self.sent.append(self.topic)


class StandInNode:
    """What TickExchange asks of a node: publishers, raw subscriptions, a name."""

    def __init__(self):
        self.sent, self.callbacks = [], {}

    def get_name(self):
        return "biped_sim"

    def create_publisher(self, kind, topic, qos):
        return Publisher(self.sent, topic)

    def create_subscription(self, kind, topic, callback, qos, raw=False):
        self.callbacks[topic] = callback


class Peers:
    """
    The peers as an executor: they answer only after ``silent_requests`` re-requests.

    refusing: how many more unsigned messages the controller reports refused after each
    request of the plant.
    """

    def __init__(self, node, silent_requests, refusing=0):
        self.node, self.silent_requests, self.refusing = node, silent_requests, refusing
        self.heard, self.refused = 0, 0

    def spin_once(self, timeout_sec=None):
        requests = self.node.sent.count(topics.HAND_ODOM)
        if requests == self.heard:
            return
        self.heard = requests
        take = self.node.callbacks
        if self.refusing:
            self.refused += self.refusing
            take[topics.PEER_STATUS](messages.status_message(
                0, {"refused": f"/joint_states {self.refused}"}, False, "refusing",
                name="biped_controller"))
        if requests > self.silent_requests + 1:
            take[topics.LEADER_WRENCH](messages.wrench_message(TICK, np.zeros(3)))
            take[topics.INTENDED_POSE](messages.pose_message(TICK, np.zeros(3), 0.0))
            take[topics.JOINT_COMMANDS](messages.command_message(TICK, np.zeros(NJ)))


def exchange_with(silent_requests, refusing=0):
    node = StandInNode()
    link = TickExchange(node, None, reply_timeout=1e-4, max_retries=8, trust=Trust(None))
    link.executor = Peers(node, silent_requests, refusing)
    return link


def sensors():
    return {topic: b"\0" * 8 for topic in topics.SENSOR_TOPICS}


def test_replies_that_do_not_come_blame_the_first_silent_peer_after_the_retries():
    link = exchange_with(silent_requests=10**9)
    with pytest.raises(PeerSilent) as silence:
        link.exchange(TICK, sensors())
    assert not isinstance(silence.value, Flooded)
    assert silence.value.nodes == ["leader"]
    assert "after 8 re-requests" in str(silence.value)


def test_a_flood_a_peer_reports_keeps_re_requesting_and_a_late_reply_is_taken():
    # Far more re-requests than max_retries, all while the controller refuses a flood.
    link = exchange_with(silent_requests=60, refusing=exchange.FLOOD_MESSAGES)
    replies = link.exchange(TICK, sensors())
    assert set(replies) == set(link.awaited)
    assert link.refused_by_node() == {"biped_controller": {"/joint_states": link.executor.refused}}


def test_a_flood_that_never_stops_ends_the_run_as_flooded_and_blames_no_peer():
    link = exchange_with(silent_requests=10**9, refusing=exchange.FLOOD_MESSAGES)
    with pytest.raises(Flooded) as flood:
        link.exchange(TICK, sensors())
    assert flood.value.nodes == []
    assert "biped_controller: /joint_states" in str(flood.value)
    assert f"after {exchange.FLOOD_RETRIES} re-requests" in str(flood.value)


def test_a_trickle_of_refusals_is_no_flood():
    link = exchange_with(silent_requests=10**9, refusing=1)
    with pytest.raises(PeerSilent) as silence:
        link.exchange(TICK, sensors())
    assert silence.value.nodes == ["leader"]


def test_a_reply_stamped_ahead_of_its_tick_is_not_taken_for_it():
    # Unsigned (an open topic's) wrenches for ticks to come, sent before those ticks: dropped,
    # so that the reply that answers the tick is the one used, and nothing piles up.
    link = exchange_with(silent_requests=0)
    for k in range(1000):
        link._take(topics.LEADER_WRENCH, messages.wrench_message(TICK + k * TICK, np.full(3, 9.0)))
    replies = link.exchange(TICK, sensors())
    assert np.all(messages.read_wrench(replies[topics.LEADER_WRENCH])[1] == 0.0)
