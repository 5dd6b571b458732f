"""
Periodic gaits by optimization (paper 20) with the heading-sensitivity cost (21).

The unknowns are the middle Bezier coefficients ``a1, a2`` of every output (seven leg
outputs, three arm outputs) and the fixed point ``x*`` (post-impact state, left chart, yaw
excluded); optionally (:class:`Freedom`) the correction term's blend and the impact poses.
The end coefficients ``a0, a3`` and ``theta+/-`` are the poses at the impacts, so they fix
the step length and width: they stay those of the initial gait unless the poses are free,
when they follow four design parameters (``biped_gait.design.impact_poses``: theta_minus,
step width, torso lean, stance knee). IPOPT (or SLSQP, the paper's recipe) solves

    min  effort / effort_0 + heading_weight * (S / S_ref)^2
    s.t. P_tilde(x*) = x_tilde*                  (the step map, mirrored; FHZD)
         speed(x*) = requested speed
         torque, friction cone, normal force, impulse, swing clearance, -dtheta/dt and
         condition number of L_g L_f h within their limits (with margins)
         and, with a reference push, the stance ankle roll right after the impact that
         follows a step pushed sideways either way (the correction term's spike); with a
         heading bound, |S| within it; with a reference pull, -dtheta/dt above a floor
         over three steps pulled backward from the cycle

with effort = integral of |u|^2 dt over a step per metre walked [N^2 m s], S = dP^(q1)/dF_ex
the yaw change over a step per newton of forward hand force [rad/N], S_ref = 1e-4 rad/N.
Every map evaluation uses the forced hybrid zero dynamics (``fhzd``), exact on the
closed loop after each impact and faster than the full model (docs/performance.md). Constraints
are sampled at fixed fractions of the step, a row per sample, so they are smooth in the
unknowns.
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
#: Scale of the heading bound's rows [rad/N]: S moves by about 0.1 rad/N per unit of the
#: scaled unknowns, so these rows' gradients are of order ten, as the other rows' are.
HEADING_ROW_SCALE = 1e-2
#: Relative speed change [-] the middle coefficients can be asked for when a0, a3 are fixed.
SPEED_RANGE = 0.3
#: The design parameters of the impact poses the optimizer moves when they are free.
POSE_PARAMETERS = ("theta_minus", "step_width", "torso_lean", "stance_knee")
#: The correction term's blend [-] when it is free: from a fast decay to nearly a whole step.
BLEND_RANGE = (0.3, 0.95)
#: Stated tolerances of a converged solve: the largest equality or inequality violation
#: (scaled residuals, as in ``Evaluation``) and the KKT residual (the gradient of the
#: Lagrangian in the scaled unknowns, with the bounds' multipliers; ``solve_quality``).
FEASIBILITY_TOLERANCE = 1e-7
OPTIMALITY_TOLERANCE = 1e-3
#: The largest violation of an iterate kept when SLSQP stops short (verify then refines the
#: fixed point by Newton; a margin 1e-4 short is 1e-3 N m of torque).
NEARLY_FEASIBLE = 1e-4
#: Steps walked under the reference pull, and the least -dtheta/dt [rad/s] they may reach:
#: the speed a pull costs settles by the Floquet multiplier each step, so three steps show
#: most of it.
PULL_STEPS = 3
PULL_MIN_THETA_RATE = 0.05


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
    smooth: a constraint row per sample and the cost's gradient by the chain rule (what IPOPT
    needs to converge); False: the worst sample of each constraint and a forward difference
    of the cost, as the paper's recipe (SLSQP) ran.
    """

    def __init__(self, biped: Biped, initial: Gait, requirements: Requirements,
                 freedom: Freedom = Freedom(), smooth: bool = True):
        if initial.start is None or initial.start["stance"] != "left":
            raise ValueError("the initial gait needs a left-stance start state")
        self.biped, self.initial, self.requirements = biped, initial, requirements
        self.smooth = smooth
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
        # Per sample: a torque row per joint, friction, normal force, theta rate, condition
        # (not smooth: the worst sample of each).
        self.n_rows = (NJ + 4) * (requirements.samples if smooth else 1) + 2 + (
            8 if requirements.reference_push else 0) + (
            2 if requirements.heading_bound is not None else 0) + (
            PULL_STEPS * requirements.samples if requirements.reference_pull else 0)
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
            # Both ankles' signed torques, each against its limit either way: a smooth row
            # each (the larger |torque| would be kinked where the larger one changes).
            torques = np.array([impact_ankle_rolls(dynamics, controller, x, push)
                                for push in (lateral, -lateral)])
            margins["impact_ankle_roll"] = np.r_[limit - torques.ravel(),
                                                 limit + torques.ravel()] / 10.0
            margins["impact_ankle_roll_demand"] = np.abs(torques).max(axis=1)
        if req.reference_pull:
            margins["pull_theta_rate"] = self._pulled_theta_rate(
                dynamics, x, -req.reference_pull * np.r_[along, 0.0]) - PULL_MIN_THETA_RATE
        if req.heading_bound is not None:
            margins["heading"] = (req.heading_bound - np.array([sensitivity, -sensitivity])
                                  ) / HEADING_ROW_SCALE
        cost = (effort_per_metre / self.effort0
                + req.heading_weight * (sensitivity / SENSITIVITY_SCALE) ** 2)
        equality = np.r_[image[1:] - x[1:], (speed - req.speed) * 10.0]
        if req.step_length is not None:
            length = float(outcome.displacement[:2] @ along)
            equality = np.r_[equality, (length - req.step_length) * 10.0]
        # The inequality rows: torque (per joint), friction, normal force, theta rate and
        # condition, then impulse and clearance, then as the requirements ask: the impact
        # ankle rolls (each ankle either way, each push), the heading bound (either way) and
        # the pulled theta rate (per sample of each pulled step).
        if self.smooth:
            # One row per sample, not the worst of them: the worst moves from sample to
            # sample as the unknowns change, which would make the rows kinked.
            rows = (
                (samples.torque(self.limits) - req.torque_margin).ravel(),
                samples.friction(mu) / 100.0,
                (samples.normal_force() - req.min_normal_force) / 100.0,
                samples.theta_rate() - req.min_theta_rate,
                [constraints.condition(c, req.max_condition) for c in samples.condition],
                margins["impulse"], margins["clearance"])
        else:                      # in the order the paper's recipe ran them
            rows = (margins["torque"], [margins[k] for k in (
                "friction", "normal_force", "impulse", "clearance", "theta_rate",
                "condition")])
        inequality = np.r_[
            *rows,
            margins.get("impact_ankle_roll", []), margins.get("heading", []),
            margins.get("pull_theta_rate", [])]
        return Evaluation(cost, equality, inequality, effort_per_metre, sensitivity, speed,
                          period, yaw, outcome.displacement[:2], margins, samples)

    def _pulled_theta_rate(self, dynamics: ForcedZeroDynamics, x: np.ndarray,
                           pull: np.ndarray) -> np.ndarray:
        """
        Return -dtheta/dt [rad/s] at ``samples`` instants of each of ``PULL_STEPS`` steps.

        The steps start from the cycle's post-impact state x, under a constant hand force
        ``pull`` [N, odom axes] from then on: where the force stalls the gait, the rate falls
        step after step before it crosses zero.
        """
        side, rates = "left", []
        for _ in range(PULL_STEPS):
            step = dynamics.step(side, x, pull, dense=True)
            times = np.linspace(0.0, step.t_impact, self.requirements.samples)
            rates.append(-step.dense(times)[6])
            x, side = step.outcome.x, step.outcome.side
        return np.concatenate(rates)

    def jacobian(self, v: np.ndarray, step: float = 1e-6) -> np.ndarray:
        """
        Return the rows of (cost, equality, inequality) by v: forward differences, one each.

        When ``smooth``, the cost's row is assembled by the chain rule from those of its two
        terms, effort and S: a forward difference of S^2 itself is off by its curvature times
        the step, which with S_ref = 1e-4 rad/N is larger than the gradient near the optimum.
        The shifted evaluations run on ``self.pool`` (forked copies of this problem) when there
        is one: they are independent, and each is the same computation anywhere.
        """
        key = np.asarray(v, dtype=float).tobytes()
        if key not in self._jacobians:
            evaluation = self.evaluate(v)
            base = self._stack(evaluation)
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
            rows = np.array([(stack - base) / step for stack in stacks]).T
            weight = 2.0 * self.requirements.heading_weight * base[2]
            cost = rows[1] + weight * rows[2] if self.smooth else rows[0]
            self._jacobians = {key: np.vstack([cost, rows[3:]])}
        return self._jacobians[key]

    def _stack(self, evaluation: Evaluation) -> np.ndarray:
        """Return what is differentiated: cost, effort / effort_0, S / S_ref, residuals."""
        if evaluation.failed:
            terms = [evaluation.cost, evaluation.cost, 0.0]
        else:
            terms = [evaluation.cost, evaluation.effort / self.effort0,
                     evaluation.sensitivity / SENSITIVITY_SCALE]
        return np.r_[terms, evaluation.equality, evaluation.inequality]


