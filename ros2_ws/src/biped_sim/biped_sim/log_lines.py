"""The plant's line of each simulated second (text only)."""
from __future__ import annotations

from biped_lockstep.pacing import behind_text


def progress_text(state, step_speed: float, hand_force, hip, pacer=None) -> str:
    """
    Return the line of each simulated second: sim time, steps, the last step's speed [m/s].

    Then the hand force [N] and the hip's position [m]; with a ``pacer`` (a paced run),
    the overruns and the lag.
    """
    late = ("" if pacer is None else
            f"  overruns = {pacer.overruns} (worst {1e3 * pacer.worst_lateness:.2f} ms)")
    if pacer is not None and pacer.is_behind:
        late += f"  {behind_text(pacer.behind)}"
    return (f"t = {state.t:6.2f} s  steps = {state.steps:3d}  "
            f"last step {step_speed:5.3f} m/s  "
            f"F_hand = ({hand_force[0]:+5.2f}, {hand_force[1]:+5.2f}) N  "
            f"hip = ({hip[0]:6.2f}, {hip[1]:+5.2f}) m{late}")
