"""Real-time factor of the three-process run at 1 kHz, and where each tick's time goes.

Run: .venv/bin/python bench/bench_dds.py [--duration S]
Runs the default scenario as three ROS 2 processes (localhost only, a private domain id)
with recording, then prints the real-time factor and the per-tick split read from the
nodes' logs: plant, controller and leader compute, and the rest (transport and waiting).
"""
from __future__ import annotations

import argparse
import re
import tempfile
from pathlib import Path

from biped_bringup.runner import run_scenario
from biped_bringup.scenario import load_scenario


def per_tick(log: Path, key: str) -> float:
    match = re.findall(rf"{key} (\d+) us per tick", log.read_text())
    return float(match[-1]) if match else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0, help="sim time [s]")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as out:
        result = run_scenario(load_scenario(), Path(out), duration=args.duration)
        logs = result.logs
        wall = re.findall(r"(\d+) us wall per tick", (logs / "biped_sim.log").read_text())
        tick = float(wall[-1]) if wall else float("nan")
        plant = per_tick(logs / "biped_sim.log", "compute")
        controller = per_tick(logs / "biped_controller.log", "compute")
        leader = per_tick(logs / "leader.log", "compute")
    print(f"three-process run, {args.duration:.1f} s sim at 1 kHz, recording on")
    print(f"  real-time factor (ticks only)  {1e3 / tick:.2f}   ({tick:.0f} us per tick)")
    print(f"  whole run incl. start-up       {args.duration / result.wall_time:.2f}")
    print(f"  per tick: plant {plant:.0f} us, controller {controller:.0f} us, "
          f"leader {leader:.0f} us, transport and waiting {tick - plant - controller - leader:.0f}"
          " us")


if __name__ == "__main__":
    main()
