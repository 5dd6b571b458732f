"""The ground's reaction at the stance pivot during single support."""
from __future__ import annotations

from biped_description.model import Chart
from biped_sim.core.impact import extended
import numpy as np
import pinocchio as pin


def ground_reaction(chart: Chart, data_ext: pin.Data, q, dq, ddq, force) -> np.ndarray:
    """
    Force [N] from the ground on the stance foot, odom axes.

    The stance pivot's translation joint in the extended model carries it: inverse
    dynamics with the pivot at rest gives the force the pivot must supply, of which the
    hand force ``force`` [N] already supplies its part.
    """
    q_e, dq_e = extended(q, dq)
    ddq_e = np.concatenate([np.zeros(3), ddq])
    tau = pin.rnea(chart.model_ext, data_ext, q_e, dq_e, ddq_e)
    return tau[:3] - force
