"""``biped sweep [SPEC]``: map where the biped follows its leader, the cases on Dask."""
from __future__ import annotations


def handle(args) -> int:
    from biped_bringup.sweep.run import sweep_command

    return sweep_command(args)


def add_to(commands) -> None:
    """Declare the verb and its arguments on ``commands`` (argparse subparsers)."""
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
    sweep_parser.set_defaults(handler=handle)
