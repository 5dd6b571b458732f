"""
The record as a file.

CRCs, one checked reader with one-line refusals, recovery after a killed plant or a full disk,
strict JSON, and a replay that delivers everything.

Every process that starts ROS nodes runs with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a
domain id of its test's own.
"""
import json
from pathlib import Path
import resource
import shutil
import signal
import subprocess
import sys
import threading
import time

from biped_bringup import cli, runner
from biped_bringup.runner import DomainReservation, run_scenario, RunResult
from biped_bringup.scenario import load_scenario
from biped_record import messages as codec
from biped_record.exit_codes import CommandExit
from biped_record.reader import open_record
from biped_record.recovery import KEPT_SUFFIX
from biped_record.summary import summarize, summary_json
from biped_record.writer import FLUSH_INTERVAL_NS, RecordWriter
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
import numpy as np
import pytest

#: Ticks a SIGKILL may lose: those of the flush interval in progress (1 kHz).
LOSS_BOUND_TICKS = FLUSH_INTERVAL_NS // 1_000_000


@pytest.fixture(scope="module")
def scenario():
    return load_scenario()


@pytest.fixture(scope="module")
def small_run(scenario, tmp_path_factory):
    """Record a real run of 0.3 s (the three nodes in one process)."""
    out = tmp_path_factory.mktemp("small")
    result = run_scenario(scenario, out, duration=0.3, compose=True)
    assert result.plant_code == 0, (out / "logs" / "biped_sim.log").read_text()
    return result


def clock_ticks(path) -> list:
    """Return the ticks [ms] of the /clock messages of an intact record, read with CRC checks."""
    with open(path, "rb") as stream:
        reader = make_reader(stream, validate_crcs=True)
        return [message.log_time // 1_000_000 for _, _, message
                in reader.iter_messages(topics=["/clock"])]


def test_every_crc_is_written_and_checks_out(small_run):
    path = next(small_run.bag.glob("*.mcap"))
    records = list(StreamReader(open(path, "rb"), validate_crcs=True, emit_chunks=True)
                   .records)
    chunks = [r for r in records if type(r).__name__ == "Chunk"]
    data_end = next(r for r in records if type(r).__name__ == "DataEnd")
    footer = next(r for r in records if type(r).__name__ == "Footer")
    assert chunks and all(chunk.uncompressed_crc != 0 for chunk in chunks)
    assert data_end.data_section_crc != 0 and footer.summary_crc != 0
    assert len(chunks) >= 300 // LOSS_BOUND_TICKS   # one chunk per flush interval
    assert clock_ticks(path) == list(range(300))
    record = open_record(small_run.bag)
    assert record.intact and set(record.embedded) == {"gait", "scenario"}


#: A record as the plant wrote it before its chunks were compressed (0.02 s of the steering
#: scenario, made by commit dddb2fe): what a record of that time holds, metadata.yaml too.
UNCOMPRESSED_RUN = Path(__file__).parent / "data" / "uncompressed_run"


def chunk_records(path) -> list:
    """Return the Chunk records of an MCAP file, read as a stream with every CRC checked."""
    with open(path, "rb") as stream:
        return [record for record in StreamReader(stream, validate_crcs=True,
                                                  emit_chunks=True).records
                if type(record).__name__ == "Chunk"]


def read_by_rosbags(bag: Path) -> dict:
    """
    Return topic -> messages of a rosbag2 directory, each decoded by rosbags.

    rosbags has a reader of its own, for metadata.yaml and MCAP with its chunks, and a CDR
    decoder of its own with Jazzy's message definitions (tf2_msgs too).
    """
    from rosbags.rosbag2 import Reader
    from rosbags.serde import SerdeError
    from rosbags.typesys import get_typestore, Stores

    store = get_typestore(Stores.ROS2_JAZZY)
    decoded = {}
    with Reader(bag) as reader:
        for connection, _, data in reader.messages():
            try:
                message = store.deserialize_cdr(data, connection.msgtype)
            except SerdeError:
                # rclpy's serializer (Fast CDR) aligns the empty effort array of a JointState
                # with velocities to 8 bytes: 4 zero bytes more than rosbags allows at the end.
                assert connection.topic == "/joint_states" and data[-4:] == bytes(4)
                message = store.deserialize_cdr(data[:-4], connection.msgtype)
            decoded.setdefault(connection.topic, []).append(message)
        assert reader.message_count == sum(len(found) for found in decoded.values())
    return decoded


