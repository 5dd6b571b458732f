"""
The plant's record written by a process of its own, beside the plant instead of in its ticks.

In the plant's thread, writing the record cost every tick the ``mcap`` writer's Python work
for each message and, once every ``FLUSH_INTERVAL_NS``, the chunk's zstd compression, all in
series with the lock-step exchange (docs/performance.md). A thread would not take that off
the tick: the writer's Python work holds the interpreter lock the tick then waits for. A
process of its own holds nothing the plant needs: the plant hands it the messages through a
pipe, a few ticks' worth per write (``SEND_BYTES``), and goes on; the writer process runs
the very ``RecordWriter`` the plant ran before, message for message in the same order, so
the file is byte for byte the one the plant would have written itself.

**Loss.** The plant's messages reach the writer within ``SEND_BYTES``. A plant killed
without warning closes the pipe; the writer then writes what it received and finalizes the
record: nothing is lost but the messages not yet handed over (under ``SEND_BYTES``). Killed
together (a SIGKILL of the process group), the two lose at most what the pipe held and the
writer's flush interval in progress. **Failure.** A write that fails in the writer (a full
disk, the file size limit) ends it; the plant learns of it at its next hand-over and raises
the same :class:`RecordWriteError` once, as the writer in its own thread did.

The pipe carries frames of (topic index, time [ns], length) then the message's bytes; the
writer process answers on its stdout one line when the record is open and one when it ends
(``OPENED``; ``FINALIZED``, or ``FAILED <errno> <text>``).
"""
from __future__ import annotations

import fcntl
import json
from pathlib import Path
import selectors
import signal
import struct
import subprocess
import sys
import time

from biped_record.topics import TYPES
from biped_record.writer import RecordWriteError, RecordWriter

#: Bytes of messages the plant gathers before it hands them to the writer (about a tick).
SEND_BYTES = 4096
#: Each message's frame header: topic index, time [ns], length [bytes].
FRAME = struct.Struct("<Hqi")
TOPICS = tuple(TYPES)
_INDEX = {topic: index for index, topic in enumerate(TOPICS)}
OPENED, FINALIZED, FAILED = "opened", "finalized", "failed"
#: How long the plant waits for the writer to open the record, or to finalize it [s].
START_TIMEOUT, CLOSE_TIMEOUT = 60.0, 120.0