def impact_ankle_rolls(dynamics: ForcedZeroDynamics, controller: HZDController,
                       x: np.ndarray, push: np.ndarray) -> np.ndarray:
    """
    Return the ankle roll torques [N m] (left, right) the law asks for after the next impact.

    That is after one step from the left-stance post-impact state x under a constant hand
    force ``push`` [N, odom axes], with the correction term reset at the impact: the
    instant of its spike.
    """
    outcome = dynamics.step("left", x, push).outcome
    q, dq = outcome.x[:NQ], outcome.x[NQ:]
    controller.start_step(outcome.side, q, dq)
    command = controller(outcome.side, q, dq, push)
    return command.joint_torques[ANKLE_ROLLS]


_WORKER_PROBLEM: GaitProblem | None = None


def _adopt_problem(problem: GaitProblem) -> None:
    global _WORKER_PROBLEM
    _WORKER_PROBLEM = problem


def _stack_in_worker(v: np.ndarray) -> np.ndarray:
    return _WORKER_PROBLEM._stack(_WORKER_PROBLEM.evaluate(v))


def solve_quality(problem: GaitProblem, u: np.ndarray, v_of, scale: np.ndarray,
                  multipliers, lower: np.ndarray, upper: np.ndarray,
                  bound_multipliers=None) -> tuple[float, float]:
    """
    Return (feasibility, optimality) at the scaled unknowns u.

    That is the largest violation of the scaled constraints, and the largest KKT residual:
    the gradient of the Lagrangian ``f - lambda^T g`` (lambda >= 0 on the inequalities
    ``g(u) >= 0``), less the bounds' multipliers (z_lower, z_upper >= 0) where the solver
    gives them, else over the unknowns not at a bound of ``lower``/``upper``. NaN without
    multipliers.
    """
    e = problem.evaluate(v_of(u))
    feasibility = float(max(np.abs(e.equality).max(), max(0.0, -e.inequality.min())))
    if multipliers is None or len(multipliers) != len(e.equality) + len(e.inequality):
        return feasibility, float("nan")
    rows = problem.jacobian(v_of(u)) * scale
    gradient = rows[0] - rows[1:].T @ np.asarray(multipliers)
    if bound_multipliers is not None:
        z_lower, z_upper = bound_multipliers
        return feasibility, float(np.abs(gradient - z_lower + z_upper).max())
    free = (u > lower + 1e-9) & (u < upper - 1e-9)
    return feasibility, float(np.abs(gradient[free]).max(initial=0.0))


