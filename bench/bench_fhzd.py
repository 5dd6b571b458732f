"""Cost of one step on the forced hybrid zero dynamics against the full closed loop.

Run: .venv/bin/python bench/bench_fhzd.py [--repeat N] [--force FX FY FZ]
From the shipped gait's start state, with a constant hand force: one full-model step
(``poincare.step``: 24 states, the law at every instant, DOP853 at 1e-10), one FHZD step
(``fhzd.step``: 10 states, same integrator and tolerance, same impact map), their
speed-up, how far apart their post-impact states are, and one Poincare-map evaluation
(``fhzd.step_map``). Medians over repeats (this machine is shared: compare figures from
one run only).
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from biped_controller.gait_file import load_gait
from biped_description.model import load_biped
from biped_gait import fhzd, poincare
from biped_gait.gaits import default_gait_path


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

    full = poincare.step(biped, gait, "left", x, force)
    dynamics = fhzd.dynamics_for(biped, gait)
    reduced = dynamics.step("left", x, force)
    z = reduced.z[len(reduced.z) // 2]
    # step() above left the dynamics in this step's chart and beta.
    field_time = median_time(lambda: dynamics.acceleration(z, force), n, 2000)
    full_time = median_time(lambda: poincare.step(biped, gait, "left", x, force),
                            max(3, n // 5))
    reduced_time = median_time(lambda: fhzd.step(biped, gait, "left", x, force), n)
    map_time = median_time(lambda: fhzd.step_map(biped, gait, x), n)

    print(f"one step from the shipped start state, F = {tuple(args.force)} N "
          f"(medians, one process, one run)")
    print(f"  {'full model (poincare.step)':44s} {full_time * 1e3:9.1f} ms")
    print(f"  {'FHZD (fhzd.step)':44s} {reduced_time * 1e3:9.1f} ms"
          f"  ({reduced.evaluations} vector-field evaluations, {len(reduced.t) - 1} steps)")
    print(f"  {'speed-up':44s} {full_time / reduced_time:9.1f} x")
    print(f"  {'FHZD vector field (lift + 5x5 solve)':44s} {field_time * 1e6:9.1f} us")
    print(f"  {'one Poincare-map evaluation (fhzd.step_map)':44s} {map_time * 1e3:9.1f} ms")
    print(f"  FHZD - full: post-impact state {np.max(np.abs(reduced.outcome.x - full.x)):.1e}, "
          f"step duration {abs(reduced.outcome.duration - full.duration):.1e} s "
          f"(of {full.duration:.4f} s)")


if __name__ == "__main__":
    main()
