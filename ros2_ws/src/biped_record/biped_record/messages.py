"""
The per-tick messages as serialized bytes, to and from the cores' types.

Every node publishes and subscribes raw CDR: the plant writes its sensors once, and the
same bytes go on the wire and into the record. Messages in the project's own layout are
read at fixed offsets (:mod:`biped_record.cdr`); any other valid message of the type is
read through the type's definition (``mcap_ros2``'s decoder, the one reading records), so
that reading a record needs no ROS installation.

Frames: the odometry is ``odom`` -> ``base_link`` and ``odom`` -> ``hand``, twists in the
child frame (nav_msgs/Odometry); poses are in ``odom``; wrenches are in ``odom`` axes,
stamped in the frame where they act (``l_sole_contact``, ``r_sole_contact``,
``hand_contact``: odom's axes at the soles and the hand).
"""
from __future__ import annotations

import functools
import math
import struct

from biped_description.joints import NJ, PHYSICAL_JOINTS
from biped_description.sensors import rotation, Sensors
from biped_record import cdr
from biped_record import topics
import numpy as np

CLOCK = cdr.clock_layout()
JOINT_STATES = cdr.joint_state_layout(PHYSICAL_JOINTS, position=True, velocity=True,
                                      effort=False)
JOINT_COMMANDS = cdr.joint_state_layout(PHYSICAL_JOINTS, position=False, velocity=False,
                                        effort=True)
BASE_ODOM = cdr.odometry_layout("odom", "base_link")
HAND_ODOM = cdr.odometry_layout("odom", "hand")
#: Each wrench is stamped in the frame at its point of action, with odom's axes
#: (``biped_description.tf_tree.CONTACT_FRAMES``), so that 3D views draw it where it acts.
WRENCH_FRAMES = {topics.LEFT_SOLE_WRENCH: "l_sole_contact",
                 topics.RIGHT_SOLE_WRENCH: "r_sole_contact",
                 topics.LEADER_WRENCH: "hand_contact"}
WRENCHES = {topic: cdr.wrench_layout(frame) for topic, frame in WRENCH_FRAMES.items()}
POSE = cdr.pose_layout("odom")

_STAMP = struct.Struct("<iI")
_ZERO3 = np.zeros(3)
_IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])


def stamp_of(data: bytes) -> int:
    """
    Return the stamp [ns] of a serialized message whose first field is a stamp or a header.

    Every per-tick message of the run has one.
    """
    sec, nanosec = _STAMP.unpack_from(data, 4)
    return sec * 1_000_000_000 + nanosec


class UnreadableMessage(RuntimeError):
    """
    Bytes that are no serialized message of their topic's type.

    A RuntimeError, as rclpy's deserializer raises, so that the nodes treat such bytes as
    they did when rclpy read them.
    """


def well_formed(topic: str, data: bytes) -> bool:
    """
    Return whether ``data`` is a message of ``topic``'s type that the nodes can read.

    For what is heard unsigned from outside the run (``biped_lockstep.trust``): a stamp
    where every per-tick message has one, and a payload its reader takes.
    """
    try:
        stamp_of(data)
        if topic == topics.LEADER_WRENCH:
            read_wrench(data)
        else:
            _deserialize(topic, data)
    except (struct.error, UnreadableMessage):
        return False
    return True


def _deserialize(topic: str, data: bytes):
    try:
        return _decoder(topics.TYPES[topic])(data)
    except Exception as err:  # noqa: BLE001 - whatever the decoder trips on, the bytes are bad
        raise UnreadableMessage(f"{topic}: not a {topics.TYPES[topic]}: {err}") from err


@functools.cache
def _decoder(type_name: str):
    from mcap.records import Schema
    from mcap_ros2.decoder import DecoderFactory

    definition, _ = _typestore().generate_msgdef(type_name, ros_version=2)
    schema = Schema(id=0, name=type_name, encoding="ros2msg", data=definition.encode())
    return DecoderFactory().decoder_for("cdr", schema)