#: The NLP solvers: IPOPT (interior point, limited-memory Hessian; cyipopt) converges on
#: these problems, SLSQP (SciPy) is the one the paper's recipe ran, and stops at its
#: iteration limit short of an optimum (docs/results.md).
SOLVERS = ("ipopt", "slsqp")


def optimize_gait(biped: Biped, initial: Gait, requirements: Requirements, name: str,
                  max_iterations: int = 200, bound: float = 5.0, progress=None,
                  freedom: Freedom = Freedom(), workers: int | None = None,
                  tolerance: float = 1e-10, solver: str = "ipopt") -> tuple[Gait, dict]:
    """
    Solve (20) from ``initial``, whose coefficients and start state are the initial guess.

    Each unknown moves at most ``bound`` times its scale from there (coefficients
    0.05 rad and 0.02 m, positions 0.01 rad, rates 0.1 rad/s, pose parameters 0.02 rad or
    m; the blend moves within ``BLEND_RANGE``). ``workers`` processes share the finite
    differences (default: one per core, at most 2); ``tolerance`` is SLSQP's on the cost.
    ``solver``: one of ``SOLVERS``. Returns the gait (its start state the fixed point) and
    a report of the solve, with its feasibility and optimality against
    ``FEASIBILITY_TOLERANCE`` and ``OPTIMALITY_TOLERANCE``.
    """
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {', '.join(SOLVERS)}, got {solver!r}")
    say = progress or (lambda text: None)
    started = time.perf_counter()
    # SLSQP runs the problem as the paper's recipe ran: a row for the worst sample of each
    # constraint and a forward difference of the whole cost (what regenerates nominal).
    problem = GaitProblem(biped, initial, requirements, freedom, smooth=solver == "ipopt")
    workers = min(2, os.cpu_count() or 1) if workers is None else workers
    if workers > 1:
        _adopt_problem(problem)       # the forked workers inherit it
        problem.pool = ProcessPoolExecutor(workers,
                                           mp_context=multiprocessing.get_context("fork"))
    try:
        return _solve(problem, requirements, name, max_iterations, bound, say, started,
                      tolerance, solver)
    finally:
        if problem.pool is not None:
            problem.pool.shutdown()
            problem.pool = None


