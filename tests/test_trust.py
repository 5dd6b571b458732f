"""
Only the run's own nodes are heard.

A process on the run's domain that is not part of the run (a second set of the nodes, an injector
of torques, wrenches, statuses, sensors, or a flood of them) changes nothing the plant records, and
is counted; DDS listens on loopback only; the nodes hold the domain's lock and die with ``biped
run``.

Every process here runs with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST on a domain of its
test's own.
"""
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import time

from biped_bringup.runner import (DomainReservation, LOCK_DIRECTORY, node_parameters, NODES,
                                  run_scenario)
from biped_bringup.scenario import load_scenario
from biped_lockstep.network import localhost_environment
from biped_lockstep.trust import KEY_VARIABLE, new_key
from biped_record.summary import summarize
from mcap.reader import make_reader
import pytest
from rclpy.serialization import deserialize_message
import yaml

DURATION = 2.0
INTRUDER = Path(__file__).with_name("intruder.py")
FLOODER = Path(__file__).with_name("flooder.py")
#: Messages a second of each flood: a reader's history (qos.QOS, 50 deep) every 25 ms, so
#: that a message of the run's can be pushed out of one before it is read, yet few enough
#: that a busy machine's nodes keep up with refusing them.
FLOOD_RATE = 2000.0


@pytest.fixture(scope="module")
def scenario():
    return load_scenario()


@pytest.fixture(scope="module")
def undisturbed(scenario, tmp_path_factory):
    result = run_scenario(scenario, tmp_path_factory.mktemp("alone"), duration=DURATION)
    assert set(result.codes.values()) == {0}, result.codes
    return result


def free_domain() -> int:
    reservation = DomainReservation()
    reservation.release()
    return reservation.domain_id


def outsider_environment(domain_id: int) -> dict:
    env = localhost_environment(domain_id)
    env.pop(KEY_VARIABLE, None)
    return env


def record(bag: Path) -> dict:
    """
    Return topic -> [(log time, bytes)] as recorded.

    /biped/status is given as its decoded values less the counts of refused messages.
    """
    from diagnostic_msgs.msg import DiagnosticArray
    by_topic = {}
    with open(sorted(bag.glob("*.mcap"))[0], "rb") as stream:
        for _, channel, message in make_reader(stream).iter_messages():
            data = message.data
            if channel.topic == "/biped/status":
                status = deserialize_message(data, DiagnosticArray).status[0]
                data = {kv.key: kv.value for kv in status.values
                        if not kv.key.startswith("refused")}
            by_topic.setdefault(channel.topic, []).append((message.log_time, data))
    return by_topic


def last_status(bag: Path) -> dict:
    from diagnostic_msgs.msg import DiagnosticArray
    with open(sorted(bag.glob("*.mcap"))[0], "rb") as stream:
        statuses = [m.data for _, _, m in make_reader(stream).iter_messages(
            topics=["/biped/status"])]
    status = deserialize_message(statuses[-1], DiagnosticArray).status[0]
    return {kv.key: kv.value for kv in status.values}


#: What the plant refuses from a second set of the nodes: its peers' replies, under another key.
SECOND_SET_REFUSED = {"/joint_commands": "biped_sim", "/leader/wrench": "biped_sim"}


def second_node_set(scenario, domain_id: int, out: Path) -> list:
    """
    Start the three nodes of another run, under a key of their own, on the same domain.

    Its own key, as a second ``biped run`` would have: unkeyed, its peers would take an
    intruder's fake ``finished`` status and end, perhaps before the run's plant heard them.
    """
    out.mkdir()
    parameters = node_parameters(scenario, out / "run", 30.0)
    env = {**outsider_environment(domain_id), KEY_VARIABLE: new_key()}
    processes = []
    for node, module in NODES:
        params = out / f"{node}.yaml"
        params.write_text(yaml.safe_dump({"/**": {"ros__parameters": parameters[node]}}))
        processes.append(subprocess.Popen(
            [sys.executable, "-m", module, "--ros-args", "--params-file", str(params)],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT))
    return processes


def intruders(modes, domain_id: int) -> list:
    return [subprocess.Popen([sys.executable, str(INTRUDER), *modes],
                             env=outsider_environment(domain_id))]