def test_every_chunk_is_zstd_compressed_and_an_independent_reader_decodes_it_all(small_run):
    from biped_description.yaml_file import parse
    from biped_record.writer import ROS_DISTRO

    path = next(small_run.bag.glob("*.mcap"))
    chunks = chunk_records(path)
    assert chunks and {chunk.compression for chunk in chunks} == {"zstd"}
    # Compressed, the steering scenario's ticks take less than a third of their size.
    assert sum(len(chunk.data) for chunk in chunks) * 3 < sum(
        chunk.uncompressed_size for chunk in chunks)
    decoded = read_by_rosbags(small_run.bag)
    assert [message.clock.nanosec for message in decoded["/clock"]] == [
        k * 1_000_000 for k in range(300)]
    assert decoded["/tf"][0].transforms and decoded["/robot_description"][0].data
    recorded = {}
    for _, channel, _ in open_record(small_run.bag).messages():
        recorded[channel.topic] = recorded.get(channel.topic, 0) + 1
    assert {topic: len(found) for topic, found in decoded.items()} == recorded
    # The distro is the one of the message definitions, in metadata.yaml and in the file.
    info = parse((small_run.bag / "metadata.yaml").read_text())
    assert info["rosbag2_bagfile_information"]["ros_distro"] == ROS_DISTRO == "jazzy"
    with open(path, "rb") as stream:
        serialized = [record.metadata["serialized_metadata"] for record in
                      make_reader(stream).iter_metadata() if record.name == "rosbag2"]
    assert len(serialized) == 1 and parse(serialized[0])["ros_distro"] == "jazzy"


def test_the_distro_is_set_on_its_own_line_only():
    from biped_record.writer import with_distro

    text = ('custom_data:\n  scenario: "a: 1\\nros_distro: rosbags\\n"\n'
            'ros_distro: rosbags\nversion: 9\n')
    assert with_distro(text) == text.replace("\nros_distro: rosbags\n", "\nros_distro: jazzy\n")
    with pytest.raises(ValueError, match="ros_distro"):
        with_distro("version: 9\n")


