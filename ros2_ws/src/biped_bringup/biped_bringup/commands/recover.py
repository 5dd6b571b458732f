"""``biped recover RUN``: rewrite a record the plant could not finalize."""
from __future__ import annotations

import sys

from biped_record.exit_codes import CommandExit


def handle(args) -> int:
    from biped_record.recovery import recover

    def say(text):
        print(f"biped recover: {text}", file=sys.stderr)
    say(recover(args.run, say))
    return CommandExit.SUCCESS


def add_to(commands) -> None:
    """Declare the verb and its arguments on ``commands`` (argparse subparsers)."""
    recover_parser = commands.add_parser(
        "recover", help="rewrite a record the plant could not finalize (killed, disk full) "
        "from what is intact, as a finalized one; the original is kept next to it")
    recover_parser.add_argument("run", help="run directory or .mcap file")
    recover_parser.set_defaults(handler=handle)
