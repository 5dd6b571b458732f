"""``biped compare A B``: two sweeps' envelopes over one spec, overlaid."""
from __future__ import annotations

import sys

from biped_record.exit_codes import CommandExit


def handle(args) -> int:
    from biped_bringup.sweep.compare import compare_figures, followed_counts
    from biped_bringup.sweep.run import SweepError

    names = tuple(args.names) if args.names else (args.first, args.second)
    out = args.out or args.second
    try:
        paths = compare_figures(args.first, args.second, names, out)
        counts = followed_counts(args.first, args.second)
    except SweepError as err:
        print(f"biped compare: {err}", file=sys.stderr)
        return CommandExit.REFUSED
    for grid, (a, b, total) in counts.items():
        print(f"{grid}: {names[0]} followed {a} of {total}, {names[1]} {b}")
    print("biped compare: wrote " + ", ".join(map(str, paths)), file=sys.stderr)
    return CommandExit.SUCCESS


def add_to(commands) -> None:
    """Declare the verb and its arguments on ``commands`` (argparse subparsers)."""
    parser = commands.add_parser(
        "compare", help="overlay two envelopes: two sweeps of one spec (e.g. --gait nominal "
                        "and the default), where each followed")
    parser.add_argument("first", help="results directory of the first sweep")
    parser.add_argument("second", help="results directory of the second sweep, same spec")
    parser.add_argument("--names", nargs=2, metavar=("FIRST", "SECOND"),
                        help="what to call them (default: the directories)")
    parser.add_argument("--out", help="folder for overlay_<grid>.png (default: the second "
                                      "sweep's directory)")
    parser.set_defaults(handler=handle)
