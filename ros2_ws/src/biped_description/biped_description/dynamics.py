"""
Terms of the swing dynamics (3), ``D q'' + C q' + G = B_l u_l + B_m u_m + J_E^T F_e``.

All from Pinocchio on a chart's 12-DOF model. ``u = (u_l, u_m)`` has 10 entries, the
generalized forces [N m] on q3..q9 (legs) and q10..q12 (arm); ``F_e`` [N] is the force on
the hand in odom axes.
"""
from __future__ import annotations

from biped_description.model import Chart
import numpy as np
import pinocchio as pin


def mass_matrix(chart: Chart, data: pin.Data, q) -> np.ndarray:
    """D(q) [kg m^2], symmetric, shape (12, 12)."""
    pin.crba(chart.model, data, q)
    upper = np.triu(data.M)
    return upper + np.triu(data.M, 1).T


def coriolis_matrix(chart: Chart, data: pin.Data, q, dq) -> np.ndarray:
    """C(q, dq), shape (12, 12), with D' - 2C skew-symmetric."""
    return pin.computeCoriolisMatrix(chart.model, data, q, dq).copy()


def gravity_vector(chart: Chart, data: pin.Data, q) -> np.ndarray:
    """G(q) [N m], the gradient of the potential energy."""
    return pin.computeGeneralizedGravity(chart.model, data, q).copy()


def nonlinear_effects(chart: Chart, data: pin.Data, q, dq) -> np.ndarray:
    """C(q, dq) dq + G(q) [N m]."""
    return pin.nonLinearEffects(chart.model, data, q, dq).copy()


def kinetic_energy(chart: Chart, data: pin.Data, q, dq) -> float:
    return float(pin.computeKineticEnergy(chart.model, data, q, dq))


def potential_energy(chart: Chart, data: pin.Data, q) -> float:
    """Gravitational potential [J] with zero at the stance foot's height."""
    return float(pin.computePotentialEnergy(chart.model, data, q))


def total_energy(chart: Chart, data: pin.Data, q, dq) -> float:
    return kinetic_energy(chart, data, q, dq) + potential_energy(chart, data, q)
