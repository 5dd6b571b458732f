"""
What a 3D view draws of a run: the transform tree, the robot's URDF, and markers.

The messages are serialized by rosbags' typestore, whose padding is zero (equal runs give
equal bytes) and which has ``tf2_msgs`` without its Python package: the plant records them
everywhere and publishes them live (scripts/setup generates ``tf2_msgs`` for a pip install).

Markers (``visualization_msgs/MarkerArray`` on ``/markers``, frame ``odom``), by namespace:
``obstacles`` (cylinders and boxes, 0.5 m tall, drawn once), ``leader`` (the leader's
intended hand position p_L, a sphere), ``leader_path`` (p_L so far, a line of a point every
0.1 s, sent every second), ``hip_path`` (the hip's path so far, the same way),
``hand_force`` (the hand force as an arrow from the hand, ``FORCE_SCALE`` m per N),
``sole_forces`` (the ground's force on each sole as an arrow in its contact frame,
``SOLE_FORCE_SCALE`` m per N: none in swing), ``footsteps`` (a disc at each footstep, kept).

``/biped/phase`` (``sensor_msgs/JointState``) carries what Fig. 2 (d) and (e) plot, which no
other topic holds: the stance leg angle theta and the heading q1 (position [rad]) and their
rates (velocity [rad/s]), of the plant's state in the stance chart.
"""
from __future__ import annotations

import functools
import math

from biped_description.obstacles import Circle
from biped_description.tf_tree import Transform
from biped_record import cdr
import numpy as np

#: Length of the hand-force arrow [m] per newton.
FORCE_SCALE = 0.02
#: Length of a sole-force arrow [m] per newton (the weight, some 300 N, is 0.6 m).
SOLE_FORCE_SCALE = 0.002
#: The contact frames the sole forces act in (odom axes at the sole), left then right.
SOLE_FRAMES = ("l_sole_contact", "r_sole_contact")
#: The names of ``/biped/phase``'s entries.
PHASE_NAMES = ("theta", "q1")
OBSTACLE_HEIGHT = 0.5


@functools.cache
def _types():
    from rosbags.typesys import get_typestore, Stores
    store = get_typestore(Stores.ROS2_JAZZY)
    return store, store.types


def _serialize(message, kind: str) -> bytes:
    return bytes(_types()[0].serialize_cdr(message, kind))


def _header(ns: int, frame: str):
    types = _types()[1]
    sec, nanosec = divmod(int(ns), 1_000_000_000)
    return types["std_msgs/msg/Header"](
        stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id=frame)


def _vector(kind: str, values):
    x, y, z = (float(v) for v in values)
    return _types()[1][kind](x=x, y=y, z=z)


