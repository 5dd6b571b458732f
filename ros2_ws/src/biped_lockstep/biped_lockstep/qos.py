"""
The QoS profiles of the project's publishers and subscriptions, each defined once.

Imports rclpy: a module that reads records must not import this one (``topics`` holds the
names and types, ROS-free). The record's own description of the latched topics' QoS, which
``ros2 bag play`` reads back, is ``biped_record.writer.RECORD_LATCHED_QOS``.
"""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: Every topic of a run: reliable, keep last 50, volatile. The protocol never has more than
#: one tick in flight; 50 is also the history a flood must overrun (``exchange``).
QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
#: The topics a late subscriber must still get (``topics.LATCHED``: /tf_static,
#: /robot_description): reliable, the last one kept, transient local, as
#: robot_state_publisher latches them.
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: ``biped play``: reliable and keep all, so that a replay loses nothing a subscriber
#: matched for.
REPLAY_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
#: ``biped play`` of the latched topics, as rosbag2 replays them with the QoS they were
#: offered with: a transient-local reader (tf2's /tf_static listener, RViz's robot model)
#: matches no volatile writer, and one that joins late still gets them.
REPLAY_LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                                reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)
