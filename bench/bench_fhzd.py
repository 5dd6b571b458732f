"""
Cost of one step on the forced hybrid zero dynamics against the full closed loop.

Run: .venv/bin/python bench/bench_fhzd.py [--repeat N] [--force FX FY FZ]
From the shipped gait's start state, with a constant hand force: one full-model step
(``FullModel.step``: 24 states, the law at every instant, DOP853 at 1e-10), one FHZD step
(``Reduced.step``: 10 states, same integrator and tolerance, same impact map), their
speed-up, how far apart their post-impact states are, and one Poincare-map evaluation
(``Reduced(biped, gait)(x)``). Medians over repeats (this machine is shared: compare
figures from one run only).
"""
from __future__ import annotations

import argparse
import statistics
import time

from biped_controller.gait_file import load_gait
from biped_description.model import load_biped
from biped_gait.fhzd import Reduced
from biped_gait.gaits import default_gait_path
from biped_gait.step_map import FullModel
import numpy as np


def median_time(function, repeat: int, number: int = 1) -> float:
    """Median over ``repeat`` batches of the time per call [s]."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            function()
        times.append((time.perf_counter() - start) / number)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15)
    parser.add_argument("--force", type=float, nargs=3, default=(1.0, 0.5, 0.0),
                        metavar=("FX", "FY", "FZ"), help="hand force [N, odom]")
    args = parser.parse_args()
    biped = load_biped()
    gait = load_gait(default_gait_path())
    x = np.r_[gait.start["q"], gait.start["dq"]]
    force = np.array(args.force)
    n = args.repeat

    full_model, reduced_model = FullModel(biped, gait), Reduced(biped, gait)
    full = full_model.step("left", x, force)
    dynamics = reduced_model.dynamics
    reduced = dynamics.step("left", x, force)
    z = reduced.z[len(reduced.z) // 2]
    # step() above left the dynamics in this step's chart and beta.
    field_time = median_time(lambda: dynamics.acceleration(z, force), n, 2000)
    full_time = median_time(lambda: full_model.step("left", x, force), max(3, n // 5))
    reduced_time = median_time(lambda: reduced_model.step("left", x, force), n)
    map_time = median_time(lambda: reduced_model(x), n)

    print(f"one step from the shipped start state, F = {tuple(args.force)} N "
          f"(medians, one process, one run)")
    print(f"  {'full model (FullModel.step)':44s} {full_time * 1e3:9.1f} ms")
    print(f"  {'FHZD (Reduced.step)':44s} {reduced_time * 1e3:9.1f} ms"
          f"  ({reduced.evaluations} vector-field evaluations, {len(reduced.t) - 1} steps)")
    print(f"  {'speed-up':44s} {full_time / reduced_time:9.1f} x")
    print(f"  {'FHZD vector field (lift + 5x5 solve)':44s} {field_time * 1e6:9.1f} us")
    print(f"  {'one Poincare-map evaluation (Reduced)':44s} {map_time * 1e3:9.1f} ms")
    print(f"  FHZD - full: post-impact state {np.max(np.abs(reduced.outcome.x - full.x)):.1e}, "
          f"step duration {abs(reduced.outcome.duration - full.duration):.1e} s "
          f"(of {full.duration:.4f} s)")


if __name__ == "__main__":
    main()
