"""
Run a scenario as three ROS 2 processes (plant, controller, leader) on a private domain.

DDS stays on this machine: every process gets ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``,
the loopback transports and the run's own ``ROS_DOMAIN_ID``
(``biped_lockstep.network``), and a fresh run key, so that the nodes hear only each other
(``biped_lockstep.trust``). The nodes share the domain's lock and die with the runner. The
plant records the run (``run/``, rosbag2 with MCAP storage); each process's output goes to
``logs/``.
"""
from __future__ import annotations

import contextlib
import ctypes
from dataclasses import dataclass
import fcntl
import os
from pathlib import Path
import random
import signal
import socket
import subprocess
import sys
import threading
import time

from biped_bringup.scenario import Scenario
from biped_controller.gait_file import start_gait_file
from biped_lockstep.lifecycle import handshake_done
from biped_lockstep.network import localhost_environment
from biped_lockstep.trust import KEY_VARIABLE, new_key, OPEN_TOPICS_VARIABLE
from biped_record.exit_codes import ExitCode
from biped_record.topics import LEADER_WRENCH
from biped_sim.parameters import PLANT_PARAMETERS
from leader_node.parameters import LIMIT_FIELDS
import yaml

NODES = (("leader", "leader_node.node"), ("biped_controller", "biped_controller.node"),
         ("biped_sim", "biped_sim.node"))
#: The three nodes in one process.
COMPOSED = "biped_bringup.compose"
#: ROS 2 domain ids valid on Linux without port clashes are 0..101; runs pick from these.
DOMAIN_IDS = range(1, 101)
#: The largest domain id one may ask for: Fast DDS's ports (7400 + 250 id + ...) stay below
#: 65536 up to 232 (102 to 214 can clash with the ephemeral ports of other programs).
LARGEST_DOMAIN_ID = 232
LOCK_DIRECTORY = Path("/tmp")
#: How the lock file of a domain held by ``run_scenario`` begins (then its pid and --out).
RUN_HOLDER = "biped run"
#: The plant's lifecycle file in a run's ``logs/`` (``biped_lockstep.lifecycle``).
LIFECYCLE_FILE = "biped_sim.lifecycle"


class DomainHeldError(ValueError, RuntimeError):
    """The domain asked for is reserved by another process of this machine; the text says which."""


def _lock_path(domain_id: int) -> Path:
    return LOCK_DIRECTORY / f"biped-ros-domain-{domain_id}.lock"


def domain_holder(domain_id: int) -> str | None:
    """
    Return who holds ``domain_id``'s lock on this machine (as its holder wrote it), or None.

    The probe takes a shared lock for an instant, which a reservation made at that very
    instant would take for a holder.
    """
    try:
        handle = open(_lock_path(domain_id))
    except FileNotFoundError:
        return None
    except OSError:
        return f"another user (its lock file {_lock_path(domain_id)} is not readable)"
    with handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError:
            return handle.read().strip() or "another process (its lock file names none)"
        fcntl.flock(handle, fcntl.LOCK_UN)
    return None


def check_domain_id(domain_id: int, given_as: str = "--domain-id") -> int:
    """Return ``domain_id`` if ROS 2 can use it; ValueError naming ``given_as`` otherwise."""
    if not 0 <= domain_id <= LARGEST_DOMAIN_ID:
        raise ValueError(f"{given_as} {domain_id}: a ROS 2 domain id is 0 to "
                         f"{LARGEST_DOMAIN_ID}")
    return domain_id


def requested_domain(flag: int | None, environ=os.environ) -> tuple[int | None, str]:
    """
    Return the domain asked for and how: ``--domain-id``, else ``ROS_DOMAIN_ID``, else none.

    As every ROS 2 program does, ``biped run`` and ``biped play`` take the environment's
    ROS_DOMAIN_ID when it is set (an empty one counts as unset); (None, "") means that no
    domain was asked for, so a free one is reserved. ValueError for one that is no domain id.
    """
    if flag is not None:
        return check_domain_id(flag), "--domain-id"
    text = environ.get("ROS_DOMAIN_ID", "").strip()
    if not text:
        return None, ""
    given_as = "ROS_DOMAIN_ID (from the environment)"
    if not text.isdigit():
        raise ValueError(f"{given_as} is {text!r}, not a domain id: set it to 0 to "
                         f"{LARGEST_DOMAIN_ID}, unset it, or pass --domain-id")
    return check_domain_id(int(text), given_as), given_as


