"""
Fixed-layout CDR codecs for the messages exchanged every tick.

The joint names and frame ids of a run never change, so each per-tick message has one CDR
layout (little-endian XCDR1, as Fast DDS writes it): a template with the constant bytes
(names, frame ids, sequence lengths, zero covariances, zero padding) and fixed offsets for
the stamp and the floats. Encoding copies the template and writes the stamp and the floats;
decoding reads them at their offsets. A message that does not have the expected layout (a
publisher outside the project with other frame ids or names) is decoded by rclpy instead,
so any valid message of the type is understood, only more slowly.

A test checks every codec byte for byte against ``rclpy.serialization.serialize_message``.
"""
from __future__ import annotations

import struct

import numpy as np

_ENCAPSULATION = b"\x00\x01\x00\x00"   # CDR, little endian, no options
_STAMP = struct.Struct("<iI")
_NS_PER_S = 1_000_000_000


class _Layout:
    """Builds a template while recording where the variable fields go."""

    def __init__(self):
        self.buffer = bytearray(_ENCAPSULATION)
        self.fields = []                          # (offset, count of float64)
        self.padding = []                         # (offset, size) of alignment bytes

    def _align(self, size: int) -> None:
        pad = -(len(self.buffer) - len(_ENCAPSULATION)) % size
        if pad:
            self.padding.append((len(self.buffer), pad))
            self.buffer += bytes(pad)

    def finish(self) -> None:
        """End on a multiple of 8 bytes, as rclpy's serializer does (at least)."""
        self._align(8)

    def stamp(self) -> None:
        self._align(4)
        self.stamp_offset = len(self.buffer)
        self.buffer += bytes(8)

    def uint32(self, value: int) -> None:
        self._align(4)
        self.buffer += struct.pack("<I", value)

    def string(self, text: str) -> None:
        data = text.encode() + b"\x00"
        self.uint32(len(data))
        self.buffer += data

    def header(self, frame_id: str) -> None:
        self.stamp()
        self.string(frame_id)

    def doubles(self, count: int, variable: bool = True) -> None:
        """``count`` float64 in a row; constant zeros unless ``variable``."""
        if count == 0:
            return
        self._align(8)
        if variable:
            self.fields.append((len(self.buffer), count))
        self.buffer += bytes(8 * count)

    def sequence(self, count: int) -> None:
        self.uint32(count)
        self.doubles(count)


class FixedLayout:
    """
    A message type with one layout: ``encode(ns, *fields)`` and ``decode(data)``.

    fields: float64 arrays in the order the layout declares them. ``decode`` returns
    ``(ns, fields)``, or None when ``data`` has another layout. The template covers the
    whole message (every length and count is in it), so bytes after it are slack.
    """

    def __init__(self, layout: _Layout):
        layout.finish()
        self.template = bytes(layout.buffer)
        self.stamp_offset = layout.stamp_offset
        self.fields = tuple(layout.fields)
        self.padding = tuple(layout.padding)
        # Padding is not compared: other writers (rclpy among them) leave it uninitialized.
        variable = sorted([(self.stamp_offset, 8)] + layout.padding
                          + [(offset, 8 * count) for offset, count in self.fields])
        constant, start = [], 0
        for offset, size in variable:
            if offset > start:
                constant.append((start, offset))
            start = offset + size
        if start < len(self.template):
            constant.append((start, len(self.template)))
        self._constant = tuple((a, b, self.template[a:b]) for a, b in constant)

    def encode(self, ns: int, *fields) -> bytes:
        if len(fields) != len(self.fields):
            raise ValueError(f"expected {len(self.fields)} fields, got {len(fields)}")
        buffer = bytearray(self.template)
        _STAMP.pack_into(buffer, self.stamp_offset, *divmod(ns, _NS_PER_S))
        for (offset, count), values in zip(self.fields, fields):
            values = np.asarray(values, dtype="<f8")
            if values.shape != (count,):
                raise ValueError(f"field at byte {offset}: expected {count} values, "
                                 f"got shape {values.shape}")
            buffer[offset:offset + 8 * count] = values.tobytes()
        return bytes(buffer)

    def decode(self, data: bytes):
        # rclpy's serializer may leave slack after the last field: bytes no reader reads.
        if len(data) < len(self.template):
            return None
        view = memoryview(data)
        for a, b, expected in self._constant:
            if view[a:b] != expected:
                return None
        sec, nanosec = _STAMP.unpack_from(data, self.stamp_offset)
        fields = tuple(np.frombuffer(data, "<f8", count, offset).copy()
                       for offset, count in self.fields)
        return sec * _NS_PER_S + nanosec, fields


