"""
The impact map (6): rigid, instantaneous, no slip, no rebound; then relabelling.

The extended model adds the stance pivot's position to the chart (15 coordinates). The
swing foot's velocity is set to zero by an impulse ``F`` [N s] at the swing foot:

    [[D_e, -E^T], [E, 0]] [dq_e+; F] = [D_e dq_e-; 0],   E = d p_swing / d q_e.
"""
from __future__ import annotations

from dataclasses import dataclass

from biped_description.kinematics import as_vector, LWA, relabel
from biped_description.model import Chart, NQ
import numpy as np
import pinocchio as pin


@dataclass(frozen=True)
class ImpactResult:
    """
    What the impact did, before relabelling (the old chart) and after (the new one).

    impulse [N s]: from the ground on the new stance foot, odom axes.
    old_stance_velocity [m/s]: the old stance foot's velocity right after the impact.
    dq_plus: old-chart joint rates right after the impact (rad/s), with the old stance foot
    moving at ``old_stance_velocity``.
    q, dq, p_stance: the post-impact state in the new chart (rooted at the new stance foot).
    """

    impulse: np.ndarray
    old_stance_velocity: np.ndarray
    dq_plus: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    p_stance: np.ndarray


def extended(q, dq=None):
    """Return the extended coordinates (p_stance = 0, q) and rates (0, dq) of a chart state."""
    q_e = np.concatenate([np.zeros(3), q])
    if dq is None:
        return q_e
    return q_e, np.concatenate([np.zeros(3), dq])


def impulse_solve(chart: Chart, data_ext: pin.Data, q, dq):
    """Solve the impact's KKT system; returns ``(dq_e+, F)`` with shapes (15,), (3,)."""
    model = chart.model_ext
    q_e, dq_e = extended(q, dq)
    mass = pin.crba(model, data_ext, q_e)
    mass = np.triu(mass) + np.triu(mass, 1).T
    jac = pin.computeFrameJacobian(model, data_ext, q_e,
                                   chart.frame_ext[f"{chart.swing}_sole"], LWA)[:3]
    n = model.nv
    kkt = np.zeros((n + 3, n + 3))
    kkt[:n, :n] = mass
    kkt[:n, n:] = -jac.T
    kkt[n:, :n] = jac
    rhs = np.concatenate([mass @ dq_e, np.zeros(3)])
    solution = np.linalg.solve(kkt, rhs)
    return solution[:n], solution[n:]


def impact_map(chart_from: Chart, chart_to: Chart, data_from: pin.Data, data_ext: pin.Data,
               q, dq, p_stance) -> ImpactResult:
    """Delta of (6): the post-impact state in the other chart, and what the impact did."""
    q, dq = as_vector("q", q, NQ), as_vector("dq", dq, NQ)
    p_stance = as_vector("p_stance", p_stance, 3)
    dq_e_plus, impulse = impulse_solve(chart_from, data_ext, q, dq)
    dq_plus = dq_e_plus[3:]
    q_new, dq_new, p_new = relabel(chart_from, chart_to, data_from, q, dq_plus, p_stance)
    return ImpactResult(impulse=impulse, old_stance_velocity=dq_e_plus[:3].copy(),
                        dq_plus=dq_plus.copy(), q=q_new, dq=dq_new, p_stance=p_new)
