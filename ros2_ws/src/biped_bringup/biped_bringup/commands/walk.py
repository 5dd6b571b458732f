"""``biped walk``: the controller and the plant in one process, one line per step."""
from __future__ import annotations

import json
import sys

from biped_bringup.commands.arguments import finite, load_biped, positive
from biped_record.exit_codes import CommandExit

#: ``biped walk`` without a scenario: steps of the shipped gait, at this control period [s].
WALK_STEPS, WALK_PERIOD = 20, 1e-3


def handle(args) -> int:
    if args.scenario:
        from biped_bringup.in_process import refuse_walk_options, walk_scenario
        from biped_bringup.scenario import load_scenario

        refuse_walk_options({name: getattr(args, name) for name in
                             ("gait", "robot", "force", "dt", "eps_l", "steps")})
        result, _ = walk_scenario(load_scenario(args.scenario), record=False,
                                  progress=not args.json)
    else:
        from biped_controller.core.law import Gains
        from biped_controller.gait_file import load_library
        from biped_gait.closed_loop import walk as walk_loop
        from biped_gait.gaits import default_gait_path, gait_file_or_name
        import numpy as np

        force = np.asarray(args.force or (0.0, 0.0, 0.0))
        gait = gait_file_or_name(args.gait) if args.gait else default_gait_path()
        result = walk_loop(load_biped(args.robot), load_library(gait),
                           args.steps or WALK_STEPS, dt=args.dt or WALK_PERIOD,
                           gains=Gains(eps_l=args.eps_l or Gains.eps_l),
                           force=(lambda t, state: force) if np.any(force) else None,
                           progress=not args.json)
    if args.json:
        for record in result.steps:
            print(json.dumps(record.as_json()))
        if result.failure is not None and (not result.steps or result.steps[-1].failure is None):
            print(json.dumps({"step": len(result.steps), "failure": result.failure.reason.value,
                              "time": result.failure.time, "message": result.failure.message}))
    sim = result.final.t
    print(f"biped walk: {len(result.steps)} steps in {sim:.3f} s of sim time, "
          f"{result.wall_time:.2f} s wall ({sim / max(result.wall_time, 1e-9):.1f}x real time); "
          f"{'no failure' if result.failure is None else result.failure}", file=sys.stderr)
    return CommandExit.SUCCESS if result.failure is None else CommandExit.NOT_COMPLETED


def add_to(commands) -> None:
    """Declare the verb and its arguments on ``commands`` (argparse subparsers)."""
    from biped_controller.core.law import Gains

    walk_parser = commands.add_parser("walk", help="walk in one process and print each step")
    walk_parser.add_argument("--gait", help="gait file or a shipped gait's name (default: "
                             "follow)")
    walk_parser.add_argument("--scenario", help="walk this scenario's leader and duration "
                             "instead (the numbers of `biped run` without the middleware): "
                             "a file or a shipped scenario's name")
    walk_parser.add_argument("--steps", type=lambda t: max(1, int(t)),
                             help=f"steps to walk (default {WALK_STEPS})")
    walk_parser.add_argument("--json", action="store_true", help="JSON lines, one per step")
    walk_parser.add_argument("--force", type=finite, nargs=3,
                             metavar=("FX", "FY", "FZ"),
                             help="constant hand force [N] in odom (default 0)")
    walk_parser.add_argument("--dt", type=positive,
                             help=f"control period [s] (default {WALK_PERIOD:g})")
    walk_parser.add_argument("--eps-l", type=positive, help="locomotion gain parameter eps_l "
                             f"of (14) [-] (default {Gains.eps_l:g})")
    walk_parser.add_argument("--robot", help="robot parameter YAML (default: the shipped one)")
    walk_parser.set_defaults(handler=handle)
