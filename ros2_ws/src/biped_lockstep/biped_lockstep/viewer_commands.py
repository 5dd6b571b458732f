"""
A viewer's velocity commands: what a Foxglove viewer publishes to the live view, as Twists.

The live view advertises ``clientPublish``; a viewer (Foxglove's or Lichtblick's Teleop panel)
then advertises a client channel and sends messages on it. A channel is taken when its topic
is ``/cmd_vel`` (the topic the view shows) or the run's command topic, its schema
``geometry_msgs/msg/Twist`` or ``geometry_msgs/Twist`` (the name the Teleop panel gives), and
its encoding ``json`` (what a viewer picks when the server lists it first:
``{"linear": {"x": ..}, "angular": {"z": ..}}``, a missing field 0, as foxglove_bridge reads
it) or ``cdr`` (a serialized ROS 2 Twist). Anything else is refused, and every viewer is told
why in a status message. The values are not judged here: they go on to the run's command
topic as a plain Twist, where the leader and the plant judge them as they judge every other
source (finite, not absurd, how often).
"""
from __future__ import annotations

import json
import struct

from biped_record import topics
from foxglove.websocket import ServerListener

#: The encodings the view declares, in the order a viewer picks from.
ENCODINGS = ("json", "cdr")
TWIST_SCHEMAS = frozenset({"geometry_msgs/msg/Twist", "geometry_msgs/Twist"})
#: CDR encapsulation identifiers: little-endian, big-endian (OMG CDR, plain).
CDR_LITTLE, CDR_BIG = b"\x00\x01", b"\x00\x00"
TWIST_CDR_SIZE = 4 + 6 * 8
FIELDS = ("x", "y", "z")


class CommandRefused(ValueError):
    """A viewer's message is no Twist; the text says what is wrong with it."""


def twist_from_json(data: bytes) -> tuple:
    """Return (linear [m/s], angular [rad/s]) of a JSON Twist; missing fields are 0."""
    try:
        message = json.loads(data)
    except (UnicodeDecodeError, ValueError) as err:
        raise CommandRefused(f"not JSON ({err})") from None
    if not isinstance(message, dict):
        raise CommandRefused("not a JSON object with 'linear' and 'angular'")
    vectors = []
    for part in ("linear", "angular"):
        vector = message.get(part, {})
        if not isinstance(vector, dict):
            raise CommandRefused(f"{part}: expected an object with x, y, z")
        values = []
        for axis in FIELDS:
            value = vector.get(axis, 0.0)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise CommandRefused(f"{part}.{axis}: expected a number, got {value!r}")
            values.append(float(value))
        vectors.append(tuple(values))
    return tuple(vectors)


def twist_from_cdr(data: bytes) -> tuple:
    """Return (linear, angular) of a CDR-serialized ROS 2 Twist."""
    if len(data) < TWIST_CDR_SIZE or data[:2] not in (CDR_LITTLE, CDR_BIG):
        raise CommandRefused(f"not a CDR geometry_msgs/Twist ({len(data)} bytes)")
    values = struct.unpack_from("<6d" if data[:2] == CDR_LITTLE else ">6d", data, 4)
    return values[:3], values[3:]


DECODERS = {"json": twist_from_json, "cdr": twist_from_cdr}


class ViewerCommands(ServerListener):
    """
    The live view's listener for client channels (the rest it leaves to foxglove-sdk).

    steer(linear, angular) is called with each Twist a viewer sends on an accepted channel
    (three floats each: m/s, rad/s), on foxglove-sdk's thread. ``command_topic`` is the
    run's; ``tell(text)`` tells every viewer (a warning status).
    """

    def __init__(self, steer, command_topic: str, tell=None):
        self.steer = steer
        self.topics = {topics.CMD_VEL, command_topic}
        self.tell = tell or (lambda text: None)
        self._decoders = {}            # (client id, client channel id) -> decoder
        self.sent = self.refused = 0

    def _refuse(self, text: str) -> None:
        self.refused += 1
        self.tell(f"live view: {text}")

    def on_client_advertise(self, client, channel) -> None:
        key = (client.id, channel.id)
        if channel.topic not in self.topics:
            self._refuse(f"refusing client channel {channel.topic!r}: viewers may publish "
                         f"only {' or '.join(sorted(self.topics))}")
        elif channel.schema_name not in TWIST_SCHEMAS:
            self._refuse(f"refusing client channel {channel.topic}: schema "
                         f"{channel.schema_name!r}, expected geometry_msgs/msg/Twist")
        elif channel.encoding not in DECODERS:
            self._refuse(f"refusing client channel {channel.topic}: encoding "
                         f"{channel.encoding!r}, expected one of {', '.join(ENCODINGS)}")
        else:
            self._decoders[key] = DECODERS[channel.encoding]

    def on_client_unadvertise(self, client, client_channel_id: int) -> None:
        self._decoders.pop((client.id, client_channel_id), None)

    def on_message_data(self, client, client_channel_id: int, data: bytes) -> None:
        decode = self._decoders.get((client.id, client_channel_id))
        if decode is None:
            self.refused += 1            # a refused channel: the viewer was told once
            return
        try:
            linear, angular = decode(data)
        except CommandRefused as err:
            self._refuse(f"refusing a message on /cmd_vel: {err}")
            return
        self.sent += 1
        self.steer(linear, angular)

    def summary(self) -> str:
        """How many Twists the viewers sent on, and how many messages were refused."""
        return f"{self.sent} Twists from viewers sent on, {self.refused} messages refused"