def clock_layout() -> FixedLayout:
    """rosgraph_msgs/Clock."""
    layout = _Layout()
    layout.stamp()
    return FixedLayout(layout)


def joint_state_layout(names, position: bool, velocity: bool, effort: bool) -> FixedLayout:
    """
    Return the layout of a sensor_msgs/JointState over ``names``.

    Fields: the sequences that are filled, in the order position, velocity, effort (the others are
    empty).
    """
    layout = _Layout()
    layout.header("")
    layout.uint32(len(names))
    for name in names:
        layout.string(name)
    for filled in (position, velocity, effort):
        layout.sequence(len(names) if filled else 0)
    return FixedLayout(layout)


def odometry_layout(frame_id: str, child_frame_id: str) -> FixedLayout:
    """
    Return the layout of a nav_msgs/Odometry.

    Fields: position (3), orientation (x, y, z, w), linear and angular velocity (3 each); the
    covariances are zero.
    """
    layout = _Layout()
    layout.header(frame_id)
    layout.string(child_frame_id)
    layout.doubles(3)
    layout.doubles(4)
    layout.doubles(36, variable=False)
    layout.doubles(3)
    layout.doubles(3)
    layout.doubles(36, variable=False)
    return FixedLayout(layout)


def wrench_layout(frame_id: str) -> FixedLayout:
    """geometry_msgs/WrenchStamped; fields: force, torque (3 each)."""
    layout = _Layout()
    layout.header(frame_id)
    layout.doubles(3)
    layout.doubles(3)
    return FixedLayout(layout)


def pose_layout(frame_id: str) -> FixedLayout:
    """geometry_msgs/PoseStamped; fields: position (3), orientation (x, y, z, w)."""
    layout = _Layout()
    layout.header(frame_id)
    layout.doubles(3)
    layout.doubles(4)
    return FixedLayout(layout)


class SampledLayout:
    """
    A fixed-layout codec for a message too long to lay out by hand (a TFMessage, a MarkerArray).

    It is found from one sample: ``build(ns, values)`` serializes the message with ``values``
    (float64, in a fixed order) and the stamp ``ns`` in every header; building it once with
    distinct sentinel values shows where each value and stamp lies. Encoding then copies the sample
    and writes the values (one vectorized store) and the stamps.
    """

    _SENTINEL_NS = 0x5EEDBEEF * _NS_PER_S + 0x1234567

    def __init__(self, build, count: int):
        sentinels = np.ldexp(1.0 + np.arange(count) / (count + 1.0), -900)
        sample = bytes(build(self._SENTINEL_NS, sentinels))
        stamp = _STAMP.pack(*divmod(self._SENTINEL_NS, _NS_PER_S))
        self.stamp_offsets = _all_offsets(sample, stamp)
        if not self.stamp_offsets:
            raise ValueError("the sample holds no stamp")
        slots = []
        for value in sentinels:
            offsets = _all_offsets(sample, struct.pack("<d", value))
            if len(offsets) != 1 or (offsets[0] - len(_ENCAPSULATION)) % 8:
                raise ValueError(f"value {value!r} found {len(offsets)} times in the sample")
            slots.append((offsets[0] - len(_ENCAPSULATION)) // 8)
        self.slots = np.array(slots)
        self.template = sample
        self.count = count

    def encode(self, ns: int, values) -> bytes:
        values = np.asarray(values, dtype="<f8").ravel()
        if values.shape != (self.count,):
            raise ValueError(f"expected {self.count} values, got {values.size}")
        buffer = bytearray(self.template)
        doubles = np.frombuffer(buffer, "<f8", (len(buffer) - len(_ENCAPSULATION)) // 8,
                                len(_ENCAPSULATION))
        doubles[self.slots] = values
        stamp = divmod(ns, _NS_PER_S)
        for offset in self.stamp_offsets:
            _STAMP.pack_into(buffer, offset, *stamp)
        return bytes(buffer)


def _all_offsets(data: bytes, pattern: bytes) -> list:
    offsets, start = [], data.find(pattern)
    while start >= 0:
        offsets.append(start)
        start = data.find(pattern, start + 1)
    return offsets
