"""
``biped``: the project's command-line tool.

``biped run [SCENARIO]`` is the main job: the scenario's three ROS 2 nodes, recorded.
``biped walk`` runs the controller and the plant in one process.
"""
from __future__ import annotations

import argparse
import json
import math
import sys

from biped_record.exit_codes import CommandExit


#: ``biped walk`` without a scenario: steps of the shipped gait, at this control period [s].
WALK_STEPS, WALK_PERIOD = 20, 1e-3
#: ``biped plot -h``. The numbers are biped_bringup.figures.animation's (a test holds them equal);
#: importing it here would load matplotlib for every command.
PLOT_DESCRIPTION = (
    "Write the five figures of paper Fig. 2 (workspace.png, force.png, speed.png, "
    "theta.png, heading.png) and walk.gif, from the recording alone. walk.gif: 640 x 480 "
    "px, 20 frames per second of sim time, played in real time; a camera following the "
    "robot with equal axis scales; the links as thick segments with the joints as dots, "
    "the stance foot (filled square) and the swing foot (hollow circle), the leader's "
    "intended hand position (red star), the hand force as an arrow from the hand at a scale "
    "in N per m given in the legend, the obstacles, the intended path, the hip's path and "
    "the footsteps on the ground; the title gives the sim time and the step count.")


def load_biped(robot):
    # Imported when used: the models load pinocchio, and every import happens inside main(),
    # where a Ctrl-C ends in one line.
    from biped_description.model import load_biped as load

    return load(robot)


def run(args) -> int:
    from biped_bringup.main_job import run_main_job

    return run_main_job(args.scenario, args.out, duration=args.duration,
                        realtime=args.realtime, compose=args.compose,
                        viz_port=args.viz_port if args.viz else -1, domain_id=args.domain_id)


def plot(args) -> int:
    from biped_record.reader import bag_file

    def say(text):
        print(f"biped plot: {text}", file=sys.stderr)
    # A missing run is refused at once, and the first line comes before matplotlib loads.
    say(f"reading {bag_file(args.run)}")
    from biped_bringup.figures.plots import make_figures, read_figure_series

    series = read_figure_series(args.run, say)
    if series.note:
        say(series.note)
    figures = make_figures(args.run, args.out, series, say)
    say(f"wrote {', '.join(str(f) for f in figures)}")
    return CommandExit.SUCCESS


def recover_run(args) -> int:
    from biped_record.recovery import recover

    def say(text):
        print(f"biped recover: {text}", file=sys.stderr)
    say(recover(args.run, say))
    return CommandExit.SUCCESS


def play_run(args) -> int:
    from biped_record.reader import open_record

    def say(text):
        print(f"biped play: {text}", file=sys.stderr)
    # Checked before rclpy loads: a record that cannot be played is refused at once.
    record = open_record(args.run, progress=say)
    from biped_bringup.play import play_on_domain

    return play_on_domain(record, rate=args.rate, topics=args.topics,
                          wait_subscribers=args.wait_subscribers, domain_id=args.domain_id)


def teleop_run(args) -> int:
    from biped_bringup.teleop import steer

    sent, topic = steer(args.run, domain_id=args.domain_id, rate=args.rate, topic=args.topic,
                        speed=args.speed, max_speed=args.max_speed,
                        max_turn_rate=args.max_turn_rate)
    print(f"biped teleop: sent {sent} commands on {topic}", file=sys.stderr)
    return CommandExit.SUCCESS


def walk(args) -> int:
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


def gait_design(args) -> int:
    from biped_controller.core.gait import with_measured
    from biped_controller.gait_file import save_gait
    from biped_gait.gaits import FIRST_WALK, design_first_walk

    biped = load_biped(args.robot)
    gait = design_first_walk(biped, progress=True)
    # Its measured block is the design it was made from, which holds for what was made.
    save_gait(with_measured(gait, gait.measured), args.out)
    print(f"biped gait design: wrote {args.out} ({FIRST_WALK})", file=sys.stderr)
    return CommandExit.SUCCESS


