"""The shipped gaits and how each was made."""
from __future__ import annotations

from pathlib import Path

from biped_controller.core.gait import Gait
from biped_controller.gait_file import default_gait_file
from biped_description.joints import NJ
from biped_description.model import Biped
from biped_description.resources import share_path
from biped_gait.closed_loop import walk
from biped_gait.design import design_gait, GaitDesign, impact_consistent
from biped_gait.requirements import Requirements
from biped_sim.core.checks import CheckLimits
import numpy as np

FIRST_WALK = "first_walk"
NOMINAL = "nominal"
NO_HEADING_TERM = "no_heading_term"
#: The default gait: nominal with its correction term shaped for margin and the cycle form
#: of h_c (``correction_form: cycle``). Made in three solves, each warm-started from the
#: last, the blend free: ``biped gait optimize --initial nominal --speed 0.577 --solver
#: slsqp --free-blend --reference-push 2 --max-iterations 150 --out follow_2N.yaml``, then
#: the same from follow_2N.yaml with ``--reference-push 5 --max-iterations 120``, then,
#: with ``correction_form: cycle`` added to that file, ``biped gait optimize --initial
#: FILE --speed 0.577 --free-blend --reference-push 5 --heading-weight 0 --heading-bound
#: 1e-6`` (IPOPT, converged to the stated tolerances: docs/results.md).
FOLLOW = "follow"
#: Its slower siblings, solved by IPOPT, the blend and the impact poses free, with a
#: constant backward pull in the problem and 45% of the friction coefficient in reserve:
#: ``biped gait optimize --initial A --speed V --free-blend --free-poses --reference-push 2
#: --reference-pull 1 --friction-margin 0.45 --heading-weight 0 --heading-bound 1e-6``, A
#: for ``follow_0.35``, ``follow_0.28`` and ``follow_0.22`` the last release's gait of the
#: same name (each solved so from the one before, without the friction reserve), for
#: ``follow_0.20`` the new ``follow_0.22``. ``follow_library`` lists them, slowest first,
#: with ``follow`` last, its start. Every ``follow`` file has a ``pull_lean`` block (gain
#: 0.02 rad/N, offset 1 N, limit 0.3 rad): added to ``follow`` and to the last release's
#: siblings, whose measured blocks were re-stamped (``biped gait verify --write``, the
#: solve's ``optimization`` entry kept: the lean is zero on a cycle), and carried from them
#: into the new siblings' solves.
FOLLOW_LIBRARY = "follow_library"
#: The shipped optimized gaits: from first_walk (the initial guess), the same speed, with and
#: without the heading term (21), the paper's recipe (SLSQP): ``biped gait optimize --speed
#: 0.577 --solver slsqp --max-iterations 40 --out nominal.yaml`` (add ``--heading-weight 0``
#: for the other) regenerates them.
NOMINAL_REQUIREMENTS = Requirements(speed=0.577, heading_weight=1.0)
NO_HEADING_TERM_REQUIREMENTS = Requirements(speed=0.577, heading_weight=0.0)
#: Offsets found by a Nelder-Mead search (objective: the worst ratio of torque, friction and
#: impulse to their limits over a settled cycle, with a floor on speed): to a[2] of the
#: seven leg outputs, then to step_width [m] and torso_lean [rad] of the base design below.
FIRST_WALK_OFFSETS = (-0.005904944750773983, 0.1140282822497643, 0.028352427147768235,
                      -0.0647355615853919, 0.011438198571938979, -0.04538910267491582,
                      0.045110744439700916, -0.0014166011542205556, -0.016519806856844472)
FIRST_WALK_BASE = {"step_width": 0.05, "torso_lean": 0.10, "theta_minus": -0.18}
#: While the first walks settle onto the cycle they may exceed the limits; these checks only
#: catch a fall.
SETTLING_LIMITS = CheckLimits(torque=(1e4,) * NJ, friction_coefficient=100.0)


def gait_path(name: str) -> Path:
    """Return a shipped gait file by name (``first_walk``, ``nominal``, ``follow``, ...)."""
    return share_path("biped_controller", f"gaits/{name}.yaml")


def gait_file_or_name(text: str) -> Path:
    """
    Return the gait file ``text`` names: a file, else a shipped gait by its name.

    FileNotFoundError lists the shipped gaits when it is neither.
    """
    if Path(text).is_file():
        return Path(text)
    try:
        return gait_path(text)
    except FileNotFoundError:
        names = sorted(p.stem for p in gait_path(NOMINAL).parent.glob("*.yaml"))
        raise FileNotFoundError(f"{text}: no such file, nor a shipped gait "
                                f"({', '.join(names)})") from None


def default_gait_path() -> Path:
    return default_gait_file()


def first_walk_design() -> GaitDesign:
    offsets = FIRST_WALK_OFFSETS
    return GaitDesign(step_width=FIRST_WALK_BASE["step_width"] + offsets[7],
                      torso_lean=FIRST_WALK_BASE["torso_lean"] + offsets[8],
                      theta_minus=FIRST_WALK_BASE["theta_minus"])


def face_forward(biped: Biped, gait: Gait) -> Gait:
    """
    Turn the start state about the vertical so that a stride goes along +x of odom.

    The unforced closed loop is yaw-equivariant, so this rotates the whole walk.
    """
    result = walk(biped, gait, 3)
    stride = result.steps[2].foot - result.steps[0].foot
    start = dict(gait.start)
    start["q"] = start["q"].copy()
    start["q"][0] -= np.arctan2(stride[1], stride[0])
    return Gait(**{**gait.__dict__, "start": start})


def design_first_walk(biped: Biped, progress: bool = False) -> Gait:
    """Regenerate the shipped ``first_walk`` gait (``biped gait design --out FILE``)."""
    gait = design_gait(biped, first_walk_design(), name=FIRST_WALK)
    leg = gait.leg.copy()
    leg[:, 2] += np.asarray(FIRST_WALK_OFFSETS[:7])
    gait = Gait(**{**gait.__dict__, "leg": leg})
    gait = impact_consistent(biped, gait, iterations=6, steps=4, limits=SETTLING_LIMITS,
                             progress=progress)
    return face_forward(biped, gait)
