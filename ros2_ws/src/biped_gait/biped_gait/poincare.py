"""
The Poincare map of the closed loop on the impact surface, with yaw factored out (18).

Everything here works on a :class:`~biped_gait.step_map.StepMap` (the full model or the
FHZD): the fixed point of its step map by Newton, Jacobians and multipliers, the heading
sensitivity (21), and :func:`verify`, all that ``biped gait verify`` measures. States are
post-impact states in the left-stance chart, ``x = (q, dq)`` (24); ``x_tilde`` drops q1
(index 0), the heading the unforced map is equivariant to.
"""
from __future__ import annotations

from dataclasses import dataclass

from biped_controller.core.gait import Gait
from biped_description.model import Biped, NQ
from biped_gait.fhzd import Reduced
from biped_gait.margins import Margins, step_margins
from biped_gait.step_map import FullModel, StepMap
from biped_record.step_measures import step_length_and_width
import numpy as np

#: Half-width [N] of the central difference giving the heading sensitivity (21). On the
#: optimized gaits S is of order 1e-6 rad/N, so a larger step measures the cubic term
#: (at +-2 N it reads 2.5 times the derivative).
HEADING_FORCE_STEP = 0.25


def jacobian(step_map: StepMap, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central-difference Jacobian of the step map P at x."""
    columns = []
    for i in range(len(x)):
        e = np.zeros(len(x))
        e[i] = h
        columns.append((step_map(x + e) - step_map(x - e)) / (2 * h))
    return np.array(columns).T


def multipliers(matrix: np.ndarray) -> np.ndarray:
    """Eigenvalues sorted by decreasing modulus."""
    values = np.linalg.eigvals(matrix)
    return values[np.argsort(-np.abs(values))]


def fixed_point(step_map: StepMap, x0: np.ndarray, iterations: int = 4,
                tolerance: float = 1e-10, progress=None):
    """
    Newton on P_tilde(x_tilde) = x_tilde (the step map, yaw excluded).

    Returns ``(x, residual, jacobian_of_the_step_map)``; q1 is carried along unchanged.
    """
    x = np.array(x0, dtype=float)
    residual = np.inf
    for iteration in range(iterations):
        image = step_map(x)
        error = (image - x)[1:]
        residual = float(np.linalg.norm(error))
        if progress:
            progress(f"  fixed point {iteration}: |P(x) - x| = {residual:.3e}")
        if residual < tolerance:
            break
        jac = jacobian(step_map, x)
        reduced = jac[1:, 1:] - np.eye(len(x) - 1)
        x[1:] -= np.linalg.lstsq(reduced, error, rcond=None)[0]
    else:
        residual = float(np.linalg.norm((step_map(x) - x)[1:]))   # at the point returned
    return x, residual, jacobian(step_map, x)


def symmetric_orbit(step_map: StepMap, x: np.ndarray) -> np.ndarray:
    """
    Turn x about the vertical so that its period-2 orbit is symmetric about +x.

    A step from the turned state turns the heading from -f/2 to +f/2.
    """
    turned = np.array(x, dtype=float)
    turned[0] -= (step_map.step("left", x).x[0] + x[0]) / 2
    return turned


def heading_sensitivity(step_map: StepMap, x: np.ndarray,
                        delta: float = HEADING_FORCE_STEP) -> float:
    """
    Measure |d P^(q1) / d F_ex| [rad/N] of (21) by central differences of +-delta [N].

    It is the yaw change over one step per newton of a constant forward hand force.
    """
    ahead = step_map.step("left", x, np.array([delta, 0.0, 0.0])).x[0]
    behind = step_map.step("left", x, np.array([-delta, 0.0, 0.0])).x[0]
    return float(abs(ahead - behind) / (2 * delta))


@dataclass(frozen=True)
class GaitReport:
    """
    What :func:`verify` measures on a gait at its fixed point.

    All of it is measured on the full model but the multipliers.
    gait: its name; residual [rad, rad/s]: |P(x*) - x*| with yaw excluded;
    yaw_neutral_multiplier [-]: the step map's along a pure heading change (-1);
    step_multipliers (23,): the others, complex, by decreasing modulus; step_period [s];
    step_length, step_width [m]: of the first step, along and across the line of travel
    (``footsteps.step_length_and_width``); speed [m/s];
    heading_sensitivity [rad/N]: |dP^q1/dF_ex| by central differences of
    +-heading_force_step [N]; margins: of one step from x*; fixed_point: x* (24,), on the
    orbit symmetric about +x. :meth:`as_dict` is the JSON of ``biped gait verify --json``
    and the gait files' ``measured`` block.
    """

    gait: str
    residual: float
    yaw_neutral_multiplier: float
    step_multipliers: np.ndarray
    step_period: float
    step_length: float
    step_width: float
    speed: float
    heading_sensitivity: float
    heading_force_step: float
    margins: Margins
    fixed_point: np.ndarray

    @property
    def largest_multiplier(self) -> float:
        """Return the largest |multiplier| [-] per step but the yaw-neutral one."""
        return float(np.abs(self.step_multipliers[0]))

    def as_dict(self) -> dict:
        others, x = self.step_multipliers, self.fixed_point
        return {
            "gait": self.gait,
            "residual": self.residual,
            "yaw_neutral_multiplier": self.yaw_neutral_multiplier,
            "largest_multiplier": self.largest_multiplier,
            "step_multipliers": [[float(v.real), float(v.imag)] for v in others],
            "stride_multipliers_abs": [float(abs(v) ** 2) for v in others],
            "step_period": self.step_period,
            "step_length": self.step_length,
            "step_width": self.step_width,
            "speed": self.speed,
            "heading_sensitivity": self.heading_sensitivity,
            "heading_force_step": self.heading_force_step,
            "margins": self.margins.as_dict(),
            "fixed_point": {"q": x[:NQ].tolist(), "dq": x[NQ:].tolist()},
        }


def verify(biped: Biped, gait: Gait, progress=None, reduced: bool = True) -> GaitReport:
    """
    Everything measured on a gait at its fixed point (``biped gait verify``).

    reduced: find the fixed point and the Jacobian with the FHZD step map (``fhzd``, the
    same map to about 1e-10, much faster: docs/performance.md), so the multipliers are the FHZD
    Jacobian's (equal to the full model's to 4e-7, ``biped_gait/test/test_fhzd.py``); the point is
    then refined on the full model, and the residual, steps, margins and heading
    sensitivity are measured on it there. The returned fixed point lies on the orbit
    symmetric about +x, where S is defined.
    """
    if gait.start is None or gait.start["stance"] != "left":
        raise ValueError("verify: the gait needs a left-stance start state near its cycle")
    full = FullModel(biped, gait)
    x0 = np.r_[gait.start["q"], gait.start["dq"]]
    x, residual, jac = fixed_point(Reduced(biped, gait) if reduced else full, x0,
                                   progress=progress)
    if reduced:
        # Chord steps on the full model's map with the FHZD's Jacobian (equal to ~1e-5):
        # the two maps differ by their integration errors, ~1e-9.
        chord = jac[1:, 1:] - np.eye(len(x) - 1)
        for _ in range(3):
            error = (full(x) - x)[1:]
            residual = float(np.linalg.norm(error))
            if progress:
                progress(f"  full model: |P(x) - x| = {residual:.3e}")
            if residual < 1e-11:
                break
            x[1:] -= np.linalg.solve(chord, error)
        else:
            residual = float(np.linalg.norm((full(x) - x)[1:]))
    x = symmetric_orbit(full, x)     # the map is yaw-equivariant; F_ex is not
    values, vectors = np.linalg.eig(jac)
    yaw = int(np.argmax(np.abs(vectors[0])))          # the direction that is pure heading
    others = np.delete(values, yaw)
    others = others[np.argsort(-np.abs(others))]
    outcome = full.step("left", x)
    second = full.step(outcome.side, outcome.x)
    # The first step's footprints: the start's stance foot, where the step lands, and where
    # the start's stance foot lands next.
    landing = outcome.displacement
    following = outcome.displacement + second.displacement
    step_length, step_width = step_length_and_width(np.zeros(3), landing, following)
    if progress:
        progress("  margins and heading sensitivity")
    return GaitReport(
        gait=gait.name, residual=residual,
        yaw_neutral_multiplier=complex(values[yaw]).real, step_multipliers=others,
        step_period=outcome.duration, step_length=step_length, step_width=step_width,
        speed=float(np.linalg.norm(following[:2]) / (outcome.duration + second.duration)),
        heading_sensitivity=heading_sensitivity(full, x),
        heading_force_step=HEADING_FORCE_STEP, margins=step_margins(biped, gait, x),
        fixed_point=x)
