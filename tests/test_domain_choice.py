"""
The ROS domain a run, a replay or a teleop is on: chosen, joined, or refused when held.

Every process that starts ROS nodes here runs with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
and a domain id reserved for its test.
"""
import os
from pathlib import Path
import subprocess
import sys
import time

from biped_bringup import cli
from biped_bringup.runner import (domain_holder, DomainHeldError, DomainReservation,
                                  requested_domain)
import pytest

#: Stands for the lock a `biped run` holds on its domain (as run_scenario writes it).
RUN_HOLDER = "biped run (pid 4242) writing /somewhere/runs/other"
RECORD = Path(__file__).parent / "data" / "uncompressed_run"


@pytest.fixture()
def held_by_a_run():
    """Return a domain id that a (stand-in) run of this machine holds for the test's life."""
    with DomainReservation(holder=RUN_HOLDER) as reservation:
        yield reservation.domain_id


def one_line(capsys) -> str:
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1, lines
    return lines[0]


def test_a_reservation_names_its_holder_while_it_holds_the_domain():
    with DomainReservation(holder="the holder's name") as reservation:
        assert domain_holder(reservation.domain_id) == "the holder's name"
        with pytest.raises(DomainHeldError, match="held by the holder's name"):
            DomainReservation(reservation.domain_id)
    assert domain_holder(reservation.domain_id) is None


@pytest.mark.parametrize("how", ["flag", "environment"])
def test_biped_run_refuses_a_domain_a_run_holds_at_once_naming_it(
        held_by_a_run, how, tmp_path, monkeypatch, capsys):
    out = tmp_path / "out"
    argv = ["run", "--out", str(out), "--duration", "0.3"]
    if how == "flag":
        argv += ["--domain-id", str(held_by_a_run)]
    else:
        monkeypatch.setenv("ROS_DOMAIN_ID", str(held_by_a_run))
    started = time.monotonic()
    assert cli.main(argv) == 2
    assert time.monotonic() - started < 10
    given_as = "--domain-id" if how == "flag" else "ROS_DOMAIN_ID (from the environment)"
    assert one_line(capsys) == (f"biped run: {given_as} {held_by_a_run} is held by "
                                f"{RUN_HOLDER}; choose another domain, or none: a free one "
                                "is reserved")
    assert not out.exists()          # refused before anything is written


@pytest.mark.parametrize("argv, message", [
    (["--domain-id", "233"], "--domain-id 233: a ROS 2 domain id is 0 to 232"),
    (["--domain-id", "-1"], "--domain-id -1: a ROS 2 domain id is 0 to 232"),
])
def test_a_domain_id_ros_cannot_use_is_refused(argv, message, tmp_path, capsys):
    assert cli.main(["run", "--out", str(tmp_path / "out"), *argv]) == 2
    assert one_line(capsys) == f"biped run: {message}"


def test_the_environments_domain_is_taken_unless_the_flag_says_otherwise():
    assert requested_domain(None, {"ROS_DOMAIN_ID": "7"}) == (
        7, "ROS_DOMAIN_ID (from the environment)")
    assert requested_domain(12, {"ROS_DOMAIN_ID": "7"}) == (12, "--domain-id")
    assert requested_domain(None, {"ROS_DOMAIN_ID": ""}) == (None, "")   # unset, as in ROS
    assert requested_domain(None, {}) == (None, "")
    with pytest.raises(ValueError, match="ROS_DOMAIN_ID .* is 'seven', not a domain id"):
        requested_domain(None, {"ROS_DOMAIN_ID": "seven"})


def test_biped_play_refuses_a_domain_a_run_holds(held_by_a_run, capsys, monkeypatch):
    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    assert cli.main(["play", str(RECORD), "--domain-id", str(held_by_a_run)]) == 2
    assert one_line(capsys) == (f"biped play: --domain-id {held_by_a_run} is held by "
                                f"{RUN_HOLDER}; choose another domain, or none: a free one "
                                "is reserved")


def test_biped_teleop_refuses_a_missing_run_directory_at_once(tmp_path, capsys):
    started = time.monotonic()
    assert cli.main(["teleop", str(tmp_path / "no_such_run")]) == 2
    assert time.monotonic() - started < 2
    assert one_line(capsys) == (f"biped teleop: {tmp_path / 'no_such_run'}: no such run "
                                "directory (give the --out of a `biped run` started first, "
                                "or --domain-id)")


def test_biped_teleop_says_it_waits_for_a_run_directory_without_its_run_yet(
        tmp_path, capsys):
    from biped_bringup.teleop import run_settings

    with pytest.raises(FileNotFoundError, match="no domain_id after 0.3 s"):
        run_settings(tmp_path, wait=0.3)
    assert f"waiting up to 0.3 s for the run in {tmp_path} to start" in \
        capsys.readouterr().err


def test_a_run_on_a_chosen_domain_is_heard_there_and_holds_it(tmp_path, capsys, monkeypatch):
    """
    A listener with the stock Fast DDS settings joins the run's graph on its domain.

    While the run lasts, a second run on that domain is refused, naming the first.
    """
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    with DomainReservation() as probe:
        domain = probe.domain_id         # free now; the run takes it below
    out = tmp_path / "first"
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env.pop("ROS_DOMAIN_ID", None)
    runner = subprocess.Popen([sys.executable, "-m", "biped_bringup.cli", "run", "--compose",
                               "--domain-id", str(domain), "--duration", "20", "--out",
                               str(out)], env=env, stderr=subprocess.PIPE, text=True)
    context = rclpy.Context()
    heard = []
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not (out / "domain_id").exists():
            time.sleep(0.05)
        assert int((out / "domain_id").read_text()) == domain
        holder = domain_holder(domain)
        assert holder.startswith("biped run (pid ") and holder.endswith(str(out.resolve()))
        assert cli.main(["run", "--domain-id", str(domain), "--out", str(tmp_path / "second"),
                         "--duration", "1"]) == 2
        assert f"--domain-id {domain} is held by {holder}" in one_line(capsys)
        monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        monkeypatch.delenv("FASTRTPS_DEFAULT_PROFILES_FILE", raising=False)   # stock settings
        rclpy.init(context=context, domain_id=domain)
        node = rclpy.create_node("joined_listener", context=context)
        node.create_subscription(Clock, "/clock", lambda message: heard.append(
            message.clock.sec), QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not heard:
            executor.spin_once(timeout_sec=0.1)
        executor.shutdown()
        node.destroy_node()
    finally:
        if context.ok():
            rclpy.shutdown(context=context)
        runner.terminate()                     # Ctrl-C's twin: the run finalizes and ends
        _, stderr = runner.communicate(timeout=60)
    assert heard, stderr
    assert f"on ROS_DOMAIN_ID={domain}, localhost only" in stderr
