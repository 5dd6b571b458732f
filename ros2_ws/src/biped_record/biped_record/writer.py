"""
Record a run to MCAP in the rosbag2 layout (``ros2 bag play`` takes the directory).

Messages are written as the serialized bytes the plant publishes or accepts, with log time
= sim time, so the record is lossless and deterministic. ``close`` finalizes the file and
writes ``metadata.yaml``; the plant node calls it on every way out (normal end, abort,
Ctrl-C, SIGTERM).

rosbags' ``Writer`` keeps the rosbag2 side (connections, message definitions, QoS, the
``rosbag2`` metadata record and ``metadata.yaml``, whose ``ros_distro`` is set to the
distro whose message definitions the record carries, ``jazzy``, where rosbags writes its
own name); the file itself is written by the ``mcap`` package's ``Writer``, which computes
the CRC of every chunk, of the data section and of the summary (rosbags writes zeros there,
so a flipped byte went unnoticed).

**Compression.** Every chunk is compressed with zstd (``CHUNK_COMPRESSION``), which
rosbag2's MCAP storage, Foxglove and every MCAP reader read: a record is several times
smaller than uncompressed (the message indexes beside the chunks, which rosbags and
Foxglove's indexed reader need, stay uncompressed). It is done as each chunk closes. The
plant runs this writer in a process of its own (``biped_record.writer_process``), so that
neither the compression nor the writing is in its ticks; ``biped recover`` runs it in its
own thread. Records written uncompressed before are read as ever (each chunk says how it is
compressed).

**Bounded loss.** Every ``FLUSH_INTERVAL_NS`` of sim time (10 ms: 10 ticks at 1 kHz) the
chunk in progress is closed and handed to the operating system, and no chunk grows beyond
``CHUNK_SIZE`` (64 KiB). A writer killed without warning (SIGKILL, a crash) therefore
loses at most the messages since the last flush: at most 10 ticks at 1 kHz (their size:
docs/performance.md, "The record"), never more than 64 KiB plus one
message. The file is then left without its summary and index; ``biped recover`` (or
``biped run`` itself, when the plant died) rewrites it from what is intact. The scenario
and the gait are also written in a metadata record at the start of the file
(``EMBEDDED_METADATA``), so a file cut short still says what was run. The flush does not
``fsync``: a power cut may lose what the operating system had not yet written.
"""
from __future__ import annotations

from contextlib import contextmanager
import errno
from pathlib import Path
import re

from biped_record.topics import LATCHED, TYPES
import mcap
from mcap.writer import CompressionType
from mcap.writer import Writer as McapFileWriter
from rosbags.interfaces import (MessageDefinitionFormat, Qos, QosDurability, QosHistory,
                                QosLiveliness, QosReliability, QosTime)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

#: The QoS of a transient-local topic (/tf_static, /robot_description) in the record, so
#: that a replay latches them as robot_state_publisher does (``biped_lockstep.qos.LATCHED_QOS``
#: as rosbag2 describes it).
_FOREVER = QosTime(sec=2147483647, nsec=4294967295)
RECORD_LATCHED_QOS = (Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE,
                          QosDurability.TRANSIENT_LOCAL, _FOREVER, _FOREVER,
                          QosLiveliness.AUTOMATIC, _FOREVER, False),)

#: Sim time between two hand-overs of the record to the operating system [ns].
FLUSH_INTERVAL_NS = 10_000_000
#: The largest chunk [bytes]: bounds the loss whatever the control rate.
CHUNK_SIZE = 64 * 1024
#: The metadata record written first, with the embedded texts (name -> text).
EMBEDDED_METADATA = "biped_custom_data"
#: How every chunk is compressed (rosbag2's MCAP storage reads zstd chunks); NONE only to
#: measure what compression costs (bench/bench_record.py).
CHUNK_COMPRESSION = CompressionType.ZSTD


#: The ROS distro of the record's message definitions (rosbags' Jazzy typestore), which
#: rosbag2 writes as ``ros_distro`` in the bag's metadata.
ROS_DISTRO = "jazzy"
#: rosbags' value of that field: its own name.
_ROSBAGS_DISTRO = re.compile(r"^(\s*)ros_distro: rosbags$", re.MULTILINE)


def with_distro(metadata: str) -> str:
    """
    Return rosbag2 metadata (YAML) with the record's ``ros_distro`` in place of rosbags'.

    The key is a line of its own (every text under ``custom_data`` is one quoted scalar, its
    line breaks escaped), so only that line changes and the rest stays as rosbags wrote it.
    """
    replaced, count = _ROSBAGS_DISTRO.subn(rf"\1ros_distro: {ROS_DISTRO}", metadata)
    if count != 1:
        raise ValueError(f"rosbag2 metadata without rosbags' ros_distro line ({count} found)")
    return replaced


class RecordWriteError(Exception):
    """
    The record could not be written (disk full, file size limit, I/O error).

    What was flushed before stays readable and recoverable. ``errno``: the operating system's.
    """

    def __init__(self, text: str, errno_value: int | None = None):
        super().__init__(text)
        self.errno = errno_value