def refuse_held_domain(domain_id: int, given_as: str, runs_only: bool = False) -> None:
    """
    Refuse a domain held by another process of this machine (only by a run if ``runs_only``).

    ValueError names the domain, how it was asked for and its holder.
    """
    holder = domain_holder(domain_id)
    if holder is not None and (not runs_only or holder.startswith(RUN_HOLDER)):
        raise DomainHeldError(f"{given_as} {domain_id} is held by {holder}; choose another "
                              "domain, or none: a free one is reserved")


class DomainReservation:
    """
    An exclusive lock on a ROS domain id for the life of a run.

    Concurrent runs (and tests) on one machine thus never share a domain and feed each other
    replies. ``holder`` is written into the lock file, so that a process refused the domain
    can say who holds it (default: this process's id and program).
    """

    def __init__(self, preferred: int | None = None, holder: str | None = None):
        holder = holder or f"process {os.getpid()} ({Path(sys.argv[0]).name})"
        candidates = [preferred] if preferred is not None else random.sample(
            list(DOMAIN_IDS), len(DOMAIN_IDS))
        for domain_id in candidates:
            try:
                # Opened without truncating it: a held file keeps its holder's name.
                handle = os.fdopen(os.open(_lock_path(domain_id), os.O_RDWR | os.O_CREAT,
                                           0o666), "r+")
            except OSError:                  # another user's lock file: not ours to take
                if preferred is None:
                    continue
                raise DomainHeldError(f"ROS domain {domain_id}: its lock file "
                                      f"{_lock_path(domain_id)} is another user's") from None
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                handle.close()
                if preferred is None:
                    continue
                holder = domain_holder(domain_id) or "another process"
                raise DomainHeldError(f"ROS domain {domain_id} is held by {holder}") from None
            handle.truncate(0)
            handle.write(f"{holder}\n")
            handle.flush()
            self.domain_id, self._handle = domain_id, handle
            return
        raise RuntimeError(f"no free ROS domain id among {candidates[:5]}...")

    def fileno(self) -> int:
        return self._handle.fileno()

    def release(self) -> None:
        if self._handle is not None:
            self._handle.close()
            self._handle = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


@dataclass
class RunResult:
    """Exit codes by node, the plant's exit code meaning, and paths."""

    codes: dict
    bag: Path
    logs: Path
    domain_id: int
    wall_time: float
    #: One line if the plant left its record unfinalized and the runner recovered it.
    recovered: str | None = None
    #: The run was stopped by a signal to the runner (Ctrl-C, SIGTERM, SIGHUP), before
    #: the plant's first tick if ``started`` is False.
    interrupted: bool = False
    started: bool = True

    @property
    def plant_code(self) -> int:
        return self.codes["biped_sim"]


PR_SET_PDEATHSIG = 1
# Resolved once here: the pre-exec hook runs between fork and exec, where loading a
# library is not safe.
_prctl = ctypes.CDLL(None, use_errno=True).prctl
_NOT_SUPERVISED = int(ExitCode.NOT_SUPERVISED)


def _die_with(parent: int):
    """
    Return a child's pre-exec hook that sends it SIGTERM when ``parent`` dies.

    Whether the parent is killed (SIGKILL) or loses its terminal (SIGHUP), no node of a run
    outlives its runner.
    """
    def hook():
        if _prctl(PR_SET_PDEATHSIG, signal.SIGTERM) != 0:
            os._exit(_NOT_SUPERVISED)        # a node that would outlive its runner: none
        if os.getppid() != parent:           # the parent died before the hook ran
            os.kill(os.getpid(), signal.SIGTERM)
    return hook


def check_options(scenario: Scenario, duration: float | None = None, realtime: bool = False,
                  compose: bool = False, viz_port: int = -1) -> None:
    """
    Refuse a run of ``scenario`` that the nodes could not make with these options.

    The options are ``run_scenario``'s. The run is refused before anything is started or
    written; ValueError says which option to change.
    """
    if scenario.leader.source == "cmd_vel" and not realtime:
        raise ValueError(f"scenario {scenario.name!r} has a live leader (leader.source: "
                         "cmd_vel), steered as time goes by: run it with --realtime")
    if scenario.leader.source == "external" and compose:
        raise ValueError(f"scenario {scenario.name!r}: an external leader is a process of "
                         "its own; run it without --compose")
    if duration is not None:
        low, longest = PLANT_PARAMETERS["duration"].range
        shortest = max(low, 1.0 / scenario.control_rate)
        if not shortest <= duration <= longest:
            raise ValueError(f"--duration must be within [{shortest:g}, {longest:g}] s (the "
                             f"plant's range, at least one tick), got {duration:g}")
    if viz_port > 0:
        with socket.socket() as probe:
            try:
                probe.bind(("127.0.0.1", viz_port))
            except OSError as err:
                raise ValueError(f"--viz-port {viz_port}: cannot serve the live view there "
                                 f"({err.strerror}); choose another port") from None