def _rotation(xyzw):
    x, y, z, w = (float(v) for v in xyzw)
    return _types()[1]["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w)


def tf_message(ns: int, transforms) -> bytes:
    """``tf2_msgs/TFMessage`` of ``biped_description.tf_tree.Transform`` s stamped ns."""
    types = _types()[1]
    stamped = [types["geometry_msgs/msg/TransformStamped"](
        header=_header(ns, transform.parent), child_frame_id=transform.child,
        transform=types["geometry_msgs/msg/Transform"](
            translation=_vector("geometry_msgs/msg/Vector3", transform.translation),
            rotation=_rotation(transform.rotation)))
        for transform in transforms]
    return _serialize(types["tf2_msgs/msg/TFMessage"](transforms=stamped),
                      "tf2_msgs/msg/TFMessage")


def string_message(text: str) -> bytes:
    return _serialize(_types()[1]["std_msgs/msg/String"](data=text), "std_msgs/msg/String")


def impulse_message(ns: int, impulse, frame: str) -> bytes:
    """
    Encode a ``geometry_msgs/Vector3Stamped``: an impulse [N s] in odom axes.

    It is stamped with the exact time ``ns`` it acts, in the frame where it acts.
    """
    types = _types()[1]
    return _serialize(types["geometry_msgs/msg/Vector3Stamped"](
        header=_header(ns, frame), vector=_vector("geometry_msgs/msg/Vector3", impulse)),
        "geometry_msgs/msg/Vector3Stamped")


def step_speed_message(ns: int, biped: float, leader: float, duration: float) -> bytes:
    """
    Encode ``/biped/step_speed``, a ``geometry_msgs/Vector3Stamped`` at the step's end ``ns``.

    x: the biped's average speed over the step [m/s], y: the leader's (NaN with an external
    leader, which sends no intended pose), z: the step's duration [s].
    """
    types = _types()[1]
    return _serialize(types["geometry_msgs/msg/Vector3Stamped"](
        header=_header(ns, "odom"),
        vector=_vector("geometry_msgs/msg/Vector3", (biped, leader, duration))),
        "geometry_msgs/msg/Vector3Stamped")


def _marker(ns: int, namespace: str, ident: int, kind: str, position, scale, color,
            orientation=(0.0, 0.0, 0.0, 1.0), points=(), frame="odom"):
    types = _types()[1]
    marker = types["visualization_msgs/msg/Marker"]
    point = types["geometry_msgs/msg/Point"]
    zero = types["builtin_interfaces/msg/Duration"](sec=0, nanosec=0)     # forever
    r, g, b, a = color
    return marker(
        header=_header(ns, frame), ns=namespace, id=ident, type=getattr(marker, kind),
        action=marker.ADD,
        pose=types["geometry_msgs/msg/Pose"](
            position=point(x=float(position[0]), y=float(position[1]),
                           z=float(position[2])),
            orientation=_rotation(orientation)),
        scale=_vector("geometry_msgs/msg/Vector3", scale),
        color=types["std_msgs/msg/ColorRGBA"](r=r, g=g, b=b, a=a), lifetime=zero,
        frame_locked=False,
        points=[point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in points],
        colors=[], texture_resource="",
        texture=types["sensor_msgs/msg/CompressedImage"](
            header=_header(0, ""), format="", data=np.zeros(0, np.uint8)),
        uv_coordinates=[], text="", mesh_resource="",
        mesh_file=types["visualization_msgs/msg/MeshFile"](filename="",
                                                           data=np.zeros(0, np.uint8)),
        mesh_use_embedded_materials=False)


def _array(markers) -> bytes:
    types = _types()[1]
    return _serialize(types["visualization_msgs/msg/MarkerArray"](markers=list(markers)),
                      "visualization_msgs/msg/MarkerArray")


def obstacle_markers(ns: int, obstacles) -> bytes:
    """
    Encode the scenario's obstacles as markers.

    Each is a ``biped_description.obstacles`` Circle or Box.
    """
    markers = []
    for i, obstacle in enumerate(obstacles):
        x, y = obstacle.center
        position = (x, y, OBSTACLE_HEIGHT / 2)
        if isinstance(obstacle, Circle):
            diameter = 2 * obstacle.radius
            markers.append(_marker(ns, "obstacles", i, "CYLINDER", position,
                                   (diameter, diameter, OBSTACLE_HEIGHT),
                                   (0.55, 0.55, 0.6, 0.8)))
        else:
            yaw = obstacle.yaw
            markers.append(_marker(ns, "obstacles", i, "CUBE", position,
                                   (*obstacle.size, OBSTACLE_HEIGHT), (0.55, 0.55, 0.6, 0.8),
                                   (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))))
    return _array(markers)


def _leader_markers(ns: int, values) -> bytes:
    intended, hand, tip = np.reshape(values, (3, 3))
    return _array([
        _marker(ns, "leader", 0, "SPHERE", intended, (0.06, 0.06, 0.06),
                (0.1, 0.4, 1.0, 0.9)),
        _marker(ns, "hand_force", 0, "ARROW", (0, 0, 0), (0.015, 0.03, 0.04),
                (1.0, 0.3, 0.1, 1.0), points=(hand, tip))])


