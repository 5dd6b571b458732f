"""The shipped gaits and how each was made."""
from __future__ import annotations

from pathlib import Path

from biped_description.model import Biped
from biped_description.resources import share_path
from biped_gait.design import GaitDesign, design_gait, impact_consistent
from biped_sim.core.checks import CheckLimits

FIRST_WALK = "first_walk"
#: The hand design of the first walking gait (see ``biped_gait.design``).
FIRST_WALK_DESIGN = GaitDesign(step_width=0.1, torso_lean=0.1, theta_minus=-0.18)
#: While the first walks settle onto the cycle they may exceed the limits; these checks only
#: catch a fall.
SETTLING_LIMITS = CheckLimits(torque=(1e4,) * 11, friction_coefficient=100.0)


def default_gait_path() -> Path:
    return share_path("biped_controller", f"gaits/{FIRST_WALK}.yaml")


def design_first_walk(biped: Biped, progress: bool = False):
    """Regenerate the shipped ``first_walk`` gait (``biped gait design --out FILE``)."""
    gait = design_gait(biped, FIRST_WALK_DESIGN, name=FIRST_WALK)
    return impact_consistent(biped, gait, iterations=5, limits=SETTLING_LIMITS,
                             progress=progress)
