"""``biped plot RUN``: a run's figures and ``walk.gif``, from its record alone."""
from __future__ import annotations

import sys

from biped_record.exit_codes import CommandExit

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


def handle(args) -> int:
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


def add_to(commands) -> None:
    """Declare the verb and its arguments on ``commands`` (argparse subparsers)."""
    plot_parser = commands.add_parser(
        "plot", help="make a run's figures and animation from its recording",
        description=PLOT_DESCRIPTION)
    plot_parser.add_argument("run", help="run directory or .mcap file")
    plot_parser.add_argument("--out", help="where to write them (default: the run directory)")
    plot_parser.set_defaults(handler=handle)
