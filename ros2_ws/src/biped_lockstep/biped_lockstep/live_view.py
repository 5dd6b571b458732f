"""
A live 3D view: what the plant records, streamed to Foxglove over its WebSocket protocol.

The plant hands every message it records to :meth:`LiveView.log`; the view serves them on
``ws://127.0.0.1:PORT`` (``foxglove-sdk``), each topic a channel of ROS 2 CDR with its
``ros2msg`` schema, so Foxglove decodes them as it decodes a record (the same layout
applies). Per-tick topics are thinned to one message every ``every_ns`` of sim time (the
TF rate) so that a viewer is not sent ten thousand messages a second; the footsteps, the
impulses, the markers, the status and the TF are all sent. The latched topics
(``/tf_static``, ``/robot_description``, the obstacles) are sent again every second, for
viewers that connect late. Only localhost is served.

Viewers connect with either name of Foxglove's protocol, ``foxglove.websocket.v1`` (open
viewers such as Lichtblick, older Foxglove) or ``foxglove.sdk.v1``
(:mod:`biped_lockstep.subprotocols`: a front on ``port`` before the SDK's server, which
listens on another loopback port). With ``steer`` (a live leader's run) the view advertises
``clientPublish`` and hands the Twists a viewer sends on ``/cmd_vel`` to ``steer``
(:mod:`biped_lockstep.viewer_commands`).
"""
from __future__ import annotations

from biped_record import topics

#: Sent whenever they come; the rest every ``every_ns``.
ALWAYS = frozenset({topics.TF, topics.TF_STATIC, topics.ROBOT_DESCRIPTION, topics.MARKERS,
                    topics.IMPACT_IMPULSE, topics.FOOTSTEP, topics.STATUS, topics.CMD_VEL})
REPEAT_NS = 1_000_000_000


class LiveView:
    """
    A Foxglove WebSocket server on 127.0.0.1:``port`` with a channel per recorded topic.

    port: 0 for any free port (``self.port`` says which). every_ns: the per-tick topics'
    period [ns of sim time]. steer(linear, angular): where a viewer's Twists go (m/s, rad/s;
    None: viewers cannot publish); command_topic: the run's, which viewers may also name.
    """

    def __init__(self, port: int, every_ns: int, steer=None, command_topic: str = ""):
        import foxglove
        from rosbags.typesys import get_typestore, Stores

        from biped_lockstep.subprotocols import SubprotocolFront

        store = get_typestore(Stores.ROS2_JAZZY)
        self.context = foxglove.Context()
        self.commands = None
        publishing = {}
        if steer is not None:
            from biped_lockstep.viewer_commands import ENCODINGS, ViewerCommands
            self.commands = ViewerCommands(steer, command_topic or topics.CMD_VEL, self._tell)
            publishing = {"capabilities": [foxglove.Capability.ClientPublish],
                          "supported_encodings": list(ENCODINGS),
                          "server_listener": self.commands}
        self.server = foxglove.start_server(name="biped", host="127.0.0.1", port=0,
                                            context=self.context, **publishing)
        try:
            self.front = SubprotocolFront(self.server.port, port)
        except BaseException:
            self.server.stop()
            raise
        self.port = self.front.port
        self.channels = {
            topic: foxglove.Channel(topic, message_encoding="cdr", context=self.context,
                                    schema=foxglove.Schema(
                                        name=kind, encoding="ros2msg",
                                        data=store.generate_msgdef(kind, ros_version=2)[0]
                                        .encode()))
            for topic, kind in topics.TYPES.items()}
        self.every_ns = every_ns
        self._latched = {}           # topic -> [bytes] sent again every second
        self._repeated_at = 0

    def log(self, topic: str, data: bytes, ns: int) -> None:
        if (topic in (topics.TF_STATIC, topics.ROBOT_DESCRIPTION)
                or (topic == topics.MARKERS and ns == 0)):
            self._latched.setdefault(topic, []).append(data)
        if topic in ALWAYS or ns % self.every_ns == 0:
            self.channels[topic].log(data, log_time=ns)
        if ns - self._repeated_at >= REPEAT_NS:
            self._repeated_at = ns
            for latched, messages in self._latched.items():
                for message in messages:
                    self.channels[latched].log(message, log_time=ns)

    def _tell(self, text: str) -> None:
        import foxglove
        self.server.publish_status(text, foxglove.StatusLevel.Warning)

    def close(self) -> None:
        self.front.close()
        self.server.stop()


def twist_publisher(node, topic: str):
    """
    Return ``steer(linear, angular)``, which publishes a Twist on ``topic`` from ``node``.

    linear [m/s], angular [rad/s]: three components each. A plain Twist over DDS, as any
    outside source sends it: the leader and the plant hear a viewer's commands as they
    hear ``biped teleop``'s, with the same checks and limits.
    """
    from geometry_msgs.msg import Twist, Vector3
    publisher = node.create_publisher(Twist, topic, 10)

    def steer(linear, angular) -> None:
        publisher.publish(Twist(linear=Vector3(x=linear[0], y=linear[1], z=linear[2]),
                                angular=Vector3(x=angular[0], y=angular[1], z=angular[2])))
    return steer


def open_live_view(node, port: int, every_ns: int, command_topic: str = "") -> LiveView:
    """
    Serve ``node``'s run to Foxglove on 127.0.0.1:``port`` (0: any free port); say where.

    every_ns: the per-tick topics' period [ns of sim time]. command_topic: a live leader's
    ('' = none), on which the viewers may then steer (``twist_publisher``).
    """
    view = LiveView(port, every_ns,
                    steer=twist_publisher(node, command_topic) if command_topic else None,
                    command_topic=command_topic)
    node.get_logger().info(f"live view: Foxglove on ws://127.0.0.1:{view.port}"
                           + (f" (viewers may publish Twists on {topics.CMD_VEL})"
                              if command_topic else ""))
    return view
