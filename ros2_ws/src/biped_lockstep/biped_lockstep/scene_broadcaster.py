"""
The plant's scene on the run's topics: what a 3D view and the layout's plots draw.

A :class:`SceneBroadcaster` encodes the scene messages (``biped_lockstep.scene``) and hands
each to ``publish(topic, data, ns)``, the tick exchange's, which publishes and records it:
once at the start what never changes, at every scene tick the transforms, the phase, the
sole forces, the leader and the paths so far, at every footstep its impulse and disc. The
order of the messages is the record's, so it never changes. ROS-free.
"""
from __future__ import annotations

from biped_description.joints import PHYSICAL_JOINTS
from biped_description.sensors import Sensors
from biped_lockstep import scene
from biped_record import messages, topics
from biped_record.step_measures import average_speed

#: The leader's and the hip's path markers: a point every 0.1 s of sim time [ns], the line
#: sent every second [ns].
PATH_POINT_NS, PATH_MARKER_NS = 100_000_000, 1_000_000_000


class SceneBroadcaster:
    """
    Publish a run's scene through ``publish(topic, data, ns)``.

    tree: the robot's ``biped_description.tf_tree.TransformTree``; urdf: its URDF text;
    obstacles: the scenario's (``biped_description.obstacles``), drawn once.
    """

    def __init__(self, publish, tree, urdf: str, obstacles=()):
        self.publish = publish
        self.tree, self.urdf, self.obstacles = tree, urdf, obstacles
        self.codec = scene.SceneCodec(tree)
        self.leader_path = []                    # p_L [m] every PATH_POINT_NS
        self.hip_path = []                       # the base's position [m], the same
        #: Footsteps drawn so far (each disc's marker id).
        self.footsteps = 0
        #: The stamp [ns] of the footstep whose tick has not come yet, and the last one's
        #: (stamp, hip, leader) where the step began.
        self.step_end_ns, self._step_start = None, None
        #: The biped's average speed over the last step [m/s] (NaN before two footsteps).
        self.last_step_speed = float("nan")

    def static(self) -> None:
        """Publish what never changes: the fixed joints, the URDF, the obstacles (at t = 0)."""
        self.publish(topics.TF_STATIC, scene.tf_message(0, self.tree.static), 0)
        self.publish(topics.ROBOT_DESCRIPTION, scene.string_message(self.urdf), 0)
        if self.obstacles:
            self.publish(topics.MARKERS, scene.obstacle_markers(0, self.obstacles), 0)

    def tick(self, ns: int, sensors: Sensors, phase, hand_force,
             intended_pose: bytes | None) -> None:
        """
        Publish the scene at tick ``ns``.

        The transforms of every link, the phase (theta, q1 [rad] and their rates [rad/s],
        ``phase`` in that order), the soles' forces, the hip's and the leader's paths and the
        leader's markers: its intended position (from ``intended_pose``, the leader's reply;
        None for an external leader, which sends none) and the hand force [N].
        """
        transforms = self.tree.transforms(sensors.base_position, sensors.base_orientation,
                                          dict(zip(PHYSICAL_JOINTS, sensors.joint_positions)))
        self.publish(topics.TF, self.codec.tf(ns, transforms), ns)
        self.publish(topics.PHASE, self.codec.phase(ns, *phase), ns)
        self.publish(topics.MARKERS, self.codec.sole_forces(ns, sensors.left_sole_force,
                                                            sensors.right_sole_force), ns)
        if ns % PATH_POINT_NS == 0:
            self.hip_path.append(sensors.base_position)
        if ns % PATH_MARKER_NS == 0:
            self.publish(topics.MARKERS, scene.hip_path_marker(ns, self.hip_path), ns)
        if intended_pose is None:
            return
        intended = messages.read_pose(intended_pose)[1]
        self.publish(topics.MARKERS, self.codec.leader(ns, intended, sensors.hand_position,
                                                       hand_force), ns)
        if ns % PATH_POINT_NS == 0:
            self.leader_path.append(intended)
        if ns % PATH_MARKER_NS == 0:
            self.publish(topics.MARKERS, scene.path_marker(ns, self.leader_path), ns)

    def step_boundary(self, ns: int, base_position, intended_pose: bytes | None) -> None:
        """
        At a footstep's tick: publish the average speeds of the step it ends.

        base_position: the hip's [m] at that tick (``/odom``), intended_pose: the leader's
        reply of the tick (None for an external leader).
        """
        self.step_end_ns = None
        leader = (messages.read_pose(intended_pose)[1] if intended_pose is not None else None)
        if self._step_start is not None:
            t0_ns, hip0, leader0 = self._step_start
            t0, t1 = t0_ns * 1e-9, ns * 1e-9
            self.last_step_speed = average_speed(hip0, base_position, t0, t1)
            leader_speed = (average_speed(leader0, leader, t0, t1) if leader is not None
                            else float("nan"))
            self.publish(topics.STEP_SPEED, scene.step_speed_message(
                ns, self.last_step_speed, leader_speed, t1 - t0), ns)
        self._step_start = (ns, tuple(base_position[:2]),
                            None if leader is None else tuple(leader[:2]))

    def footstep(self, ns: int, impact_ns: int, position, impulse, sole: str) -> None:
        """
        Publish an impact: its impulse [N s] and a disc at the new footprint ``position`` [m].

        The impulse is stamped with the exact instant ``impact_ns`` it acts, in the frame
        where it acts (``sole``: the new stance sole's contact frame); the disc with the
        tick ``ns`` the message goes with.
        """
        self.publish(topics.IMPACT_IMPULSE, scene.impulse_message(impact_ns, impulse, sole), ns)
        self.step_end_ns = ns
        self.footsteps += 1
        self.publish(topics.MARKERS, scene.footstep_marker(ns, self.footsteps, position), ns)
