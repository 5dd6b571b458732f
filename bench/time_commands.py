"""
Time the commands the README documents, so that the times docs/performance.md quotes stay true.

Run: .venv/bin/python bench/time_commands.py [--only NAME ...] [--list]
Runs each command as a user would (``python -m biped_bringup.cli ...``, output into a
temporary folder, DDS on localhost and on a domain the run reserves) one after another and
prints, per command, its wall time, how long it took to print its first line, and the
longest silence between two lines (a command that takes over 2 s should never be silent
longer than that), with the line that ended it. The commands that need a record use the
one the first ``run`` wrote. Interactive commands (teleop, a live run) and the long ones
(sweep, gait optimize) are not timed. Nothing here fails on a slow machine; the exit code
is 1 only if a command failed.
"""
from __future__ import annotations

import argparse
import os
import selectors
import subprocess
import sys
import tempfile
import time

#: name -> the command's arguments after ``biped`` ({out}: the temporary folder); in order:
#: the later ones read the record of ``run``.
COMMANDS = {
    "run": ["run", "--out", "{out}/run"],
    "run --compose": ["run", "--compose", "--out", "{out}/run_compose"],
    "walk": ["walk"],
    "walk --scenario steering": ["walk", "--scenario", "steering"],
    "gait verify": ["gait", "verify"],
    "plot": ["plot", "{out}/run", "--out", "{out}/plot"],
    "play --rate 20": ["play", "{out}/run", "--rate", "20"],
    "recover": ["recover", "{out}/run"],
}


def timed(argv: list) -> dict:
    """
    Run ``biped argv``; return its exit code, wall time, first line and longest silence [s].

    ``after``: the output that ended the longest silence (its first 60 characters).
    """
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env.pop("ROS_DOMAIN_ID", None)       # each run and replay reserves a free domain
    started = time.monotonic()
    process = subprocess.Popen([sys.executable, "-m", "biped_bringup.cli", *argv], env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    selector = selectors.DefaultSelector()
    selector.register(process.stdout, selectors.EVENT_READ)
    last, first, silence, tail, after = started, None, 0.0, b"", ""
    while True:
        if not selector.select(timeout=1.0):
            continue
        chunk = os.read(process.stdout.fileno(), 65536)
        now = time.monotonic()
        if not chunk:
            break
        if b"\n" in chunk or b"\r" in chunk:
            first = now - started if first is None else first
            if now - last > silence:
                silence, after = now - last, chunk.decode(errors="replace").strip()[:60]
            last = now
        tail = (tail + chunk)[-400:]
    code = process.wait()
    ended = time.monotonic()
    if ended - last > silence:
        silence, after = ended - last, "(the end)"
    return {"code": code, "wall": ended - started, "first": first, "silence": silence,
            "after": after, "tail": tail.decode(errors="replace")}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument("--only", nargs="+", metavar="NAME", choices=COMMANDS,
                        help="time only these (those after run need run's record)")
    parser.add_argument("--list", action="store_true", help="list the commands and stop")
    args = parser.parse_args()
    if args.list:
        for name, argv in COMMANDS.items():
            print(f"{name:28} biped {' '.join(argv)}")
        return 0
    failed = 0
    with tempfile.TemporaryDirectory() as out:
        print(f"{'command':28} {'exit':>4} {'wall [s]':>9} {'first line [s]':>15} "
              f"{'longest silence [s]':>20}")
        for name in args.only or COMMANDS:
            argv = [part.format(out=out) for part in COMMANDS[name]]
            found = timed(argv)
            first = "-" if found["first"] is None else f"{found['first']:.1f}"
            print(f"{name:28} {found['code']:>4} {found['wall']:9.1f} {first:>15} "
                  f"{found['silence']:20.1f}  (ended by: {found['after']})", flush=True)
            if found["code"] not in (0,):
                failed = 1
                print(f"  its last output: {found['tail'].strip()}")
    return failed


if __name__ == "__main__":
    sys.exit(main())