@dataclass
class _Scaled:
    """The unknowns as the solvers see them: u = (v - v0) / scale, within [lower, upper]."""

    problem: GaitProblem
    scale: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    def v_of(self, u):
        return self.problem.v0 + self.scale * u

    def evaluate(self, u) -> Evaluation:
        return self.problem.evaluate(self.v_of(u))

    def rows(self, u, first, last=None):
        return self.problem.jacobian(self.v_of(u))[first:last] * self.scale


def _scaled(problem: GaitProblem, bound: float) -> _Scaled:
    freedom = problem.freedom
    scale = np.r_[np.full(7 * len(FREE_COLUMNS), 0.05), np.full(3 * len(FREE_COLUMNS), 0.02),
                  np.full(NQ - 1, 0.01), np.full(NQ, 0.1), [0.1] if freedom.blend else [],
                  np.full(len(POSE_PARAMETERS), 0.02) if freedom.poses else []]
    lower, upper = np.full(len(scale), -bound), np.full(len(scale), bound)
    if freedom.blend:         # the blend's own range instead of the box
        b0, i = problem.initial.correction_blend, 10 * len(FREE_COLUMNS) + 2 * NQ - 1
        lower[i], upper[i] = (BLEND_RANGE[0] - b0) / 0.1, (BLEND_RANGE[1] - b0) / 0.1
    return _Scaled(problem, scale, lower, upper)


