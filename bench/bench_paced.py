"""
Paced runs against the wall clock: lateness percentiles, the worst lateness and the drift.

Run: .venv/bin/python bench/bench_paced.py [--duration S] [--cases NAME,...]
Runs the default scenario paced to the wall clock (``biped run --realtime``), with recording,
in each case: ``compose`` (the three nodes in one process, idle machine), ``compose-loaded``
(the same with one CPU-bound process beside it for the whole run), ``three`` (three
processes, idle). A tick's lateness is how long after its deadline (k + 1) * period it ended
(0 when on time); the drift is how far behind the wall clock the run ended. Prints, per case,
the late ticks, the lateness percentiles 50/90/99/99.9, the worst and the drift [ms], read
from the plant's log, and the targets (issue "Real time with room to spare").
"""
from __future__ import annotations

import argparse
from contextlib import contextmanager
from pathlib import Path
import re
import subprocess
import sys
import tempfile

from biped_bringup.runner import run_scenario
from biped_bringup.scenario import load_scenario

#: case -> (compose, a CPU-bound process beside the run, worst lateness allowed [s])
CASES = {"compose": (True, False, 0.020), "compose-loaded": (True, True, 0.100),
         "three": (False, False, 0.100)}
REALTIME_LINE = re.compile(
    r"realtime: (\d+) overruns in (\d+) ticks; lateness p50 ([\d.]+) ms, p90 ([\d.]+) ms, "
    r"p99 ([\d.]+) ms, p99.9 ([\d.]+) ms, worst ([\d.]+) ms; drift at the end ([\d.]+) ms")
FIELDS = ("overruns", "ticks", "p50", "p90", "p99", "p99.9", "worst", "drift")


@contextmanager
def busy_neighbour(on: bool):
    """Keep a CPU-bound process running for the duration of the block (when ``on``)."""
    process = (subprocess.Popen([sys.executable, "-c", "while True: pass"]) if on else None)
    try:
        yield
    finally:
        if process is not None:
            process.kill()
            process.wait()


def paced_run(duration: float, compose: bool, loaded: bool) -> dict:
    with tempfile.TemporaryDirectory() as out, busy_neighbour(loaded):
        result = run_scenario(load_scenario(), Path(out), duration=duration, realtime=True,
                              compose=compose)
        log = (result.logs / "biped_sim.log").read_text()
    match = REALTIME_LINE.search(log)
    if result.plant_code != 0 or match is None:
        raise SystemExit(f"the paced run ended with code {result.plant_code}:\n{log[-2000:]}")
    return dict(zip(FIELDS, (float(v) for v in match.groups())))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0, help="sim time [s] per run")
    parser.add_argument("--cases", default=",".join(CASES),
                        help=f"comma-separated, of {', '.join(CASES)}")
    args = parser.parse_args()
    cases = [case for case in args.cases.split(",") if case]
    unknown = sorted(set(cases) - set(CASES))
    if unknown:
        raise SystemExit(f"unknown case {', '.join(unknown)}; known: {', '.join(CASES)}")
    print(f"paced runs of the steering scenario, {args.duration:g} s sim at 1 kHz, recording on")
    print(f"  {'case':15s} {'late ticks':>16s} {'p50':>7s} {'p90':>7s} {'p99':>7s} "
          f"{'p99.9':>7s} {'worst':>8s} {'drift':>8s}   target (worst)")
    for case in cases:
        compose, loaded, target = CASES[case]
        f = paced_run(args.duration, compose, loaded)
        verdict = "met" if f["worst"] < 1e3 * target else "MISSED"
        late = f"{f['overruns']:.0f} of {f['ticks']:.0f}"
        print(f"  {case:15s} {late:>16s} "
              f"{f['p50']:7.2f} {f['p90']:7.2f} {f['p99']:7.2f} {f['p99.9']:7.2f} "
              f"{f['worst']:8.2f} {f['drift']:8.2f}   < {1e3 * target:.0f} ms: {verdict}",
              flush=True)
    print("  (lateness and drift in ms)")


if __name__ == "__main__":
    main()
