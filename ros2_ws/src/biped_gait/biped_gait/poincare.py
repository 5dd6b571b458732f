"""The Poincare map of the closed loop on the impact surface, with yaw factored out (18).

States are post-impact states in the left-stance chart, ``x = (q, dq)`` (24). One step of
the continuous-time closed loop (the law evaluated at every instant, DOP853) from a
left-stance ``x`` ends in a right-stance post-impact state; mirrored into the left chart it
is the *step map*. Two steps without mirroring make the *stride map*. Under the mirror,
yaw changes sign, so the step map sends the yaw-neutral direction to -1; the stride map
keeps it at +1. ``x_tilde`` drops q1 (index 0).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from biped_controller.core.gait import Gait
from biped_controller.core.law import Gains, HZDController
from biped_description.kinematics import mirror
from biped_description.model import Biped
from biped_sim.core.integrator import PlantState, simulate_step

#: Tolerance of the step integration (relative and absolute).
STEP_TOLERANCE = 1e-10
#: Half-width [N] of the central difference giving the heading sensitivity (21). On the
#: optimized gaits S is of order 1e-6 rad/N, so a larger step measures the cubic term
#: (at +-2 N it reads 2.5 times the derivative).
HEADING_FORCE_STEP = 0.25


@dataclass(frozen=True)
class StepOutcome:
    """The next post-impact state (in the chart it lands in), the step's duration [s] and
    the new stance foot's displacement [m] in odom."""

    x: np.ndarray
    side: str
    duration: float
    displacement: np.ndarray


def step(biped: Biped, gait: Gait, side: str, x: np.ndarray, force=np.zeros(3),
         gains: Gains = Gains(), t_max: float = 3.0) -> StepOutcome:
    """One step of the continuous closed loop from post-impact state x in ``side``'s chart,
    with a constant hand force [N, odom]."""
    controller = HZDController(biped, gait, gains, condition_every=0)
    force = np.asarray(force, dtype=float)
    controller.start_step(side, x[:12], x[12:])

    def law(_t, q, dq):
        return controller(side, q, dq, force).u, force

    state = PlantState(0.0, side, x[:12], x[12:])
    solution = simulate_step(biped, state, law, t_max, rtol=STEP_TOLERANCE,
                             atol=STEP_TOLERANCE)
    if solution.impact is None:
        raise ValueError(f"no foot strike within {t_max} s")
    after = solution.after
    return StepOutcome(np.r_[after.q, after.dq], after.stance, solution.impact.time,
                       after.p_stance - state.p_stance)


def step_map(biped: Biped, gait: Gait, x: np.ndarray, force=np.zeros(3)) -> np.ndarray:
    """P of one step, left chart to left chart (the landing state mirrored)."""
    outcome = step(biped, gait, "left", x, force)
    return np.r_[mirror(outcome.x[:12]), mirror(outcome.x[12:])]


def stride_map(biped: Biped, gait: Gait, x: np.ndarray, force=np.zeros(3)) -> np.ndarray:
    """P of two steps, left to left, without mirroring."""
    first = step(biped, gait, "left", x, force)
    return step(biped, gait, first.side, first.x, force).x


