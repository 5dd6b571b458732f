"""
Bezier polynomials in s in [0, 1] and their first two derivatives.

``h(s) = sum_k alpha_k C(M, k) s^k (1 - s)^(M - k)``; coefficients are stored one row per
output, ``alpha`` of shape (n_outputs, M + 1).
"""
from __future__ import annotations

from math import comb

import numpy as np


def _bernstein(degree: int, s: float) -> np.ndarray:
    k = np.arange(degree + 1)
    binomial = np.array([comb(degree, i) for i in k], dtype=float)
    return binomial * s ** k * (1.0 - s) ** (degree - k)


def bezier(alpha: np.ndarray, s: float):
    """(h, dh/ds, d2h/ds2) at s, each shape (n_outputs,)."""
    degree = alpha.shape[1] - 1
    value = alpha @ _bernstein(degree, s)
    first = degree * (np.diff(alpha, axis=1) @ _bernstein(degree - 1, s))
    second = (degree * (degree - 1) * (np.diff(alpha, n=2, axis=1) @ _bernstein(degree - 2, s))
              if degree >= 2 else np.zeros(alpha.shape[0]))
    return value, first, second


class Cubic:
    """
    Degree-3 Bezier polynomials with their derivative coefficients computed once.

    The coefficients are computed once for evaluation every control tick.
    """

    def __init__(self, alpha: np.ndarray):
        if alpha.shape[1] != 4:
            raise ValueError(f"Cubic: expected 4 coefficients per output, got {alpha.shape[1]}")
        self.alpha = np.array(alpha, dtype=float)
        self._first = 3.0 * np.diff(self.alpha, axis=1)
        self._second = 6.0 * np.diff(self.alpha, n=2, axis=1)

    def __call__(self, s: float):
        """(h, dh/ds, d2h/ds2) at s."""
        r = 1.0 - s
        value = self.alpha @ np.array([r * r * r, 3.0 * s * r * r, 3.0 * s * s * r, s * s * s])
        first = self._first @ np.array([r * r, 2.0 * s * r, s * s])
        second = self._second @ np.array([r, s])
        return value, first, second
