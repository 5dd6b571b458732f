"""
Real-time factor of the three-process run at 1 kHz, and where each tick's time goes.

Run: .venv/bin/python bench/bench_dds.py [--duration S] [--repeat N] [--realtime]
                                         [--compose] [--viz]
Runs the default scenario as three ROS 2 processes (or, with --compose, as three nodes of
one process), localhost only on a private domain id, with recording, then prints the
real-time factor (ticks only, and the whole run with start-up) and, per node, the compute
(physics, law, impedance) apart from the ROS overhead (message encoding and decoding,
publishing, recording, the executor), read from the nodes' logs. With --repeat the
figures of every run are printed, then their medians.
"""
from __future__ import annotations

import argparse
from pathlib import Path
import re
import statistics
import tempfile

from biped_bringup.runner import run_scenario
from biped_bringup.scenario import load_scenario

FIELDS = ("wall", "compute", "messages", "waiting")


def timing(log: Path, node: str) -> dict:
    """Return the per-tick figures [us] of a node's last ``timing:`` line in a log."""
    lines = [line for line in log.read_text().splitlines() if f"[{node}]: timing:" in line]
    if not lines:
        raise SystemExit(f"{log}: no timing line of {node} (did the run end early?)")
    patterns = {"wall": r"(\d+) us wall per tick"}
    return {key: float(match.group(1)) for key in FIELDS
            if (match := re.search(patterns.get(key, rf"{key} (\d+) us per tick"),
                                   lines[-1]))}


def one_run(duration: float, realtime: bool, compose: bool, viz: bool = False) -> dict:
    with tempfile.TemporaryDirectory() as out:
        result = run_scenario(load_scenario(), Path(out), duration=duration,
                              realtime=realtime, compose=compose,
                              viz_port=0 if viz else -1)
        if result.plant_code != 0:
            raise SystemExit(f"the run ended with code {result.plant_code}:\n"
                             + (result.logs / "biped_sim.log").read_text()[-2000:])
        figures = {node: timing(result.logs / f"{'biped_sim' if compose else node}.log", node)
                   for node in ("biped_sim", "biped_controller", "leader")}
        figures["whole"] = duration / result.wall_time
    return figures


def report(f: dict, duration: float) -> None:
    plant, controller, leader = f["biped_sim"], f["biped_controller"], f["leader"]
    tick = plant["wall"]
    print(f"  real-time factor (ticks only)  {1e3 / tick:.2f}   ({tick:.0f} us per tick)")
    print(f"  whole run incl. start-up       {f['whole']:.2f}   ({duration:.1f} s sim)")
    print(f"  {'per tick [us]':18s} {'compute':>8s} {'ROS':>8s}")
    print(f"  {'plant':18s} {plant['compute']:8.0f} {plant['messages']:8.0f}   "
          f"(then waits {plant['waiting']:.0f} for the replies)")
    for name, node in (("controller", controller), ("leader", leader)):
        print(f"  {name:18s} {node['compute']:8.0f} {node['messages']:8.0f}")
    print("  (compute: physics and sensing, law and reconstruction, impedance and path; "
          "ROS: codecs, publishing, recording, callbacks)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0, help="sim time [s]")
    parser.add_argument("--repeat", type=int, default=1, help="runs, one after the other")
    parser.add_argument("--realtime", action="store_true", help="pace to the wall clock")
    parser.add_argument("--compose", action="store_true", help="the three nodes in one "
                        "process")
    parser.add_argument("--viz", action="store_true", help="the plant streams to Foxglove "
                        "(no viewer connected); with --repeat, alternates runs without "
                        "and with, and prints both medians")
    args = parser.parse_args()
    if args.viz:
        compare_viz(args)
        return
    runs = []
    kind = "three nodes in one process" if args.compose else "three-process run"
    for i in range(args.repeat):
        runs.append(one_run(args.duration, args.realtime, args.compose))
        print(f"{kind} {i + 1} of {args.repeat}, {args.duration:.1f} s sim at 1 kHz, "
              f"recording on{', paced' if args.realtime else ''}")
        report(runs[-1], args.duration)
    if args.repeat > 1:
        median = {node: {key: statistics.median(r[node][key] for r in runs)
                         for key in runs[0][node]}
                  for node in ("biped_sim", "biped_controller", "leader")}
        median["whole"] = statistics.median(r["whole"] for r in runs)
        print(f"median of {args.repeat} runs")
        report(median, args.duration)


def compare_viz(args) -> None:
    """Run without and with the live view, alternating, and return their medians."""
    runs = {False: [], True: []}
    for i in range(max(args.repeat, 1)):
        for viz in (False, True):
            runs[viz].append(one_run(args.duration, args.realtime, args.compose, viz))
            wall = runs[viz][-1]["biped_sim"]["wall"]
            print(f"round {i + 1}: {'with' if viz else 'without'} the live view: "
                  f"{wall:.0f} us wall per tick")
    medians = {viz: statistics.median(r["biped_sim"]["wall"] for r in runs[viz])
               for viz in runs}
    print(f"median us wall per tick: without {medians[False]:.0f}, with {medians[True]:.0f} "
          f"(ratio {medians[True] / medians[False]:.3f})")


if __name__ == "__main__":
    main()
