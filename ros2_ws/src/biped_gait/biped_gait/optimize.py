"""
Periodic gaits by optimization (paper 20) with the heading-sensitivity cost (21).

The unknowns are the middle Bezier coefficients ``a1, a2`` of every output (seven leg
outputs, three arm outputs) and the fixed point ``x*`` (post-impact state, left chart, yaw
excluded); optionally (:class:`Freedom`) the correction term's blend and the impact poses.
The end coefficients ``a0, a3`` and ``theta+/-`` are the poses at the impacts, so they fix
the step length and width: they stay those of the initial gait unless the poses are free,
when they follow four design parameters (``biped_gait.design.impact_poses``: theta_minus,
step width, torso lean, stance knee). SLSQP solves

    min  effort / effort_0 + heading_weight * (S / S_ref)^2
    s.t. P_tilde(x*) = x_tilde*                  (the step map, mirrored; FHZD)
         speed(x*) = requested speed
         torque, friction cone, normal force, impulse, swing clearance, -dtheta/dt and
         condition number of L_g L_f h within their limits (with margins)
         and, with a reference push, the stance ankle roll right after the impact that
         follows a step pushed sideways either way (the correction term's spike)

with effort = integral of |u|^2 dt over a step per metre walked [N^2 m s], S = dP^(q1)/dF_ex
the yaw change over a step per newton of forward hand force [rad/N], S_ref = 1e-4 rad/N.
Every map evaluation uses the forced hybrid zero dynamics (``fhzd``), exact on the
closed loop after each impact and faster than the full model (docs/performance.md). Constraints
are sampled at fixed fractions of the step, so they are smooth in the unknowns.
"""
from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, replace
import multiprocessing
import os
import sys
import time

from biped_controller.core.gait import Gait
from biped_controller.core.law import HZDController
from biped_description.joints import ANKLE_ROLLS, joint_torque_limits, NJ
from biped_description.kinematics import mirror, theta
from biped_description.model import Biped, LEG_ACTUATED, NQ
from biped_gait.design import impact_poses, pose_design
from biped_gait.fhzd import ForcedZeroDynamics
from biped_gait.margins import instant, StepSamples
from biped_gait.poincare import GaitReport, verify
from biped_gait.requirements import Requirements
from biped_sim.core import constraints
import numpy as np
from scipy.optimize import minimize

#: The Bezier columns the optimizer moves: a1 and a2 (a0, a3 are the impact poses).
FREE_COLUMNS = (1, 2)
#: Scale of the heading sensitivity in the cost [rad/N].
SENSITIVITY_SCALE = 1e-4
#: Relative speed change [-] the middle coefficients can be asked for when a0, a3 are fixed.
SPEED_RANGE = 0.3
#: The constraints in the order of their inequality rows (torque: one row per joint;
#: impact_ankle_roll: one per direction of the reference push, if there is one).
CONSTRAINTS = ("torque", "friction", "normal_force", "impulse", "clearance", "theta_rate",
               "condition", "impact_ankle_roll")
#: The design parameters of the impact poses the optimizer moves when they are free.
POSE_PARAMETERS = ("theta_minus", "step_width", "torso_lean", "stance_knee")
#: The correction term's blend [-] when it is free: from a fast decay to nearly a whole step.
BLEND_RANGE = (0.3, 0.95)
#: Stated tolerances of a converged solve: the largest equality or inequality violation
#: (scaled residuals, as in ``Evaluation``) and the KKT residual (the gradient of the
#: Lagrangian in the scaled unknowns, bounds' components left out where a bound is active).
FEASIBILITY_TOLERANCE = 1e-7
OPTIMALITY_TOLERANCE = 1e-3
#: The largest violation of an iterate kept when SLSQP stops short (verify then refines the
#: fixed point by Newton; a margin 1e-4 short is 1e-3 N m of torque).
NEARLY_FEASIBLE = 1e-4


@dataclass(frozen=True)
class Freedom:
    """What the optimizer moves besides a1, a2 and x*: the blend, the impact poses."""

    blend: bool = False
    poses: bool = False