def jacobian(map_, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central-difference Jacobian of ``map_`` at x."""
    columns = []
    for i in range(len(x)):
        e = np.zeros(len(x))
        e[i] = h
        columns.append((map_(x + e) - map_(x - e)) / (2 * h))
    return np.array(columns).T


def multipliers(matrix: np.ndarray) -> np.ndarray:
    """Eigenvalues sorted by decreasing modulus."""
    values = np.linalg.eigvals(matrix)
    return values[np.argsort(-np.abs(values))]


def fixed_point(biped: Biped, gait: Gait, x0: np.ndarray, iterations: int = 4,
                tolerance: float = 1e-10, progress=None, map_=step_map):
    """Newton on P_tilde(x_tilde) = x_tilde (the step map, yaw excluded).

    ``map_(biped, gait, x)`` is the step map: this module's full-model one, or another
    with its signature (``fhzd.step_map``). Returns ``(x, residual,
    jacobian_of_the_step_map)``; q1 is carried along unchanged."""
    x = np.array(x0, dtype=float)

    def p(y):
        return map_(biped, gait, y)
    residual = np.inf
    for iteration in range(iterations):
        image = p(x)
        error = (image - x)[1:]
        residual = float(np.linalg.norm(error))
        if progress:
            progress(f"  fixed point {iteration}: |P(x) - x| = {residual:.3e}")
        if residual < tolerance:
            break
        jac = jacobian(p, x)
        reduced = jac[1:, 1:] - np.eye(len(x) - 1)
        x[1:] -= np.linalg.lstsq(reduced, error, rcond=None)[0]
    else:
        residual = float(np.linalg.norm((p(x) - x)[1:]))   # at the point returned
    return x, residual, jacobian(p, x)


def symmetric_orbit(biped: Biped, gait: Gait, x: np.ndarray) -> np.ndarray:
    """x turned about the vertical so that its period-2 orbit is symmetric about +x: a step
    from it turns the heading from -f/2 to +f/2."""
    turned = np.array(x, dtype=float)
    turned[0] -= (step(biped, gait, "left", x).x[0] + x[0]) / 2
    return turned


def heading_sensitivity(biped: Biped, gait: Gait, x: np.ndarray,
                        delta: float = HEADING_FORCE_STEP) -> float:
    """|d P^(q1) / d F_ex| [rad/N] of (21): the yaw change over one step per newton of a
    constant forward hand force, by central differences of +-delta [N]."""
    ahead = step(biped, gait, "left", x, np.array([delta, 0.0, 0.0])).x[0]
    behind = step(biped, gait, "left", x, np.array([-delta, 0.0, 0.0])).x[0]
    return float(abs(ahead - behind) / (2 * delta))


def step_margins(biped: Biped, gait: Gait, x: np.ndarray, gains: Gains = Gains()) -> dict:
    """The smallest margin of every constraint along one step from x (continuous loop).

    torque [N m]: min over joints and time of limit - |torque|; friction [N]: min of
    mu F_z - |F_xy|; normal_force [N]: min F_z; impulse [N s]: mu F_z - |F_xy| of the
    strike's impulse; theta_rate [rad/s]: min of -dtheta/dt; clearance [m]: the swing foot's
    height at mid-step; condition: the largest condition number of L_g L_f h.
    """
    from biped_description.joints import joint_torque_limits
    from biped_description.kinematics import swing_foot_height, theta_rate
    from biped_sim.core.flow import acceleration
    from biped_sim.core.ground import ground_reaction

    side = "left"
    chart = biped[side]
    data, data_ext = chart.model.createData(), chart.model_ext.createData()
    controller = HZDController(biped, gait, gains, condition_every=1)
    controller.start_step(side, x[:12], x[12:])

    def law(_t, q, dq):
        return controller(side, q, dq, np.zeros(3)).u, np.zeros(3)

    solution = simulate_step(biped, PlantState(0.0, side, x[:12], x[12:]), law, 3.0,
                             rtol=STEP_TOLERANCE, atol=STEP_TOLERANCE, max_step=0.002)
    mu = biped.params.limits.friction_coefficient
    limits = joint_torque_limits(biped.params)
    torque, friction, normal, rate, condition, heights = [], [], [], [], [], []
    for t, state in zip(solution.t, solution.x):
        q, dq = state[:12], state[12:]
        command = controller(side, q, dq, np.zeros(3))
        ddq = acceleration(chart, data, q, dq, command.u, np.zeros(3))
        grf = ground_reaction(chart, data_ext, q, dq, ddq, np.zeros(3))
        torque.append(np.min(limits - np.abs(command.joint_torques)))
        friction.append(mu * grf[2] - np.hypot(grf[0], grf[1]))
        normal.append(grf[2])
        rate.append(-theta_rate(dq))
        condition.append(command.condition)
        heights.append((abs(command.s - 0.5), swing_foot_height(chart, data, q)))
    impulse = solution.impact.result.impulse
    return {"torque": float(min(torque)), "friction": float(min(friction)),
            "normal_force": float(min(normal)),
            "impulse": float(mu * impulse[2] - np.hypot(impulse[0], impulse[1])),
            "theta_rate": float(min(rate)), "clearance": float(min(heights)[1]),
            "condition": float(max(condition))}


def verify(biped: Biped, gait: Gait, progress=None, reduced: bool = True) -> dict:
    """Everything measured on a gait at its fixed point (``biped gait verify``).

    reduced: find the fixed point and the Jacobian with the FHZD step map (``fhzd``, the
    same map to about 1e-10, some 20 times faster), so the multipliers are the FHZD
    Jacobian's (equal to the full model's to 4e-7, ``tests/test_fhzd.py``); the point is
    then refined on the full model, and the residual, steps, margins and heading
    sensitivity are measured on it there. The returned fixed point lies on the orbit
    symmetric about +x, where S is defined.
    """
    from biped_gait import fhzd

    if gait.start is None or gait.start["stance"] != "left":
        raise ValueError("verify: the gait needs a left-stance start state near its cycle")
    x0 = np.r_[gait.start["q"], gait.start["dq"]]
    x, residual, jac = fixed_point(biped, gait, x0, progress=progress,
                                   map_=fhzd.step_map if reduced else step_map)
    if reduced:
        # Chord steps on the full model's map with the FHZD's Jacobian (equal to ~1e-5):
        # the two maps differ by their integration errors, ~1e-9.
        chord = jac[1:, 1:] - np.eye(len(x) - 1)
        for _ in range(3):
            error = (step_map(biped, gait, x) - x)[1:]
            residual = float(np.linalg.norm(error))
            if progress:
                progress(f"  full model: |P(x) - x| = {residual:.3e}")
            if residual < 1e-11:
                break
            x[1:] -= np.linalg.solve(chord, error)
        else:
            residual = float(np.linalg.norm((step_map(biped, gait, x) - x)[1:]))
    x = symmetric_orbit(biped, gait, x)     # the map is yaw-equivariant; F_ex is not
    values, vectors = np.linalg.eig(jac)
    yaw = int(np.argmax(np.abs(vectors[0])))          # the direction that is pure heading
    others = np.delete(values, yaw)
    others = others[np.argsort(-np.abs(others))]
    outcome = step(biped, gait, "left", x)
    second = step(biped, gait, outcome.side, outcome.x)
    # Length and width relative to the line of travel (the stride's direction), in odom.
    stride = (outcome.displacement + second.displacement)[:2]
    along = stride / np.linalg.norm(stride)
    across = np.array([-along[1], along[0]])
    if progress:
        progress("  margins and heading sensitivity")
    return {
        "gait": gait.name,
        "residual": residual,
        "yaw_neutral_multiplier": complex(values[yaw]).real,
        "largest_multiplier": float(np.abs(others[0])),
        "step_multipliers": [[float(v.real), float(v.imag)] for v in others],
        "stride_multipliers_abs": [float(abs(v) ** 2) for v in others],
        "step_period": outcome.duration,
        "step_length": float(outcome.displacement[:2] @ along),
        "step_width": float(abs(outcome.displacement[:2] @ across)),
        "speed": float(np.linalg.norm(stride) / (outcome.duration + second.duration)),
        "heading_sensitivity": heading_sensitivity(biped, gait, x),
        "heading_force_step": HEADING_FORCE_STEP,
        "margins": step_margins(biped, gait, x),
        "fixed_point": {"q": x[:12].tolist(), "dq": x[12:].tolist()},
    }