def node_parameters(scenario: Scenario, bag: Path, duration: float | None,
                    realtime: bool = False, viz_port: int = -1) -> dict:
    """
    Return each node's parameters for a scenario.

    The plant embeds the scenario's file and starts from its gait's fixed point; the plant
    and the controller load its robot.
    """
    leader = scenario.leader
    period = 1.0 / scenario.control_rate
    flat = lambda pairs: [float(v) for pair in pairs for v in pair]  # noqa: E731
    parameters = {
        "biped_sim": {"control_period": period, "duration": float(duration or scenario.duration),
                      "start_state": str(start_gait_file(scenario.gait)),
                      "robot": scenario.robot,
                      "output": str(bag), "scenario_file": scenario.source,
                      "realtime": realtime, "viz_port": viz_port},
        "biped_controller": {"gait": scenario.gait, "robot": scenario.robot},
        "leader": {"stiffness": leader.stiffness, "damping": leader.damping},
    }
    if leader.source == "external":
        parameters["biped_sim"]["leader"] = "external"
        del parameters["leader"]
    elif leader.source == "cmd_vel":
        topic, limits = leader.commands.topic, leader.commands.limits
        parameters["biped_sim"].update(command_topic=topic, command_hold=limits.hold)
        parameters["leader"].update(source="cmd_vel", command_topic=topic, **{
            name: getattr(limits, field) for name, field in LIMIT_FIELDS.items()})
    else:
        parameters["leader"].update(waypoints=flat(leader.path),
                                    speed_profile=flat(leader.speed))
    return parameters


def _wait(process, timeout: float) -> None:
    try:
        process.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
#: How long the peers get to exit on the plant's final status before they are stopped [s].
PEER_GRACE = 5.0


