"""
What a real robot adds to the simulated one: noisy velocity sensing and a model that is off.

The closed loop (``closed_loop.walk``) takes both. :class:`VelocityNoise` corrupts the joint
velocities the controller measures (the encoders' rates, before it rebuilds its state from
them): on every tick, and separately on the tick that starts a step, whose state sets the
correction term h_c (paper IV-B) that cancels the post-impact error. :func:`mass_error_biped`
gives the plant a robot whose links are heavier or lighter than the controller's model of
it. Both are drawn from a seed, so that a walk with them is reproduced exactly.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
import math

from biped_description.model import Biped, biped_from_params, SIDES
from biped_description.sensors import Sensors
import numpy as np
import pinocchio as pin

#: The robot's links, each a body of both single-support charts.
LINKS = ("torso", "l_thigh", "l_shin", "r_thigh", "r_shin", "upper_arm", "forearm")
#: The joint each link's body hangs on in a chart, by its role in that chart (``stance``
#: and ``swing`` become ``l`` or ``r`` with the chart's side).
_BODY_JOINTS = {"q3_stance_roll": "stance_shin", "q4_stance_knee": "stance_thigh",
                "q6_stance_hip_roll": "torso", "q8_swing_hip_pitch": "swing_thigh",
                "q9_swing_knee": "swing_shin", "q11_shoulder_pitch": "upper_arm",
                "q12_elbow": "forearm"}
#: Independent streams of one seed: the link masses, the per-tick noise, the noise at impact.
_MASS_STREAM, _TICK_STREAM, _IMPACT_STREAM = 0, 1, 2


def _seed(value, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) \
            or not 0 <= value < 2 ** 63:
        raise ValueError(f"{where}: expected an integer in [0, 2^63), got {value!r}")
    return int(value)


def _deviation(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or value < 0.0:
        raise ValueError(f"{where}: expected a finite number >= 0, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class VelocityNoise:
    """
    Gaussian noise on the joint velocities the controller measures.

    joint [rad/s]: standard deviation of the noise added to each of the 11 encoder rates on
    every tick, independently; impact [rad/s]: standard deviation of the noise added, in
    addition, to the rates the controller sets the correction term h_c from on the first
    tick of each step (the post-impact state), and to nothing else: the law's torques on
    that tick use the rates without it; seed: of both (independent streams of it).
    """

    joint: float = 0.0
    impact: float = 0.0
    seed: int = 0

    def __post_init__(self):
        _deviation(self.joint, "velocity noise")
        _deviation(self.impact, "impact velocity noise")
        _seed(self.seed, "noise seed")

    @property
    def active(self) -> bool:
        return self.joint > 0.0 or self.impact > 0.0


class NoisySensing:
    """
    One walk's draws of :class:`VelocityNoise`, in tick order.

    ``every_tick(sensors)`` and ``at_step_start(sensors)`` return the sensors with the
    joint velocities corrupted; with a deviation of zero they return them unchanged.
    """

    def __init__(self, noise: VelocityNoise):
        self.noise = noise
        self._tick = np.random.default_rng([noise.seed, _TICK_STREAM])
        self._impact = np.random.default_rng([noise.seed, _IMPACT_STREAM])

    def _add(self, sensors: Sensors, deviation: float, generator) -> Sensors:
        rates = sensors.joint_velocities
        return replace(sensors, joint_velocities=rates + generator.normal(
            0.0, deviation, rates.shape))

    def every_tick(self, sensors: Sensors) -> Sensors:
        if self.noise.joint == 0.0:
            return sensors
        return self._add(sensors, self.noise.joint, self._tick)

    def at_step_start(self, sensors: Sensors) -> Sensors:
        if self.noise.impact == 0.0:
            return sensors
        return self._add(sensors, self.noise.impact, self._impact)


def link_mass_factors(mass_error: float, seed: int) -> dict:
    """
    Return link -> the factor [-] its mass is off by: 1 + mass_error * u.

    u is drawn uniformly in [-1, 1] for each link of :data:`LINKS` from ``seed``, so every
    link is off by up to ``mass_error`` (a fraction), each in its own direction.
    """
    mass_error = _deviation(mass_error, "mass error")
    if not mass_error < 1.0:
        raise ValueError(f"mass error: expected less than 1 (a link keeps some mass), got "
                         f"{mass_error}")
    draws = np.random.default_rng([_seed(seed, "mass seed"), _MASS_STREAM]).uniform(
        -1.0, 1.0, len(LINKS))
    return {link: 1.0 + mass_error * float(u) for link, u in zip(LINKS, draws)}


def _scaled_model(model: pin.Model, side: str, factors: dict) -> None:
    stance, swing = ("l", "r") if side == "left" else ("r", "l")
    for joint_id in range(1, model.njoints):
        role = _BODY_JOINTS.get(model.names[joint_id])
        body = model.inertias[joint_id]
        if role is None:
            if body.mass != 0.0:
                raise ValueError(f"mass error: the chart's joint {model.names[joint_id]} "
                                 "carries a body that is no known link")
            continue
        link = role.replace("stance_", f"{stance}_").replace("swing_", f"{swing}_")
        factor = factors[link]
        model.inertias[joint_id] = pin.Inertia(body.mass * factor, body.lever.copy(),
                                               body.inertia * factor)


def with_link_masses(biped: Biped, factors: dict) -> Biped:
    """
    Return a robot like ``biped`` whose links' masses are scaled by ``factors``.

    factors: link (:data:`LINKS`) -> factor [-]. Each link keeps its shape: its centre of
    mass stays, and its rotational inertia scales with its mass. Both charts (and their
    extended models) get the same physical links scaled, so their impacts hand the same
    robot over. ``biped`` itself is left as it is: it stays the controller's model.
    """
    unknown = sorted(set(factors) - set(LINKS))
    if unknown:
        raise ValueError(f"mass error: unknown link(s) {', '.join(unknown)} (known: "
                         f"{', '.join(LINKS)})")
    factors = {link: float(factors.get(link, 1.0)) for link in LINKS}
    if not all(math.isfinite(f) and f > 0.0 for f in factors.values()):
        raise ValueError(f"mass error: every factor must be positive, got {factors}")
    heavier = biped_from_params(biped.params)
    for side in SIDES:
        chart = heavier[side]
        _scaled_model(chart.model, side, factors)
        _scaled_model(chart.model_ext, side, factors)
    return heavier


def mass_error_biped(biped: Biped, mass_error: float, seed: int) -> Biped:
    """Return the plant's robot: ``biped`` with each link's mass off by up to ``mass_error``."""
    return with_link_masses(biped, link_mass_factors(mass_error, seed))
