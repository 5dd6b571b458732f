"""
What a 3D view draws, from the record alone.

The transform tree agrees with the recorded odometry, every URDF link has a transform, the wrenches
are stamped in frames of the tree, the markers and impulses say what they should, and the shipped
Foxglove layout asks only for topics a record has.

Every process runs with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST on a domain of its own
(the runner reserves one).
"""
import json
import re
import xml.etree.ElementTree as ElementTree

from biped_bringup.runner import run_scenario
from biped_bringup.scenario import load_scenario
from biped_description.params import load_params
from biped_description.resources import share_path
from biped_description.urdf import generate_urdf
from biped_lockstep import scene
from biped_record.summary import summarize
from mcap_ros2.reader import read_ros2_messages
import numpy as np
import pinocchio as pin
import pytest

DURATION = 2.5


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    scenario = load_scenario()
    result = run_scenario(scenario, tmp_path_factory.mktemp("scene"), duration=DURATION)
    assert result.plant_code == 0
    by_topic = {}
    for message in read_ros2_messages(str(sorted(result.bag.glob("*.mcap"))[0])):
        by_topic.setdefault(message.channel.topic, []).append(message)
    return by_topic, result, scenario


def stamp(message) -> int:
    return message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec


def placement(transform) -> pin.SE3:
    r, p = transform.rotation, transform.translation
    return pin.SE3(pin.Quaternion(r.w, r.x, r.y, r.z).toRotationMatrix(),
                   np.array([p.x, p.y, p.z]))


def tree_at(tf_message, static) -> dict:
    """Return child -> (parent, placement) of one /tf message and /tf_static."""
    return {t.child_frame_id: (t.header.frame_id, placement(t.transform))
            for t in (*static.transforms, *tf_message.transforms)}


def in_odom(tree: dict, frame: str) -> pin.SE3:
    if frame == "odom":
        return pin.SE3.Identity()
    parent, local = tree[frame]
    return in_odom(tree, parent) * local


def test_the_tf_chain_odom_to_hand_is_the_recorded_hand_odometry(record):
    by_topic, _, _ = record
    static = by_topic["/tf_static"][0].ros_msg
    hands = {stamp(m.ros_msg): m.ros_msg.pose.pose for m in by_topic["/hand/odom"]}
    tfs = by_topic["/tf"]
    assert len(tfs) == round(DURATION / 0.01)              # 100 Hz
    for message in tfs:
        ns = stamp(message.ros_msg.transforms[0])
        assert all(stamp(t) == ns for t in message.ros_msg.transforms)
        hand = in_odom(tree_at(message.ros_msg, static), "hand")
        pose = hands[ns]
        np.testing.assert_allclose(hand.translation, [pose.position.x, pose.position.y,
                                                      pose.position.z], atol=1e-9)
        recorded = pin.Quaternion(pose.orientation.w, pose.orientation.x,
                                  pose.orientation.y, pose.orientation.z).toRotationMatrix()
        np.testing.assert_allclose(hand.rotation, recorded, atol=1e-9)


def test_every_urdf_link_has_a_transform_and_every_wrench_a_frame_of_the_tree(record):
    by_topic, _, _ = record
    urdf = by_topic["/robot_description"][0].ros_msg.data
    assert urdf == generate_urdf(load_params())
    links = {link.get("name") for link in ElementTree.fromstring(urdf).iter("link")}
    tree = tree_at(by_topic["/tf"][-1].ros_msg, by_topic["/tf_static"][0].ros_msg)
    assert links - {"base_link"} <= set(tree) and tree["base_link"][0] == "odom"
    for topic in ("/l_sole/wrench", "/r_sole/wrench", "/leader/wrench"):
        frame = by_topic[topic][0].ros_msg.header.frame_id
        assert frame in tree, (topic, frame)
        # At the point the force acts, with odom's axes: the force reads the same.
        contact = in_odom(tree, frame)
        np.testing.assert_allclose(contact.rotation, np.eye(3), atol=1e-12)
    hand_contact = in_odom(tree, "hand_contact").translation
    last_hand = by_topic["/hand/odom"][-1].ros_msg.pose.pose.position
    assert stamp(by_topic["/tf"][-1].ros_msg.transforms[0]) == stamp(
        by_topic["/hand/odom"][-1 - 9].ros_msg)                # the last 100 Hz tick
    assert np.linalg.norm(hand_contact - [last_hand.x, last_hand.y, last_hand.z]) < 0.01


