"""
Every topic of a run, its message type, the QoS, and the stamps of the lock-step protocol.

Stamps are sim time ``t_k = k * control_period`` in integer nanoseconds; the probe that
precedes tick 0 is stamped ``PROBE_NS`` (-1 s).
"""
from __future__ import annotations

CLOCK = "/clock"
JOINT_STATES = "/joint_states"
ODOM = "/odom"
HAND_ODOM = "/hand/odom"
LEFT_SOLE_WRENCH = "/l_sole/wrench"
RIGHT_SOLE_WRENCH = "/r_sole/wrench"
FOOTSTEP = "/footstep"
STATUS = "/biped/status"
JOINT_COMMANDS = "/joint_commands"
LEADER_WRENCH = "/leader/wrench"
INTENDED_POSE = "/leader/intended_pose"
#: A live leader's velocity commands, as the plant records them.
CMD_VEL = "/cmd_vel"
#: What a 3D view draws (``biped_lockstep.scene``).
TF = "/tf"
TF_STATIC = "/tf_static"
ROBOT_DESCRIPTION = "/robot_description"
MARKERS = "/markers"
#: The impulse [N s] of each impact, stamped with its exact time.
IMPACT_IMPULSE = "/impact_impulse"
#: Fig. 2 (d), (e): theta and q1 and their rates, with /tf (``biped_lockstep.scene``).
PHASE = "/biped/phase"

#: topic -> ROS type name (package/msg/Type), in recording order.
TYPES = {
    CLOCK: "rosgraph_msgs/msg/Clock",
    JOINT_STATES: "sensor_msgs/msg/JointState",
    ODOM: "nav_msgs/msg/Odometry",
    HAND_ODOM: "nav_msgs/msg/Odometry",
    LEFT_SOLE_WRENCH: "geometry_msgs/msg/WrenchStamped",
    RIGHT_SOLE_WRENCH: "geometry_msgs/msg/WrenchStamped",
    FOOTSTEP: "geometry_msgs/msg/PoseStamped",
    STATUS: "diagnostic_msgs/msg/DiagnosticArray",
    JOINT_COMMANDS: "sensor_msgs/msg/JointState",
    LEADER_WRENCH: "geometry_msgs/msg/WrenchStamped",
    INTENDED_POSE: "geometry_msgs/msg/PoseStamped",
    CMD_VEL: "geometry_msgs/msg/Twist",
    TF: "tf2_msgs/msg/TFMessage",
    TF_STATIC: "tf2_msgs/msg/TFMessage",
    ROBOT_DESCRIPTION: "std_msgs/msg/String",
    MARKERS: "visualization_msgs/msg/MarkerArray",
    IMPACT_IMPULSE: "geometry_msgs/msg/Vector3Stamped",
    PHASE: "sensor_msgs/msg/JointState",
}
#: Each peer's count of the messages it refused (``biped_lockstep.peer``), for the plant's
#: status and the summary: signed, not recorded (the plant's status carries the counts).
PEER_STATUS = "/biped/peer_status"
UNRECORDED_TYPES = {PEER_STATUS: "diagnostic_msgs/msg/DiagnosticArray"}
#: The plant's topics for 3D views, published live where their Python types import
#: (``tf2_msgs`` is not in the rclpy wheels) and always recorded.
SCENE_TOPICS = (TF, TF_STATIC, ROBOT_DESCRIPTION, MARKERS, IMPACT_IMPULSE, PHASE)
#: Topics a late subscriber must still get (transient local, like robot_state_publisher's).
LATCHED = (TF_STATIC, ROBOT_DESCRIPTION)

#: What the plant publishes every tick: the sensors and /clock.
SENSOR_TOPICS = (HAND_ODOM, JOINT_STATES, ODOM, LEFT_SOLE_WRENCH, RIGHT_SOLE_WRENCH, CLOCK)

PROBE_NS = -1_000_000_000
#: Plant states after which the run is over (``/biped/status`` key ``state``).
FINAL_STATES = frozenset({"finished", "failed", "aborted"})


def __getattr__(name: str):
    # QOS is made on first use, so that reading recordings needs no rclpy.
    if name == "QOS":
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        #: Reliable, keep last 50, volatile: the protocol never has more than one tick in
        #: flight.
        return QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
    if name == "LATCHED_QOS":
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        return QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
    raise AttributeError(name)


def message_class(topic: str):
    """Return the Python message class of a topic of the run."""
    package, _, name = (TYPES.get(topic) or UNRECORDED_TYPES[topic]).split("/")
    module = __import__(f"{package}.msg", fromlist=[name])
    return getattr(module, name)


def tick_ns(k: int, period_ns: int) -> int:
    """Return the stamp [ns] of tick k."""
    return k * period_ns


def stamp_ns(stamp) -> int:
    """Return a builtin_interfaces/Time as integer nanoseconds."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec
