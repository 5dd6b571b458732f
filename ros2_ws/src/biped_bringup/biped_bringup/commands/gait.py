"""``biped gait design|optimize|verify``: make, optimize and verify gaits."""
from __future__ import annotations

import json
import sys

from biped_bringup.commands.arguments import load_biped, positive
from biped_record.exit_codes import CommandExit


def design(args) -> int:
    from biped_controller.core.gait import with_measured
    from biped_controller.gait_file import save_gait
    from biped_gait.gaits import FIRST_WALK, design_first_walk

    biped = load_biped(args.robot)
    gait = design_first_walk(biped, progress=True)
    # Its measured block is the design it was made from, which holds for what was made.
    save_gait(with_measured(gait, gait.measured), args.out)
    print(f"biped gait design: wrote {args.out} ({FIRST_WALK})", file=sys.stderr)
    return CommandExit.SUCCESS


def optimize(args) -> int:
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
                                    step_length=args.step_length,
                                    heading_bound=args.heading_bound,
                                    reference_pull=args.reference_pull,
                                    **({} if args.friction_margin is None else
                                       {"friction_margin": args.friction_margin}))
        gait, solve = optimize_gait(biped, initial, requirements, args.name or out.stem,
                                    max_iterations=args.max_iterations,
                                    progress=print_progress, bound=args.box,
                                    freedom=Freedom(args.free_blend, args.free_poses),
                                    solver=args.solver)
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


def verify(args) -> int:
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


def add_to(commands) -> None:
    """Declare the verb and its arguments on ``commands`` (argparse subparsers)."""
    gait_parser = commands.add_parser("gait", help="gait tools")
    gait_commands = gait_parser.add_subparsers(dest="gait_command", required=True)
    design_parser = gait_commands.add_parser(
        "design", help="regenerate the shipped first walking gait from its design")
    design_parser.add_argument("--out", required=True, help="gait file to write")
    design_parser.add_argument("--robot", help="robot parameter YAML (default: the shipped one)")
    design_parser.set_defaults(handler=design)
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
    optimize_parser.add_argument("--solver", choices=("ipopt", "slsqp"), default="ipopt",
                                 help="NLP solver: ipopt (default; converges to the stated "
                                      "tolerances) or slsqp (the paper's recipe, which stops "
                                      "at its iteration limit)")
    optimize_parser.add_argument("--max-iterations", type=lambda t: max(1, int(t)), default=200,
                                 help="solver iterations at most (default 200)")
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
    optimize_parser.add_argument("--reference-pull", type=float, default=0.0,
                                 help="hand force [N] backward along the line of travel, from "
                                      "the cycle on, under which three steps are walked "
                                      "without stalling (default 0: none)")
    optimize_parser.add_argument("--friction-margin", type=float,
                                 help="share [-] of the friction coefficient kept in reserve "
                                      "on the cycle: tangential force at most (1 - margin) mu "
                                      "times the normal force (default: Requirements', 0.2)")
    optimize_parser.add_argument("--heading-bound", type=positive,
                                 help="|S| [rad/N] at most this, as a constraint (default: "
                                      "none); with --heading-weight 0 the cost is the effort "
                                      "alone")
    optimize_parser.add_argument("--robot", help="robot parameter YAML (default: the shipped "
                                 "one)")
    optimize_parser.set_defaults(handler=optimize)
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
    verify_parser.set_defaults(handler=verify)
