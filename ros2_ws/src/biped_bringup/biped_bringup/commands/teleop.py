"""``biped teleop [RUN]``: steer a run's live leader from the keyboard."""
from __future__ import annotations

import sys

from biped_bringup.commands.arguments import positive
from biped_record.exit_codes import CommandExit


def handle(args) -> int:
    from biped_bringup.teleop import steer

    sent, topic = steer(args.run, domain_id=args.domain_id, rate=args.rate, topic=args.topic,
                        speed=args.speed, max_speed=args.max_speed,
                        max_turn_rate=args.max_turn_rate)
    print(f"biped teleop: sent {sent} commands on {topic}", file=sys.stderr)
    return CommandExit.SUCCESS


def add_to(commands) -> None:
    """Declare the verb and its arguments on ``commands`` (argparse subparsers)."""
    teleop_parser = commands.add_parser(
        "teleop", help="steer a run's live leader from the keyboard (Twist on /cmd_vel)")
    teleop_parser.add_argument("run", nargs="?", default="runs/latest",
                               help="the run's directory (its --out; default runs/latest): "
                                    "its domain id and the leader's limits")
    teleop_parser.add_argument("--domain-id", type=int,
                               help="ROS_DOMAIN_ID to steer on instead of a run directory's "
                                    "(the environment's is not used: the run directory says "
                                    "its domain); discovery stays on localhost")
    teleop_parser.add_argument("--topic", help="Twist topic (default: the run's, /cmd_vel)")
    teleop_parser.add_argument("--rate", type=positive, default=20.0,
                               help="commands per second [Hz] (default 20)")
    teleop_parser.add_argument("--speed", type=float, help="starting speed [m/s] (default: "
                               "the run's fallback speed, the gait's)")
    teleop_parser.add_argument("--max-speed", type=positive, help="[m/s] (default: the run's)")
    teleop_parser.add_argument("--max-turn-rate", type=positive,
                               help="[rad/s] (default: the run's)")
    teleop_parser.set_defaults(handler=handle)
