"""
The compiled 1 kHz path of a support chart (``src/chart_kernels.cpp``), over Pinocchio's C++ API.

The plant's RK4 tick (``biped_sim.core.integrator.HybridPlant``) and the control law
(``biped_controller.core.law.HZDController``) run on these kernels by default. Each kernel is the
same sequence of operations as its numpy implementation, which stays as the reference
(``fast=False``) that the equivalence tests compare against: they agree to rounding, which
differs only where a library sums in another order.

The kernel rebuilds the chart's Pinocchio model from its description (joints, placements,
inertias, frames, gravity), so that it computes with the very numbers of the Python model.
"""
from __future__ import annotations

from biped_description._chart_kernels import ChartKernel, PREPARED_LAYOUT, PREPARED_SIZE
from biped_description.joints import PHYSICAL_TO_CHART
from biped_description.model import Biped, Chart, SIDES
import numpy as np
import pinocchio as pin

__all__ = ["chart_kernel", "chart_kernels", "ChartKernel", "describe", "PREPARED_LAYOUT",
           "PREPARED_SIZE"]


def describe(model: pin.Model) -> dict:
    """Return what the kernel rebuilds a model from: joints, inertias, frames, gravity."""
    for name in ("damping", "friction", "rotorInertia"):
        values = getattr(model, name, None)
        if values is not None and np.any(np.asarray(values) != 0.0):
            raise ValueError(f"chart kernel: the model's {name} is not zero; the kernel "
                             "has no such term")
    joints = [(model.joints[i].shortname(), int(model.parents[i]),
               model.jointPlacements[i].rotation.copy(),
               model.jointPlacements[i].translation.copy(), model.names[i])
              for i in range(1, model.njoints)]
    inertias = [(float(y.mass), y.lever.copy(), y.inertia.copy()) for y in model.inertias]
    frames = [(f.name, int(f.parentJoint), int(f.parentFrame), f.placement.rotation.copy(),
               f.placement.translation.copy(), int(f.type)) for f in list(model.frames)[1:]]
    return {"joints": joints, "inertias": inertias, "frames": frames,
            "gravity": model.gravity.vector.copy(), "armature": np.array(model.armature)}


def chart_kernel(chart: Chart) -> ChartKernel:
    """Return a kernel of ``chart`` (its own Pinocchio data: one per user, as ``pin.Data``)."""
    torso_joint = chart.model.frames[chart.frame["base_link"]].parentJoint
    return ChartKernel(describe(chart.model), describe(chart.model_ext), chart.frame["hand"],
                       chart.swing_sole, chart.swing_shin, chart.frame["base_link"], torso_joint,
                       PHYSICAL_TO_CHART[chart.side])


def chart_kernels(biped: Biped) -> dict:
    """Return side -> a kernel of that chart, for one user (each has its own data)."""
    return {side: chart_kernel(biped[side]) for side in SIDES}
