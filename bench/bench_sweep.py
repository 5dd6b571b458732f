"""
Throughput of `biped sweep` on a local Dask cluster: cases per minute for 1 and 2 workers.

Run: .venv/bin/python bench/bench_sweep.py [--cases N] [--duration S] [--rounds R]
Runs the same N straight-walking cases (all complete, so all cost the same) on an embedded
cluster of one worker, then of two, R rounds alternating, each into a fresh results
directory. Prints cases per minute from the first submission to the last row (the
cluster's start-up apart), the mean wall time of a case on its worker, the machine's load
average before and after, and the speed-up of two workers over one in each round.
"""
from __future__ import annotations

import argparse
import os
from pathlib import Path
import tempfile
import time

from biped_bringup.sweep import case as sweep_case
from biped_bringup.sweep import run as sweep
from biped_bringup.sweep import spec as sweep_spec
import yaml


def bench_spec(folder: Path, cases: int, duration: float) -> sweep_spec.SweepSpec:
    ratios = [round(0.9 + 0.2 * k / max(cases - 1, 1), 4) for k in range(cases)]
    path = folder / "bench.yaml"
    path.write_text(yaml.safe_dump({"sweep": "bench", "duration": duration, "grids": [
        {"name": "straight", "grid": {"speed_ratio": ratios}}]}))
    return sweep_spec.load_spec(path)


def one_run(spec, workers: int, out: Path) -> tuple:
    """(cases per minute, mean case wall time [s], cluster start-up [s])."""
    started = time.perf_counter()
    cluster, client = sweep.local_cluster(workers)
    ready = time.perf_counter()
    try:
        # Each worker imports the model once; done here so that it is not in the timing.
        client.run(sweep_case._biped)
        begun = time.perf_counter()
        report = sweep.run_sweep(spec, out, client=client, figures=False, quiet=True)
        wall = time.perf_counter() - begun
    finally:
        client.close()
        cluster.close()
    mean_case = sum(row["wall_time"] for row in report.rows) / len(report.rows)
    return 60.0 * len(report.rows) / wall, mean_case, ready - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument("--cases", type=int, default=8)
    parser.add_argument("--duration", type=float, default=4.0, help="sim time per case [s]")
    parser.add_argument("--rounds", type=int, default=1)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench_sweep_") as scratch:
        folder = Path(scratch)
        spec = bench_spec(folder, args.cases, args.duration)
        print(f"{args.cases} cases of {args.duration:g} s (straight, speed ratio 0.9 to 1.1); "
              f"{os.cpu_count()} cores; load average {os.getloadavg()[0]:.2f} before")
        for round_ in range(1, args.rounds + 1):
            rates = {}
            for workers in (1, 2):
                rate, mean_case, startup = one_run(spec, workers,
                                                   folder / f"r{round_}w{workers}")
                rates[workers] = rate
                print(f"round {round_}: {workers} worker{'s' if workers > 1 else ' '}: "
                      f"{rate:6.2f} cases/min; a case takes {mean_case:.2f} s on its worker; "
                      f"cluster start-up {startup:.1f} s; load average "
                      f"{os.getloadavg()[0]:.2f}")
            print(f"round {round_}: 2 workers / 1 worker = {rates[2] / rates[1]:.2f}x")


if __name__ == "__main__":
    main()
