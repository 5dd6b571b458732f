"""
The leader's intended trajectory p_L(t): a smooth path and a speed profile along it.

The path is a C2 cubic spline through the waypoints (parametrized by chord length) and the
speed a monotone C1 interpolation of the profile (which starts at t = 0 and holds its last
speed after its last time), so p_L has continuous velocity and acceleration. The path is
traversed by arc length; past its end it continues straight along the last tangent.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator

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

    def _along(self, t: float):
        """Distance along the path [m], speed [m/s] and its rate [m/s^2] at time t [s]."""
        if t >= self._t_end:
            return self._distance_end + self._v_end * (t - self._t_end), self._v_end, 0.0
        return (float(self._distance(t)) - self._distance_zero, float(self._speed(t)),
                float(self._speed(t, 1)))

    def __call__(self, t: float) -> Sample:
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
