"""
The force on the hand in the closed loop: one interface, whatever applies it.

Each tick the loop asks its :class:`HandForce` for the force [N] (odom axes) held over the
tick, giving it a :class:`TickInput`: the tick's stamp, the plant's state and, when the loop
measures them, the sensors. A leader answers the hand's measured motion, a push or a load is
constant, a test or a study may give any function of the plant's time and state; each is a
small adapter below.
"""
from __future__ import annotations

from typing import Callable, Protocol

from biped_description.sensors import Sensors
from biped_sim.core.integrator import PlantState
import numpy as np


class TickInput:
    """
    What a tick starts from (read it, do not change it).

    stamp [s]: the tick's index times the control period, from 0 at the loop's first tick (the
    time the ROS nodes read from a tick's stamp; the plant's ``state.t`` sums the periods and
    starts where the walk starts); state: the plant's state; sensors: its measurements, or None
    when nothing in the loop reads them.
    """

    # A slotted class, not a NamedTuple or a frozen dataclass: one is made every tick, and
    # this is the cheapest to make.
    __slots__ = ("stamp", "state", "sensors")

    def __init__(self, stamp: float, state: PlantState, sensors: Sensors | None):
        self.stamp, self.state, self.sensors = stamp, state, sensors


class HandForce(Protocol):
    """A force [N] on the hand, in odom axes, held over each tick."""

    #: Whether ``force`` reads ``tick.sensors``: the loop measures them only if something does.
    needs_sensors: bool

    def force(self, tick: TickInput) -> np.ndarray:
        """Return this tick's hand force [N], shape (3,)."""


class ConstantForce:
    """The same force [N] (odom axes) every tick: a push, a load, or none (the default)."""

    needs_sensors = False

    def __init__(self, force=(0.0, 0.0, 0.0)):
        self._force = np.array(force, dtype=float)
        if self._force.shape != (3,) or not np.all(np.isfinite(self._force)):
            raise ValueError(f"ConstantForce: expected 3 finite numbers [N], got {force!r}")

    def force(self, tick: TickInput) -> np.ndarray:
        return self._force


class ForceOfState:
    """A function ``force(t, state) -> (3,)`` [N] of the plant's time t [s] and state."""

    needs_sensors = False

    def __init__(self, function: Callable[[float, PlantState], object]):
        self.function = function

    def force(self, tick: TickInput) -> np.ndarray:
        return np.asarray(self.function(tick.state.t, tick.state), float)


class LeaderForce:
    """
    A leader answering the hand's measured motion, as the ROS leader node does.

    leader: an object whose ``force(t, hand_position, hand_velocity)`` gives the force [N] at
    the tick's stamp t [s] for the hand's measured position [m] and velocity [m/s] in odom
    (``leader_node.core.leader.Leader``, or one wrapping it).
    """

    needs_sensors = True

    def __init__(self, leader):
        self.leader = leader

    def force(self, tick: TickInput) -> np.ndarray:
        sensors = tick.sensors
        return self.leader.force(tick.stamp, sensors.hand_position,
                                 sensors.hand_velocity_odom())
