"""
The fixed-layout codecs against rclpy's own serializer.

The same bytes where rclpy writes data, zero where it leaves alignment padding, and every value
read back.
"""
from biped_description.joints import NJ, PHYSICAL_JOINTS
from biped_record import messages
from biped_record.topics import PROBE_NS
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

RNG = np.random.default_rng(7)
STAMPS = (0, 1_000_000, 29_999_000_000, PROBE_NS)


def _time(ns):
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _joint_state(ns, position=(), velocity=(), effort=(), names=PHYSICAL_JOINTS):
    m = JointState()
    m.header.stamp, m.name = _time(ns), list(names)
    m.position, m.velocity, m.effort = list(position), list(velocity), list(effort)
    return m


def _odometry(ns, child, p, o, v, w):
    m = Odometry()
    m.header.stamp, m.header.frame_id, m.child_frame_id = _time(ns), "odom", child
    pose, twist = m.pose.pose, m.twist.twist
    pose.position.x, pose.position.y, pose.position.z = p
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = o
    twist.linear.x, twist.linear.y, twist.linear.z = v
    twist.angular.x, twist.angular.y, twist.angular.z = w
    return m


def _wrench(ns, force, frame="hand_contact"):
    m = WrenchStamped()
    m.header.stamp, m.header.frame_id = _time(ns), frame
    m.wrench.force.x, m.wrench.force.y, m.wrench.force.z = force
    return m


def _pose(ns, p, o):
    m = PoseStamped()
    m.header.stamp, m.header.frame_id = _time(ns), "odom"
    m.pose.position.x, m.pose.position.y, m.pose.position.z = p
    m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, \
        m.pose.orientation.w = o
    return m


def cases():
    """(name, layout, fields, the same message built field by field)."""
    for ns in STAMPS:
        q, dq, tau = (RNG.normal(size=NJ) for _ in range(3))
        p, v, w, f = (RNG.normal(size=3) for _ in range(4))
        o = RNG.normal(size=4)
        clock = Clock()
        clock.clock = _time(ns)
        yield "clock", messages.CLOCK, ns, (), clock
        yield ("joint_states", messages.JOINT_STATES, ns, (q, dq),
               _joint_state(ns, position=q, velocity=dq))
        yield ("joint_commands", messages.JOINT_COMMANDS, ns, (tau,),
               _joint_state(ns, effort=tau))
        yield ("odom", messages.BASE_ODOM, ns, (p, o, v, w),
               _odometry(ns, "base_link", p, o, v, w))
        yield ("hand_odom", messages.HAND_ODOM, ns, (p, o, v, w),
               _odometry(ns, "hand", p, o, v, w))
        for topic, frame in messages.WRENCH_FRAMES.items():
            yield (f"wrench {topic}", messages.WRENCHES[topic], ns, (f, np.zeros(3)),
                   _wrench(ns, f, frame))
        yield "pose", messages.POSE, ns, (p, o), _pose(ns, p, o)


def _padding(layout):
    """Return a mask of the alignment bytes of a layout (rclpy leaves them uninitialized)."""
    mask = np.zeros(len(layout.template), bool)
    for offset, size in layout.padding:
        mask[offset:offset + size] = True
    return mask


@pytest.mark.parametrize("name, layout, ns, fields, message",
                         list(cases()), ids=lambda v: v if isinstance(v, str) else None)
def test_a_codec_writes_what_rclpy_writes_and_reads_what_rclpy_wrote(name, layout, ns,
                                                                     fields, message):
    ours, theirs = layout.encode(ns, *fields), serialize_message(message)
    data = ~_padding(layout)
    # rclpy may leave up to 8 bytes of slack after the last field.
    assert len(ours) <= len(theirs) <= len(ours) + 8
    a, b = np.frombuffer(ours, np.uint8), np.frombuffer(theirs, np.uint8)[:len(ours)]
    np.testing.assert_array_equal(a[data], b[data])
    # rclpy reads our bytes back as the same message.
    again = np.frombuffer(serialize_message(deserialize_message(ours, type(message))),
                          np.uint8)[:len(ours)]
    np.testing.assert_array_equal(again[data], b[data])
    # And our decoder reads rclpy's bytes, whatever their padding holds, on the fast path.
    decoded = layout.decode(theirs)
    assert decoded is not None and decoded[0] == ns
    assert len(decoded[1]) == len(fields)
    for got, want in zip(decoded[1], fields):
        np.testing.assert_array_equal(got, want)


