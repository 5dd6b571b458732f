"""
The constraints along one step of the closed loop.

What they read at instants of the step, their margins (``biped_sim.core.constraints``, one
definition each) and the worst of each margin over the step.

``verify`` samples the full model (:func:`full_model_samples`, at the solver's points); the
optimizer samples the FHZD at fixed fractions of the step. Both read the samples through
:class:`StepSamples`, so a margin is computed the same way in both, and the same way the
plant's checks compute it every tick.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import NamedTuple

from biped_controller.core.gait import Gait
from biped_controller.core.law import Command, Gains, HZDController
from biped_description.joints import joint_torque_limits
from biped_description.kinematics import swing_foot_height, theta_rate
from biped_description.model import Biped, Chart, NQ
from biped_gait.step_map import STEP_TOLERANCE
from biped_sim.core import constraints
from biped_sim.core.flow import acceleration
from biped_sim.core.ground import ground_reaction
from biped_sim.core.integrator import PlantState, simulate_step
import numpy as np

_NO_FORCE = np.zeros(3)


class Instant(NamedTuple):
    """
    What the constraints read at one instant of an unforced step.

    joint_torques [N m] (``PHYSICAL_JOINTS`` order); ground_reaction [N] on the stance
    foot, odom axes; dtheta [rad/s]: theta's rate; phase s [-]; swing_height [m];
    condition [-] of L_g L_f h.
    """

    joint_torques: np.ndarray
    ground_reaction: np.ndarray
    dtheta: float
    phase: float
    swing_height: float
    condition: float


def instant(chart: Chart, data, data_ext, command: Command, q, dq, ddq,
            dtheta: float) -> Instant:
    """
    Read the :class:`Instant` at chart state (q, dq) [rad, rad/s].

    ddq [rad/s^2] is the state's acceleration under the law's ``command``, no hand force;
    ``dtheta`` [rad/s] is theta's rate as the caller's model carries it (the FHZD has it as
    a state).
    """
    grf = ground_reaction(chart, data_ext, q, dq, ddq, _NO_FORCE)
    return Instant(command.joint_torques, grf, dtheta, command.s,
                   swing_foot_height(chart, data, q), command.condition)


@dataclass(frozen=True)
class StepSamples:
    """
    The constraints' inputs at n instants of one step, and its strike.

    t [s] (n,); x (n, 24): the chart states sampled; joint_torques [N m] (n, NJ);
    ground_reaction [N] (n, 3); dtheta [rad/s], phase [-], swing_height [m] and
    condition [-] (n,); strike_impulse [N s] (3,): the ground's on the new stance foot at
    the strike. The methods, named after the constraints, give their margins: per instant,
    or once for the step.
    """

    t: np.ndarray
    x: np.ndarray
    joint_torques: np.ndarray
    ground_reaction: np.ndarray
    dtheta: np.ndarray
    phase: np.ndarray
    swing_height: np.ndarray
    condition: np.ndarray
    strike_impulse: np.ndarray

    @classmethod
    def of(cls, t, x, instants: list, strike_impulse) -> StepSamples:
        """From the sample times [s], states and :class:`Instant` s, and the impulse [N s]."""
        by_field = zip(Instant._fields, zip(*instants))
        columns = {name: np.array(column) for name, column in by_field}
        return cls(t=np.asarray(t), x=np.asarray(x), strike_impulse=np.asarray(strike_impulse),
                   **columns)

    def torque(self, limits) -> np.ndarray:
        """(n, NJ) [N m] against the joints' torque limits [N m]."""
        return np.array([constraints.torque(tau, limits) for tau in self.joint_torques])

    def friction(self, mu: float) -> np.ndarray:
        """(n,) [N] for friction coefficient mu [-]."""
        return np.array([constraints.friction(f, mu) for f in self.ground_reaction])

    def normal_force(self) -> np.ndarray:
        """(n,) [N]."""
        return np.array([constraints.normal_force(f) for f in self.ground_reaction])

    def theta_rate(self) -> np.ndarray:
        """(n,) [rad/s]."""
        return np.array([constraints.theta_rate(rate) for rate in self.dtheta])

    def clearance(self) -> float:
        """[m] at mid-step."""
        return constraints.clearance(self.phase, self.swing_height)

    def impulse(self, mu: float) -> float:
        """[N s] of the strike, for friction coefficient mu [-]."""
        return constraints.impulse(self.strike_impulse, mu)


@dataclass(frozen=True)
class Margins:
    """
    The smallest margin of every constraint along one step (``constraints``).

    torque [N m]: over joints and time; friction [N]; normal_force [N]; impulse [N s];
    theta_rate [rad/s]; clearance [m] at mid-step; condition: not a margin but the largest
    condition number [-] of L_g L_f h, which has no bound of its own.
    """

    torque: float
    friction: float
    normal_force: float
    impulse: float
    theta_rate: float
    clearance: float
    condition: float

    @classmethod
    def of(cls, samples: StepSamples, limits, mu: float) -> Margins:
        """Take the worst of ``samples``, for torque limits [N m] and friction coefficient mu."""
        return cls(torque=float(np.min(samples.torque(limits))),
                   friction=float(np.min(samples.friction(mu))),
                   normal_force=float(np.min(samples.normal_force())),
                   impulse=float(samples.impulse(mu)),
                   theta_rate=float(np.min(samples.theta_rate())),
                   clearance=samples.clearance(),
                   condition=float(np.max(samples.condition)))

    def as_dict(self) -> dict:
        return asdict(self)


def full_model_samples(biped: Biped, gait: Gait, x: np.ndarray,
                       gains: Gains = Gains()) -> StepSamples:
    """
    Sample one unforced step of the full closed loop at the solver's points.

    From left-stance post-impact state x (24,); the points are at most 2 ms apart.
    """
    side = "left"
    chart = biped[side]
    data, data_ext = chart.model.createData(), chart.model_ext.createData()
    controller = HZDController(biped, gait, gains, condition_every=1)
    controller.start_step(side, x[:NQ], x[NQ:])

    def law(_t, q, dq):
        return controller(side, q, dq, _NO_FORCE).u, _NO_FORCE

    solution = simulate_step(biped, PlantState(0.0, side, x[:NQ], x[NQ:]), law, 3.0,
                             rtol=STEP_TOLERANCE, atol=STEP_TOLERANCE, max_step=0.002)
    instants = []
    for state in solution.x:
        q, dq = state[:NQ], state[NQ:]
        command = controller(side, q, dq, _NO_FORCE)
        ddq = acceleration(chart, data, q, dq, command.u, _NO_FORCE)
        instants.append(instant(chart, data, data_ext, command, q, dq, ddq, theta_rate(dq)))
    return StepSamples.of(solution.t, solution.x, instants, solution.impact.result.impulse)


def step_margins(biped: Biped, gait: Gait, x: np.ndarray, gains: Gains = Gains()) -> Margins:
    """
    Measure the worst margin of every constraint along one step of the full model.

    The step is unforced, from x; the limits are the robot's own.
    """
    return Margins.of(full_model_samples(biped, gait, x, gains),
                      joint_torque_limits(biped.params),
                      biped.params.limits.friction_coefficient)
