"""
The correction term h_c(theta, beta) of (8).

``h_c = (a + b (theta - theta_s)) (1 - sigma)^4`` for ``0 <= sigma < 1`` and 0 after, with
``sigma = (theta - theta_s) / (theta_mid - theta_s)``: three times continuously
differentiable, zero from ``theta_mid`` (mid-step) on. ``theta_s`` is theta right after
the impact and ``beta = (theta_s, a, b)`` is chosen there so that the output and its rate
are zero: ``a`` is the error of the uncorrected output, ``b = a' + 4 a / (theta_mid -
theta_s)`` with ``a'`` its derivative with respect to theta.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Correction:
    """beta of (8). theta_start, theta_mid [rad]; a [rad or m]; b [rad/rad or m/rad]."""

    theta_start: float
    theta_mid: float
    a: np.ndarray
    b: np.ndarray

    @classmethod
    def cancelling(cls, theta_start: float, theta_mid: float, error, error_slope) -> Correction:
        """Return the correction that cancels ``error`` and its theta-derivative at theta_start."""
        span = theta_mid - theta_start
        if span == 0.0 or not np.isfinite(span):
            raise ValueError(f"correction: theta_mid - theta_start = {span} must be nonzero")
        error = np.asarray(error, dtype=float)
        return cls(theta_start, theta_mid, error.copy(),
                   np.asarray(error_slope, dtype=float) + 4.0 * error / span)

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
        line = self.a + self.b * w
        return line * g, self.b * g + line * dg, 2.0 * self.b * dg + line * ddg