def test_our_padding_is_zero_so_equal_runs_give_equal_bytes():
    padded = 0
    for _, layout, ns, fields, _ in cases():
        a = np.frombuffer(layout.encode(ns, *fields), np.uint8)
        assert not a[_padding(layout)].any()
        padded += _padding(layout).sum()
    assert padded > 0


def test_messages_of_another_layout_are_read_through_their_definition():
    # Another frame id, names in another order, a sequence left empty: all valid messages.
    force = np.array([1.0, -2.0, 3.5])
    foreign = _wrench(5_000_000, force, "hand")
    assert all(layout.decode(serialize_message(foreign)) is None
               for layout in messages.WRENCHES.values())
    ns, got = messages.read_wrench(serialize_message(foreign))
    assert ns == 5_000_000 and np.array_equal(got, force)
    names = tuple(reversed(PHYSICAL_JOINTS))
    command = _joint_state(7_000_000, effort=np.arange(float(NJ)), names=names)
    ns, got_names, effort = messages.read_command(serialize_message(command))
    assert ns == 7_000_000 and got_names == names and np.array_equal(effort, np.arange(float(NJ)))
    p, o, v, w = RNG.normal(size=3), [0.0, 0.6, 0.0, 0.8], RNG.normal(size=3), RNG.normal(size=3)
    odometry = serialize_message(_odometry(9_000_000, "pelvis", p, o, v, w))
    assert messages.BASE_ODOM.decode(odometry) is None
    ns, *got = messages.read_odometry(odometry)
    assert ns == 9_000_000 and all(map(np.array_equal, got, (p, o, v, w)))
    pose = _pose(11_000_000, p, o)
    pose.header.frame_id = "map"
    ns, got_p, got_o = messages.read_pose(serialize_message(pose))
    assert ns == 11_000_000 and np.array_equal(got_p, p) and np.array_equal(got_o, o)
    with pytest.raises(ValueError, match="expected positions and velocities"):
        wire = {"/joint_states": serialize_message(_joint_state(0, position=np.zeros(NJ))),
                "/odom": messages.BASE_ODOM.encode(0, np.zeros(3), [0, 0, 0, 1.0],
                                                   np.zeros(3), np.zeros(3)),
                "/l_sole/wrench": messages.wrench_message(0, np.zeros(3)),
                "/r_sole/wrench": messages.wrench_message(0, np.zeros(3))}
        messages.robot_sensors(wire)


def test_bytes_that_are_no_message_of_the_type_raise_a_runtime_error_as_rclpy_does():
    truncated = serialize_message(_wrench(5_000_000, np.zeros(3), "hand"))[:30]
    for data in (b"", truncated):
        with pytest.raises(RuntimeError):
            deserialize_message(data, WrenchStamped)
        with pytest.raises(messages.UnreadableMessage, match="/leader/wrench") as raised:
            messages.read_wrench(data)
        assert isinstance(raised.value, RuntimeError)


def test_every_per_tick_message_carries_its_stamp_where_stamp_of_reads_it():
    for _, layout, ns, fields, message in cases():
        assert messages.stamp_of(layout.encode(ns, *fields)) == ns
        assert messages.stamp_of(serialize_message(message)) == ns


def test_a_field_of_the_wrong_size_is_refused():
    with pytest.raises(ValueError, match="expected 3 values"):
        messages.WRENCHES["/leader/wrench"].encode(0, np.zeros(2), np.zeros(3))
    with pytest.raises(ValueError, match="expected 2 fields"):
        messages.WRENCHES["/leader/wrench"].encode(0, np.zeros(3))
