"""
Open a run's record through one checked reader.

``open_record`` reads the whole file once as a stream (the ``mcap`` package's
``StreamReader``) and checks what the file claims about itself: the magic at both ends, the
CRC of every chunk, of the data section and of the summary, that a summary is there. An
intact record is then read through the summary's index; a damaged one is either refused
(:class:`RecordError`, one line naming the file and what is wrong) or, where the chunks
before the damage are intact, read up to the damage, with a one-line note saying so
(``biped_record.recovery`` rewrites such a record as a finalized one).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
import struct
import zlib

from biped_description.fields import FieldError
from biped_description.yaml_file import MAX_FILE_BYTES, parse
from mcap.data_stream import ReadDataStream
from mcap.exceptions import EndOfFile, McapError, RecordLengthLimitExceeded
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Footer, Message, Metadata, Schema
from mcap.stream_reader import (breakup_chunk, CRCValidationError, get_chunk_data_stream,
                                StreamReader)
from zstandard import ZstdError

MAGIC = b"\x89MCAP0\r\n"
CLOCK = "/clock"


class RecordError(Exception):
    """A record that cannot be read at all: the text is one line naming the file."""


def bag_file(run) -> Path:
    """Return the .mcap file of a run directory, its ``run/`` directory or the file itself."""
    run = Path(run)
    if run.is_file():
        return run
    for candidate in (run, run / "run"):
        files = sorted(candidate.glob("*.mcap")) if candidate.is_dir() else []
        if files:
            return files[0]
    if not run.exists():
        raise RecordError(f"{run}: no such file or directory")
    raise RecordError(f"{run}: no .mcap file (give a run directory or a .mcap file)")


@dataclass
class RecordFile:
    """
    What the check found.

    ``problem`` is None for an intact record; otherwise the chunks at ``chunk_offsets`` (those
    before the damage) are what can be read.
    """

    path: Path
    problem: str | None = None
    #: Texts embedded by the recorder (name -> text): the scenario and the gait.
    embedded: dict = field(default_factory=dict)
    chunk_offsets: list = field(default_factory=list)
    #: Messages outside any chunk (none in the plant's records, legal in MCAP).
    loose_records: list = field(default_factory=list)
    #: Log time [ns] of the last message in the readable part (None: no message).
    end_ns: int | None = None

    @property
    def intact(self) -> bool:
        return self.problem is None

    def topic_types(self) -> dict:
        """Map the topic of every channel of the readable part to its ROS type name."""
        if self.intact:
            with open(self.path, "rb") as stream:
                summary = make_reader(stream).get_summary()
            return {channel.topic: summary.schemas[channel.schema_id].name
                    for channel in summary.channels.values()}
        schemas, channels = self._definitions()
        return {channel.topic: schemas[channel.schema_id].name
                for channel in channels.values() if channel.schema_id in schemas}

    def _definitions(self, found=None):
        """
        Return (schemas, channels) by id, from the readable chunks.

        Their messages go into ``found``, a list, if given.
        """
        schemas, channels = {}, {}
        with open(self.path, "rb") as stream:
            for offset in self.chunk_offsets:
                stream.seek(offset + 1 + 8)
                chunk = Chunk.read(ReadDataStream(stream))
                for record in breakup_chunk(chunk, validate_crc=True):
                    if isinstance(record, Schema):
                        schemas[record.id] = record
                    elif isinstance(record, Channel):
                        channels[record.id] = record
                    elif found is not None and isinstance(record, Message):
                        found.append(record)
        for record in self.loose_records:
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif found is not None:
                found.append(record)
        return schemas, channels

    def messages(self, topics=None, log_time_order: bool = True):
        """
        Yield (schema, channel, message) of the readable part.

        In log-time order (ties in file order) or in file order; chunk CRCs are checked again as
        chunks are read.
        """
        wanted = None if topics is None else set(topics)
        if self.intact:
            with open(self.path, "rb") as stream:
                reader = make_reader(stream, validate_crcs=True)
                yield from reader.iter_messages(
                    topics=sorted(wanted) if wanted is not None else None,
                    log_time_order=log_time_order)
            return
        found = []
        schemas, channels = self._definitions(found)
        if log_time_order:
            found.sort(key=lambda message: message.log_time)
        for message in found:
            channel = channels.get(message.channel_id)
            if channel is not None and (wanted is None or channel.topic in wanted):
                yield schemas.get(channel.schema_id), channel, message

    def note(self) -> str:
        """One line: what is wrong and what is read instead ('' for an intact record)."""
        if self.intact:
            return ""
        until = (f", up to t = {self.end_ns * 1e-9:.3f} s" if self.end_ns is not None
                 else "")
        return (f"{self.path}: {self.problem}; reading what is intact: "
                f"{len(self.chunk_offsets)} chunks{until}")


def _embedded(metadata: dict) -> dict:
    """
    Return the embedded texts (scenario, gait).

    The rosbag2 custom data of a finalized record, else the metadata record the recorder writes
    first.
    """
    from biped_record.writer import EMBEDDED_METADATA

    info = metadata.get("rosbag2", {}).get("serialized_metadata")
    if info:
        # Read as every file the project is given: a record may come from anyone.
        if len(info) > MAX_FILE_BYTES:
            raise FieldError(f"larger than the cap of {MAX_FILE_BYTES} bytes")
        document = parse(info)
        custom = document.get("custom_data") if isinstance(document, dict) else None
        if isinstance(custom, dict):
            return {str(name): text for name, text in custom.items() if isinstance(text, str)}
    return dict(metadata.get(EMBEDDED_METADATA, {}))


def _check_summary_crc(stream, footer: Footer, footer_end: int) -> str | None:
    if footer.summary_start == 0:
        return "no summary (the record was not finalized)"
    if footer.summary_crc == 0:
        return None
    # The CRC covers the summary section and the footer up to its own CRC field.
    stream.seek(footer.summary_start)
    covered = stream.read(footer_end - 4 - footer.summary_start)
    stream.seek(footer_end)
    if zlib.crc32(covered) != footer.summary_crc:
        return "summary CRC mismatch (its index is damaged)"
    return None


def open_record(run, salvage: bool = True, progress=None) -> RecordFile:
    """
    Check a record and say how it can be read.

    RecordError (one line) for a missing, empty, non-MCAP or unreadable file, and for a damaged one
    unless ``salvage``. ``progress(text)``: told how far the check is, about once a second
    (None: silent): it reads the whole file.
    """
    from biped_record.progress import Progress

    told = Progress(progress)
    path = bag_file(run)
    size = path.stat().st_size
    if size == 0:
        raise RecordError(f"{path}: empty file (0 bytes), not an MCAP record")
    record = RecordFile(path)
    metadata, chunks, offset, problem = {}, 0, len(MAGIC), None
    with open(path, "rb") as stream:
        start = stream.read(len(MAGIC))
        if start != MAGIC:
            raise RecordError(f"{path}: not an MCAP file (it starts with {start[:8]!r}, "
                              f"not the MCAP magic)")
        stream.seek(0)
        reader = StreamReader(stream, emit_chunks=True, validate_crcs=True,
                              record_size_limit=size)
        try:
            for item in reader.records:
                end = stream.tell()
                told.every(lambda: f"checking {path}: {end / size:.0%} read")
                if isinstance(item, Chunk):
                    chunks += 1
                    try:
                        get_chunk_data_stream(item, validate_crc=True)
                    except (McapError, ValueError, ZstdError) as err:   # CRC, compression
                        # A damaged zstd chunk may not decompress at all, before its CRC.
                        problem = f"chunk {chunks} (byte {offset}) is damaged: {err}"
                        break
                    record.chunk_offsets.append(offset)
                    record.end_ns = max(record.end_ns or 0, item.message_end_time)
                elif isinstance(item, (Schema, Channel, Message)):
                    record.loose_records.append(item)
                    if isinstance(item, Message):
                        record.end_ns = max(record.end_ns or 0, item.log_time)
                elif isinstance(item, Metadata):
                    metadata[item.name] = item.metadata
                elif isinstance(item, Footer):
                    problem = _check_summary_crc(stream, item, end)
                offset = end
        except (EndOfFile, RecordLengthLimitExceeded):
            problem = (f"truncated after {chunks} chunks: the file ends inside the record "
                       f"at byte {offset} (no summary: the record was not finalized)")
        except CRCValidationError as err:
            problem = f"data section CRC mismatch: a byte before {offset} is damaged ({err})"
        except (McapError, ValueError, struct.error, UnicodeDecodeError, MemoryError) as err:
            problem = f"unreadable record at byte {offset} ({type(err).__name__}: {err})"
    record.problem = problem
    try:
        record.embedded = _embedded(metadata)
    except FieldError as err:
        record.problem = problem or f"its rosbag2 metadata record is unreadable ({err})"
    if record.intact:
        return record
    if not salvage:
        raise RecordError(f"{path}: {record.problem}")
    if not record.chunk_offsets and not any(isinstance(r, Message)
                                            for r in record.loose_records):
        raise RecordError(f"{path}: {record.problem}; nothing before it can be read")
    return record
