"""``biped``: the project's command-line tool.

``biped run`` is the main job. Until the ROS nodes and the steering scenario exist it walks
the shipped gait in one process and writes a summary, the step records and figures.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from biped_controller.core.law import Gains
from biped_description.model import load_biped


def run(args) -> int:
    from biped_bringup.figures import walk_figures
    from biped_controller.gait_file import load_gait
    from biped_gait.closed_loop import walk as walk_loop
    from biped_gait.gaits import default_gait_path

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    biped = load_biped(args.robot)
    gait = load_gait(args.gait or default_gait_path())
    print(f"biped run: walking gait {gait.name!r} unforced for {args.duration:.1f} s at "
          f"{1 / args.dt:.0f} Hz in one process (the steering scenario comes with the ROS "
          "nodes)", file=sys.stderr)
    result = walk_loop(biped, gait, 10 ** 9, dt=args.dt, max_time=args.duration, record=True,
                       progress=True)
    steps = result.steps
    with open(out / "steps.jsonl", "w") as stream:
        for record in steps:
            stream.write(json.dumps(record.as_json()) + "\n")
    failure = result.failure
    summary = {
        "kind": "walk", "gait": gait.name,
        "completed": failure is None,
        "failure": None if failure is None else {"reason": failure.reason.value,
                                                 "time": failure.time,
                                                 "message": failure.message},
        "sim_time": result.final.t, "steps": len(steps),
        "distance": float(np.linalg.norm(steps[-1].foot[:2] - steps[0].foot[:2]))
        if len(steps) > 1 else 0.0,
        "final_speed": steps[-1].speed if steps else None,
        "final_step_duration": steps[-1].duration if steps else None,
        "wall_time": result.wall_time,
        "real_time_factor": result.final.t / max(result.wall_time, 1e-9),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    figures = walk_figures(result, gait, out)
    print(f"biped run: {'completed' if failure is None else failure}; {len(steps)} steps; "
          f"wrote {out}/summary.json, steps.jsonl, {', '.join(f.name for f in figures)}",
          file=sys.stderr)
    return 0 if failure is None else 1


def walk(args) -> int:
    from biped_controller.gait_file import load_gait
    from biped_gait.closed_loop import walk as walk_loop
    from biped_gait.gaits import default_gait_path

    biped = load_biped(args.robot)
    gait = load_gait(args.gait or default_gait_path())
    force = np.asarray(args.force, dtype=float)
    if not np.all(np.isfinite(force)):
        print(f"biped walk: --force must be finite, got {args.force}", file=sys.stderr)
        return 2
    result = walk_loop(biped, gait, args.steps, dt=args.dt, gains=Gains(eps_l=args.eps_l),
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
    return 0 if result.failure is None else 1


def gait_design(args) -> int:
    from biped_controller.gait_file import save_gait
    from biped_gait.gaits import FIRST_WALK, design_first_walk

    biped = load_biped(args.robot)
    gait = design_first_walk(biped, progress=True)
    save_gait(gait, args.out)
    print(f"biped gait design: wrote {args.out} ({FIRST_WALK})", file=sys.stderr)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="biped", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    run_parser = commands.add_parser("run", help="run the main job")
    run_parser.add_argument("--out", default="runs/latest", help="output directory")
    run_parser.add_argument("--gait", help="gait file (default: the shipped gait)")
    run_parser.add_argument("--duration", type=positive, default=10.0, help="sim time [s]")
    run_parser.add_argument("--dt", type=positive, default=1e-3, help="control period [s]")
    run_parser.add_argument("--robot", help="robot parameter YAML (default: the shipped one)")
    run_parser.set_defaults(handler=run)

    walk_parser = commands.add_parser("walk", help="walk in one process and print each step")
    walk_parser.add_argument("--gait", help="gait file (default: the shipped gait)")
    walk_parser.add_argument("--steps", type=lambda t: max(1, int(t)), default=20,
                             help="steps to walk")
    walk_parser.add_argument("--json", action="store_true", help="JSON lines, one per step")
    walk_parser.add_argument("--force", type=float, nargs=3, default=(0.0, 0.0, 0.0),
                             metavar=("FX", "FY", "FZ"),
                             help="constant hand force [N] in odom (default 0)")
    walk_parser.add_argument("--dt", type=positive, default=1e-3, help="control period [s]")
    walk_parser.add_argument("--eps-l", type=positive, default=Gains.eps_l,
                             help="locomotion gain parameter eps_l of (14) [-]")
    walk_parser.add_argument("--robot", help="robot parameter YAML (default: the shipped one)")
    walk_parser.set_defaults(handler=walk)

    gait_parser = commands.add_parser("gait", help="gait tools")
    gait_commands = gait_parser.add_subparsers(dest="gait_command", required=True)
    design_parser = gait_commands.add_parser(
        "design", help="regenerate the shipped first walking gait from its design")
    design_parser.add_argument("--out", required=True, help="gait file to write")
    design_parser.add_argument("--robot", help="robot parameter YAML (default: the shipped one)")
    design_parser.set_defaults(handler=gait_design)
    return parser


def positive(text: str) -> float:
    value = float(text)
    if not (np.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return value


def main(argv=None) -> int:
    from biped_controller.core.gait import GaitError
    from biped_description.params import ParameterError

    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except (GaitError, ParameterError, OSError, ValueError) as err:
        print(f"biped {args.command}: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