def test_a_record_written_uncompressed_before_is_read_as_ever(tmp_path, capsys):
    from biped_bringup.figures.plots import read_figure_series

    path = next((UNCOMPRESSED_RUN / "run").glob("*.mcap"))
    assert {chunk.compression for chunk in chunk_records(path)} == {""}
    record = open_record(UNCOMPRESSED_RUN)
    assert record.intact and set(record.embedded) == {"gait", "scenario"}
    decoded = read_by_rosbags(UNCOMPRESSED_RUN / "run")
    assert len(decoded["/clock"]) == 20 and len(decoded["/joint_states"]) == 20
    assert len(read_figure_series(UNCOMPRESSED_RUN).t) == 20
    # Cut short, it is recovered into a record of today: compressed, every tick kept.
    cut = tmp_path / "cut" / "run"
    cut.mkdir(parents=True)
    data = path.read_bytes()
    (cut / "run.mcap").write_bytes(data[:len(data) * 3 // 4])
    assert cli.main(["recover", str(cut.parent)]) == 0, capsys.readouterr().err
    recovered = clock_ticks(cut / "run.mcap")
    assert recovered == list(range(len(recovered))) and len(recovered) >= 10
    assert {chunk.compression for chunk in chunk_records(cut / "run.mcap")} == {"zstd"}


def damaged_copies(source: Path, where: Path) -> dict:
    """Map names to paths of damaged copies of ``source`` (or of a file that is no record)."""
    data = source.read_bytes()
    middle = len(data) // 2

    def write(name, content):
        path = where / name / "run"
        path.mkdir(parents=True)
        (path / "run.mcap").write_bytes(content)
        return path.parent

    def flipped(at):
        return data[:at] + bytes([data[at] ^ 0x10]) + data[at + 1:]
    return {"truncated": write("truncated", data[:middle]),
            "flipped": write("flipped", flipped(middle)),
            "flipped_summary": write("flipped_summary", flipped(len(data) - 200)),
            "not_mcap": write("not_mcap", b"name,value\n" * 100),
            "empty": write("empty", b""),
            "missing": where / "missing"}


#: name -> (exit code of `biped plot`, what its one line about the record says)
DAMAGE = {
    "truncated": (0, "truncated after"),
    "flipped": (0, "is damaged: "),
    "flipped_summary": (0, "summary CRC mismatch"),
    "not_mcap": (2, "not an MCAP file"),
    "empty": (2, "empty file (0 bytes)"),
    "missing": (2, "no such file or directory"),
}


@pytest.fixture(scope="module")
def damaged(small_run, tmp_path_factory):
    return damaged_copies(next(small_run.bag.glob("*.mcap")),
                          tmp_path_factory.mktemp("damaged"))


@pytest.mark.parametrize("name", DAMAGE)
def test_a_damaged_record_is_refused_or_salvaged_in_one_line(name, damaged, tmp_path, capsys):
    code, text = DAMAGE[name]
    assert cli.main(["plot", str(damaged[name]), "--out", str(tmp_path)]) == code
    lines = capsys.readouterr().err.splitlines()
    about = [line for line in lines if text in line]
    assert len(about) == 1, lines
    assert about[0].startswith("biped plot: ") and str(damaged[name]) in about[0]
    assert not any("Traceback" in line for line in lines)
    if code == 0:    # salvaged: the figures of what is intact
        assert "reading what is intact" in about[0]
        assert (tmp_path / "theta.png").exists()


def test_a_byte_flipped_anywhere_in_a_compressed_chunk_is_found_in_one_line(
        small_run, tmp_path):
    """Compressed data may fail to decompress before its CRC is checked: damage all the same."""
    path = next(small_run.bag.glob("*.mcap"))
    data = path.read_bytes()
    with open(path, "rb") as stream:
        starts = [chunk.chunk_start_offset for chunk in make_reader(stream).get_summary()
                  .chunk_indexes]
    first, second = starts[len(starts) // 2:len(starts) // 2 + 2]
    copy = tmp_path / "run"
    copy.mkdir()
    problems = set()
    for at in range(first + 40, second, max((second - first) // 60, 1)):
        (copy / "run.mcap").write_bytes(data[:at] + bytes([data[at] ^ 0x10]) + data[at + 1:])
        record = open_record(copy)        # never raises: read up to the damage
        assert not record.intact and "\n" not in record.note()
        problems.add(record.problem.split(": ")[1] if "is damaged" in record.problem
                     else record.problem)
    assert any("crc validation failed" in problem for problem in problems), problems


@pytest.mark.parametrize("name", [n for n, (code, _) in DAMAGE.items() if code])
def test_play_and_recover_refuse_a_file_that_is_no_record_in_one_line(name, damaged,
                                                                      capsys, monkeypatch):
    for key in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE",
                "RMW_FASTRTPS_PUBLICATION_MODE"):
        monkeypatch.delenv(key, raising=False)    # `biped play` sets them for its node
    for command in ("play", "recover"):
        assert cli.main([command, str(damaged[name])]) == 2
        err = capsys.readouterr().err
        assert len(err.splitlines()) == 1 and DAMAGE[name][1] in err, err


def test_recover_rewrites_a_truncated_record_readable_by_an_independent_reader(
        damaged, small_run, tmp_path, capsys):
    run = tmp_path / "truncated"
    shutil.copytree(damaged["truncated"], run)
    assert cli.main(["recover", str(run)]) == 0
    assert "recovered" in capsys.readouterr().err
    path = run / "run" / "run.mcap"
    ticks = clock_ticks(path)
    assert ticks == list(range(len(ticks))) and len(ticks) >= 100
    assert (run / "run" / f"run.mcap{KEPT_SUFFIX}").exists()
    assert (run / "run" / "metadata.yaml").exists()
    from rosbags.rosbag2 import Reader
    with Reader(run / "run") as bag:
        assert bag.message_count == sum(1 for _ in bag.messages())
    record = open_record(run)
    assert record.intact and set(record.embedded) == {"gait", "scenario"}
    # The payloads are the original bytes, in the original order per topic (some topics
    # hold two messages at one log time: the obstacles and the leader's markers at 0).
    first, recovered = {}, {}
    with open(next(small_run.bag.glob("*.mcap")), "rb") as original:
        for _, channel, message in make_reader(original).iter_messages():
            first.setdefault(channel.topic, []).append((message.log_time, message.data))
    for _, channel, message in record.messages():
        recovered.setdefault(channel.topic, []).append((message.log_time, message.data))
    for topic, messages in recovered.items():
        assert messages == first[topic][:len(messages)], topic


#: Imports the summary and the figures' reader where no ROS package can be imported, runs
#: them on a record (argv: the run result as JSON, a copy of its record) and prints what
#: they found.
WITHOUT_ROS = """
import importlib.abc, json, sys
from types import SimpleNamespace


class NoRos(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        root = name.split(".")[0]
        if root in ("rclpy", "rosidl_runtime_py") or root.endswith(("_msgs", "_interfaces")):
            raise ImportError(f"no ROS here: {name}")


sys.meta_path.insert(0, NoRos())
import numpy as np
from biped_bringup.figures.plots import read_figure_series
from biped_bringup.scenario import load_scenario
from biped_record.summary import summarize, summary_json

result = SimpleNamespace(**json.loads(sys.argv[1]))
original, copy = read_figure_series(result.bag), read_figure_series(sys.argv[2])
print(json.dumps({"summary": summary_json(summarize(result, load_scenario())),
                  "ticks": len(original.t),
                  "same_forces": bool(np.array_equal(original.force, copy.force))}))
"""


def test_the_summary_and_the_figures_read_a_record_without_ros(small_run, scenario, tmp_path):
    from geometry_msgs.msg import WrenchStamped
    from rclpy.serialization import serialize_message

    # A copy whose leader wrenches another publisher wrote: stamped in another frame, so
    # that no fixed layout reads them.
    record = open_record(small_run.bag)
    recorder = RecordWriter(tmp_path / "copy", texts=record.embedded)
    for _, channel, message in record.messages():
        data = message.data
        if channel.topic == "/leader/wrench":
            ns, force = codec.read_wrench(data)
            wrench = WrenchStamped()
            wrench.header.stamp.sec, wrench.header.stamp.nanosec = divmod(ns, 1_000_000_000)
            wrench.header.frame_id = "haptic_device"
            wrench.wrench.force.x, wrench.wrench.force.y, wrench.wrench.force.z = force
            data = serialize_message(wrench)
        recorder.write_serialized(channel.topic, data, message.log_time)
    assert recorder.close()
    result = {"bag": str(small_run.bag), "codes": small_run.codes, "wall_time":
              small_run.wall_time, "domain_id": small_run.domain_id, "recovered": None,
              "plant_code": small_run.plant_code}
    done = subprocess.run([sys.executable, "-c", WITHOUT_ROS, json.dumps(result),
                           str(tmp_path / "copy")], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    found = json.loads(done.stdout)
    assert found["summary"] == summary_json(summarize(small_run, scenario))
    assert found["ticks"] >= 290 and found["same_forces"]


def test_the_summary_is_strict_json_where_values_would_be_nan(tmp_path, scenario):
    bag = tmp_path / "run"
    recorder = RecordWriter(bag)
    # A wrench with NaN, no status: the failure time and the forces would be NaN.
    for k in range(3):
        recorder.write_serialized("/leader/wrench", codec.wrench_message(
            k * 1_000_000, np.array([np.nan, 0.0, 0.0])), k * 1_000_000)
    assert recorder.close()
    result = RunResult({"biped_sim": 2}, bag, tmp_path, 0, 0.0)
    text = summary_json(summarize(result, scenario))

    def refuse(constant):
        raise ValueError(f"not strict JSON: {constant}")
    summary = json.loads(text, parse_constant=refuse)
    assert summary["max_hand_force"] is None and summary["real_time_factor"] is None


def test_a_write_error_is_raised_once_and_what_was_flushed_stays_recoverable(tmp_path):
    limit = 200_000
    script = f"""
import resource, signal, sys
import numpy as np
from biped_record import messages as codec
from biped_record.writer import RecordWriter, RecordWriteError
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, ({limit}, {limit}))
recorder = RecordWriter(sys.argv[1])
try:
    for k in range(100000):
        recorder.write_serialized("/leader/wrench", codec.wrench_message(
            k * 1_000_000, np.zeros(3)), k * 1_000_000)
except RecordWriteError as err:
    print(type(err).__name__, err)
recorder.write_serialized("/leader/wrench", b"", 0)   # dropped, not raised again
print("finalized" if recorder.close() else "not finalized")
"""
    done = subprocess.run([sys.executable, "-c", script, str(tmp_path / "run")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("RecordWriteError ") and "cannot write the record" in \
        done.stdout and "not finalized" in done.stdout, done.stdout
    assert not open_record(tmp_path).intact
    assert "recovered" in runner.recover_if_unfinalized(tmp_path / "run")
    assert open_record(tmp_path).intact


@pytest.mark.slow
def test_sigkill_of_the_plant_loses_at_most_one_flush_interval(scenario, tmp_path,
                                                               monkeypatch):
    """
    The controller is stopped first, so the plant waits at a known tick when it is killed.

    That tick is its last /clock, seen by a listener here. The plant's writer process outlives
    it and finalizes what it was handed (``biped_record.writer_process``), well within the
    bound of a writer killed too (biped_record/test/test_record_writer_process.py).
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    reservation = DomainReservation()
    domain = reservation.domain_id
    reservation.release()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node("clock_listener", context=context)
    seen = []
    node.create_subscription(Clock, "/clock", lambda m: seen.append(
        m.clock.sec * 1000 + m.clock.nanosec // 1_000_000),
        QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    reached = []

    def kill(processes):
        def act():
            # Past 1 s of sim time as the listener hears it: it may discover the plant late,
            # however fast the run.
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline and not (seen and max(seen) >= 1000):
                time.sleep(0.05)
            processes["biped_controller"].send_signal(signal.SIGSTOP)
            time.sleep(1.0)    # below the 2 s after which the plant gives up on it
            reached.append(max(seen))
            processes["biped_sim"].send_signal(signal.SIGKILL)
            time.sleep(0.2)
            processes["biped_controller"].send_signal(signal.SIGCONT)
        threading.Thread(target=act, daemon=True).start()
    try:
        result = run_scenario(scenario, tmp_path, duration=30.0, domain_id=domain,
                              on_start=kill)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
    assert result.plant_code == -signal.SIGKILL
    # The plant's writer process finalized the record when the plant's pipe closed.
    assert result.recovered is None and (result.bag / "metadata.yaml").exists()
    ticks = clock_ticks(next(result.bag.glob("*.mcap")))
    assert ticks == list(range(len(ticks)))
    lost = reached[0] - ticks[-1]
    assert 0 <= lost <= LOSS_BOUND_TICKS, (reached, ticks[-1])
    summary = summarize(result, scenario)
    assert summary["failure"]["state"] == "aborted"
    assert summary["failure"]["reason"] == "killed"
    assert "killed" in summary["outcome"] and not summary["completed"]


def file_size_limited(limit: int):
    """Return a pre-exec hook: files of the child stop growing at ``limit`` bytes (EFBIG)."""
    def hook():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)    # a failed write, not a killed process
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return hook


def test_a_recovery_that_cannot_write_ends_in_one_line_and_leaves_the_record(
        damaged, tmp_path):
    run = tmp_path / "truncated"
    shutil.copytree(damaged["truncated"], run)
    before = (run / "run" / "run.mcap").read_bytes()
    done = subprocess.run([sys.executable, "-m", "biped_bringup.cli", "recover", str(run)],
                          capture_output=True, text=True, timeout=120,
                          preexec_fn=file_size_limited(50_000))
    assert done.returncode == 2, done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and "cannot write the recovered record" in lines[0] \
        and "a full disk or the file size limit" in lines[0], done.stderr
    assert (run / "run" / "run.mcap").read_bytes() == before
    assert sorted(p.name for p in run.iterdir()) == ["run"]    # no half-written copy left


def test_a_summary_that_cannot_be_written_ends_in_one_line_and_a_documented_code(
        small_run, scenario, tmp_path, monkeypatch, capsys):
    """The disk fills once the nodes are done: summary.json cannot be written."""
    from biped_bringup import main_job

    out = tmp_path / "out"
    shutil.copytree(small_run.bag.parent / "run", out / "run")
    result = RunResult(small_run.codes, out / "run", out / "logs", small_run.domain_id,
                       small_run.wall_time)
    monkeypatch.setattr(main_job, "run_scenario", lambda *args, **kwargs: result)
    monkeypatch.setattr(main_job, "check_options", lambda *args, **kwargs: None)
    saved = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM), \
        signal.getsignal(signal.SIGXFSZ), resource.getrlimit(resource.RLIMIT_FSIZE)
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (100, saved[3][1]))
    try:
        code = cli.main(["run", "--out", str(out), "--duration", "0.3"])
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, saved[3])
        for number, handler in zip((signal.SIGINT, signal.SIGTERM, signal.SIGXFSZ), saved):
            signal.signal(number, handler)
    err = capsys.readouterr().err
    assert code == CommandExit.OUTPUT_NOT_WRITTEN == 3, err
    assert "Traceback" not in err
    problem = [line for line in err.splitlines() if "cannot write" in line]
    assert len(problem) == 1 and "summary.json (File too large)" in problem[0], err
    assert "completed" in err.splitlines()[-1] and "except summary.json" in err, err
    assert not (out / "summary.json").exists()     # no part of one, read as a summary


@pytest.mark.slow
def test_a_full_disk_aborts_the_run_as_record_write_failed(tmp_path, monkeypatch, capsys):
    """`biped run` with the plant and its writer under a 1 MB file size limit (RLIMIT_FSIZE)."""
    limit = 1_000_000

    def limited(*args, **kwargs):
        def on_start(processes):
            plant = processes["biped_sim"].pid
            resource.prlimit(plant, resource.RLIMIT_FSIZE, (limit, limit))
            # The record's writer process inherits the limit, or, started already, gets it.
            for child in Path(f"/proc/{plant}/task/{plant}/children").read_text().split():
                resource.prlimit(int(child), resource.RLIMIT_FSIZE, (limit, limit))
        return runner.run_scenario(*args, **kwargs, on_start=on_start)
    from biped_bringup import main_job

    # Where `biped run` looks it up (main_job imported it by name, maybe in an earlier test).
    monkeypatch.setattr(main_job, "run_scenario", limited)
    saved = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    try:
        code = cli.main(["run", "--out", str(tmp_path), "--duration", "5"])
    finally:
        signal.signal(signal.SIGINT, saved[0])
        signal.signal(signal.SIGTERM, saved[1])
    err = capsys.readouterr().err
    assert code == 1
    assert sum("aborted: the record could not be written" in line
               for line in err.splitlines()) == 1, err
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["failure"]["reason"] == "record_write_failed"
    assert summary["exit_codes"]["biped_sim"] == 6
    # The peers exit on the final status, or on the runner's Ctrl-C if that comes first
    # (it does not wait for them once the plant has ended); not killed after a timeout.
    assert all(summary["exit_codes"][peer] in (0, 130) for peer in ("leader",
                                                                    "biped_controller"))
    assert summary["record"]["recovered"]
    ticks = clock_ticks(next((tmp_path / "run").glob("*.mcap")))
    assert ticks == list(range(len(ticks))) and len(ticks) > 100
    log = (tmp_path / "logs" / "biped_sim.log").read_text()
    assert "cannot write the record" in log