def test_the_markers_draw_obstacles_footsteps_the_leader_and_the_hand_force(record):
    by_topic, _, scenario = record
    markers = [marker for m in by_topic["/markers"] for marker in m.ros_msg.markers]
    by_namespace = {}
    for marker in markers:
        by_namespace.setdefault(marker.ns, []).append(marker)
    assert len(by_namespace["obstacles"]) == len(scenario.obstacles)
    assert len(by_namespace["footsteps"]) == len(by_topic["/footstep"])
    forces = {stamp(m.ros_msg): m.ros_msg.wrench.force for m in by_topic["/leader/wrench"]}
    hands = {stamp(m.ros_msg): m.ros_msg.pose.pose.position for m in by_topic["/hand/odom"]}
    for arrow in by_namespace["hand_force"]:
        ns = stamp(arrow)
        base, tip = (np.array([p.x, p.y, p.z]) for p in arrow.points)
        f, h = forces[ns], hands[ns]
        np.testing.assert_allclose(base, [h.x, h.y, h.z], atol=1e-12)
        np.testing.assert_allclose(tip - base, scene.FORCE_SCALE * np.array([f.x, f.y, f.z]),
                                   atol=1e-12)
    assert len(by_namespace["leader"]) == len(by_topic["/tf"])
    # The leader's path so far: its intended positions every 0.1 s.
    intended = {stamp(m.ros_msg): m.ros_msg.pose.position
                for m in by_topic["/leader/intended_pose"]}
    path = by_namespace["leader_path"][-1]
    expected = [intended[k * 100_000_000] for k in range(len(path.points))]
    assert len(path.points) == int(stamp(path) / 100_000_000) + 1 >= 20
    for point, pose in zip(path.points, expected):
        assert (point.x, point.y, point.z) == (pose.x, pose.y, pose.z)


def test_impulses_balance_the_vertical_momentum_with_the_sole_forces(record):
    """
    Over a whole stride, the ground's vertical forces and the impact impulses carry the weight.

    The vertical forces are each sole wrench over its tick; the hand force's part is small and
    counted. Without the impulses the sole forces alone fall short by several percent.
    """
    by_topic, _, _ = record
    params = load_params()
    weight = params.total_mass * params.gravity
    impulses = [(stamp(m.ros_msg), m.ros_msg.vector.z) for m in by_topic["/impact_impulse"]]
    assert len(impulses) == len(by_topic["/footstep"]) >= 4
    for (ns, _), footstep in zip(impulses, by_topic["/footstep"]):
        assert 0 < stamp(footstep.ros_msg) - ns <= 1_000_000      # stamped with the next tick
    start, end = impulses[1][0], impulses[3][0]                   # a stride, impact to impact
    dt = 1e-3
    vertical = 0.0
    for topic in ("/l_sole/wrench", "/r_sole/wrench", "/leader/wrench"):
        # The wrench stamped t_k acts over [t_k, t_k+1) (docs/interfaces.md).
        vertical += dt * sum(m.ros_msg.wrench.force.z for m in by_topic[topic]
                             if start <= stamp(m.ros_msg) < end)
    impulse = sum(z for ns, z in impulses if start < ns <= end)
    duration = (end - start) * 1e-9
    without = vertical / (weight * duration)
    with_impulses = (vertical + impulse) / (weight * duration)
    assert without < 0.97
    assert with_impulses == pytest.approx(1.0, abs=0.01)


#: What a 3D panel draws of each topic the layout shows it (Foxglove has no wrench display).
DRAWN = {"visualization_msgs/msg/MarkerArray", "geometry_msgs/msg/PoseStamped",
         "std_msgs/msg/String"}


def field(message, path: str):
    """Return the value at a Foxglove message path's fields (``.a.b[2]``) of a message."""
    value = message
    for name, index in re.findall(r"\.(\w+)(?:\[(\d+)\])?", path):
        value = getattr(value, name)
        if index:
            value = value[int(index)]
    return value


def test_every_path_the_foxglove_layout_plots_is_a_number_in_a_record(record):
    """Each topic the layout names is in a real record, each plotted field a number there."""
    by_topic, _, _ = record
    layout = json.loads(share_path("biped_bringup", "config/foxglove/biped_layout.json")
                        .read_text())
    drawn, plotted = set(), set()
    for config in layout["configById"].values():
        drawn |= set(config.get("topics", {}))
        drawn |= {layer["topic"] for layer in config.get("layers", {}).values()
                  if "topic" in layer}
        plotted |= {path["value"] for path in config.get("paths", [])}
        if "xAxisPath" in config:
            plotted.add(config["xAxisPath"]["value"])
        if "topicPath" in config:
            assert config["topicPath"] in by_topic
    assert "/markers" in drawn and len(plotted) >= 7, (drawn, plotted)
    for topic in drawn:
        assert topic in by_topic, f"the layout draws {topic}, which the record lacks"
        schema = by_topic[topic][0].schema.name
        assert schema in DRAWN, f"{topic}: a 3D panel draws no {schema}"
    for path in plotted:
        topic, fields = re.fullmatch(r"(/[\w/]+)((?:\.\w+(?:\[\d+\])?)+)", path).groups()
        assert topic in by_topic, f"the layout plots {path}; the record has no {topic}"
        for message in (by_topic[topic][0], by_topic[topic][-1]):
            value = field(message.ros_msg, fields)
            assert isinstance(value, float) and np.isfinite(value), (path, value)


