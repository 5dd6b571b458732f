"""What the plant says in its log about its progress, its pace and its timing (text only)."""
from __future__ import annotations


def behind_text(behind: float) -> str:
    """How a paced run says it lags the wall clock by ``behind`` [s]."""
    return f"behind real time by {behind:.1f} s"


def lag_text(pacer, ns: int) -> str:
    """Return the line that says the run fell behind the wall clock at ``ns``, or caught up."""
    if pacer.is_behind:
        return (f"{behind_text(pacer.behind)} (sim t = {ns * 1e-9:.3f} s): this machine does "
                "not keep pace; what the leader commands now acts that much later")
    return f"back in real time (sim t = {ns * 1e-9:.3f} s)"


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


def timing_texts(ticks: int, wall: float, compute: float, waiting: float,
                 pacer=None) -> list:
    """
    Return the lines of where a run's time went, per tick [us]; with a ``pacer``, lateness.

    wall, compute, waiting: the whole run's [s].
    """
    us = 1e6 / ticks
    lines = [f"timing: {ticks} ticks, {wall * us:.0f} us wall per tick, compute "
             f"{compute * us:.0f} us per tick, messages "
             f"{(wall - compute - waiting) * us:.0f} us per tick, waiting "
             f"{waiting * us:.0f} us per tick"]
    if pacer is not None:
        report = pacer.report()
        lines.append(
            f"realtime: {pacer.overruns} overruns in {report['ticks']} ticks; lateness "
            + ", ".join(f"{key[9:].replace('999', '99.9')} {1e3 * report[key]:.3f} ms"
                        for key in ("lateness_p50", "lateness_p90", "lateness_p99",
                                    "lateness_p999"))
            + f", worst {1e3 * report['worst_lateness']:.3f} ms; drift at the end "
            f"{1e3 * report['drift']:.3f} ms")
    return lines
