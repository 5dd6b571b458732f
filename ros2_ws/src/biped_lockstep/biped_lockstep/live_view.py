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
"""
from __future__ import annotations

from biped_lockstep import topics as t

#: Sent whenever they come; the rest every ``every_ns``.
ALWAYS = frozenset({t.TF, t.TF_STATIC, t.ROBOT_DESCRIPTION, t.MARKERS, t.IMPACT_IMPULSE,
                    t.FOOTSTEP, t.STATUS, t.CMD_VEL})
REPEAT_NS = 1_000_000_000


class LiveView:
    """A Foxglove WebSocket server on 127.0.0.1:``port`` with a channel per recorded topic."""

    def __init__(self, port: int, every_ns: int):
        import foxglove
        from rosbags.typesys import get_typestore, Stores

        store = get_typestore(Stores.ROS2_JAZZY)
        self.context = foxglove.Context()
        self.server = foxglove.start_server(name="biped", host="127.0.0.1", port=port,
                                            context=self.context)
        self.port = self.server.port
        self.channels = {
            topic: foxglove.Channel(topic, message_encoding="cdr", context=self.context,
                                    schema=foxglove.Schema(
                                        name=kind, encoding="ros2msg",
                                        data=store.generate_msgdef(kind, ros_version=2)[0]
                                        .encode()))
            for topic, kind in t.TYPES.items()}
        self.every_ns = every_ns
        self._latched = {}           # topic -> [bytes] sent again every second
        self._repeated_at = 0

    def log(self, topic: str, data: bytes, ns: int) -> None:
        if topic in (t.TF_STATIC, t.ROBOT_DESCRIPTION) or (topic == t.MARKERS and ns == 0):
            self._latched.setdefault(topic, []).append(data)
        if topic in ALWAYS or ns % self.every_ns == 0:
            self.channels[topic].log(data, log_time=ns)
        if ns - self._repeated_at >= REPEAT_NS:
            self._repeated_at = ns
            for latched, messages in self._latched.items():
                for message in messages:
                    self.channels[latched].log(message, log_time=ns)

    def close(self) -> None:
        self.server.stop()
