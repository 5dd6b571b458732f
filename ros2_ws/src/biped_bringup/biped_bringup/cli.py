"""``biped``: the project's command-line tool.

``biped run`` is the main job. Until the walking controller and the steering scenario
exist it runs the plant demonstration (``biped_bringup.demo``) and writes its summary.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from biped_controller.core.law import Gains
from biped_description.model import load_biped
from biped_sim.core.integrator import HybridPlant


def run(args) -> int:
    from biped_bringup.demo import SwingPD, initial_state

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    biped = load_biped(args.robot)
    plant = HybridPlant(biped, dt=args.dt)
    state = initial_state(biped)
    torques = SwingPD(biped, state)
    print(f"biped run: plant demonstration (the steering scenario needs the walking "
          f"controller), {args.duration:.2f} s at {1 / args.dt:.0f} Hz", file=sys.stderr)
    samples, impacts, failure = [], [], None
    wall_start = time.perf_counter()
    while state.t < args.duration - 1e-12:
        result = plant.advance(state, torques(state), np.zeros(3))
        impacts += [{"time": e.time, "stance_before": e.stance_before,
                     "impulse": e.result.impulse.tolist(),
                     "old_stance_velocity": e.result.old_stance_velocity.tolist()}
                    for e in result.impacts]
        state = result.state
        samples.append([state.t, *result.ground_reaction])
        if round(state.t / args.dt) % 100 == 0:
            print(f"  t = {state.t:6.3f} s  steps = {state.steps}  vertical ground reaction = "
                  f"{result.ground_reaction[2]:7.1f} N", file=sys.stderr)
        if result.failure is not None:
            failure = result.failure
            break
    wall = time.perf_counter() - wall_start
    summary = {
        "kind": "plant_demo",
        "completed": failure is None,
        "failure": None if failure is None else {"reason": failure.reason.value,
                                                 "time": failure.time,
                                                 "message": failure.message},
        "sim_time": state.t, "steps": state.steps, "impacts": impacts,
        "wall_time": wall, "real_time_factor": state.t / wall if wall > 0 else None,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    np.savetxt(out / "ground_reaction.csv", np.array(samples), delimiter=",",
               header="t [s], F_x [N], F_y [N], F_z [N] (on the stance foot, odom axes)")
    print(f"biped run: {'completed' if failure is None else failure}; "
          f"{len(impacts)} impact(s); wrote {out}/summary.json", file=sys.stderr)
    return 0


def walk(args) -> int:
    from biped_controller.core.gait import load_gait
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
    from biped_controller.core.gait import save_gait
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
    run_parser.add_argument("--duration", type=float, default=1.0, help="sim time [s]")
    run_parser.add_argument("--dt", type=float, default=1e-3, help="control period [s]")
    run_parser.add_argument("--robot", help="robot parameter YAML (default: the shipped one)")
    run_parser.set_defaults(handler=run)

    walk_parser = commands.add_parser("walk", help="walk in one process and print each step")
    walk_parser.add_argument("--gait", help="gait file (default: the shipped gait)")
    walk_parser.add_argument("--steps", type=int, default=20, help="steps to walk")
    walk_parser.add_argument("--json", action="store_true", help="JSON lines, one per step")
    walk_parser.add_argument("--force", type=float, nargs=3, default=(0.0, 0.0, 0.0),
                             metavar=("FX", "FY", "FZ"),
                             help="constant hand force [N] in odom (default 0)")
    walk_parser.add_argument("--dt", type=float, default=1e-3, help="control period [s]")
    walk_parser.add_argument("--eps-l", type=float, default=Gains.eps_l,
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


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    return args.handler(args)


if __name__ == "__main__":
    sys.exit(main())
