"""The swing-phase flow (3)/(4): ``D q'' + C q' + G = B u + J_E^T F_e``."""
from __future__ import annotations

from biped_description.kinematics import LWA
from biped_description.model import ACTUATED, Chart, NQ
import numpy as np
import pinocchio as pin


def actuation(u) -> np.ndarray:
    """``B u`` [N m] (12,) for chart input u (10,) [N m]."""
    tau = np.zeros(NQ)
    tau[ACTUATED] = u
    return tau


def _with_hand_force(chart: Chart, data: pin.Data, q, tau_u, force) -> np.ndarray:
    if force[0] != 0.0 or force[1] != 0.0 or force[2] != 0.0:
        jac = pin.computeFrameJacobian(chart.model, data, q, chart.frame["hand"], LWA)
        return tau_u + jac[:3].T @ force
    return tau_u


def generalized_forces(chart: Chart, data: pin.Data, q, u, force) -> np.ndarray:
    """``B u + J_E^T F_e`` [N m] for chart input u (10,) [N m] and hand force (3,) [N]."""
    return _with_hand_force(chart, data, q, actuation(u), force)


def acceleration(chart: Chart, data: pin.Data, q, dq, u, force) -> np.ndarray:
    """Return q'' [rad/s^2] from the swing dynamics, by Pinocchio's ABA."""
    tau = generalized_forces(chart, data, q, u, force)
    return pin.aba(chart.model, data, q, dq, tau).copy()


def state_derivative(chart: Chart, data: pin.Data, x, u, force) -> np.ndarray:
    """dx/dt for x = (q, dq), shape (24,)."""
    return held_state_derivative(chart, data, x, actuation(u), force)


def held_state_derivative(chart: Chart, data: pin.Data, x, tau_u, force) -> np.ndarray:
    """dx/dt with the actuation ``B u`` (12,) [N m] given, as over a tick of held inputs."""
    q, dq = x[:NQ], x[NQ:]
    return np.concatenate([dq, pin.aba(chart.model, data, q, dq,
                                       _with_hand_force(chart, data, q, tau_u, force))])