def flooders(topics, domain_id: int) -> list:
    """Start a flood of FLOOD_RATE messages a second on each topic, until killed."""
    return [subprocess.Popen([sys.executable, str(FLOODER), topic, "--now", "--rate",
                              str(FLOOD_RATE)], env=outsider_environment(domain_id),
                             stdout=subprocess.DEVNULL) for topic in topics]


def wait_for_refusals(logs: Path, refusals: dict, processes, timeout: float = 60.0) -> None:
    """Return once each node of ``refusals`` (topic -> node) has logged a refusal of its topic."""
    deadline = time.monotonic() + timeout
    waiting = dict(refusals)
    while waiting:
        for topic, node in list(waiting.items()):
            log = logs / f"{node}.log"
            if log.exists() and f"refusing messages on {topic} " in log.read_text():
                del waiting[topic]
        dead = [p.args for p in processes if p.poll() is not None]
        assert not dead, f"an outsider ended before the run's nodes heard it: {dead}"
        assert time.monotonic() < deadline, f"no refusal after {timeout} s: {waiting}"
        time.sleep(0.05)


def run_among(scenario, out: Path, start_outsiders=None, floods=None, refused=None):
    """
    Run the scenario among outsiders and floods; return its result.

    start_outsiders(domain_id) starts processes with the run's nodes; floods (topic -> the
    node that takes it) are on from the first tick to the last. Discovery of a new
    participant can take seconds, longer than a run; so the run is held (one node stopped:
    the plant, or the leader where the plant is to refuse) until every node of ``floods``
    and ``refused`` (topic -> node) has refused its topic, and a flood lasts until the run
    has ended.
    """
    domain_id = free_domain()
    outsiders = []
    awaited = {**(floods or {}), **(refused or {})}

    def on_start(processes):
        held = processes["leader" if "biped_sim" in awaited.values() else "biped_sim"]
        if awaited:
            held.send_signal(signal.SIGSTOP)
        try:
            outsiders.extend(flooders(floods, domain_id) if floods else [])
            outsiders.extend(start_outsiders(domain_id) if start_outsiders else [])
            if awaited:
                wait_for_refusals(Path(out) / "logs", awaited, outsiders)
        finally:
            if awaited:
                held.send_signal(signal.SIGCONT)

    try:
        result = run_scenario(scenario, out, duration=DURATION, domain_id=domain_id,
                              on_start=on_start)
    finally:
        for process in outsiders:
            process.send_signal(signal.SIGINT)
        for process in outsiders:
            try:
                process.wait(10)
            except subprocess.TimeoutExpired:
                process.kill()
    return result


def assert_unchanged(result, undisturbed, refused_topics, node="biped_sim"):
    # The peers, too, end on the plant's final status, not on the runner's stop signal.
    assert set(result.codes.values()) == {0}, (result.codes, (
        result.logs / "biped_sim.log").read_text()[-3000:])
    mine, alone = record(result.bag), record(undisturbed.bag)
    assert set(mine) == set(alone)
    for topic in alone:
        assert mine[topic] == alone[topic], topic
    counts = summarize(result, load_scenario())["refused_messages"]
    for topic in refused_topics:
        assert counts.get(node, {}).get(topic, 0) > 0, counts
    assert summarize(undisturbed, load_scenario())["refused_messages"] == {}


@pytest.mark.slow
def test_every_injection_and_a_second_node_set_at_once_change_nothing(scenario, undisturbed,
                                                                      tmp_path):
    def outsiders(domain_id):
        return (second_node_set(scenario, domain_id, tmp_path / "other")
                + intruders(["zero-torque", "huge-wrench", "fake-status", "fake-sensors"],
                            domain_id))
    result = run_among(scenario, tmp_path / "run", outsiders, refused=SECOND_SET_REFUSED)
    assert_unchanged(result, undisturbed, ["/joint_commands", "/leader/wrench"])
    peers = {name: (result.logs / f"{name}.log").read_text() for name in
             ("biped_controller", "leader")}
    assert "refusing messages on /biped/status" in peers["leader"]
    assert "refusing messages on /joint_states" in peers["biped_controller"]


@pytest.mark.slow
@pytest.mark.parametrize("modes", [["zero-torque"], ["huge-wrench"], ["fake-status"],
                                   ["fake-sensors"], ["flood"]], ids=lambda modes: modes[0])
