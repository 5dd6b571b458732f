"""Speed of the in-process closed loop: simulated seconds per wall second at 1 kHz.

Run: .venv/bin/python bench/bench_walk.py [--steps N] [--profile]
Walks the shipped gait unforced (the default) or with a constant hand force, reports the
real-time factor and, with --profile, where the time goes.
"""
from __future__ import annotations

import argparse
import cProfile
import io
import pstats

import numpy as np

from biped_controller.gait_file import load_gait
from biped_description.model import load_biped
from biped_gait.closed_loop import walk
from biped_gait.gaits import default_gait_path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--profile", action="store_true")
    args = parser.parse_args()
    biped = load_biped()
    gait = load_gait(default_gait_path())
    force = np.array([2.0, 0.0, 0.0])
    for label, force_fn in (("unforced", None), ("2 N hand force", lambda t, s: force)):
        factors = []
        for _ in range(args.repeat):
            result = walk(biped, gait, args.steps, force=force_fn)
            factors.append(result.final.t / result.wall_time)
        ticks = round(result.final.t / 1e-3)
        print(f"{label:16s} {len(result.steps)} steps, {result.final.t:.2f} s sim, {ticks} ticks:"
              f" {np.median(factors):.1f}x real time (median of {args.repeat}),"
              f" {1e6 * result.wall_time / ticks:.0f} us per tick")
    if args.profile:
        profiler = cProfile.Profile()
        profiler.enable()
        walk(biped, gait, args.steps)
        profiler.disable()
        text = io.StringIO()
        pstats.Stats(profiler, stream=text).sort_stats("tottime").print_stats(15)
        print(text.getvalue())


if __name__ == "__main__":
    main()