class _CheckedMcapStorage:
    """rosbags' MCAP storage interface over the ``mcap`` package's Writer (CRCs on)."""

    def __init__(self, path: Path, _compression):
        self.path = path / f"{path.name}.mcap"
        self._file = self.path.open("xb")
        self.writer = McapFileWriter(self._file, chunk_size=CHUNK_SIZE,
                                     compression=CHUNK_COMPRESSION, enable_crcs=True,
                                     enable_data_crcs=True)
        self.writer.start(profile="ros2", library=f"biped_record, mcap {mcap.__version__}")
        self._schemas, self._channels = {}, {}

    def add_msgtype(self, connection) -> None:
        encoding = ("ros2msg" if connection.msgdef.format == MessageDefinitionFormat.MSG
                    else "ros2idl")
        self._schemas[connection.msgtype] = self.writer.register_schema(
            connection.msgtype, encoding, connection.msgdef.data.encode())

    def add_connection(self, connection, offered_qos_profiles: str) -> None:
        self._channels[connection.id] = self.writer.register_channel(
            connection.topic, connection.ext.serialization_format,
            self._schemas[connection.msgtype], {"offered_qos_profiles": offered_qos_profiles})

    def write(self, connection, timestamp: int, data: bytes) -> None:
        self.writer.add_message(self._channels[connection.id], timestamp, data, timestamp)

    def close(self, _version: int, metadata: str) -> None:
        self.writer.add_metadata("rosbag2", {"serialized_metadata": with_distro(metadata)})
        self.writer.finish()
        self._file.close()

    def abort(self) -> None:
        try:
            self._file.close()
        except OSError:
            pass   # the buffered tail cannot be written either; the flushed part stays


class _CheckedWriter(Writer):
    STORAGE_PLUGINS = {StoragePlugin.MCAP: _CheckedMcapStorage}


class RecordWriter:
    """
    A rosbag2 (MCAP storage) directory at ``path``, which must not exist yet.

    After a failed write (:class:`RecordWriteError`, raised once) the recorder drops every
    further message: the run can still end cleanly and say why.
    """

    def __init__(self, path: str | Path, embed: dict | None = None,
                 texts: dict | None = None):
        """
        Open the record, embedding the scenario and the gait.

        ``embed``: name -> file whose text goes into the bag's custom data (the scenario and the
        gait), so the recording alone describes the run; ``texts``: name -> text, the same for
        texts already read (``biped recover`` passes those of the original).
        """
        self.path = Path(path)
        custom = {name: Path(file).read_text() for name, file in (embed or {}).items()}
        custom.update(texts or {})
        typestore = get_typestore(Stores.ROS2_JAZZY)
        self._writer = _CheckedWriter(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        for name, text in custom.items():
            self._writer.set_custom_data(name, text)
        self._open = False
        self.failure: RecordWriteError | None = None
        with self._writing("open"):
            self._writer.open()
            self._storage = self._writer.storage
            if custom:
                self._storage.writer.add_metadata(EMBEDDED_METADATA, custom)
            self._connections = {topic: self._writer.add_connection(
                topic, kind, typestore=typestore,
                offered_qos_profiles=RECORD_LATCHED_QOS if topic in LATCHED else ())
                for topic, kind in TYPES.items()}
            self._storage.writer.flush()
        self.counts = dict.fromkeys(TYPES, 0)
        self._flush_at = 0
        #: mirror(topic, data, ns): also given every message written (a live view).
        self.mirror = None
        self._open = True

    @contextmanager
    def _writing(self, what: str):
        """Turn an OSError into one RecordWriteError naming the file; close it as it is."""
        try:
            yield
        except RecordWriteError:
            raise
        except OSError as error:
            self._open = False
            reason = ("a full disk or the file size limit"
                      if error.errno in (errno.EFBIG, errno.ENOSPC) else "an I/O error")
            self.failure = RecordWriteError(
                f"{self.path}: cannot {what} the record ({reason}: "
                f"{error.strerror or error})", error.errno)
            storage = getattr(self, "_storage", None)
            if storage is not None:
                storage.abort()
            raise self.failure from error

    def write_serialized(self, topic: str, data: bytes, time_ns: int) -> None:
        if not self._open:
            return
        with self._writing("write"):
            if time_ns >= self._flush_at:
                # What came before this interval goes to the OS now: a kill loses no more.
                self._storage.writer.flush()
                self._flush_at = (time_ns // FLUSH_INTERVAL_NS + 1) * FLUSH_INTERVAL_NS
            # The storage's own write: the writer's checks compare the connection against
            # every connection of the bag, per message, and these are the bag's own.
            connection = self._connections[topic]
            self._storage.write(connection, int(time_ns), data)
            self._writer.counts[connection.id] += 1
        self.counts[topic] += 1
        if self.mirror is not None:
            self.mirror(topic, data, int(time_ns))

    def _write_distro(self) -> None:
        """Put the record's distro into ``metadata.yaml`` (rosbags wrote its own name)."""
        metadata = self._writer.metapath
        fixed = metadata.with_suffix(".yaml.tmp")
        fixed.write_text(with_distro(metadata.read_text()))
        fixed.replace(metadata)

    def close(self) -> bool:
        """
        Finalize the file (summary, index, CRCs) and write ``metadata.yaml``.

        False if the record could not be finalized (``failure`` says why).
        """
        if self._open:
            self._open = False
            try:
                with self._writing("finalize"):
                    self._writer.close()
                    self._write_distro()
            except RecordWriteError:
                pass
        return self.failure is None
