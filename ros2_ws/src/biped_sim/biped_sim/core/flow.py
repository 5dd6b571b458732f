"""The swing-phase flow (3)/(4): ``D q'' + C q' + G = B u + J_E^T F_e``."""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from biped_description.kinematics import LWA
from biped_description.model import ACTUATED, NQ, Chart


def generalized_forces(chart: Chart, data: pin.Data, q, u, force) -> np.ndarray:
    """``B u + J_E^T F_e`` [N m] for chart input u (10,) [N m] and hand force (3,) [N]."""
    tau = np.zeros(NQ)
    tau[ACTUATED] = u
    if force[0] != 0.0 or force[1] != 0.0 or force[2] != 0.0:
        jac = pin.computeFrameJacobian(chart.model, data, q, chart.frame["hand"], LWA)
        tau += jac[:3].T @ force
    return tau


def acceleration(chart: Chart, data: pin.Data, q, dq, u, force) -> np.ndarray:
    """q'' [rad/s^2] from the swing dynamics, by Pinocchio's ABA."""
    tau = generalized_forces(chart, data, q, u, force)
    return pin.aba(chart.model, data, q, dq, tau).copy()


def state_derivative(chart: Chart, data: pin.Data, x, u, force) -> np.ndarray:
    """dx/dt for x = (q, dq), shape (24,)."""
    q, dq = x[:NQ], x[NQ:]
    return np.concatenate([dq, acceleration(chart, data, q, dq, u, force)])
