"""
``biped``: the project's command-line tool.

``biped run [SCENARIO]`` is the main job: the scenario's three ROS 2 nodes, recorded.
``biped walk`` runs the controller and the plant in one process. Each verb is a module of
``biped_bringup.commands``, its arguments declared beside its handler; the handlers import
what they use when they run, so that ``biped -h`` loads neither ROS nor matplotlib.
"""
from __future__ import annotations

import argparse
import sys

from biped_bringup.commands import (compare, gait, play, plot, recover, run, sweep, teleop,
                                    walk)
from biped_record.exit_codes import CommandExit

#: The verbs in the order ``biped -h`` lists them.
VERBS = (run, plot, play, recover, teleop, walk, gait, sweep, compare)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="biped", description=__doc__.strip().splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    for verb in VERBS:
        verb.add_to(commands)
    return parser


def _one_line(text: str) -> str:
    """``text`` with control characters and line breaks escaped: one line, none forged."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def main(argv=None) -> int:
    command = "biped"
    try:
        from biped_record.reader import RecordError
        from biped_controller.core.gait import GaitError
        from biped_description.params import ParameterError

        args = build_parser().parse_args(argv)
        command = " ".join(filter(None, ("biped", args.command,
                                         getattr(args, "gait_command", None))))
        try:
            return args.handler(args)
        except (GaitError, ParameterError, RecordError, OSError, ValueError) as err:
            # A message may quote a file's key or value, or a path: escaped, it cannot
            # print a line of its own (such as a forged "biped run: completed").
            print(f"{command}: {_one_line(str(err))}", file=sys.stderr)
            return CommandExit.REFUSED
    except KeyboardInterrupt:        # also during the imports: no traceback
        print(f"{command}: interrupted", file=sys.stderr)
        return CommandExit.INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