def path_marker(ns: int, points) -> bytes:
    """Encode the leader's intended path so far, as a line through ``points`` [m]."""
    return _array([_marker(ns, "leader_path", 0, "LINE_STRIP", (0, 0, 0), (0.01, 0.0, 0.0),
                           (0.1, 0.4, 1.0, 0.6), points=points)])


def hip_path_marker(ns: int, points) -> bytes:
    """Encode the hip's path so far, as a line through ``points`` [m]."""
    return _array([_marker(ns, "hip_path", 0, "LINE_STRIP", (0, 0, 0), (0.01, 0.0, 0.0),
                           (0.2, 0.2, 0.9, 0.8), points=points)])


def _sole_markers(ns: int, values) -> bytes:
    tips = np.reshape(values, (2, 3))
    return _array([_marker(ns, "sole_forces", side, "ARROW", (0, 0, 0), (0.015, 0.03, 0.04),
                           (0.9, 0.7, 0.1, 1.0), points=((0.0, 0.0, 0.0), tip), frame=frame)
                   for side, (frame, tip) in enumerate(zip(SOLE_FRAMES, tips))])


def _phase(ns: int, values) -> bytes:
    types = _types()[1]
    position, velocity = np.reshape(values, (2, 2))
    return _serialize(types["sensor_msgs/msg/JointState"](
        header=_header(ns, ""), name=list(PHASE_NAMES), position=position,
        velocity=velocity, effort=np.zeros(0)), "sensor_msgs/msg/JointState")


def footstep_marker(ns: int, step: int, position) -> bytes:
    return _array([_marker(ns, "footsteps", step, "CYLINDER",
                           (position[0], position[1], 0.002), (0.08, 0.08, 0.004),
                           (0.2, 0.7, 0.3, 0.9))])


class SceneCodec:
    """
    The per-tick scene messages of one robot, encoded from templates.

    ``biped_record.cdr.SampledLayout``: the bytes rosbags writes, faster (docs/performance.md).
    """

    def __init__(self, tree):
        self.tree = tree
        self._tf = None
        self._leader = cdr.SampledLayout(_leader_markers, 9)
        self._soles = cdr.SampledLayout(_sole_markers, 6)
        self._phase = cdr.SampledLayout(_phase, 4)

    def tf(self, ns: int, transforms) -> bytes:
        """``tf2_msgs/TFMessage`` of ``tree.transforms(...)`` (always the same frames)."""
        if self._tf is None:
            names = [(t.parent, t.child) for t in transforms]

            def build(stamp, values):
                rows = np.reshape(values, (-1, 7))
                return tf_message(stamp, [Transform(parent, child, row[:3], row[3:])
                                          for (parent, child), row in zip(names, rows)])
            self._tf = cdr.SampledLayout(build, 7 * len(names))
        values = np.empty((len(transforms), 7))
        for row, transform in zip(values, transforms):
            row[:3], row[3:] = transform.translation, transform.rotation
        return self._tf.encode(ns, values)

    def leader(self, ns: int, intended, hand, force) -> bytes:
        """
        Encode the leader's intended hand position and the hand force at the hand.

        Positions [m], force [N].
        """
        values = np.empty((3, 3))
        values[0], values[1] = intended, hand
        values[2] = values[1] + FORCE_SCALE * np.asarray(force, float)
        return self._leader.encode(ns, values)

    def sole_forces(self, ns: int, left, right) -> bytes:
        """Encode the ground's force on each sole [N] as an arrow from its contact frame."""
        return self._soles.encode(ns, SOLE_FORCE_SCALE * np.concatenate([left, right]))

    def phase(self, ns: int, theta: float, q1: float, theta_rate: float,
              q1_rate: float) -> bytes:
        """Encode ``/biped/phase``: theta and q1 [rad], their rates [rad/s]."""
        return self._phase.encode(ns, (theta, q1, theta_rate, q1_rate))
