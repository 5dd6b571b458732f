"""
Cost of the plant's pieces: one swing-dynamics evaluation, one control tick, one step.

Run: .venv/bin/python bench/bench_plant.py [--repeat N]
Prints medians over repeats (this machine is shared: compare figures from one run only).
"""
from __future__ import annotations

import argparse
import statistics
import time

from biped_description import dynamics
from biped_description.joints import chart_inputs
from biped_description.model import load_biped
from biped_sim.core.flow import state_derivative
from biped_sim.core.impact import impact_map
from biped_sim.core.integrator import HybridPlant, PlantState, simulate_step
from biped_sim.open_loop import initial_state, SwingPD
import numpy as np


def median_time(function, repeat: int, number: int) -> float:
    """Median over ``repeat`` batches of the time per call [s]."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            function()
        times.append((time.perf_counter() - start) / number)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15)
    args = parser.parse_args()
    biped = load_biped()
    state = initial_state(biped)
    chart = biped[state.stance]
    data = chart.model.createData()
    x, u = state.x, np.linspace(-10, 10, 10)
    force = np.array([10.0, 5.0, 0.0])
    plant = HybridPlant(biped)
    torques = SwingPD(biped, state)(state)

    def one_step_ticks():
        s = state
        pd = SwingPD(biped, s)
        while True:
            result = plant.advance(s, pd(s), np.zeros(3))
            if result.impacts or result.failure:
                return result
            s = result.state

    pd = SwingPD(biped, state)

    def continuous_pd(t, q, dq):
        return chart_inputs(state.stance, pd(PlantState(t, state.stance, q, dq))), np.zeros(3)

    def one_step_adaptive():
        return simulate_step(biped, state, continuous_pd, t_max=1.0, rtol=1e-9, atol=1e-9)

    n = args.repeat
    rows = [
        ("D, C, G (crba + Coriolis matrix + gravity)",
         median_time(lambda: (dynamics.mass_matrix(chart, data, state.q),
                              dynamics.coriolis_matrix(chart, data, state.q, state.dq),
                              dynamics.gravity_vector(chart, data, state.q)), n, 2000)),
        ("swing dynamics dx/dt, F_e = 0 (ABA)",
         median_time(lambda: state_derivative(chart, data, x, u, np.zeros(3)), n, 2000)),
        ("swing dynamics dx/dt, F_e != 0 (J_E + ABA)",
         median_time(lambda: state_derivative(chart, data, x, u, force), n, 2000)),
        ("impact map (KKT solve + relabel)",
         median_time(lambda: impact_map(chart, biped["left"], data, chart.model_ext.createData(),
                                        state.q, state.dq, state.p_stance), n, 500)),
        ("plant tick, 1 ms (RK4 + guard + checks)",
         median_time(lambda: plant.advance(state, torques, np.zeros(3)), n, 300)),
    ]
    result = one_step_ticks()
    ticks = round(result.state.t / plant.dt)
    step_ticks = median_time(one_step_ticks, max(3, n // 3), 1)
    step_adaptive = median_time(one_step_adaptive, max(3, n // 3), 1)
    print(f"plant cost, medians of {n} batches (one process, one run)")
    for name, seconds in rows:
        print(f"  {name:48s} {seconds * 1e6:9.1f} us")
    print(f"  {'one step, tick by tick (' + str(ticks) + ' ticks, 1 kHz ZOH)':48s}"
          f" {step_ticks * 1e3:9.2f} ms  ({result.state.t / step_ticks:.1f}x real time)")
    print(f"  {'one step, adaptive DOP853 at 1e-9':48s} {step_adaptive * 1e3:9.2f} ms")
    tick = rows[-1][1]
    print(f"  tick / swing-dynamics evaluation = {tick / rows[1][1]:.1f}")


if __name__ == "__main__":
    main()
