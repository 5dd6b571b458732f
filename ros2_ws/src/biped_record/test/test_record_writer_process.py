"""
The plant's record written by a process of its own (``biped_record.writer_process``).

The same bytes as the writer in the plant's thread, the same single error on a full disk,
and a record finalized by the writer when the plant dies without warning.
"""
import hashlib
from pathlib import Path
import subprocess
import sys

from biped_record import messages as codec
from biped_record import topics
from biped_record.reader import open_record
from biped_record.writer import RecordWriter
from biped_record.writer_process import RecordWriterProcess, SEND_BYTES, wait_until_written
import numpy as np
import pytest

TEXTS = {"scenario": "name: test\n", "gait": "name: g\n"}


def ticks(count: int):
    """Yield a plausible message sequence: a wrench and a pose a tick, a status now and then."""
    for k in range(count):
        ns = k * 1_000_000
        yield topics.LEADER_WRENCH, codec.wrench_message(ns, np.array([k, -k, 0.5])), ns
        yield topics.INTENDED_POSE, codec.pose_message(ns, np.array([k, 0.0, 0.9]), 0.1), ns
        if k % 100 == 0:
            yield topics.STATUS, codec.status_message(ns, {"state": "running"}, False,
                                                      "running"), ns


def digest(bag: Path) -> tuple:
    return tuple(hashlib.sha256((bag / name).read_bytes()).hexdigest()
                 for name in (f"{bag.name}.mcap", "metadata.yaml"))


def test_the_writer_process_writes_the_very_bytes_of_the_writer_in_the_thread(tmp_path):
    bags = {}
    for name, writer_class in (("thread", RecordWriter), ("process", RecordWriterProcess)):
        bag = tmp_path / name / "run"
        bag.parent.mkdir()
        writer = writer_class(bag, texts=TEXTS)
        for message in ticks(2000):
            writer.write_serialized(*message)
        assert writer.close()
        assert writer.counts[topics.LEADER_WRENCH] == 2000
        bags[name] = bag
    assert digest(bags["process"]) == digest(bags["thread"])
    record = open_record(bags["process"])
    assert record.intact and record.embedded == TEXTS


def test_a_record_the_writer_process_cannot_open_is_an_error_of_the_plant(tmp_path):
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "run.mcap").write_bytes(b"taken")
    with pytest.raises(Exception) as raised:
        RecordWriterProcess(tmp_path / "run", texts=TEXTS)
    assert type(raised.value).__name__ == "RecordWriteError"
    assert "cannot open the record" in str(raised.value)


def test_a_full_disk_in_the_writer_process_is_raised_once_in_the_plant(tmp_path):
    limit = 200_000
    script = f"""
import resource, signal, sys
import numpy as np
from biped_record import messages as codec
from biped_record.writer import RecordWriteError
from biped_record.writer_process import RecordWriterProcess
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, ({limit}, {limit}))   # the writer inherits it
recorder = RecordWriterProcess(sys.argv[1])
raised = 0
for k in range(100000):
    try:
        recorder.write_serialized("/leader/wrench", codec.wrench_message(
            k * 1_000_000, np.zeros(3)), k * 1_000_000)
    except RecordWriteError as err:
        raised += 1
        print(type(err).__name__, err.errno, err)
print("raised", raised)
print("finalized" if recorder.close() else "not finalized")
"""
    done = subprocess.run([sys.executable, "-c", script, str(tmp_path / "run")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0].startswith("RecordWriteError 27 ") and "cannot write the record" in lines[0]
    assert lines[1:] == ["raised 1", "not finalized"], done.stdout
    record = open_record(tmp_path)
    assert not record.intact and record.end_ns is not None


def test_a_plant_killed_without_warning_leaves_its_writer_to_finalize_the_record(tmp_path):
    script = """
import os, signal, sys
from pathlib import Path
sys.path.insert(0, sys.argv[2])
from test_record_writer_process import TEXTS, ticks
from biped_record.writer_process import RecordWriterProcess
recorder = RecordWriterProcess(sys.argv[1], texts=TEXTS)
for message in ticks(3000):
    recorder.write_serialized(*message)
print(recorder.counts["/leader/wrench"], flush=True)
os.kill(os.getpid(), signal.SIGKILL)
"""
    bag = tmp_path / "run"
    done = subprocess.run([sys.executable, "-c", script, str(bag), str(Path(__file__).parent)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == -9, done.stderr
    assert done.stdout.strip() == "3000"
    assert wait_until_written(bag, timeout=60)
    record = open_record(bag)
    assert record.intact and (bag / "metadata.yaml").exists()
    clocks = [m.log_time for _, channel, m in record.messages()
              if channel.topic == "/leader/wrench"]
    # Lost: what the plant had gathered but not yet handed over, under SEND_BYTES.
    assert clocks == [k * 1_000_000 for k in range(len(clocks))]
    tick_bytes = len(codec.wrench_message(0, np.zeros(3))) + len(codec.pose_message(
        0, np.zeros(3), 0.0))
    assert 3000 - len(clocks) <= SEND_BYTES // tick_bytes + 1, len(clocks)