def gait_optimize(args) -> int:
    from biped_controller.core.gait import with_measured
    from biped_controller.gait_file import check_writable, load_gait, save_gait
    from biped_gait.gaits import gait_file_or_name
    from biped_gait.optimize import Freedom, measured_gait, optimize_gait, print_progress
    from biped_gait.requirements import Requirements

    out = check_writable(args.out)
    try:
        # Only its numbers start the search; what was measured on it is not used.
        initial = load_gait(gait_file_or_name(args.initial), check_measured=False)
    except FileNotFoundError as err:
        print(f"biped gait optimize: --initial {err}", file=sys.stderr)
        return CommandExit.REFUSED
    biped = load_biped(args.robot)
    try:
        requirements = Requirements(speed=args.speed, heading_weight=args.heading_weight,
                                    reference_push=args.reference_push,
                                    step_length=args.step_length)
        gait, solve = optimize_gait(biped, initial, requirements, args.name or out.stem,
                                    max_iterations=args.max_iterations,
                                    progress=print_progress, bound=args.box,
                                    freedom=Freedom(args.free_blend, args.free_poses))
    except ValueError as err:
        print(f"biped gait optimize: {err}", file=sys.stderr)
        return CommandExit.REFUSED
    print_progress(f"biped gait optimize: {solve['message']} after {solve['iterations']} "
                   f"iterations, {solve['wall_time']:.0f} s; measuring the gait")
    gait, verified = measured_gait(biped, gait, solve, initial, requirements,
                                   progress=print_progress)
    save_gait(with_measured(gait, gait.measured), out)
    print_progress(f"biped gait optimize: wrote {out}: speed {verified.speed:.4f} m/s, "
                   f"residual {verified.residual:.1e}, largest multiplier "
                   f"{verified.largest_multiplier:.4f}, heading sensitivity "
                   f"{verified.heading_sensitivity:.2e} rad/N")
    unmet = requirements.unmet(verified)
    if unmet:
        print_progress(f"biped gait optimize: {out} was written, but the gait is not a stable "
                       "cycle at the asked speed within its limits: " + "; ".join(unmet))
    return CommandExit.NOT_COMPLETED if unmet else CommandExit.SUCCESS


def gait_verify(args) -> int:
    from biped_controller.core.gait import measured_matches, with_measured
    from biped_controller.gait_file import check_writable, load_gait, save_gait, \
        start_gait_file
    from biped_gait.gaits import default_gait_path, gait_file_or_name
    from biped_gait.poincare import verify

    # A library's start gait (the others are verified by name).
    path = start_gait_file(gait_file_or_name(args.file) if args.file else default_gait_path())
    if args.write:
        check_writable(path)
    biped = load_biped(args.robot)
    # Measured anew here, so a measured block that no longer fits is no reason to refuse.
    gait = load_gait(path, check_measured=False)
    say = (lambda text: print(text, file=sys.stderr))
    say(f"biped gait verify: {gait.name}: fixed point of the step map (Newton on the "
        "FHZD), then the full model there (about five seconds)")
    report = verify(biped, gait, progress=say)
    if args.write:
        fresh = report.as_dict()
        # What the block holds beyond the report (how the gait was made) stays only if it
        # was written for these very numbers.
        kept = {k: v for k, v in gait.measured.items() if k not in fresh
                and k != "fingerprint"} if measured_matches(gait) else {}
        dropped = sorted(set(gait.measured) - set(fresh) - set(kept) - {"fingerprint"})
        save_gait(with_measured(gait, {**fresh, **kept}), path)
        say(f"biped gait verify: wrote the measured block of {path}"
            + (f"; dropped {', '.join(dropped)}, written for other numbers" if dropped
               else ""))
    if args.json:
        print(json.dumps(report.as_dict()))
        return CommandExit.SUCCESS
    print(f"gait {report.gait}")
    print(f"  fixed-point residual |P(x*) - x*| (yaw excluded)  {report.residual:.2e}")
    print(f"  yaw-neutral step multiplier   {report.yaw_neutral_multiplier:+.6f}")
    print(f"  largest other |multiplier|    {report.largest_multiplier:.4f} per step"
          f" ({report.largest_multiplier ** 2:.4f} per stride)")
    print("  all other step multipliers    "
          + ", ".join(f"{complex(v):.4f}" for v in report.step_multipliers[:8]) + ", ...")
    print(f"  speed {report.speed:.4f} m/s, step {report.step_length:.4f} m long and "
          f"{report.step_width:.4f} m wide (along and across the line of travel), "
          f"{report.step_period:.4f} s")
    print(f"  heading sensitivity |dP^q1/dF_ex|  {report.heading_sensitivity:.3e} rad/N")
    margins = report.margins
    print(f"  margins: torque {margins.torque:.1f} N m, friction {margins.friction:.1f}"
          f" N, normal force {margins.normal_force:.1f} N, impulse {margins.impulse:.2f}"
          f" N s, -dtheta/dt {margins.theta_rate:.3f} rad/s, mid-step clearance "
          f"{margins.clearance:.3f} m, condition number up to {margins.condition:.1f}")
    return CommandExit.SUCCESS


def sweep(args) -> int:
    from biped_bringup.sweep.run import sweep_command

    return sweep_command(args)