def _vector(v) -> np.ndarray:
    return np.array([v.x, v.y, v.z])


def _quaternion(o) -> np.ndarray:
    return np.array([o.x, o.y, o.z, o.w])


# -- the plant's sensors -------------------------------------------------------------------------
def sensor_messages(sensors: Sensors, ns: int) -> dict:
    """
    Return topic -> bytes of the sensors the plant publishes each tick.

    The topics are ``topics.SENSOR_TOPICS``.
    """
    # In the order the peers need them: the leader's input first, /clock (no peer's) last.
    return {
        topics.HAND_ODOM: HAND_ODOM.encode(ns, sensors.hand_position, sensors.hand_orientation,
                                           sensors.hand_linear_velocity,
                                           sensors.hand_angular_velocity),
        topics.JOINT_STATES: JOINT_STATES.encode(ns, sensors.joint_positions,
                                                 sensors.joint_velocities),
        topics.ODOM: BASE_ODOM.encode(ns, sensors.base_position, sensors.base_orientation,
                                      sensors.base_linear_velocity,
                                      sensors.base_angular_velocity),
        topics.LEFT_SOLE_WRENCH: WRENCHES[topics.LEFT_SOLE_WRENCH].encode(
            ns, sensors.left_sole_force, _ZERO3),
        topics.RIGHT_SOLE_WRENCH: WRENCHES[topics.RIGHT_SOLE_WRENCH].encode(
            ns, sensors.right_sole_force, _ZERO3),
        topics.CLOCK: CLOCK.encode(ns),
    }


def read_joint_states(data: bytes):
    """(ns, names, positions, velocities) of a sensor_msgs/JointState."""
    decoded = JOINT_STATES.decode(data)
    if decoded is not None:
        ns, (position, velocity) = decoded
        return ns, PHYSICAL_JOINTS, position, velocity
    message = _deserialize(topics.JOINT_STATES, data)
    return (topics.stamp_ns(message.header.stamp), tuple(message.name),
            np.array(message.position, float), np.array(message.velocity, float))


def read_odometry(data: bytes, layout: cdr.FixedLayout = BASE_ODOM):
    """(ns, position, orientation xyzw, linear, angular velocity in the child frame)."""
    decoded = layout.decode(data)
    if decoded is not None:
        return (decoded[0], *decoded[1])
    message = _deserialize(topics.ODOM, data)
    pose, twist = message.pose.pose, message.twist.twist
    return (topics.stamp_ns(message.header.stamp), _vector(pose.position),
            _quaternion(pose.orientation), _vector(twist.linear), _vector(twist.angular))


def read_wrench(data: bytes):
    """(ns, force [N]) of a geometry_msgs/WrenchStamped."""
    for layout in WRENCHES.values():
        decoded = layout.decode(data)
        if decoded is not None:
            return decoded[0], decoded[1][0]
    message = _deserialize(topics.LEADER_WRENCH, data)
    return topics.stamp_ns(message.header.stamp), _vector(message.wrench.force)


def robot_sensors(inputs: dict) -> Sensors:
    """
    Return the robot's own sensors (encoders, base odometry, foot forces) from one tick's messages.

    The messages are topic -> bytes; the hand's entries are left at rest.
    """
    ns, names, positions, velocities = read_joint_states(inputs[topics.JOINT_STATES])
    if (tuple(names) != PHYSICAL_JOINTS or positions.shape != (NJ,)
            or velocities.shape != positions.shape):
        raise ValueError(f"{topics.JOINT_STATES}: expected positions and velocities of "
                         f"{PHYSICAL_JOINTS}, got {len(positions)} and {len(velocities)} "
                         f"for {list(names)}")
    _, position, orientation, linear, angular = read_odometry(inputs[topics.ODOM])
    return Sensors(
        t=ns * 1e-9, joint_positions=positions, joint_velocities=velocities,
        base_position=position, base_orientation=orientation,
        base_linear_velocity=linear, base_angular_velocity=angular,
        hand_position=_ZERO3, hand_orientation=_IDENTITY,
        hand_linear_velocity=_ZERO3, hand_angular_velocity=_ZERO3,
        left_sole_force=read_wrench(inputs[topics.LEFT_SOLE_WRENCH])[1],
        right_sole_force=read_wrench(inputs[topics.RIGHT_SOLE_WRENCH])[1])