class RecordWriterProcess:
    """
    :class:`RecordWriter`'s interface, the writing done by a child process.

    ``path``, ``embed`` and ``texts`` as :class:`RecordWriter`'s; the embedded files are
    read here, so that a missing one is this process's error.
    """

    def __init__(self, path: str | Path, embed: dict | None = None,
                 texts: dict | None = None):
        self.path = Path(path)
        custom = {name: Path(file).read_text() for name, file in (embed or {}).items()}
        custom.update(texts or {})
        self.counts = dict.fromkeys(TYPES, 0)
        #: mirror(topic, data, ns): also given every message written (a live view).
        self.mirror = None
        self.failure: RecordWriteError | None = None
        self._pending = bytearray()
        # A session of its own: a Ctrl-C or a hang-up of the plant's terminal does not reach
        # it; it ends when the plant's pipe closes.
        self._child = subprocess.Popen(
            [sys.executable, "-m", "biped_record.writer_process", str(self.path)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, start_new_session=True)
        try:
            self._child.stdin.write(json.dumps(custom).encode() + b"\n")
            self._child.stdin.flush()
        except OSError:
            pass        # the writer ended at once: its answer says why
        answer = self._answer(START_TIMEOUT)
        if answer != OPENED:
            self._end_child()
            raise self._failure_from(answer)
        self._open = True

    def write_serialized(self, topic: str, data: bytes, time_ns: int) -> None:
        if not self._open:
            return
        self._pending += FRAME.pack(_INDEX[topic], time_ns, len(data))
        self._pending += data
        self.counts[topic] += 1
        if self.mirror is not None:
            self.mirror(topic, data, int(time_ns))
        if len(self._pending) >= SEND_BYTES:
            self._send()

    def _send(self) -> None:
        try:
            self._child.stdin.write(self._pending)
            self._child.stdin.flush()
        except OSError:          # the writer ended: it says why on its stdout
            self._open = False
            try:
                self._child.stdin.close()
            except OSError:
                pass
            self.failure = self._failure_from(self._answer(CLOSE_TIMEOUT))
            self._end_child()
            raise self.failure from None
        finally:
            self._pending.clear()

    def close(self) -> bool:
        """Hand over what is left, let the writer finalize; False if it could not."""
        if self._open:
            self._open = False
            try:
                if self._pending:
                    self._child.stdin.write(self._pending)
                self._child.stdin.close()
            except OSError:
                pass        # the writer ended early: its last line says why
            answer = self._answer(CLOSE_TIMEOUT)
            self._end_child()
            if answer != FINALIZED:
                self.failure = self._failure_from(answer)
        return self.failure is None

    def _end_child(self) -> None:
        for pipe in (self._child.stdin, self._child.stdout):
            try:
                pipe.close()
            except OSError:
                pass
        self._child.wait()

    def _answer(self, timeout: float) -> str:
        """Return the writer's next line (its state), or why there is none."""
        with selectors.DefaultSelector() as selector:
            selector.register(self._child.stdout, selectors.EVENT_READ)
            if not selector.select(timeout):
                self._child.kill()
                return f"{FAILED} 0 the record's writer did not answer within {timeout:.0f} s"
        line = self._child.stdout.readline().decode(errors="replace").strip()
        return line or f"{FAILED} 0 the record's writer ended (exit code {self._child.wait()})"

    def _failure_from(self, answer: str) -> RecordWriteError:
        _, errno_text, text = (answer.split(" ", 2) + ["", ""])[:3]
        return RecordWriteError(text or answer, int(errno_text) if errno_text.isdigit()
                                and int(errno_text) else None)


def wait_until_written(bag: Path, timeout: float = CLOSE_TIMEOUT) -> bool:
    """
    Wait until no writer process holds a record of ``bag`` (a rosbag2 directory) [s].

    A plant that dies leaves its writer finalizing the record; whoever reads or recovers it
    next waits for that first. False if a writer still holds it after ``timeout``.
    """
    deadline = time.monotonic() + timeout
    for path in sorted(Path(bag).glob("*.mcap")):
        with path.open("rb") as record:
            while True:
                try:
                    fcntl.flock(record, fcntl.LOCK_SH | fcntl.LOCK_NB)
                    break
                except BlockingIOError:
                    if time.monotonic() > deadline:
                        return False
                    time.sleep(0.05)
    return True


def _serve(path: str) -> int:
    """Be the writer process: open the record, write every frame received, finalize at EOF."""
    # Its life is the plant's: it ends when the pipe closes, whatever signal the group gets.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)     # a failed write, not a killed process
    source, answer = sys.stdin.buffer, sys.stdout

    def say(line: str) -> None:
        try:
            answer.write(line + "\n")
            answer.flush()
        except OSError:     # the plant has gone: the record itself is what it leaves
            pass

    def failed(error: RecordWriteError) -> int:
        say(f"{FAILED} {error.errno or 0} {error}")
        return 1
    try:
        writer = RecordWriter(path, texts=json.loads(source.readline()))
    except RecordWriteError as error:
        return failed(error)
    except Exception as error:  # noqa: BLE001 - e.g. rosbags refusing an existing directory
        say(f"{FAILED} 0 {path}: cannot open the record: {error}")
        return 1
    # Held until this process ends, however it ends: see wait_until_written.
    lock = open(writer.path / f"{writer.path.name}.mcap", "rb")
    fcntl.flock(lock, fcntl.LOCK_EX)
    say(OPENED)
    write, header, buffer = writer.write_serialized, FRAME.size, b""
    try:
        while chunk := source.read1(1 << 16):
            buffer += chunk
            at, end = 0, len(buffer)
            while end - at >= header:
                index, time_ns, length = FRAME.unpack_from(buffer, at)
                if end - at - header < length:
                    break
                start = at + header
                write(TOPICS[index], buffer[start:start + length], time_ns)
                at = start + length
            buffer = buffer[at:]
    except RecordWriteError as error:
        writer.close()
        return failed(error)
    except Exception as error:  # noqa: BLE001 - a bad frame: keep what was written
        writer.close()
        say(f"{FAILED} 0 {path}: the record's writer failed: {error!r}")
        return 1
    if not writer.close():
        return failed(writer.failure)
    say(FINALIZED)
    return 0


if __name__ == "__main__":
    sys.exit(_serve(sys.argv[1]))
