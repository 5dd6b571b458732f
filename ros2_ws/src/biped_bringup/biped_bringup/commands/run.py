"""``biped run [SCENARIO]``: the main job, a scenario's three nodes over DDS, recorded."""
from __future__ import annotations

from biped_bringup.commands.arguments import port, positive


def handle(args) -> int:
    from biped_bringup.main_job import run_main_job

    return run_main_job(args.scenario, args.out, duration=args.duration,
                        realtime=args.realtime, compose=args.compose,
                        viz_port=args.viz_port if args.viz else -1, domain_id=args.domain_id)


def add_to(commands) -> None:
    """Declare the verb and its arguments on ``commands`` (argparse subparsers)."""
    run_parser = commands.add_parser(
        "run", help="run a scenario: plant, controller and leader over DDS, recorded")
    run_parser.add_argument("scenario", nargs="?", help="scenario file or a shipped "
                            "scenario's name (steering, straight, slow_leader, sharp_turn, "
                            "live; default: steering, the paper's Fig. 2 experiment)")
    run_parser.add_argument("--out", help="output directory (default: runs/<date-time>, "
                            "linked from runs/latest)")
    run_parser.add_argument("--duration", type=positive, help="sim time [s] (default: the "
                            "scenario's)")
    run_parser.add_argument("--realtime", action="store_true", help="pace the ticks to the "
                            "wall clock (real-time factor 1); a lag of more than 0.25 s is "
                            "told at once; lateness and drift go to summary.json")
    run_parser.add_argument("--compose", action="store_true", help="run the three nodes in "
                            "one process (as a component container): the same topics and "
                            "record, faster on few cores")
    run_parser.add_argument("--viz", action="store_true", help="stream the run to Foxglove "
                            "(WebSocket on 127.0.0.1) as it goes: the robot, markers, forces")
    run_parser.add_argument("--viz-port", type=port, default=8765,
                            help="port of the live view (default 8765, Foxglove's)")
    run_parser.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID to run on, e.g. "
                            "that of a viewer (default: the environment's ROS_DOMAIN_ID, "
                            "else a free one); refused if another process of this machine "
                            "holds it; discovery stays on localhost")
    run_parser.set_defaults(handler=handle)