def test_the_phase_topic_holds_the_charts_theta_and_heading(record):
    """/biped/phase (Fig. 2 d, e) is theta and q1 of the state the sensors give, per /tf."""
    by_topic, _, _ = record
    from biped_bringup.figures.plots import read_figure_series
    from biped_description.kinematics import theta, theta_rate
    _, result, _ = record
    recording = read_figure_series(result.bag)
    at = {round(t * 1e9): i for i, t in enumerate(recording.t)}
    phases = by_topic["/biped/phase"]
    assert len(phases) == len(by_topic["/tf"])
    for message in phases[::25]:
        i = at[stamp(message.ros_msg)]
        assert tuple(message.ros_msg.name) == ("theta", "q1")
        np.testing.assert_allclose(message.ros_msg.position,
                                   [theta(recording.q[i]), recording.q[i, 0]], atol=1e-9)
        np.testing.assert_allclose(message.ros_msg.velocity,
                                   [theta_rate(recording.dq[i]), recording.dq[i, 0]],
                                   atol=1e-8)


def test_the_sole_forces_are_drawn_in_their_contact_frames(record):
    by_topic, _, _ = record
    arrows = [marker for m in by_topic["/markers"] for marker in m.ros_msg.markers
              if marker.ns == "sole_forces"]
    assert len(arrows) == 2 * len(by_topic["/tf"])
    forces = {(topic, stamp(m.ros_msg)): m.ros_msg.wrench.force
              for topic in ("/l_sole/wrench", "/r_sole/wrench") for m in by_topic[topic]}
    for arrow in arrows:
        topic = {"l_sole_contact": "/l_sole/wrench",
                 "r_sole_contact": "/r_sole/wrench"}[arrow.header.frame_id]
        f = forces[topic, stamp(arrow)]
        base, tip = (np.array([p.x, p.y, p.z]) for p in arrow.points)
        np.testing.assert_array_equal(base, 0.0)
        np.testing.assert_allclose(tip, scene.SOLE_FORCE_SCALE * np.array([f.x, f.y, f.z]),
                                   atol=1e-12)
    hip = [marker for m in by_topic["/markers"] for marker in m.ros_msg.markers
           if marker.ns == "hip_path"][-1]
    odom = {stamp(m.ros_msg): m.ros_msg.pose.pose.position for m in by_topic["/odom"]}
    assert len(hip.points) == int(stamp(hip) / 100_000_000) + 1 >= 20
    for k, point in enumerate(hip.points):
        expected = odom[k * 100_000_000]
        assert (point.x, point.y, point.z) == (expected.x, expected.y, expected.z)


def test_each_steps_average_speeds_are_the_ones_the_summary_computes_from_the_record(record):
    # Fig. 2 (c) in the layout: the plant's /biped/step_speed against the record's own
    # footsteps, hip track and intended positions, read independently of the plant.
    by_topic, result, scenario = record
    speeds = by_topic["/biped/step_speed"]
    feet = [m.log_time_ns for m in by_topic["/footstep"]]
    assert len(speeds) == len(feet) - 1 >= 3
    hips = {m.log_time_ns: m.ros_msg.pose.pose.position for m in by_topic["/odom"]}
    intended = {m.log_time_ns: m.ros_msg.pose.position for m in by_topic["/leader/intended_pose"]}
    for message, t0, t1 in zip(speeds, feet[:-1], feet[1:]):
        assert message.log_time_ns == stamp(message.ros_msg) == t1
        duration = (t1 - t0) * 1e-9
        for track, measured in ((hips, message.ros_msg.vector.x),
                                (intended, message.ros_msg.vector.y)):
            distance = np.hypot(track[t1].x - track[t0].x, track[t1].y - track[t0].y)
            assert measured == pytest.approx(distance / duration, rel=1e-12)
        assert message.ros_msg.vector.z == pytest.approx(duration, rel=1e-12)
        assert 0.2 < message.ros_msg.vector.x < 1.0
    summary = summarize(result, scenario)
    assert summary["final_speed"] == pytest.approx(speeds[-1].ros_msg.vector.x, rel=1e-12)
    assert summary["final_leader_speed"] == pytest.approx(speeds[-1].ros_msg.vector.y,
                                                          rel=1e-12)
