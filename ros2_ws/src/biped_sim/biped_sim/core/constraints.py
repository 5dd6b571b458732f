"""
The signed margin of every constraint a walking gait must satisfy, each defined once.

A margin is positive where its constraint holds, negative where it is violated, in the
constraint's own unit: how far the gait is from the boundary. The plant's checks
(``checks``), the gait measurements (``biped_gait.poincare.verify``) and the gait optimizer
(``biped_gait.optimize``) all compute them here, from the same physical quantities: the
joint torques, the ground's reaction or impulse, theta's rate, the swing foot's height and
the condition number of the law's decoupling matrix. What a user asks beyond the bare
constraint (a torque reserve, a smaller friction coefficient, a minimum normal force) is an
offset on these margins, kept by that user (``biped_gait.requirements.Requirements``).

The plant evaluates them every tick, so each is the few operations of its comparison and
nothing more.
"""
from __future__ import annotations

import numpy as np


def torque(joint_torques, limits) -> np.ndarray:
    """Torque margin, limit - |torque| [N m], per physical joint (``PHYSICAL_JOINTS``)."""
    return limits - np.abs(joint_torques)


def friction(force, mu: float) -> float:
    """
    Friction margin, mu F_z - |F_xy| [N], of the ground's force on the stance foot.

    The force is in odom axes; the margin is negative when the foot would slip. ``mu`` [-]
    is the friction coefficient the force must keep to.
    """
    return mu * force[2] - np.hypot(force[0], force[1])


def normal_force(force) -> float:
    """
    Normal-force margin, F_z [N], of the ground's force on the stance foot.

    Negative when the ground would have to pull; zero means the foot carries no load, which
    the plant counts as lost contact.
    """
    return force[2]


def impulse(impulse, mu: float) -> float:
    """
    Impulse margin, mu F_z - |F_xy| [N s], of the ground's impulse at a foot strike.

    The impulse on the new stance foot, odom axes, must keep to the friction cone of
    :func:`friction`.
    """
    return friction(impulse, mu)


def theta_rate(rate: float) -> float:
    """
    Progress margin, -dtheta/dt [rad/s], from theta's rate.

    Walking forward theta decreases (REP 103 pitch), so the margin is negative when the hip
    moves back over the stance foot; zero means the step stalls, which the plant counts as
    a failure.
    """
    return -rate


def clearance(phases, heights) -> float:
    """
    Clearance margin: the swing foot's height [m] at mid-step, s = 1/2.

    Linearly interpolated between samples of one step: phases s [-] in increasing order
    and the swing foot's height above the ground [m] at each.
    """
    return float(np.interp(0.5, phases, heights))


def condition(number: float, maximum: float) -> float:
    """
    Condition margin, 1 - number / maximum [-]: the fraction of the bound left.

    ``number`` is the 2-norm condition number of L_g L_f h, ``maximum`` its bound: near a
    singular decoupling matrix the law asks for unbounded torques.
    """
    return 1.0 - number / maximum
