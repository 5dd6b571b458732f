"""
The correction term h_c(theta, beta) of (8).

``h_c = (a + b w + c w^2) (1 - sigma)^4`` for ``0 <= sigma < 1`` and 0 after, with
``w = theta - theta_s`` and ``sigma = w / (theta_mid - theta_s)``: three times continuously
differentiable, zero from ``theta_mid`` (mid-step) on. ``theta_s`` is theta right after the
impact and ``beta = (theta_s, a, b, c)`` is chosen there so that the output and its rate
are zero: ``a`` is the error of the uncorrected output, ``b = a' + 4 a / (theta_mid -
theta_s)`` with ``a'`` its derivative with respect to theta.

``c`` sets the curvature h_c'' at the impact, which the law turns into joint accelerations
right after it (the stance ankle roll's spike). The paper's form has ``c = 0``: the
curvature is whatever a and b give, ``12 a / D^2 - 8 b / D`` with ``D = theta_mid -
theta_s``, so it grows with the post-impact error. Given a curvature instead (a gait's
``correction_form: cycle``: the one its own cycle has at its impact), ``c`` makes h_c'' at
the impact that curvature, so an error beyond the cycle's is cancelled later in the step,
not by an acceleration at the impact.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Correction:
    """
    beta of (8).

    theta_start, theta_mid [rad]; a [rad]; b [rad/rad]; c [rad/rad^2] (zero: the paper's
    form).
    """

    theta_start: float
    theta_mid: float
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray = field(default=None)

    def __post_init__(self):
        if self.c is None:
            object.__setattr__(self, "c", np.zeros_like(self.a))

    @classmethod
    def cancelling(cls, theta_start: float, theta_mid: float, error, error_slope,
                   curvature=None) -> Correction:
        """
        Return the correction that cancels ``error`` and its theta-derivative at theta_start.

        curvature: h_c'' [rad/rad^2] wanted at theta_start (None: the paper's form).
        """
        span = theta_mid - theta_start
        if span == 0.0 or not np.isfinite(span):
            raise ValueError(f"correction: theta_mid - theta_start = {span} must be nonzero")
        a = np.array(error, dtype=float)
        b = np.asarray(error_slope, dtype=float) + 4.0 * a / span
        if curvature is None:
            return cls(theta_start, theta_mid, a, b)
        # h_c''(theta_start) = 2 c - 8 b / span + 12 a / span^2.
        c = 0.5 * (np.asarray(curvature, dtype=float) + 8.0 * b / span - 12.0 * a / span ** 2)
        return cls(theta_start, theta_mid, a, b, c)

    def __call__(self, theta: float):
        """(h_c, dh_c/dtheta, d2h_c/dtheta2) at theta."""
        span = self.theta_mid - self.theta_start
        w = theta - self.theta_start
        sigma = w / span
        if sigma >= 1.0:
            zero = np.zeros_like(self.a)
            return zero, zero, zero
        g = (1.0 - sigma) ** 4
        dg = -4.0 * (1.0 - sigma) ** 3 / span
        ddg = 12.0 * (1.0 - sigma) ** 2 / span ** 2
        if not self.c.any():          # the paper's form, evaluated as it always was
            line = self.a + self.b * w
            return line * g, self.b * g + line * dg, 2.0 * self.b * dg + line * ddg
        line = self.a + (self.b + self.c * w) * w
        slope = self.b + 2.0 * self.c * w
        return (line * g, slope * g + line * dg,
                2.0 * self.c * g + 2.0 * slope * dg + line * ddg)


def impact_curvature(error, error_slope, span: float) -> np.ndarray:
    """
    Return h_c'' [rad/rad^2] at the impact of the paper's form cancelling (error, slope).

    span: theta_mid - theta_s [rad].
    """
    a = np.asarray(error, dtype=float)
    b = np.asarray(error_slope, dtype=float) + 4.0 * a / span
    return 12.0 * a / span ** 2 - 8.0 * b / span
