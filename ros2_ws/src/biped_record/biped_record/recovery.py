"""
Recover a record cut short: rewrite what is intact as a finalized record.

A plant killed without warning, or a full disk, leaves a record without its summary and
index (or damaged after some point). ``recover`` reads it through the checked reader, up to
the damage, and writes it anew through the plant's own writer (summary, index, CRCs,
``metadata.yaml``), keeping the original next to it.
"""
from __future__ import annotations

import os
import shutil

from biped_record.progress import Progress
from biped_record.reader import bag_file, CLOCK, open_record, RecordError
from biped_record.topics import TYPES
from biped_record.writer import RecordWriteError, RecordWriter
from biped_record.writer_process import wait_until_written

#: Suffix of the original file that ``recover`` keeps next to the rewritten one.
KEPT_SUFFIX = ".before-recover"


def recover(run, progress=None) -> str:
    """
    Rewrite a record that was not finalized (or is damaged) from what is intact.

    The result is a finalized record with summary, index, CRCs and ``metadata.yaml``; the original
    is kept as ``<file>.before-recover``. Returns one line saying what was done.
    ``progress(text)``: told how far the rewriting is, about once a second (None: silent).
    """
    try:
        return _recover(run, progress)
    except RecordWriteError as err:
        # The recovered copy goes next to the original: on a full disk it cannot be written.
        raise RecordError(f"cannot write the recovered record: {err}") from None


def _recover(run, progress=None) -> str:
    told = Progress(progress)
    # A plant that died leaves its writer process finishing the record: that comes first.
    if not wait_until_written(bag_file(run).parent):
        raise RecordError(f"{bag_file(run)}: its writer process still writes it")
    source = open_record(run, progress=progress)
    bag = source.path.parent
    if source.intact and (bag / "metadata.yaml").exists():
        return f"{source.path}: intact and finalized; nothing to recover"
    work = bag.parent / f".{bag.name}.recovering"
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir()
    try:
        # The writer names its file after its directory: the original file's name.
        recorder = RecordWriter(work / source.path.stem, texts=source.embedded)
        written, ticks = 0, 0
        for _, channel, message in source.messages(log_time_order=False):
            told.every(lambda: f"rewriting: t = {message.log_time * 1e-9:.1f} s")
            if channel.topic not in TYPES:
                raise RecordError(f"{source.path}: topic {channel.topic} is not one of a "
                                  f"run's; not a record of the plant")
            recorder.write_serialized(channel.topic, message.data, message.log_time)
            written += 1
            ticks += channel.topic == CLOCK
        if not recorder.close():
            raise RecordError(f"{source.path}: cannot write the recovered record: "
                              f"{recorder.failure}")
        kept = source.path.with_name(source.path.name + KEPT_SUFFIX)
        kept.unlink(missing_ok=True)
        os.link(source.path, kept)
        os.replace(work / source.path.stem / source.path.name, source.path)
        os.replace(work / source.path.stem / "metadata.yaml", bag / "metadata.yaml")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    until = f" up to t = {source.end_ns * 1e-9:.3f} s" if source.end_ns is not None else ""
    why = source.problem or "metadata.yaml missing"
    return (f"{source.path}: {why}; recovered {written} messages ({ticks} ticks{until}) "
            f"into a finalized record, the original kept as {kept.name}")
