"""
The leader's intended trajectory p_L(t): a smooth path and a speed profile along it.

The path is a C2 cubic spline through the waypoints (parametrized by chord length) and the
speed a monotone C1 interpolation of the profile (which starts at t = 0 and holds its last
speed after its last time), so p_L has continuous velocity and acceleration. The path is
traversed by arc length; past its end it continues straight along the last tangent.
"""
from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass
import math

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator, PPoly

SAMPLES_PER_SEGMENT = 400


class TrajectoryError(ValueError):
    """Waypoints or a speed profile that cannot make a trajectory; the message says why."""


@dataclass(frozen=True)
class Sample:
    """p [m], v [m/s], a [m/s^2] in odom, and the path's heading [rad] at a time."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    heading: float


class Piecewise:
    """
    A SciPy piecewise polynomial evaluated in Python floats, one scalar output.

    The polynomial of the interval holding x (the first and last extrapolate, as SciPy's do) by
    Horner's rule, without the per-call cost of SciPy's array machinery, which was most of a
    leader's tick. It agrees with SciPy's evaluation to rounding.
    """

    def __init__(self, polynomial: PPoly, column: int = 0):
        coefficients = np.asarray(polynomial.c, dtype=float)
        rows = coefficients.reshape(coefficients.shape[0], coefficients.shape[1], -1)
        self.breaks = np.asarray(polynomial.x, dtype=float).tolist()
        self.last = rows.shape[1] - 1
        # Per derivative order 0, 1, 2: each interval's coefficients, highest power first.
        degree = rows.shape[0] - 1
        powers = np.arange(degree, -1, -1)                  # of the rows, highest first
        self.derivatives = []
        for nu in range(3):
            keep = powers >= nu
            factors = np.array([math.perm(int(k), nu) for k in powers[keep]], dtype=float)
            table = rows[keep, :, column].T * factors        # (intervals, terms)
            self.derivatives.append(table.tolist() if keep.any()
                                    else [[0.0]] * rows.shape[1])

    def __call__(self, x: float, nu: int = 0) -> float:
        """Return the nu-th derivative (0, 1 or 2) at x."""
        i = bisect_right(self.breaks, x) - 1
        i = 0 if i < 0 else (self.last if i > self.last else i)
        s = x - self.breaks[i]
        coefficients = self.derivatives[nu][i]
        result = coefficients[0]
        for c in coefficients[1:]:
            result = result * s + c
        return result


class IntendedTrajectory:
    """
    p_L(t) in odom from waypoints, a speed profile and a constant height.

    The waypoints are [[x, y], ...] [m], the speed profile [[t, v], ...] [s, m/s], the height [m].
    """

    def __init__(self, waypoints, speed_profile, height: float):
        points = np.asarray(waypoints, dtype=float)
        if points.ndim != 2 or points.shape[1] != 2 or len(points) < 2:
            raise TrajectoryError("waypoints: expected at least two [x, y] points")
        if not np.all(np.isfinite(points)):
            raise TrajectoryError("waypoints: not finite")
        chords = np.linalg.norm(np.diff(points, axis=0), axis=1)
        if np.any(chords <= 1e-9):
            raise TrajectoryError("waypoints: two consecutive points coincide")
        profile = np.asarray(speed_profile, dtype=float)
        if profile.ndim != 2 or profile.shape[1] != 2 or len(profile) < 1:
            raise TrajectoryError("speed profile: expected [[t, v], ...]")
        if not np.all(np.isfinite(profile)):
            raise TrajectoryError("speed profile: not finite")
        if len(profile) > 1 and np.any(np.diff(profile[:, 0]) <= 0):
            raise TrajectoryError("speed profile: times must increase strictly")
        if np.any(profile[:, 1] < 0):
            raise TrajectoryError("speed profile: speeds must not be negative")
        if not np.isfinite(height):
            raise TrajectoryError("height: not finite")
        self.height = float(height)
        knots = np.r_[0.0, np.cumsum(chords)]
        self._path = CubicSpline(knots, points, bc_type="natural")
        # Arc length along the spline parameter, inverted by a spline of its own.
        u = np.linspace(0.0, knots[-1], SAMPLES_PER_SEGMENT * (len(points) - 1) + 1)
        speed = np.linalg.norm(self._path(u, 1), axis=1)
        arc = np.r_[0.0, np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(u))]
        self.length = float(arc[-1])
        self._parameter = CubicSpline(arc, u)
        self._end_parameter = float(knots[-1])
        if profile[0, 0] != 0.0:
            raise TrajectoryError("speed profile: the first time must be 0")
        # Flat segments before and after make the speed's rate vanish at both ends, so the
        # acceleration stays continuous when the profile gives way to constant speed.
        profile = np.vstack([[-1.0, profile[0, 1]], profile, [profile[-1, 0] + 1.0,
                                                              profile[-1, 1]]])
        self._t_end, self._v_end = profile[-1, 0], profile[-1, 1]
        self._speed = PchipInterpolator(profile[:, 0], profile[:, 1])
        self._distance = self._speed.antiderivative()
        self._distance_zero = float(self._distance(0.0))
        self._distance_end = float(self._distance(self._t_end)) - self._distance_zero
        self._fast = (Piecewise(self._speed), Piecewise(self._distance),
                      Piecewise(self._parameter), Piecewise(self._path, 0),
                      Piecewise(self._path, 1))

    def _along(self, t: float):
        """Distance along the path [m], speed [m/s] and its rate [m/s^2] at time t [s]."""
        if t >= self._t_end:
            return self._distance_end + self._v_end * (t - self._t_end), self._v_end, 0.0
        return (float(self._distance(t)) - self._distance_zero, float(self._speed(t)),
                float(self._speed(t, 1)))

    def __call__(self, t: float) -> Sample:
        """Return the intended sample at time t [s]; :meth:`reference` computes it by SciPy."""
        speed, distance, parameter, x, y = self._fast
        t = float(t)
        if t >= self._t_end:
            s, v, dv = self._distance_end + self._v_end * (t - self._t_end), self._v_end, 0.0
        else:
            s, v, dv = distance(t) - self._distance_zero, speed(t), speed(t, 1)
        if s <= self.length:
            u = parameter(s)
            tangent, curve = (x(u, 1), y(u, 1)), (x(u, 2), y(u, 2))
            norm = math.sqrt(tangent[0] * tangent[0] + tangent[1] * tangent[1])
            unit = (tangent[0] / norm, tangent[1] / norm)
            along = unit[0] * curve[0] + unit[1] * curve[1]
            curvature = ((curve[0] - unit[0] * along) / norm ** 2,
                         (curve[1] - unit[1] * along) / norm ** 2)
            point = (x(u), y(u))
        else:
            end = self._end_parameter
            tangent = (x(end, 1), y(end, 1))
            norm = math.sqrt(tangent[0] * tangent[0] + tangent[1] * tangent[1])
            unit = (tangent[0] / norm, tangent[1] / norm)
            curvature = (0.0, 0.0)
            point = (x(end) + unit[0] * (s - self.length), y(end) + unit[1] * (s - self.length))
        return Sample(np.array([point[0], point[1], self.height]),
                      np.array([unit[0] * v, unit[1] * v, 0.0]),
                      np.array([unit[0] * dv + curvature[0] * v * v,
                                unit[1] * dv + curvature[1] * v * v, 0.0]),
                      math.atan2(unit[1], unit[0]))

    def reference(self, t: float) -> Sample:
        """Return the intended sample at time t [s] by SciPy's evaluation: the reference."""
        s, v, dv = self._along(t)
        if s <= self.length:
            u = float(self._parameter(s))
            tangent, curve = self._path(u, 1), self._path(u, 2)
            norm = np.linalg.norm(tangent)
            unit = tangent / norm
            # d/ds of the unit tangent: the path's curvature vector.
            curvature = (curve - unit * (unit @ curve)) / norm ** 2
            point = self._path(u)
        else:
            tangent = self._path(self._end_parameter, 1)
            unit = tangent / np.linalg.norm(tangent)
            curvature = np.zeros(2)
            point = self._path(self._end_parameter) + unit * (s - self.length)
        position = np.r_[point, self.height]
        velocity = np.r_[unit * v, 0.0]
        acceleration = np.r_[unit * dv + curvature * v * v, 0.0]
        return Sample(position, velocity, acceleration, float(np.arctan2(unit[1], unit[0])))