@dataclass
class Evaluation:
    """
    Everything one set of unknowns gives: cost, residuals and what they came from.

    The equality and inequality residuals are feasible when ``equality == 0`` and
    ``inequality >= 0``.

    margins: each constraint's slack beyond its requirement (``constraints``' margins less
    the requirement's offset), scaled to order one: torque [N m] per joint
    (``PHYSICAL_JOINTS`` order), friction and normal_force [100 N], impulse [N s],
    clearance [m], theta_rate [rad/s], condition [fraction of the bound]; samples: what
    the margins were read from, along the step. effort [N^2 m s] per metre, sensitivity
    [rad/N], speed [m/s], period [s], yaw [rad]: the heading change over the step from
    q1 = 0; failed: why the step could not be made.
    """

    cost: float
    equality: np.ndarray
    inequality: np.ndarray
    effort: float = np.nan
    sensitivity: float = np.nan
    speed: float = np.nan
    period: float = np.nan
    yaw: float = 0.0
    step_displacement: np.ndarray | None = None
    margins: dict | None = None
    samples: StepSamples | None = None
    failed: str | None = None


class GaitProblem:
    """
    The unknowns of the gait problem and their evaluation.

    The unknowns are ``v = (a1, a2 of the 10 outputs, x_tilde, blend?, poses?)`` (20 + 23,
    then 1 and 4 as ``freedom`` says); evaluations and Jacobians are cached by ``v``.
    """

    def __init__(self, biped: Biped, initial: Gait, requirements: Requirements,
                 freedom: Freedom = Freedom()):
        if initial.start is None or initial.start["stance"] != "left":
            raise ValueError("the initial gait needs a left-stance start state")
        self.biped, self.initial, self.requirements = biped, initial, requirements
        self.freedom = freedom
        self.design = pose_design(biped, initial) if freedom.poses else None
        self.pool = None
        self.limits = joint_torque_limits(biped.params)
        self.mu = biped.params.limits.friction_coefficient
        self._chart = biped["left"]
        self._data = self._chart.model.createData()
        self._data_ext = self._chart.model_ext.createData()
        self._cache, self._jacobians = {}, {}
        self.evaluations = 0
        self.v0 = np.r_[initial.leg[:, FREE_COLUMNS].ravel(),
                        initial.arm[:, FREE_COLUMNS].ravel(),
                        initial.start["q"][1:], initial.start["dq"],
                        [initial.correction_blend] if freedom.blend else [],
                        [getattr(self.design, name) for name in POSE_PARAMETERS]
                        if freedom.poses else []]
        self.n_rows = NJ + len(CONSTRAINTS) - 2 + (2 if requirements.reference_push else 0)
        self.effort0 = 1.0
        first = self.evaluate(self.v0)
        if first.failed:
            raise ValueError(f"the initial gait does not walk: {first.failed}")
        self.effort0 = first.effort
        self._cache.clear()      # its cost was computed before the normalization
        if requirements.step_length is not None and not freedom.poses:
            raise ValueError("a step length can only be asked for with the poses free")
        if not freedom.poses and abs(requirements.speed / first.speed - 1.0) > SPEED_RANGE:
            raise ValueError(
                f"speed {requirements.speed} m/s is more than {SPEED_RANGE:.0%} from the "
                f"initial gait's {first.speed:.3f} m/s: its impact poses fix the step "
                f"length ({np.linalg.norm(first.step_displacement):.3f} m), so start from a "
                "gait with a step near the one wanted")

    def gait(self, v: np.ndarray, name: str | None = None) -> Gait:
        leg, arm = self.initial.leg.copy(), self.initial.arm.copy()
        n = len(FREE_COLUMNS)
        leg[:, FREE_COLUMNS] = v[:7 * n].reshape(7, n)
        arm[:, FREE_COLUMNS] = v[7 * n:10 * n].reshape(3, n)
        x = self.state(v)
        changes = {}
        rest = list(v[10 * n + 2 * NQ - 1:])
        if self.freedom.blend:
            changes["correction_blend"] = float(rest.pop(0))
        if self.freedom.poses:
            design = replace(self.design, **dict(zip(POSE_PARAMETERS, map(float, rest))))
            q_plus, q_minus = impact_poses(self.biped, design, xtol=1e-13)
            leg[:, 0], leg[:, 3] = q_plus[LEG_ACTUATED], q_minus[LEG_ACTUATED]
            changes.update(theta_plus=theta(q_plus), theta_minus=theta(q_minus))
        return replace(self.initial, name=name or self.initial.name, leg=leg, arm=arm,
                       start={"stance": "left", "q": x[:NQ], "dq": x[NQ:]}, measured={},
                       **changes)

    @staticmethod
    def state(v: np.ndarray) -> np.ndarray:
        """Return the post-impact state with q1 = 0 (the unforced map is yaw-equivariant)."""
        first = 10 * len(FREE_COLUMNS)
        return np.r_[0.0, v[first:first + 2 * NQ - 1]]

    def evaluate(self, v: np.ndarray) -> Evaluation:
        key = np.asarray(v, dtype=float).tobytes()
        if key not in self._cache:
            self.evaluations += 1
            try:
                self._cache[key] = self._evaluate(np.asarray(v, dtype=float))
            except (ValueError, RuntimeError, np.linalg.LinAlgError) as err:
                self._cache[key] = self._infeasible(str(err))
        return self._cache[key]

    def _infeasible(self, why: str) -> Evaluation:
        rows = 2 * NQ + (self.requirements.step_length is not None)
        return Evaluation(cost=1e6, equality=np.full(rows, 1e3),
                          inequality=np.full(self.n_rows, -1e3), failed=why)

    def _evaluate(self, v: np.ndarray) -> Evaluation:
        req, gait, x = self.requirements, self.gait(v), self.state(v)
        dynamics = ForcedZeroDynamics(self.biped, gait)
        step = dynamics.step("left", x, dense=True)
        outcome = step.outcome
        image = np.r_[mirror(outcome.x[:NQ]), mirror(outcome.x[NQ:])]
        # The period-2 orbit is symmetric about +x when q1* = -yaw/2; this one starts at
        # q1 = 0, so it is that orbit turned by +yaw/2, and so is its line of travel.
        yaw, period = outcome.x[0], outcome.duration
        along = np.array([np.cos(yaw / 2), np.sin(yaw / 2)])
        speed = float(outcome.displacement[:2] @ along) / period

        controller = HZDController(self.biped, gait, condition_every=1)
        controller.start_step("left", x[:NQ], x[NQ:])
        zero = np.zeros(3)
        times = np.linspace(0.0, period, req.samples)
        states, instants, effort = [], [], []
        for z in step.dense(times).T:
            q, dq = dynamics.lift(z)
            command = controller("left", q, dq, zero)
            ddq = dynamics.full_acceleration(z, zero)
            states.append(np.r_[q, dq])
            # theta's rate is a state of the FHZD: read there, not recomputed from the lift.
            instants.append(instant(self._chart, self._data, self._data_ext, command, q, dq,
                                    ddq, z[6]))
            effort.append(command.u @ command.u)
        samples = StepSamples.of(times, states, instants, step.impulse)
        effort_per_metre = float(np.trapezoid(effort, times)) / np.linalg.norm(
            outcome.displacement[:2])
        # The friction reserve is a smaller coefficient: (1 - margin) mu.
        mu = (1 - req.friction_margin) * self.mu
        margins = {
            "torque": np.min(samples.torque(self.limits), axis=0) - req.torque_margin,
            "friction": np.min(samples.friction(mu)) / 100.0,
            "normal_force": (np.min(samples.normal_force()) - req.min_normal_force) / 100.0,
            "impulse": samples.impulse(mu),
            "clearance": samples.clearance() - req.min_clearance,
            "theta_rate": np.min(samples.theta_rate()) - req.min_theta_rate,
            "condition": constraints.condition(np.max(samples.condition), req.max_condition),
        }
        # S on the orbit that is symmetric about +x, where F_ex points along the travel: the
        # response to a lateral force is two orders larger, so q1 matters here.
        push, on_orbit = np.array([req.force_step, 0.0, 0.0]), x.copy()
        on_orbit[0] = -yaw / 2
        ahead = dynamics.step("left", on_orbit, push).outcome.x[0]
        behind = dynamics.step("left", on_orbit, -push).outcome.x[0]
        sensitivity = float((ahead - behind) / (2 * req.force_step))
        if req.reference_push:
            lateral = req.reference_push * np.array([-along[1], along[0], 0.0])
            limit = self.limits[ANKLE_ROLLS].min() - req.torque_margin
            demand = [impact_ankle_roll(dynamics, controller, x, push) for push in
                      (lateral, -lateral)]
            margins["impact_ankle_roll"] = (limit - np.array(demand)) / 10.0
        cost = (effort_per_metre / self.effort0
                + req.heading_weight * (sensitivity / SENSITIVITY_SCALE) ** 2)
        equality = np.r_[image[1:] - x[1:], (speed - req.speed) * 10.0]
        if req.step_length is not None:
            length = float(outcome.displacement[:2] @ along)
            equality = np.r_[equality, (length - req.step_length) * 10.0]
        inequality = np.r_[margins["torque"], [margins[k] for k in CONSTRAINTS[1:-1]],
                           margins.get("impact_ankle_roll", [])]
        return Evaluation(cost, equality, inequality, effort_per_metre, sensitivity, speed,
                          period, yaw, outcome.displacement[:2], margins, samples)

    def jacobian(self, v: np.ndarray, step: float = 1e-6) -> np.ndarray:
        """
        Forward differences of (cost, equality, inequality) stacked, one row each.

        The shifted evaluations run on ``self.pool`` (forked copies of this problem) when
        there is one: they are independent, and each is the same computation anywhere.
        """
        key = np.asarray(v, dtype=float).tobytes()
        if key not in self._jacobians:
            base = self._stack(self.evaluate(v))
            shifted = []
            for i in range(len(v)):
                point = np.array(v, dtype=float)
                point[i] += step
                shifted.append(point)
            if self.pool is None:
                stacks = [self._stack(self.evaluate(point)) for point in shifted]
            else:
                chunk = -(-len(shifted) // self.pool._max_workers)
                stacks = list(self.pool.map(_stack_in_worker, shifted, chunksize=chunk))
                self.evaluations += len(shifted)
            columns = [(stack - base) / step for stack in stacks]
            self._jacobians = {key: np.array(columns).T}   # only the latest is reused
        return self._jacobians[key]

    @staticmethod
    def _stack(evaluation: Evaluation) -> np.ndarray:
        return np.r_[evaluation.cost, evaluation.equality, evaluation.inequality]


def impact_ankle_roll(dynamics: ForcedZeroDynamics, controller: HZDController,
                      x: np.ndarray, push: np.ndarray) -> float:
    """
    Return the larger ankle roll torque [N m] the law asks for right after the next impact.

    That is after one step from the left-stance post-impact state x under a constant hand
    force ``push`` [N, odom axes], with the correction term reset at the impact: the
    instant of its spike.
    """
    outcome = dynamics.step("left", x, push).outcome
    q, dq = outcome.x[:NQ], outcome.x[NQ:]
    controller.start_step(outcome.side, q, dq)
    command = controller(outcome.side, q, dq, push)
    return float(np.abs(command.joint_torques[ANKLE_ROLLS]).max())


_WORKER_PROBLEM: GaitProblem | None = None


def _adopt_problem(problem: GaitProblem) -> None:
    global _WORKER_PROBLEM
    _WORKER_PROBLEM = problem


def _stack_in_worker(v: np.ndarray) -> np.ndarray:
    return GaitProblem._stack(_WORKER_PROBLEM.evaluate(v))


def solve_quality(problem: GaitProblem, u: np.ndarray, v_of, scale: np.ndarray,
                  multipliers, bound: float) -> tuple[float, float]:
    """
    Return (feasibility, optimality) at the scaled unknowns u.

    That is the largest violation of the scaled constraints, and the largest KKT residual
    ``|grad f - A^T lambda|`` over the unknowns not at a bound (NaN without multipliers).
    """
    e = problem.evaluate(v_of(u))
    feasibility = float(max(np.abs(e.equality).max(), max(0.0, -e.inequality.min())))
    if multipliers is None or len(multipliers) != len(e.equality) + len(e.inequality):
        return feasibility, float("nan")
    rows = problem.jacobian(v_of(u)) * scale
    gradient = rows[0] - rows[1:].T @ np.asarray(multipliers)
    free = np.abs(np.abs(u) - bound) > 1e-9
    return feasibility, float(np.abs(gradient[free]).max(initial=0.0))


def optimize_gait(biped: Biped, initial: Gait, requirements: Requirements, name: str,
                  max_iterations: int = 200, bound: float = 5.0, progress=None,
                  freedom: Freedom = Freedom(), workers: int | None = None,
                  tolerance: float = 1e-10) -> tuple[Gait, dict]:
    """
    Solve (20) from ``initial``, whose coefficients and start state are the initial guess.

    Each unknown moves at most ``bound`` times its scale from there (coefficients
    0.05 rad and 0.02 m, positions 0.01 rad, rates 0.1 rad/s, pose parameters 0.02 rad or
    m; the blend moves within ``BLEND_RANGE``). ``workers`` processes share the finite
    differences (default: one per core, at most 2); ``tolerance`` is SLSQP's on the cost.
    Returns the gait (its start state the fixed point) and a report of the solve, with its
    feasibility and optimality against ``FEASIBILITY_TOLERANCE`` and ``OPTIMALITY_TOLERANCE``.
    """
    say = progress or (lambda text: None)
    started = time.perf_counter()
    problem = GaitProblem(biped, initial, requirements, freedom)
    n_eq = len(problem.evaluate(problem.v0).equality)
    workers = min(2, os.cpu_count() or 1) if workers is None else workers
    if workers > 1:
        _adopt_problem(problem)       # the forked workers inherit it
        problem.pool = ProcessPoolExecutor(workers,
                                           mp_context=multiprocessing.get_context("fork"))
    try:
        return _solve(problem, requirements, name, max_iterations, bound, say, started,
                      n_eq, tolerance)
    finally:
        if problem.pool is not None:
            problem.pool.shutdown()
            problem.pool = None


def _solve(problem, requirements, name, max_iterations, bound, say, started, n_eq,
           tolerance):
    iteration = [0]
    # SLSQP returns its last iterate when it stops at the iteration limit, which may be a
    # line search's trial far from the path; the best feasible iterate is kept instead.
    best_iterate = [None, np.inf]

    def report(u, v_of):
        iteration[0] += 1
        e = problem.evaluate(v_of(u))
        violation = max(np.abs(e.equality).max(), max(0.0, -e.inequality.min()))
        if violation <= NEARLY_FEASIBLE and e.cost < best_iterate[1]:
            best_iterate[:] = [np.array(u), e.cost]
        say(f"  iteration {iteration[0]:3d}: cost {e.cost:.5f}  |P(x) - x| "
            f"{np.linalg.norm(e.equality[:2 * NQ - 1]):.2e}  speed {e.speed:.4f} m/s  "
            f"S {e.sensitivity:+.3e} rad/N  worst margin {e.inequality.min():+.4f}  "
            f"({time.perf_counter() - started:.0f} s, {problem.evaluations} evaluations)")

    # SLSQP works on u = (v - v0) / scale, boxed: steps stay near the walking initial guess.
    freedom = problem.freedom
    scale = np.r_[np.full(7 * len(FREE_COLUMNS), 0.05), np.full(3 * len(FREE_COLUMNS), 0.02),
                  np.full(NQ - 1, 0.01), np.full(NQ, 0.1), [0.1] if freedom.blend else [],
                  np.full(len(POSE_PARAMETERS), 0.02) if freedom.poses else []]
    bounds = [(-bound, bound)] * len(scale)
    if freedom.blend:         # the blend's own range instead of the box
        b0, i = problem.initial.correction_blend, 10 * len(FREE_COLUMNS) + 2 * NQ - 1
        bounds[i] = ((BLEND_RANGE[0] - b0) / 0.1, (BLEND_RANGE[1] - b0) / 0.1)

    def v_of(u):
        return problem.v0 + scale * u

    def rows(u, first, last):
        return problem.jacobian(v_of(u))[first:last] * scale

    say(f"optimizing {name}: speed {requirements.speed} m/s, heading weight "
        f"{requirements.heading_weight}, reference push {requirements.reference_push} N; "
        f"{len(problem.v0)} unknowns (blend {'free' if freedom.blend else 'fixed'}, poses "
        f"{'free' if freedom.poses else 'fixed'}), {n_eq} equalities")
    report(np.zeros(len(scale)), v_of)
    solution = minimize(
        lambda u: problem.evaluate(v_of(u)).cost, np.zeros(len(scale)),
        jac=lambda u: rows(u, 0, 1)[0], method="SLSQP",
        bounds=bounds,
        constraints=[
            {"type": "eq", "fun": lambda u: problem.evaluate(v_of(u)).equality,
             "jac": lambda u: rows(u, 1, 1 + n_eq)},
            {"type": "ineq", "fun": lambda u: problem.evaluate(v_of(u)).inequality,
             "jac": lambda u: rows(u, 1 + n_eq, None)}],
        options={"maxiter": max_iterations, "ftol": tolerance},
        callback=lambda u: report(u, v_of))
    if not solution.success and best_iterate[0] is not None:
        say(f"  SLSQP stopped: {solution.message}; keeping the best nearly feasible iterate "
            f"(cost {best_iterate[1]:.5f})")
        solution.x = best_iterate[0]
    feasibility, optimality = solve_quality(problem, solution.x, v_of, scale,
                                            getattr(solution, "multipliers", None), bound)
    converged = bool(solution.success and feasibility <= FEASIBILITY_TOLERANCE
                     and optimality <= OPTIMALITY_TOLERANCE)
    say(f"  {'converged' if converged else 'NOT converged'}: feasibility {feasibility:.2e} "
        f"(tolerance {FEASIBILITY_TOLERANCE:.0e}), optimality {optimality:.2e} (tolerance "
        f"{OPTIMALITY_TOLERANCE:.0e}), SLSQP: {solution.message}")
    solution.x = v_of(solution.x)
    best = problem.evaluate(solution.x)
    gait = problem.gait(solution.x, name)
    gait.start["q"][0] = -best.yaw / 2      # the orbit symmetric about +x
    return gait, {
        "success": bool(solution.success), "message": str(solution.message),
        "converged": converged, "feasibility": feasibility, "optimality": optimality,
        "feasibility_tolerance": FEASIBILITY_TOLERANCE,
        "optimality_tolerance": OPTIMALITY_TOLERANCE,
        "iterations": int(solution.nit), "evaluations": problem.evaluations,
        "wall_time": time.perf_counter() - started, "cost": best.cost,
        "effort": best.effort, "heading_sensitivity": best.sensitivity, "speed": best.speed,
        "fixed_point_residual": float(np.linalg.norm(best.equality[:2 * NQ - 1])),
        "worst_margin": float(best.inequality.min()),
        "correction_blend": gait.correction_blend,
        "freedom": asdict(problem.freedom),
        "impact_ankle_roll": None if best.margins is None or "impact_ankle_roll" not in
        best.margins else [float(problem.limits[ANKLE_ROLLS].min()
                                 - requirements.torque_margin - 10.0 * m)
                           for m in best.margins["impact_ankle_roll"]],
    }


def measured_gait(biped: Biped, gait: Gait, solve: dict, initial: Gait,
                  requirements: Requirements, progress=None) -> tuple[Gait, GaitReport]:
    """
    Verify an optimized gait and return it with what was measured, and the report.

    The gait's start state becomes the verified fixed point (on the orbit symmetric about
    +x) and its ``measured`` block the report with the solve's (``optimize_gait``'s).
    """
    report = verify(biped, gait, progress=progress)
    measured = {**report.as_dict(), "optimization": {
        **solve, "initial_gait": initial.name, "requirements": asdict(requirements)}}
    fixed = report.fixed_point
    return replace(gait, measured=measured, start={
        "stance": "left", "q": fixed[:NQ].copy(), "dq": fixed[NQ:].copy()}), report


def print_progress(text: str) -> None:
    print(text, file=sys.stderr, flush=True)