def _slsqp(scaled: _Scaled, n_eq: int, max_iterations: int, tolerance: float, report):
    """Run SLSQP; return (u, success, message, multipliers, None: no bound multipliers)."""
    # SLSQP returns its last iterate when it stops at the iteration limit, which may be a
    # line search's trial far from the path; the best nearly feasible iterate is kept instead.
    best = [None, np.inf]

    def callback(u):
        e = report(u)
        violation = max(np.abs(e.equality).max(), max(0.0, -e.inequality.min()))
        if violation <= NEARLY_FEASIBLE and e.cost < best[1]:
            best[:] = [np.array(u), e.cost]

    solution = minimize(
        lambda u: scaled.evaluate(u).cost, np.zeros(len(scaled.scale)),
        jac=lambda u: scaled.rows(u, 0, 1)[0], method="SLSQP",
        bounds=list(zip(scaled.lower, scaled.upper)),
        constraints=[
            {"type": "eq", "fun": lambda u: scaled.evaluate(u).equality,
             "jac": lambda u: scaled.rows(u, 1, 1 + n_eq)},
            {"type": "ineq", "fun": lambda u: scaled.evaluate(u).inequality,
             "jac": lambda u: scaled.rows(u, 1 + n_eq)}],
        options={"maxiter": max_iterations, "ftol": tolerance}, callback=callback)
    u, message = solution.x, str(solution.message)
    if not solution.success and best[0] is not None:
        message += f"; kept the best nearly feasible iterate (cost {best[1]:.5f})"
        u = best[0]
    return u, bool(solution.success), message, getattr(solution, "multipliers", None), None


class _IpoptProblem:
    """
    The scaled problem in cyipopt's callbacks: equalities, then inequalities >= 0.

    Each iteration's report also measures the stated tolerances at IPOPT's iterate with its
    multipliers; once both are met the solve stops there (``converged``).
    """

    def __init__(self, scaled: _Scaled, report):
        self.scaled, self.report = scaled, report
        self.nlp, self.converged = None, False

    def objective(self, u):
        return self.scaled.evaluate(u).cost

    def gradient(self, u):
        return self.scaled.rows(u, 0, 1)[0]

    def constraints(self, u):
        e = self.scaled.evaluate(u)
        return np.r_[e.equality, e.inequality]

    def jacobian(self, u):
        return self.scaled.rows(u, 1).ravel()

    def intermediate(self, *_):
        iterate = self.nlp.get_current_iterate()
        u = iterate["x"]
        scaled = self.scaled
        feasibility, optimality = solve_quality(
            scaled.problem, u, scaled.v_of, scaled.scale, -iterate["mult_g"], scaled.lower,
            scaled.upper, (iterate["mult_x_L"], iterate["mult_x_U"]))
        self.report(u, f"  KKT {optimality:.1e}")
        self.converged = bool(feasibility <= FEASIBILITY_TOLERANCE
                              and optimality <= OPTIMALITY_TOLERANCE)
        return not self.converged          # False stops IPOPT at this iterate


#: IPOPT's options: a limited-memory Hessian (the finite-difference Jacobians give no
#: second derivatives), no scaling or bound relaxation of its own (the unknowns and
#: residuals are scaled to order one here), no banner. Its own convergence test is set
#: tighter than the stated tolerances, which stop it first (``_IpoptProblem``).
IPOPT_OPTIONS = {"hessian_approximation": "limited-memory", "limited_memory_max_history": 50,
                 "tol": 1e-6,
                 "mu_strategy": "adaptive", "nlp_scaling_method": "none",
                 "bound_relax_factor": 0.0, "print_level": 0, "sb": "yes"}


def _ipopt(scaled: _Scaled, n_eq: int, max_iterations: int, report):
    """Run IPOPT; return (u, success, message, multipliers, bound multipliers)."""
    import cyipopt

    n_ineq = scaled.problem.n_rows
    upper = np.r_[np.zeros(n_eq), np.full(n_ineq, 2e19)]     # 2e19: IPOPT's infinity
    callbacks = _IpoptProblem(scaled, report)
    nlp = callbacks.nlp = cyipopt.Problem(n=len(scaled.scale), m=n_eq + n_ineq,
                                          problem_obj=callbacks, lb=scaled.lower,
                                          ub=scaled.upper, cl=np.zeros(n_eq + n_ineq), cu=upper)
    for key, value in {**IPOPT_OPTIONS, "max_iter": max_iterations}.items():
        nlp.add_option(key, value)
    u, info = nlp.solve(np.zeros(len(scaled.scale)))
    message = info["status_msg"].decode() if isinstance(info["status_msg"], bytes) \
        else str(info["status_msg"])
    if callbacks.converged:
        message = "the stated tolerances met"
    # IPOPT's Lagrangian is f + lambda^T g; this module's is f - lambda^T g.
    return (np.asarray(u), callbacks.converged or info["status"] in (0, 1), message,
            -np.asarray(info["mult_g"]),
            (np.asarray(info["mult_x_L"]), np.asarray(info["mult_x_U"])))