def test_each_injection_alone_changes_nothing(scenario, undisturbed, tmp_path, modes):
    # Who refuses what (topic -> node); the run is held until they have (discovery can
    # outlast it).
    refused = {"zero-torque": {"/joint_commands": "biped_sim"},
               "huge-wrench": {"/leader/wrench": "biped_sim"},
               "fake-status": {"/biped/status": "leader"},
               "fake-sensors": {"/joint_states": "biped_controller"},
               "flood": {"/joint_commands": "biped_sim", "/leader/wrench": "biped_sim"}}[modes[0]]
    result = run_among(scenario, tmp_path, lambda domain_id: intruders(modes, domain_id),
                       refused=refused)
    assert_unchanged(result, undisturbed, [])
    counts = summarize(result, load_scenario())["refused_messages"]
    for topic, node in refused.items():
        assert counts.get(node, {}).get(topic, 0) > 0, counts


def test_a_flood_on_the_peers_inputs_is_counted_by_them_and_blames_no_one(scenario, undisturbed,
                                                                          tmp_path):
    # Two processes flood what the leader and the controller take from the plant; the peers
    # refuse it and report it, and the plant does not take the lost re-requests for silence.
    result = run_among(scenario, tmp_path, floods={
        "/hand/odom": "leader", "/joint_states": "biped_controller"})
    summary = summarize(result, load_scenario())
    assert summary["failure"] is None, summary["failure"]
    assert_unchanged(result, undisturbed, ["/hand/odom"], node="leader")
    assert summary["refused_messages"]["biped_controller"]["/joint_states"] > 0, summary
    assert "biped_sim" not in summary["refused_messages"], summary


@pytest.mark.slow
def test_a_flood_on_the_intended_pose_leaves_every_tick_in_the_record(scenario, undisturbed,
                                                                      tmp_path):
    # The plant waits for the pose as for every reply, and re-requests it when it is lost.
    result = run_among(scenario, tmp_path, floods={
        "/leader/intended_pose": "biped_sim"})
    assert_unchanged(result, undisturbed, ["/leader/intended_pose"])
    assert len(record(result.bag)["/leader/intended_pose"]) == round(DURATION / 1e-3)


@pytest.mark.slow
def test_a_second_node_set_alone_changes_nothing(scenario, undisturbed, tmp_path):
    result = run_among(scenario, tmp_path / "run", lambda domain_id: second_node_set(
        scenario, domain_id, tmp_path / "other"), refused=SECOND_SET_REFUSED)
    assert_unchanged(result, undisturbed, ["/joint_commands", "/leader/wrench"])


# -- sockets ---------------------------------------------------------------------------------
def udp_sockets(pid: int) -> list:
    """(local address, port) of every UDP socket of a process."""
    inodes = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            match = re.match(r"socket:\[(\d+)\]", os.readlink(f"/proc/{pid}/fd/{fd}"))
        except OSError:
            continue
        if match:
            inodes.add(match.group(1))
    sockets = []
    for line in Path("/proc/net/udp").read_text().splitlines()[1:]:
        fields = line.split()
        if fields[9] in inodes:
            address, port = fields[1].split(":")
            sockets.append((".".join(str(b) for b in bytes.fromhex(address)[::-1]),
                            int(port, 16)))
    return sockets


def rtps_ports(domain_id: int, participants: int = 10) -> set:
    """
    Return the RTPS well-known ports of a domain: what DDS receives on.

    Discovery and user traffic, unicast and multicast.
    """
    base = 7400 + 250 * domain_id
    return {base, base + 1} | {base + offset + 2 * i for offset in (10, 11)
                               for i in range(participants)}


def owned_shared_memory(pid: int) -> dict:
    """Path -> mode of the Fast DDS shared-memory files a process made (it holds their locks)."""
    modes = {}
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            lock = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if lock.startswith("/dev/shm/fastrtps_") and lock.endswith("_el"):
            for path in (lock, lock[:-3]):
                try:
                    modes[path] = os.stat(path).st_mode & 0o777
                except OSError:
                    pass
    return modes