def build_parser() -> argparse.ArgumentParser:
    from biped_controller.core.law import Gains

    parser = argparse.ArgumentParser(prog="biped", description=__doc__.strip().splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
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
    run_parser.set_defaults(handler=run)

    plot_parser = commands.add_parser(
        "plot", help="make a run's figures and animation from its recording",
        description=PLOT_DESCRIPTION)
    plot_parser.add_argument("run", help="run directory or .mcap file")
    plot_parser.add_argument("--out", help="where to write them (default: the run directory)")
    plot_parser.set_defaults(handler=plot)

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
    play_parser.set_defaults(handler=play_run)

    recover_parser = commands.add_parser(
        "recover", help="rewrite a record the plant could not finalize (killed, disk full) "
        "from what is intact, as a finalized one; the original is kept next to it")
    recover_parser.add_argument("run", help="run directory or .mcap file")
    recover_parser.set_defaults(handler=recover_run)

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
    teleop_parser.set_defaults(handler=teleop_run)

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
    walk_parser.set_defaults(handler=walk)

    gait_parser = commands.add_parser("gait", help="gait tools")
    gait_commands = gait_parser.add_subparsers(dest="gait_command", required=True)
    design_parser = gait_commands.add_parser(
        "design", help="regenerate the shipped first walking gait from its design")
    design_parser.add_argument("--out", required=True, help="gait file to write")
    design_parser.add_argument("--robot", help="robot parameter YAML (default: the shipped one)")
    design_parser.set_defaults(handler=gait_design)
    optimize_parser = gait_commands.add_parser(
        "optimize", help="a periodic gait by optimization (paper 20, 21), from an initial gait")
    optimize_parser.add_argument("--speed", type=positive, required=True,
                                 help="walking speed [m/s]")
    optimize_parser.add_argument("--out", required=True, help="gait file to write")
    optimize_parser.add_argument("--heading-weight", type=float, default=1.0,
                                 help="weight of the heading sensitivity (21) in the cost; "
                                      "0 switches it off (default 1)")
    optimize_parser.add_argument("--initial", default="first_walk",
                                 help="initial guess: a gait file or the name of a shipped "
                                      "gait (default first_walk)")
    optimize_parser.add_argument("--name", help="the gait's name (default: from --out)")
    optimize_parser.add_argument("--max-iterations", type=lambda t: max(1, int(t)), default=200,
                                 help="SLSQP iterations at most (default 200)")
    optimize_parser.add_argument("--box", type=positive, default=5.0,
                                 help="each unknown moves at most this many times its scale "
                                      "from the initial gait (default 5; 1 for short "
                                      "continuation steps)")
    optimize_parser.add_argument("--free-blend", action="store_true",
                                 help="make the correction term's blend an unknown")
    optimize_parser.add_argument("--free-poses", action="store_true",
                                 help="make the impact poses unknowns (step length, width, "
                                      "torso lean, stance knee), so the step can change")
    optimize_parser.add_argument("--step-length", type=positive,
                                 help="step length [m] along the line of travel to ask for "
                                      "(with --free-poses; default: free)")
    optimize_parser.add_argument("--reference-push", type=float, default=0.0,
                                 help="lateral hand force [N] over one step, either way, under "
                                      "which the stance ankle roll's demand after the next "
                                      "impact stays within its limit (default 0: none)")
    optimize_parser.add_argument("--robot", help="robot parameter YAML (default: the shipped "
                                 "one)")
    optimize_parser.set_defaults(handler=gait_optimize)
    verify_parser = gait_commands.add_parser(
        "verify", help="fixed point, Floquet multipliers, margins and heading sensitivity")
    verify_parser.add_argument("file", nargs="?", help="gait file or a shipped gait's name "
                               "(default: follow)")
    verify_parser.add_argument("--json", action="store_true", help="one JSON object")
    verify_parser.add_argument("--write", action="store_true", help="write what was "
                               "measured into the file's measured block, stamped with the "
                               "fingerprint of its numbers (refreshes a block that no longer "
                               "fits them)")
    verify_parser.add_argument("--robot", help="robot parameter YAML (default: the shipped one)")
    verify_parser.set_defaults(handler=gait_verify)

    sweep_parser = commands.add_parser(
        "sweep", help="map where the biped follows its leader: a grid of leader parameters, "
                      "each case walked in one process, the cases in parallel on Dask")
    sweep_parser.add_argument("spec", nargs="?", help="sweep spec YAML (default: the shipped "
                              "envelope spec, config/sweeps/envelope.yaml)")
    sweep_parser.add_argument("--gait", help="run the cases on this gait (a file or a shipped "
                              "gait's name, e.g. nominal) instead of the spec's; results go "
                              "to sweeps/<spec name>-<gait>")
    sweep_parser.add_argument("--out", help="results directory (default: sweeps/<spec "
                              "name>); a sweep run again on it skips the cases it holds")
    sweep_parser.add_argument("--workers", type=int, help="worker processes of the local "
                              "Dask cluster (default: one per core)")
    sweep_parser.add_argument("--scheduler", metavar="ADDRESS", help="use the Dask "
                              "cluster of this scheduler (tcp://HOST:PORT, from `dask "
                              "scheduler`) instead of a local one")
    sweep_parser.add_argument("--serial", action="store_true", help="run the cases one "
                              "after another in this process, without Dask")
    sweep_parser.add_argument("--retry-crashed", action="store_true", help="run again the "
                              "cases recorded as crashed or worker_died")
    sweep_parser.add_argument("--no-figures", action="store_true", help="skip the figures")
    sweep_parser.set_defaults(handler=sweep)
    return parser


def port(text: str) -> int:
    value = int(text)
    if not 1 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"must be a TCP port, 1 to 65535, got {text}")
    return value


def finite(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text}")
    return value


def positive(text: str) -> float:
    value = float(text)
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return value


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
