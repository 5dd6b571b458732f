"""
What a gait is asked for: the optimizer's targets and reserves, and when a gait counts.

The optimizer aims for the :class:`Requirements` with their reserves on every constraint
(offsets on the margins of ``biped_sim.core.constraints``). A gait it returns is *usable*
(:meth:`Requirements.unmet` is empty) when ``verify`` finds it a stable cycle at the asked
speed within the robot's own limits: SLSQP may stop at its iteration limit short of the
reserves, and the reserves are a design choice, not a limit of the robot.
"""
from __future__ import annotations

from dataclasses import dataclass

from biped_gait.poincare import GaitReport, HEADING_FORCE_STEP
import numpy as np

#: Largest fixed-point residual |P(x*) - x*| of a usable gait [rad, rad/s].
MAX_RESIDUAL = 1e-8
#: Largest relative difference [-] between a usable gait's speed and the asked one.
SPEED_TOLERANCE = 0.02
#: The margins that must be positive, with their units (``Margins``; condition has a bound).
_MARGIN_UNITS = {"torque": "N m", "friction": "N", "normal_force": "N", "impulse": "N s",
                 "theta_rate": "rad/s", "clearance": "m"}


@dataclass(frozen=True)
class Requirements:
    """
    What the optimized gait must satisfy.

    speed [m/s] along the line of travel; heading_weight [-] of (S / 1e-4 rad/N)^2 in the
    cost (0 switches (21) off); torque_margin [N m] below every joint's limit;
    friction_margin [-]: tangential force at most (1 - margin) mu times the normal force,
    through the step and in the impact impulse; min_normal_force [N]; min_clearance [m] of
    the swing foot at mid-step; min_theta_rate [rad/s] of -dtheta/dt; max_condition [-] of
    L_g L_f h; force_step [N] of the central difference giving S (small: S is small and
    the response's cubic term is not); samples per step; reference_push [N]: a constant
    lateral hand force over one step from the cycle, either way, under which the stance
    ankle roll's demand right after the next impact (where the correction term's spike
    falls) must stay ``torque_margin`` below its limit (0: no such constraint);
    step_length [m]: asked for along the line of travel (None: free, if the poses are);
    heading_bound [rad/N]: |S| at most this, as a constraint (None: none; with it the
    heading term can leave the cost, heading_weight 0, which keeps the cost's curvature
    that of the effort); reference_pull [N]: a constant hand force backward along the line
    of travel from the cycle on, under which three steps are walked without -dtheta/dt
    falling below 0.05 rad/s (0: no such constraint; ``optimize.PULL_STEPS``).
    """

    speed: float
    heading_weight: float = 1.0
    torque_margin: float = 5.0
    friction_margin: float = 0.2
    min_normal_force: float = 50.0
    min_clearance: float = 0.02
    min_theta_rate: float = 0.2
    max_condition: float = 2000.0
    force_step: float = HEADING_FORCE_STEP
    samples: int = 41
    reference_push: float = 0.0
    step_length: float | None = None
    heading_bound: float | None = None
    reference_pull: float = 0.0

    def __post_init__(self):
        if not (np.isfinite(self.speed) and 0.05 <= self.speed <= 3.0):
            raise ValueError(f"speed must lie in [0.05, 3] m/s, got {self.speed}")
        for name in ("heading_weight", "torque_margin", "min_normal_force", "min_clearance",
                     "min_theta_rate"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a number >= 0, got {value}")
        if not 0.0 <= self.friction_margin < 1.0:
            raise ValueError(f"friction_margin must lie in [0, 1), got {self.friction_margin}")
        if not self.max_condition > 1.0:
            raise ValueError(f"max_condition must exceed 1, got {self.max_condition}")
        if not (np.isfinite(self.force_step) and self.force_step > 0):
            raise ValueError(f"force_step must be a positive force [N], got {self.force_step}")
        if not (np.isfinite(self.reference_push) and 0.0 <= self.reference_push <= 50.0):
            raise ValueError(f"reference_push must lie in [0, 50] N, got {self.reference_push}")
        if self.step_length is not None and not (np.isfinite(self.step_length)
                                                 and 0.05 <= self.step_length <= 0.6):
            raise ValueError(f"step_length must lie in [0.05, 0.6] m, got {self.step_length}")
        if self.heading_bound is not None and not (np.isfinite(self.heading_bound)
                                                   and 0.0 < self.heading_bound <= 1e-2):
            raise ValueError(f"heading_bound must lie in (0, 1e-2] rad/N, got "
                             f"{self.heading_bound}")
        if not (np.isfinite(self.reference_pull) and 0.0 <= self.reference_pull <= 50.0):
            raise ValueError(f"reference_pull must lie in [0, 50] N, got {self.reference_pull}")
        if self.samples < 5:
            raise ValueError(f"samples must be at least 5 per step, got {self.samples}")

    def unmet(self, report: GaitReport) -> list[str]:
        """
        List what keeps the verified gait of ``report`` from being usable.

        One item per failed condition, naming it and by how much; empty if it is usable.
        """
        unmet = []
        if not report.residual < MAX_RESIDUAL:
            unmet.append(f"fixed-point residual {report.residual:.2e} is not below "
                         f"{MAX_RESIDUAL:.0e}")
        if not report.largest_multiplier < 1.0:
            unmet.append(f"largest multiplier {report.largest_multiplier:.4f} is not inside "
                         "the unit circle: the cycle is unstable")
        off = report.speed / self.speed - 1.0
        if not abs(off) < SPEED_TOLERANCE:
            unmet.append(f"speed {report.speed:.4f} m/s is {off:+.1%} from the asked "
                         f"{self.speed} m/s (at most {SPEED_TOLERANCE:.0%})")
        margins = report.margins
        for name, unit in _MARGIN_UNITS.items():
            value = getattr(margins, name)
            if not value > 0:
                unmet.append(f"{name} margin {value:.4g} {unit} is not positive")
        if not margins.condition < self.max_condition:
            unmet.append(f"condition number {margins.condition:.1f} is not below "
                         f"{self.max_condition:g}")
        return unmet