def test_dds_listens_on_loopback_only_and_shares_memory_with_no_other_user(scenario, tmp_path):
    domain_id = free_domain()
    seen, shared = {}, {}

    def inspect(processes):
        # Every socket and shared-memory file a node holds at any time of its life, sampled
        # until the nodes exit: no wait guesses when they are made, however fast the run.
        while any(process.poll() is None for process in processes.values()):
            for name, process in processes.items():
                try:
                    seen.setdefault(name, set()).update(udp_sockets(process.pid))
                    # The latest mode of each file counts: a node narrows them once it is up.
                    shared.setdefault(name, {}).update(owned_shared_memory(process.pid))
                except OSError:
                    pass                     # it has just exited
            time.sleep(0.02)
    result = run_scenario(scenario, tmp_path, duration=DURATION, domain_id=domain_id,
                          on_start=inspect)
    assert result.plant_code == 0
    assert set(seen) == {"leader", "biped_controller", "biped_sim"}
    ports = rtps_ports(domain_id)
    for name, sockets in seen.items():
        receiving = [s for s in sockets if s[1] in ports]
        assert receiving and all(address == "127.0.0.1" for address, _ in receiving), sockets
        # rmw_fastrtps 8.4's own UDP transport keeps two send-only sockets (biped_lockstep.
        # network); nothing else is bound off loopback.
        elsewhere = [s for s in sockets if s[0] != "127.0.0.1"]
        assert len(elsewhere) <= 2 and not {p for _, p in elsewhere} & ports, sockets
    # Each node's segments: its user's alone (Fast DDS makes them 0644).
    assert set(shared) == set(seen)
    for name, modes in shared.items():
        segments = [path for path in modes if not path.endswith("_el")]
        assert segments, (name, modes)
        assert all(modes[path] == 0o600 for path in segments), (name, modes)


# -- the nodes live and die with biped run ---------------------------------------------------
def node_processes(out: Path) -> dict:
    """Return name -> pid of the nodes whose parameters are under ``out``."""
    found = {}
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            command = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        for name, module in NODES:
            if module.encode() in command and any(str(out).encode() in c for c in command):
                found[name] = int(pid)
    return found


def lock_holders(domain_id: int) -> list:
    """Return the processes that hold a domain's lock file open."""
    lock = str(LOCK_DIRECTORY / f"biped-ros-domain-{domain_id}.lock")
    holders = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            if any(os.readlink(f"/proc/{pid}/fd/{fd}") == lock
                   for fd in os.listdir(f"/proc/{pid}/fd")):
                holders.append(int(pid))
        except OSError:
            continue
    return holders


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except OSError:
        return False
    return state != "Z"


def start_biped_run(out: Path) -> subprocess.Popen:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    runner = subprocess.Popen([sys.executable, "-m", "biped_bringup.cli", "run", "--duration",
                               "60", "--out", str(out)], env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 60
    log = out / "logs" / "biped_sim.log"
    while time.monotonic() < deadline and not (
            log.exists() and "t =   1.00 s" in log.read_text()):
        time.sleep(0.1)
    return runner


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGHUP])
def test_the_nodes_hold_the_domain_and_stop_with_biped_run(tmp_path, how):
    out = tmp_path / "run"
    runner = start_biped_run(out)
    nodes = node_processes(out)
    assert set(nodes) == {"leader", "biped_controller", "biped_sim"}
    domain_id = int(re.search(rb"ROS_DOMAIN_ID=(\d+)", Path(
        f"/proc/{nodes['biped_sim']}/environ").read_bytes()).group(1))
    if how == signal.SIGKILL:
        for pid in nodes.values():
            os.kill(pid, signal.SIGSTOP)    # so that they are surely alive below
    runner.send_signal(how)
    runner.wait(60)
    if how == signal.SIGKILL:
        assert set(nodes.values()) <= set(lock_holders(domain_id))   # held by the nodes
        with pytest.raises(RuntimeError):
            DomainReservation(domain_id)
        for pid in nodes.values():
            os.kill(pid, signal.SIGCONT)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and any(alive(pid) for pid in nodes.values()):
        time.sleep(0.1)
    assert not any(alive(pid) for pid in nodes.values())
    # Free again: no process of this run holds the lock (another test may have taken the
    # domain since).
    assert not [pid for pid in lock_holders(domain_id)
                if str(out).encode() in Path(f"/proc/{pid}/cmdline").read_bytes()]
    status = last_status(out / "run")
    assert status["state"] == "aborted" and status["failure"] == "interrupted"
    if how == signal.SIGHUP:                # the runner itself finished its work
        summary = __import__("json").loads((out / "summary.json").read_text())
        assert summary["outcome"] == "interrupted" and summary["failure"]["reason"] == \
            "interrupted"
