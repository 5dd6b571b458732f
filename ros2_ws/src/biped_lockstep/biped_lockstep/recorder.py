"""Record a run to MCAP in the rosbag2 layout (``ros2 bag play`` takes the directory).

Messages are written as the serialized bytes the plant publishes or accepts, with log time
= sim time, so the record is lossless and deterministic. ``close`` finalizes the file and
writes ``metadata.yaml``; the plant node calls it on every way out (normal end, abort,
Ctrl-C, SIGTERM).
"""
from __future__ import annotations

from pathlib import Path

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from biped_lockstep.topics import TYPES


class Recorder:
    """A rosbag2 (MCAP storage) directory at ``path``, which must not exist yet."""

    def __init__(self, path: str | Path, embed: dict | None = None):
        """``embed``: name -> file whose text goes into the bag's custom data (the scenario
        and the gait), so the recording alone describes the run."""
        self.path = Path(path)
        typestore = get_typestore(Stores.ROS2_JAZZY)
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        for name, file in (embed or {}).items():
            self._writer.set_custom_data(name, Path(file).read_text())
        self._writer.open()
        self._connections = {topic: self._writer.add_connection(topic, kind,
                                                                typestore=typestore)
                             for topic, kind in TYPES.items()}
        self.counts = {topic: 0 for topic in TYPES}
        self._open = True

    def write_serialized(self, topic: str, data: bytes, time_ns: int) -> None:
        if self._open:
            self._writer.write(self._connections[topic], int(time_ns), data)
            self.counts[topic] += 1

    def close(self) -> None:
        if self._open:
            self._open = False
            self._writer.close()
