"""
Hybrid integrators: one control tick at a time with held inputs, and whole steps for analysis.

:class:`HybridPlant` is what the plant node calls every control tick: physical joint torques
and the hand force are held over ``[t_k, t_k + dt)`` (zero-order hold), the flow is
integrated, a foot strike inside the tick is located by root finding on the integrator's
own map (to ~1e-12 s), the impact map is applied, and the rest of the tick runs in the new
chart with the same held torques. :func:`simulate_step` integrates one whole step with a
continuous-time input (a controller as a function of the state) by an adaptive 8th-order
Runge-Kutta method, for Poincare maps and reference solutions.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math

from biped_description.joints import chart_inputs, NJ
from biped_description.kernels import chart_kernels
from biped_description.kinematics import all_finite, as_vector, theta_rate
from biped_description.model import Biped, check_side, NQ, other_side
from biped_sim.core import checks
from biped_sim.core.checks import CheckLimits, Failure
from biped_sim.core.flow import acceleration, actuation, held_state_derivative, state_derivative
from biped_sim.core.ground import ground_reaction
from biped_sim.core.guard import crossed, swing_foot_height
from biped_sim.core.impact import impact_map, ImpactResult
import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

#: Tolerances of the reference integrator (relative, absolute).
REFERENCE_RTOL = 1e-12
REFERENCE_ATOL = 1e-12
EVENT_TIME_TOL = 1e-13  # s


@dataclass(frozen=True)
class PlantState:
    """
    The plant's hybrid state.

    t [s]; stance: ``'left'`` or ``'right'``; q [rad] and dq [rad/s] in the stance chart,
    shape (12,); p_stance [m]: the stance foot in odom; step_start [s]: when this step
    began; steps: impacts so far.
    """

    t: float
    stance: str
    q: np.ndarray
    dq: np.ndarray
    p_stance: np.ndarray = field(default_factory=lambda: np.zeros(3))
    step_start: float = 0.0
    steps: int = 0

    def __post_init__(self):
        check_side(self.stance)
        object.__setattr__(self, "q", as_vector("q", self.q, NQ))
        object.__setattr__(self, "dq", as_vector("dq", self.dq, NQ))
        object.__setattr__(self, "p_stance", as_vector("p_stance", self.p_stance, 3))
        if not np.isfinite(self.t):
            raise ValueError(f"t: not finite ({self.t})")

    @property
    def x(self) -> np.ndarray:
        return np.concatenate([self.q, self.dq])

    @classmethod
    def of_plant(cls, t: float, stance: str, x: np.ndarray, p_stance: np.ndarray,
                 step_start: float, steps: int) -> PlantState:
        """
        Return a state the plant computed: (q, dq) = x (24,), stance already checked.

        The checks of the constructor cost more than the rest of a tick; this keeps the one that
        can fail on a computed state (finite values) and raises the constructor's error.
        """
        if not (all_finite(x) and math.isfinite(t)):
            return cls(t, stance, x[:NQ], x[NQ:], p_stance, step_start, steps)
        state = object.__new__(cls)
        state.__dict__.update(t=t, stance=stance, q=x[:NQ], dq=x[NQ:], p_stance=p_stance,
                              step_start=step_start, steps=steps)
        return state


def _is_vector(value, size: int) -> bool:
    """Whether ``value`` is already a float vector of ``size`` (finite or not)."""
    return type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (size,)


@dataclass(frozen=True)
class ImpactEvent:
    """A foot strike: the pre-impact state (old chart) and what the impact map did."""

    time: float
    stance_before: str
    q_minus: np.ndarray
    dq_minus: np.ndarray
    p_stance_before: np.ndarray
    result: ImpactResult


@dataclass(frozen=True)
class _TickEnd:
    ground_reaction: np.ndarray   # N
    swing_height: float           # m, above the stance foot
    hip_height: float             # m, base_link above the stance foot


@dataclass(frozen=True)
class TickResult:
    """
    The state at the end of the tick (or where it failed), impacts in it, and checks.

    ground_reaction [N]: on the stance foot at the end of the tick, odom axes.
    """

    state: PlantState
    impacts: list
    ground_reaction: np.ndarray
    failure: Failure | None


class HybridPlant:
    """
    The hybrid plant advanced one control tick at a time (zero-order-hold inputs).

    dt [s]: the control period; substeps: Runge-Kutta steps per tick; method ``'rk4'``
    (classical fourth order, fixed step; the default) or ``'reference'`` (adaptive
    DOP853 at 1e-12, for validation; slow). fast: run the RK4 tick on the compiled chart
    kernels (``biped_description.kernels``); False runs the numpy reference, the same
    operations in Python.
    """

    def __init__(self, biped: Biped, dt: float = 1e-3, substeps: int = 1,
                 method: str = "rk4", limits: CheckLimits | None = None, fast: bool = True):
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive number of seconds, got {dt}")
        if int(substeps) != substeps or substeps < 1:
            raise ValueError(f"substeps must be a positive integer, got {substeps}")
        if method not in ("rk4", "reference"):
            raise ValueError(f"method must be 'rk4' or 'reference', got {method!r}")
        self.biped = biped
        self.dt = float(dt)
        self.substeps = int(substeps)
        self.method = method
        self.limits = limits or CheckLimits.from_params(biped.params)
        self._data = {s: biped[s].model.createData() for s in ("left", "right")}
        self._data_ext = {s: biped[s].model_ext.createData() for s in ("left", "right")}
        self._kernel = chart_kernels(biped) if fast and method == "rk4" else None

    # -- the flow over a fraction of a tick ------------------------------------------------
    def flow(self, side: str, x: np.ndarray, u, force, duration: float) -> np.ndarray:
        """Return the state after ``duration`` [s] of swing, chart input u and force held."""
        return self._flow(side, x, u, actuation(u), force, duration)

    def _flow(self, side: str, x: np.ndarray, u, tau_u, force, duration: float) -> np.ndarray:
        """``flow`` with the actuation ``tau_u = B u`` [N m] (12,) computed once a tick."""
        if self._kernel is not None:
            return self._kernel[side].flow(x, tau_u, force, duration, self.substeps)
        chart, data = self.biped[side], self._data[side]
        if duration <= 0.0:
            return x.copy()
        if self.method == "reference":
            solution = solve_ivp(lambda _t, y: state_derivative(chart, data, y, u, force),
                                 (0.0, duration), x, method="DOP853",
                                 rtol=REFERENCE_RTOL, atol=REFERENCE_ATOL)
            if not solution.success:
                raise RuntimeError(f"reference integration failed: {solution.message}")
            return solution.y[:, -1]
        h = duration / self.substeps
        for _ in range(self.substeps):
            k1 = held_state_derivative(chart, data, x, tau_u, force)
            k2 = held_state_derivative(chart, data, x + 0.5 * h * k1, tau_u, force)
            k3 = held_state_derivative(chart, data, x + 0.5 * h * k2, tau_u, force)
            k4 = held_state_derivative(chart, data, x + h * k3, tau_u, force)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x

    def _height(self, side: str, x: np.ndarray) -> float:
        if self._kernel is not None:
            return self._kernel[side].swing_height(x[:NQ])
        return swing_foot_height(self.biped[side], self._data[side], x[:NQ])

    # -- one tick -----------------------------------------------------------------------------
    def advance(self, state: PlantState, joint_torques, hand_force) -> TickResult:
        """
        Advance ``state`` by one tick with joint torques and hand force held constant.

        The physical joint torques are (NJ,) [N m], the hand force (3,) [N, odom axes].
        """
        if not (self._kernel is not None and _is_vector(joint_torques, NJ)
                and _is_vector(hand_force, 3)):
            # The kernel checks that they are finite; this names what is wrong where not.
            joint_torques = as_vector("joint_torques", joint_torques, NJ)
            hand_force = as_vector("hand_force", hand_force, 3)
        limits = self.limits
        failure = checks.check_torques(joint_torques, limits, state.t)
        if failure is not None:
            return TickResult(state, [], np.full(3, np.nan), failure)

        side, x, p_stance = state.stance, state.x, state.p_stance
        steps, step_start = state.steps, state.step_start
        t_end = state.t + self.dt
        x_end, end = self._tick(side, x, joint_torques, hand_force, self.dt)
        impacts = []
        # Only a foot on or under the ground at the tick's end can have struck in it.
        if end.swing_height <= 0.0 and crossed(self._height(side, x), end.swing_height):
            u = chart_inputs(side, joint_torques)
            tau_u = actuation(u)
            tau = brentq(lambda s: self._height(side, self._flow(side, x, u, tau_u, hand_force,
                                                                 s)),
                         0.0, self.dt, xtol=EVENT_TIME_TOL, rtol=4 * np.finfo(float).eps)
            x_minus = self._flow(side, x, u, tau_u, hand_force, tau)
            t_impact = state.t + tau
            event, failure = self.strike(side, x_minus, p_stance, t_impact)
            impacts.append(event)
            if failure is not None:
                failed = PlantState(t_impact, side, x_minus[:NQ], x_minus[NQ:], p_stance,
                                    step_start, steps)
                return TickResult(failed, impacts, np.full(3, np.nan), failure)
            result = event.result
            side, p_stance = other_side(side), result.p_stance
            steps, step_start = steps + 1, t_impact
            x_end, end = self._tick(side, np.concatenate([result.q, result.dq]), joint_torques,
                                    hand_force, t_end - t_impact)
        new_state = PlantState.of_plant(t_end, side, x_end, p_stance, step_start, steps)
        failure = (checks.check_hip_height(p_stance[2] + end.hip_height, limits, t_end)
                   or checks.check_ground_reaction(end.ground_reaction, limits, t_end)
                   or checks.check_swing_foot(end.swing_height, t_end)
                   or checks.check_progress(theta_rate(new_state.dq), t_end - step_start,
                                            limits, t_end))
        return TickResult(new_state, impacts, end.ground_reaction, failure)

    def _tick(self, side: str, x, joint_torques, force, duration: float):
        """(x, end-of-tick terms) after ``duration`` [s] of the flow under held inputs."""
        if self._kernel is not None:
            try:
                out = self._kernel[side].tick(x, joint_torques, force, duration, self.substeps)
            except ValueError:
                as_vector("joint_torques", joint_torques, NJ)      # names what is wrong
                as_vector("hand_force", force, 3)
                raise
            return out[:2 * NQ], _TickEnd(out[2 * NQ:2 * NQ + 3], out[-2], out[-1])
        u = chart_inputs(side, joint_torques)
        tau_u = actuation(u)
        x_end = self._flow(side, x, u, tau_u, force, duration)
        return x_end, self._end_of_tick(side, x_end, u, tau_u, force)

    def _end_of_tick(self, side: str, x, u, tau_u, force) -> _TickEnd:
        """Ground reaction and the swing foot's and hip's heights at a state."""
        if self._kernel is not None:
            return _TickEnd(*self._kernel[side].end_of_tick(x, tau_u, force))
        chart, data = self.biped[side], self._data[side]
        q, dq = x[:NQ], x[NQ:]
        ddq = acceleration(chart, data, q, dq, u, force)
        grf = ground_reaction(chart, self._data_ext[side], q, dq, ddq, force)
        pin.framesForwardKinematics(chart.model, data, q)
        return _TickEnd(grf, data.oMf[chart.swing_sole].translation[2],
                        data.oMf[chart.frame["base_link"]].translation[2])

    def ground_reaction(self, state: PlantState, joint_torques, hand_force) -> np.ndarray:
        """Force [N] from the ground on the stance foot at ``state`` under these inputs."""
        u = chart_inputs(state.stance, as_vector("joint_torques", joint_torques, NJ))
        return self._end_of_tick(state.stance, state.x, u, actuation(u),
                                 as_vector("hand_force", hand_force, 3)).ground_reaction

    def strike(self, side: str, x_minus, p_stance, t: float):
        """Apply the impact map to a pre-impact state and check the impulse and lift-off."""
        chart, other = self.biped[side], self.biped[other_side(side)]
        q, dq = x_minus[:NQ], x_minus[NQ:]
        result = impact_map(chart, other, self._data[side], self._data_ext[side], q, dq,
                            p_stance)
        event = ImpactEvent(t, side, q.copy(), dq.copy(), p_stance.copy(), result)
        failure = (checks.check_impulse(result.impulse, self.limits, t)
                   or checks.check_liftoff(result.old_stance_velocity, t))
        return event, failure


# -- whole steps, for analysis ----------------------------------------------------------------
@dataclass(frozen=True)
class StepSolution:
    """
    One step integrated with a continuous-time input.

    t [s] and x (n, 24) along the step (solver points); impact: the strike ending it, or
    None if ``t_max`` came first; after: the post-impact state in the next chart.
    """

    t: np.ndarray
    x: np.ndarray
    impact: ImpactEvent | None
    after: PlantState | None


def simulate_step(biped: Biped, state: PlantState, input_fn, t_max: float,
                  rtol: float = REFERENCE_RTOL, atol: float = REFERENCE_ATOL,
                  max_step: float = np.inf) -> StepSolution:
    """
    Integrate one swing phase from ``state`` until the foot strike or ``state.t + t_max``.

    ``input_fn(t, q, dq) -> (u, force)``: chart input (10,) [N m] and hand force (3,) [N]
    in the chart of ``state.stance``. The strike is located by the solver's event finder
    on its dense output; the impact map is applied but not checked (see ``checks``).
    """
    side = state.stance
    chart, data = biped[side], biped[side].model.createData()
    u0, force0 = input_fn(state.t, state.q, state.dq)
    as_vector("input_fn: u", u0, 10)
    as_vector("input_fn: force", force0, 3)

    def rhs(t, x):
        u, force = input_fn(t, x[:NQ], x[NQ:])
        return state_derivative(chart, data, x, u, force)

    def strike(_t, x):
        return swing_foot_height(chart, data, x[:NQ])

    strike.terminal = True
    strike.direction = -1.0
    solution = solve_ivp(rhs, (state.t, state.t + t_max), state.x, method="DOP853",
                         rtol=rtol, atol=atol, events=strike, max_step=max_step)
    if solution.status == -1:
        raise RuntimeError(f"step integration failed: {solution.message}")
    if solution.status != 1:
        return StepSolution(solution.t, solution.y.T, None, None)
    t_impact = float(solution.t_events[0][0])
    x_minus = solution.y_events[0][0]
    q, dq = x_minus[:NQ], x_minus[NQ:]
    result = impact_map(chart, biped[other_side(side)], data, chart.model_ext.createData(),
                        q, dq, state.p_stance)
    event = ImpactEvent(t_impact, side, q.copy(), dq.copy(), state.p_stance.copy(), result)
    after = PlantState(t_impact, other_side(side), result.q, result.dq, result.p_stance,
                       t_impact, state.steps + 1)
    return StepSolution(solution.t, solution.y.T, event, after)