@contextlib.contextmanager
def _signals_ignored():
    """
    Ignore Ctrl-C, SIGTERM and SIGHUP while the nodes stop.

    A second Ctrl-C (or SIGTERM, SIGHUP) must not cut the plant's finalization short nor
    leave the runner with a traceback.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {number: signal.signal(number, signal.SIG_IGN) for number in STOP_SIGNALS}
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


def _stop(processes: dict, started: bool = True) -> None:
    """
    Stop the plant first, then whatever still runs.

    The plant publishes the final status, on which its peers exit by themselves. Before
    the plant's first tick (``started`` False) there is nothing to finalize or announce:
    every node is sent SIGTERM at once, which ends one still importing its modules without
    a traceback, and is Ctrl-C to one already running.
    """
    if not started:
        for process in processes.values():
            if process.poll() is None:
                process.send_signal(signal.SIGTERM)
        for process in processes.values():
            _wait(process, 15)
        return
    plant = processes.get("biped_sim")
    if plant is not None and plant.poll() is None:
        plant.send_signal(signal.SIGINT)
        _wait(plant, 30)
    deadline = time.monotonic() + PEER_GRACE
    while time.monotonic() < deadline and any(p.poll() is None for p in processes.values()):
        time.sleep(0.02)
    for process in processes.values():
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
    for process in processes.values():
        _wait(process, 15)


def plant_started(logs: Path) -> bool:
    """
    Return whether the plant got past the handshake (then it notices a silent peer itself).

    The plant says so in its lifecycle file (``biped_lockstep.lifecycle``), which the
    runner names in its parameters.
    """
    return handshake_done(logs / LIFECYCLE_FILE)


def _echo_new_lines(path: Path, shown: int) -> int:
    lines = path.read_text(errors="replace").splitlines()
    for line in lines[shown:]:
        print(f"  {line}", file=sys.stderr)
    return len(lines)


def run_scenario(scenario: Scenario, out: Path, duration: float | None = None,
                 domain_id: int | None = None, extra_parameters: dict | None = None,
                 timeout: float | None = None, on_start=None,
                 progress: bool = False, realtime: bool = False,
                 compose: bool = False, viz_port: int = -1) -> RunResult:
    """
    Start the three nodes, wait for the plant to end, stop the others.

    on_start(processes) is called once all three are started (tests use it to kill one);
    a record the plant could not finalize (it was killed, its disk was full) is recovered
    (``biped_record.recovery.recover``) and ``RunResult.recovered`` says so;
    realtime: the plant paces its ticks to the wall clock; compose: the three nodes run in
    one process (``biped_bringup.compose``), logging to ``biped_sim.log``; viz_port >= 0:
    the plant streams what it records to Foxglove on that port of 127.0.0.1 (0: any).
    """
    check_options(scenario, duration, realtime, compose, viz_port)
    external = scenario.leader.source == "external"
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    bag, logs, params_dir = out / "run", out / "logs", out / "params"
    if bag.exists():
        raise FileExistsError(f"{bag} exists: choose another --out")
    logs.mkdir(exist_ok=True)
    params_dir.mkdir(exist_ok=True)
    parameters = node_parameters(scenario, bag, duration, realtime, viz_port)
    # Left from an earlier attempt into this folder, it would say a new plant had started.
    (logs / LIFECYCLE_FILE).unlink(missing_ok=True)
    parameters["biped_sim"]["lifecycle_file"] = str(logs / LIFECYCLE_FILE)
    for node, extra in (extra_parameters or {}).items():
        parameters[node].update(extra)
    if compose:
        nodes = (("biped_sim", COMPOSED),)
        (params_dir / "biped_sim.yaml").write_text(yaml.safe_dump(
            {node: {"ros__parameters": parameters[node]} for node in parameters}))
    else:
        nodes = tuple((node, module) for node, module in NODES
                      if not (external and node == "leader"))
        for node, _ in nodes:
            (params_dir / f"{node}.yaml").write_text(yaml.safe_dump(
                {"/**": {"ros__parameters": parameters[node]}}))
    # From here on the domain is reserved: whatever happens, the finally below frees it.
    reservation = DomainReservation(domain_id, holder=f"{RUN_HOLDER} (pid {os.getpid()}) "
                                    f"writing {out.resolve()}")
    domain_id = reservation.domain_id
    if progress:
        print(f"  on ROS_DOMAIN_ID={domain_id}, localhost only", file=sys.stderr)
    env = localhost_environment(domain_id)
    env[KEY_VARIABLE] = new_key()
    # A device cannot sign; nothing else is heard unsigned, whatever the caller exported.
    env[OPEN_TOPICS_VARIABLE] = LEADER_WRENCH if external else ""
    processes, files = {}, []
    start = time.monotonic()
    interrupted = False
    try:
        (out / "domain_id").write_text(f"{domain_id}\n")     # for biped teleop
        for node, module in nodes:
            params_file = params_dir / f"{node}.yaml"
            log = open(logs / f"{node}.log", "w")
            files.append(log)
            # A session of its own: a Ctrl-C in the terminal reaches the runner only, which
            # then stops each node once (a second signal could cut the recording short).
            # The domain's lock is inherited: the domain stays reserved while a node lives.
            processes[node] = subprocess.Popen(
                [sys.executable, "-m", module, "--ros-args", "--params-file", str(params_file)],
                env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
                pass_fds=(reservation.fileno(),), preexec_fn=_die_with(os.getpid()))
        if on_start is not None:
            on_start(processes)
        limit = timeout if timeout is not None else 60.0 + 20.0 * (duration or scenario.duration)
        plant, shown = processes["biped_sim"], 0
        while plant.poll() is None:
            peer_died = any(p.poll() is not None for n, p in processes.items() if n != "biped_sim")
            if time.monotonic() - start > limit or (peer_died and not plant_started(logs)):
                plant.send_signal(signal.SIGINT)   # a peer died before tick 0, or time is up
                _wait(plant, 30)
                break
            time.sleep(0.2)
            if progress:
                shown = _echo_new_lines(logs / "biped_sim.log", shown)
        if progress:
            _echo_new_lines(logs / "biped_sim.log", shown)
    except KeyboardInterrupt:
        interrupted = True   # the nodes are stopped below; the plant finalizes its recording
    finally:
        with _signals_ignored():
            started = plant_started(logs)
            _stop(processes, started)
            for log in files:
                log.close()
            reservation.release()
    return RunResult({node: p.returncode for node, p in processes.items()}, bag, logs,
                     domain_id, time.monotonic() - start, recover_if_unfinalized(bag),
                     interrupted, started)


def recover_if_unfinalized(bag: Path) -> str | None:
    """
    Recover the record of a plant that died without finalizing it (killed, or its disk full).

    Return one line saying what was done, or None if the record was finalized.
    """
    from biped_record.reader import RecordError
    from biped_record.recovery import recover
    from biped_record.writer_process import wait_until_written

    # A plant that died leaves its writer process finishing the record: that comes first.
    if bag.is_dir() and not wait_until_written(bag):
        return "the record's writer did not finish; the record is left as it is"
    if not bag.is_dir() or (bag / "metadata.yaml").exists() or not any(bag.glob("*.mcap")):
        return None
    try:
        return recover(bag)
    except (RecordError, OSError) as err:
        return f"could not recover the record: {err}"