def _solve(problem, requirements, name, max_iterations, bound, say, started, tolerance,
           solver):
    scaled = _scaled(problem, bound)
    n_eq = len(problem.evaluate(problem.v0).equality)
    iteration = [0]

    def report(u, quality=""):
        iteration[0] += 1
        e = scaled.evaluate(u)
        say(f"  iteration {iteration[0]:3d}: cost {e.cost:.5f}  |P(x) - x| "
            f"{np.linalg.norm(e.equality[:2 * NQ - 1]):.2e}  speed {e.speed:.4f} m/s  "
            f"S {e.sensitivity:+.3e} rad/N  worst margin {e.inequality.min():+.4f}{quality}  "
            f"({time.perf_counter() - started:.0f} s, {problem.evaluations} evaluations)")
        return e

    freedom = problem.freedom
    say(f"optimizing {name} with {solver.upper()}: speed {requirements.speed} m/s, heading "
        f"weight {requirements.heading_weight}, heading bound {requirements.heading_bound} "
        f"rad/N, reference push {requirements.reference_push} N, reference pull "
        f"{requirements.reference_pull} N; {len(problem.v0)} unknowns "
        f"(blend {'free' if freedom.blend else 'fixed'}, poses "
        f"{'free' if freedom.poses else 'fixed'}), {n_eq} equalities")
    report(np.zeros(len(scaled.scale)))
    run = _ipopt(scaled, n_eq, max_iterations, report) if solver == "ipopt" else _slsqp(
        scaled, n_eq, max_iterations, tolerance, report)
    u, success, message, multipliers, bound_multipliers = run
    iterations = iteration[0] - 1
    feasibility, optimality = solve_quality(problem, u, scaled.v_of, scaled.scale,
                                            multipliers, scaled.lower, scaled.upper,
                                            bound_multipliers)
    converged = bool(success and feasibility <= FEASIBILITY_TOLERANCE
                     and optimality <= OPTIMALITY_TOLERANCE)
    say(f"  {'converged' if converged else 'NOT converged'}: feasibility {feasibility:.2e} "
        f"(tolerance {FEASIBILITY_TOLERANCE:.0e}), optimality {optimality:.2e} (tolerance "
        f"{OPTIMALITY_TOLERANCE:.0e}), {solver.upper()}: {message}")
    v = scaled.v_of(u)
    best = problem.evaluate(v)
    gait = problem.gait(v, name)
    gait.start["q"][0] = -best.yaw / 2      # the orbit symmetric about +x
    return gait, {
        "solver": solver, "success": success, "message": message,
        "converged": converged, "feasibility": feasibility, "optimality": optimality,
        "feasibility_tolerance": FEASIBILITY_TOLERANCE,
        "optimality_tolerance": OPTIMALITY_TOLERANCE,
        "iterations": int(iterations), "evaluations": problem.evaluations,
        "wall_time": time.perf_counter() - started, "cost": best.cost,
        "effort": best.effort, "heading_sensitivity": best.sensitivity, "speed": best.speed,
        "fixed_point_residual": float(np.linalg.norm(best.equality[:2 * NQ - 1])),
        "worst_margin": float(best.inequality.min()),
        "correction_blend": gait.correction_blend,
        "freedom": asdict(problem.freedom),
        "impact_ankle_roll": None if best.margins is None or "impact_ankle_roll_demand" not in
        best.margins else [float(d) for d in best.margins["impact_ankle_roll_demand"]],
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
