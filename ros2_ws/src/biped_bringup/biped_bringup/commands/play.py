"""``biped play RUN``: replay a recorded run on its topics, timed as recorded."""
from __future__ import annotations

import sys

from biped_bringup.commands.arguments import positive


def handle(args) -> int:
    from biped_record.reader import open_record

    def say(text):
        print(f"biped play: {text}", file=sys.stderr)
    # Checked before rclpy loads: a record that cannot be played is refused at once.
    record = open_record(args.run, progress=say)
    from biped_bringup.play import play_on_domain

    return play_on_domain(record, rate=args.rate, topics=args.topics,
                          wait_subscribers=args.wait_subscribers, domain_id=args.domain_id)


def add_to(commands) -> None:
    """Declare the verb and its arguments on ``commands`` (argparse subparsers)."""
    play_parser = commands.add_parser("play", help="replay a recorded run on its topics")
    play_parser.add_argument("run", help="run directory or .mcap file")
    play_parser.add_argument("--rate", type=positive, default=1.0, help="speed factor")
    play_parser.add_argument("--topics", nargs="+", help="only these topics")
    play_parser.add_argument("--wait-subscribers", type=float, default=2.0,
                             help="wait up to this long [s] for a subscriber per topic")
    play_parser.add_argument("--domain-id", type=int,
                             help="ROS_DOMAIN_ID (default: the environment's, else a free "
                                  "one); refused if a run of this machine holds it; "
                                  "discovery stays on localhost")
    play_parser.set_defaults(handler=handle)
