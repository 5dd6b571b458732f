"""
Wall time of the gait optimization (paper 20, 21) that regenerates the nominal gait.

Run: .venv/bin/python bench/bench_optimize.py [--iterations N]
From the shipped first_walk gait (the documented initial guess), the nominal requirements
(0.577 m/s, heading weight 1): the SLSQP solve's wall time, iterations, evaluations of
(P, constraints, cost) and the time per evaluation, and one Jacobian's time. Target: under
10 minutes in all. Figures from one run only (the machine is shared).
"""
from __future__ import annotations

import argparse
import time

from biped_controller.gait_file import load_gait
from biped_description.model import load_biped
from biped_gait.gaits import FIRST_WALK, gait_path, NOMINAL_REQUIREMENTS
from biped_gait.optimize import GaitProblem, optimize_gait


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument("--iterations", type=int, default=40, help="SLSQP iterations")
    args = parser.parse_args()
    biped, initial = load_biped(), load_gait(gait_path(FIRST_WALK))

    problem = GaitProblem(biped, initial, NOMINAL_REQUIREMENTS)
    start = time.perf_counter()
    problem.jacobian(problem.v0)
    jacobian = time.perf_counter() - start
    per_evaluation = jacobian / len(problem.v0)

    _, report = optimize_gait(biped, initial, NOMINAL_REQUIREMENTS, "nominal",
                              max_iterations=args.iterations)
    print(f"one evaluation (3 FHZD steps, {NOMINAL_REQUIREMENTS.samples} constraint samples)"
          f"   {1e3 * per_evaluation:7.1f} ms")
    print(f"one Jacobian ({len(problem.v0)} forward differences)          "
          f"{jacobian:7.2f} s")
    print(f"optimization: {report['iterations']} iterations, {report['evaluations']} "
          f"evaluations, {report['wall_time']:.0f} s wall (target < 600 s: "
          f"{'met' if report['wall_time'] < 600 else 'missed'}); {report['message']}")


if __name__ == "__main__":
    main()