def hand_motion(data: bytes):
    """(ns, position [m], linear velocity [m/s] in odom axes) from ``/hand/odom``."""
    ns, position, orientation, linear, _ = read_odometry(data, HAND_ODOM)
    return ns, position, rotation(orientation) @ linear


# -- the replies -----------------------------------------------------------------------------
def command_message(ns: int, joint_torques) -> bytes:
    """``/joint_commands``: effort [N m] of the physical joints."""
    return JOINT_COMMANDS.encode(ns, joint_torques)


def read_command(data: bytes):
    """(ns, names, effort [N m]) of a ``/joint_commands`` message."""
    decoded = JOINT_COMMANDS.decode(data)
    if decoded is not None:
        return decoded[0], PHYSICAL_JOINTS, decoded[1][0]
    message = _deserialize(topics.JOINT_COMMANDS, data)
    return (topics.stamp_ns(message.header.stamp), tuple(message.name),
            np.array(message.effort, float))


def wrench_message(ns: int, force, topic: str = topics.LEADER_WRENCH) -> bytes:
    """Encode a force [N] in odom axes, no moment, stamped in ``topic``'s contact frame."""
    return WRENCHES[topic].encode(ns, force, _ZERO3)


def read_pose(data: bytes):
    """(ns, position [m], orientation xyzw) of a geometry_msgs/PoseStamped."""
    decoded = POSE.decode(data)
    if decoded is not None:
        return (decoded[0], *decoded[1])
    message = _deserialize(topics.INTENDED_POSE, data)
    return (topics.stamp_ns(message.header.stamp), _vector(message.pose.position),
            _quaternion(message.pose.orientation))


def pose_message(ns: int, position, heading: float) -> bytes:
    """Encode a position [m] in odom and a heading [rad] about z."""
    return POSE.encode(ns, position, (0.0, 0.0, np.sin(heading / 2), np.cos(heading / 2)))


# -- the plant's status and footsteps -----------------------------------------------------------
def read_twist_command(data: bytes) -> tuple:
    """
    Return (linear.x [m/s], angular.z [rad/s]) of a serialized ``geometry_msgs/Twist``.

    NaNs for bytes that hold no Twist, which a live leader refuses as it refuses a NaN.
    """
    try:
        speed, *_, turn_rate = struct.unpack_from("<6d" if data[1] else ">6d", data, 4)
    except (struct.error, IndexError):
        return math.nan, math.nan
    return speed, turn_rate


def status_message(ns: int, values: dict, error: bool, text: str,
                   name: str = "biped_sim") -> bytes:
    """
    Encode ``/biped/status``: one DiagnosticStatus named ``name`` with ``values``.

    ``values`` maps key -> str; the level is ERROR when ``error``. Serialized by rosbags, whose
    padding is zero (rclpy leaves it uninitialized), so equal runs give equal bytes on this topic
    too.
    """
    types = _typestore().types
    status = types["diagnostic_msgs/msg/DiagnosticStatus"]
    key_value = types["diagnostic_msgs/msg/KeyValue"]
    sec, nanosec = divmod(ns, 1_000_000_000)
    array = types["diagnostic_msgs/msg/DiagnosticArray"](
        header=types["std_msgs/msg/Header"](
            stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec),
            frame_id=""),
        status=[status(level=status.ERROR if error else status.OK, name=name,
                       message=text, hardware_id="biped",
                       values=[key_value(key=key, value=str(value))
                               for key, value in values.items()])])
    return bytes(_typestore().serialize_cdr(array, "diagnostic_msgs/msg/DiagnosticArray"))


@functools.cache
def _typestore():
    from rosbags.typesys import get_typestore, Stores
    return get_typestore(Stores.ROS2_JAZZY)
