"""
Speed of the in-process closed loop: simulated seconds per wall second at 1 kHz.

Run: .venv/bin/python bench/bench_walk.py [--steps N] [--repeat N] [--profile]
Walks the shipped gait unforced and with a constant hand force, reports the real-time
factor, the law's and the plant's cost per tick side by side (timed on the walk's own
states) and, with --profile, where the time goes.
"""
from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import time

from biped_controller.gait_file import load_gait
from biped_description.model import load_biped
from biped_gait.closed_loop import start_state, walk
from biped_gait.gaits import default_gait_path
import numpy as np


def per_tick_costs(biped, gait, force, ticks: int = 2000) -> tuple:
    """Median cost [us] of one law evaluation and one plant tick along a forced walk."""
    from biped_controller.core.law import HZDController
    from biped_sim.core.integrator import HybridPlant

    plant, law = HybridPlant(biped), HZDController(biped, gait)
    law_times, plant_times = [], []
    state = start_state(gait)
    for _ in range(ticks):
        started = time.perf_counter()
        command = law(state.stance, state.q, state.dq, force)
        middle = time.perf_counter()
        result = plant.advance(state, command.joint_torques, force)
        law_times.append(middle - started)
        plant_times.append(time.perf_counter() - middle)
        state = result.state
        if result.failure is not None:
            break
    return 1e6 * float(np.median(law_times)), 1e6 * float(np.median(plant_times))


def pinocchio_floor(biped, gait, force, repeat: int = 2000) -> float:
    """
    Return the median cost [us] of the Pinocchio calls one tick makes, alone.

    The plant's four RK4 stages and end-of-tick acceleration (hand Jacobian + ABA each), its ground
    reaction (RNEA on the extended model) and frame placements; the law's D^-1, C dq + G and hand
    Jacobian. No numpy, no glue: what Python bindings cost per tick at the least.
    """
    from biped_description.kinematics import LWA
    from biped_sim.core.impact import extended
    import pinocchio as pin

    state = start_state(gait)
    chart = biped[state.stance]
    data, data_ext = chart.model.createData(), chart.model_ext.createData()
    q, dq, tau = state.q, state.dq, np.zeros(12)
    q_e, dq_e = extended(q, dq)
    ddq_e = np.zeros(15)
    hand = chart.frame["hand"]
    times = []
    for _ in range(repeat):
        started = time.perf_counter()
        for _ in range(5):
            pin.computeFrameJacobian(chart.model, data, q, hand, LWA)
            pin.aba(chart.model, data, q, dq, tau)
        pin.rnea(chart.model_ext, data_ext, q_e, dq_e, ddq_e)
        pin.framesForwardKinematics(chart.model, data, q)
        pin.computeMinverse(chart.model, data, q)
        pin.nonLinearEffects(chart.model, data, q, dq)
        pin.computeFrameJacobian(chart.model, data, q, hand, LWA)
        times.append(time.perf_counter() - started)
    return 1e6 * float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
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
    law_us, plant_us = per_tick_costs(biped, gait, force)
    print(f"per tick, side by side: law {law_us:.0f} us (prepare + finish), plant "
          f"{plant_us:.0f} us (one RK4 tick with its checks)")
    floor = pinocchio_floor(biped, gait, force)
    print(f"the Pinocchio calls of a tick alone: {floor:.0f} us, a ceiling of "
          f"{1e3 / floor:.0f}x real time for any Python loop that makes them")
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
