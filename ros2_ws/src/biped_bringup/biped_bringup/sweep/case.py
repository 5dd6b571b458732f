"""
One case of a ``biped sweep``: walked in one process, measured, as a row of :data:`COLUMNS`.

A case is walked by the in-process loop (``in_process.walk_scenario``, equal to the DDS
run) on a Dask worker or in the sweep's own process; what it measures is a row of the
results table, whose columns, units and meanings are :data:`COLUMNS`.
"""
from __future__ import annotations

from dataclasses import dataclass
import functools
import math
import os
import socket
import time

from biped_bringup.scenario import scenario_from_dict
from biped_bringup.sweep.spec import Case, PARAMETERS, SweepSpec
import numpy as np


class PushedLeader:
    """
    A leader whose force on the hand has a push [N] (odom axes) added.

    That is what a collaborator leaning on the object does while steering. The push grows
    linearly from zero at t = 0 to its value at ``rise`` [s], and stays (``rise`` 0: all of
    it from the first tick). Everything else is the wrapped leader's.
    """

    def __init__(self, leader, push, rise: float = 0.0):
        self.leader = leader
        self.push = np.array([push[0], push[1], 0.0], dtype=float)
        self.rise = float(rise)

    def force(self, t: float, hand_position, hand_velocity) -> np.ndarray:
        share = min(t / self.rise, 1.0) if self.rise > 0.0 else 1.0
        return self.leader.force(t, hand_position, hand_velocity) + share * self.push

    def intended(self, t: float, hand_position):
        return self.leader.intended(t, hand_position)


@functools.lru_cache(maxsize=1)
def _biped():
    from biped_description.model import load_biped

    return load_biped()


#: Failures found before the tick's end state exists: that tick has no ground reaction.
_NO_END_STATE = ("torque_limit", "impact_impulse", "no_liftoff")


def robot_as_built(biped, p: dict) -> tuple:
    """
    Return (the plant's robot, the sensors' noise) of a case's parameters ``p``.

    The plant's robot is ``biped``, the controller's model, unless ``mass_error`` puts its
    links off; the noise is None unless a deviation is set. Both are drawn from
    ``random_seed``, so a case walks the same way each time it runs.
    """
    from biped_gait.robustness import mass_error_biped, VelocityNoise

    seed = int(p["random_seed"])
    plant_biped = mass_error_biped(biped, p["mass_error"], seed) if p["mass_error"] \
        else biped
    noise = VelocityNoise(p["velocity_noise"], p["impact_velocity_noise"], seed)
    return plant_biped, noise if noise.active else None


def margins(biped, result) -> dict:
    """
    Return the smallest margin over the walk of each check the plant makes every tick.

    They are what the plant checked, recomputed from the recorded series
    (``walk(record=True)``) with the plant's own margins (``biped_sim.core.constraints``);
    ``biped`` is the plant's robot.

    torque [N m]: limit - |torque| over joints and ticks (and the joint); friction [N]:
    mu F_z - |F_xy| of the ground reaction at each tick's end; normal force [N]: F_z there;
    theta rate [rad/s]: -dtheta/dt there; hand force [N]: the largest |F_e|.
    """
    from biped_description.joints import joint_torque_limits, PHYSICAL_JOINTS
    from biped_description.kinematics import theta_rate
    from biped_sim.core import constraints
    from biped_sim.core.integrator import HybridPlant, PlantState

    series = result.series
    torques, forces = series["joint_torques"], series["force"]
    limits = joint_torque_limits(biped.params)
    slack = constraints.torque(torques, limits)
    worst = np.unravel_index(int(np.argmin(slack)), slack.shape)
    # The state at the end of tick k is the recorded state of tick k + 1; the last tick's is
    # the walk's final state unless the walk ended before it.
    ends = [(series["t"][k + 1], "left" if series["stance"][k + 1] > 0 else "right",
             series["q"][k + 1], series["dq"][k + 1]) for k in range(len(torques) - 1)]
    failure = result.failure.reason.value if result.failure is not None else None
    if failure not in _NO_END_STATE:
        final = result.final
        ends.append((final.t, final.stance, final.q, final.dq))
    plant = HybridPlant(biped)
    mu = biped.params.limits.friction_coefficient
    friction, normal, rate = [], [], []
    for (t, stance, q, dq), tau, force in zip(ends, torques, forces):
        grf = plant.ground_reaction(PlantState(t, stance, q, dq), tau, force)
        friction.append(constraints.friction(grf, mu))
        normal.append(constraints.normal_force(grf))
        rate.append(constraints.theta_rate(theta_rate(dq)))
    return {"min_torque_margin": float(slack[worst]),
            "torque_margin_joint": PHYSICAL_JOINTS[worst[1]],
            "min_friction_margin": float(min(friction)) if friction else math.nan,
            "min_normal_force": float(min(normal)) if normal else math.nan,
            "min_theta_rate": float(min(rate)) if rate else math.nan,
            "max_hand_force": float(np.max(np.linalg.norm(forces, axis=1)))}


def _wrap(angle: float) -> float:
    return float((angle + math.pi) % (2.0 * math.pi) - math.pi)


def following(result, leader, speed_tolerance: float, heading_tolerance: float) -> dict:
    """
    Compare the biped's final speed and heading with the leader's.

    The biped's speed is the mean of its last two steps' (one stride, so left and right
    steps weigh the same) and its heading the direction of that stride's displacement of
    the same foot; the leader's are its intended speed and path direction at the end.
    """
    steps = [step for step in result.steps if step.failure is None]
    sample = leader.intended(result.final.t, None)
    leader_speed = float(np.linalg.norm(sample.velocity[:2]))
    out = {"leader_final_speed": leader_speed, "leader_final_heading": sample.heading,
           "final_speed": math.nan, "speed_error": math.nan, "final_heading": math.nan,
           "heading_error": math.nan}
    if len(steps) >= 3:
        speed = 0.5 * (steps[-1].speed + steps[-2].speed)
        stride = steps[-1].foot[:2] - steps[-3].foot[:2]
        heading = math.atan2(stride[1], stride[0])
        out.update(final_speed=speed, speed_error=speed - leader_speed, final_heading=heading,
                   heading_error=_wrap(heading - sample.heading))
    completed = result.failure is None
    out["followed"] = bool(
        completed and len(steps) >= 3 and leader_speed > 0.0
        and abs(out["speed_error"]) <= speed_tolerance * leader_speed
        and abs(out["heading_error"]) <= heading_tolerance)
    return out


def run_case(payload: dict) -> dict:
    """
    Walk one case and measure it: a row of ``COLUMNS``.

    It runs on a Dask worker (or in this process with ``--serial``); any exception becomes a
    ``crashed`` row.
    """
    from biped_bringup.in_process import scenario_leader, walk_scenario

    started = time.perf_counter()
    p = payload["parameters"]
    row = {"case_id": payload["case_id"], "grids": ";".join(payload["grids"]),
           **{k: p[k] for k in PARAMETERS}, "leader_speed": payload["leader_speed"],
           "duration": payload["scenario"]["duration"]}
    try:
        scenario = scenario_from_dict(payload["scenario"])
        biped = _biped()
        leader = None
        if p["push_x"] or p["push_y"]:
            leader = PushedLeader(scenario_leader(scenario), (p["push_x"], p["push_y"]),
                                  p["push_rise"])
        plant_biped, noise = robot_as_built(biped, p)
        result, leader = walk_scenario(scenario, biped, record=True, leader=leader,
                                       plant_biped=plant_biped, noise=noise)
        failure = result.failure
        row.update(outcome="completed" if failure is None else "failed",
                   failure_reason=failure.reason.value if failure else "",
                   failure_time=failure.time if failure else math.nan,
                   failure_message=failure.message if failure else "",
                   steps=sum(1 for step in result.steps if step.failure is None),
                   sim_time=float(result.final.t))
        row.update(following(result, leader, payload["speed_tolerance"],
                             payload["heading_tolerance"]))
        row.update(margins(plant_biped, result))
        del result
    except Exception as err:   # a bug or a numerical breakdown in one case: keep the rest
        row.update(outcome="crashed", followed=False, failure_reason=type(err).__name__,
                   failure_message=" ".join(str(err).split())[:300])
    row["wall_time"] = time.perf_counter() - started
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    return {column.name: row.get(column.name, column.missing) for column in COLUMNS}


def case_payload(spec: SweepSpec, case: Case) -> dict:
    return {"case_id": case.case_id, "grids": case.grids, "parameters": case.parameters,
            "scenario": case.scenario,
            "leader_speed": case.parameters["speed_ratio"] * spec.gait_speed,
            "speed_tolerance": spec.speed_tolerance,
            "heading_tolerance": spec.heading_tolerance}


def lost_case_row(payload: dict, reason: str, message: str) -> dict:
    """Build the row of a case that never returned (its workers died)."""
    p = payload["parameters"]
    row = {"case_id": payload["case_id"], "grids": ";".join(payload["grids"]),
           **{k: p[k] for k in PARAMETERS}, "leader_speed": payload["leader_speed"],
           "duration": payload["scenario"]["duration"], "outcome": reason, "followed": False,
           "failure_reason": reason, "failure_message": " ".join(message.split())[:300]}
    return {column.name: row.get(column.name, column.missing) for column in COLUMNS}


# -- the row of results ----------------------------------------------------------------------

@dataclass(frozen=True)
class Column:
    name: str
    kind: str       # str, float, int or bool
    unit: str
    meaning: str

    @property
    def missing(self):
        return {"str": "", "float": math.nan, "int": 0, "bool": False}[self.kind]


COLUMNS = (
    Column("case_id", "str", "", "digest of the gait file, rate, duration and parameters"),
    Column("grids", "str", "", "the spec's grids the case belongs to, ';'-separated"),
    *(Column(name, "float", p.unit, p.meaning) for name, p in PARAMETERS.items()),
    Column("leader_speed", "float", "m/s", "the leader's final speed"),
    Column("duration", "float", "s", "sim time the case was to walk"),
    Column("outcome", "str", "", "completed, failed (a check fired), crashed (the case "
           "raised) or worker_died (its workers kept dying)"),
    Column("followed", "bool", "", "completed with final speed and heading within the "
           "spec's tolerances of the leader's"),
    Column("failure_reason", "str", "", "the check that fired (biped_sim.core.checks), or "
           "the exception, or worker_died"),
    Column("failure_time", "float", "s", "sim time of the failure"),
    Column("failure_message", "str", "", "what the check or exception said"),
    Column("steps", "int", "", "steps completed"),
    Column("sim_time", "float", "s", "sim time walked"),
    Column("final_speed", "float", "m/s", "the biped's speed over its last stride"),
    Column("leader_final_speed", "float", "m/s", "the leader's intended speed at the end"),
    Column("speed_error", "float", "m/s", "final_speed - leader_final_speed"),
    Column("final_heading", "float", "rad", "direction of the biped's last stride"),
    Column("leader_final_heading", "float", "rad", "the leader's path direction at the end"),
    Column("heading_error", "float", "rad", "final_heading - leader_final_heading, wrapped"),
    Column("min_torque_margin", "float", "N m", "smallest torque limit - |torque|"),
    Column("torque_margin_joint", "str", "", "the joint where it was smallest"),
    Column("min_friction_margin", "float", "N", "smallest mu F_z - |F_xy| on the stance foot"),
    Column("min_normal_force", "float", "N", "smallest normal ground force on the stance foot"),
    Column("min_theta_rate", "float", "rad/s", "smallest -dtheta/dt (progress of the step)"),
    Column("max_hand_force", "float", "N", "largest |F_e| at the hand"),
    Column("wall_time", "float", "s", "wall time of the case on its worker"),
    Column("worker", "str", "", "host:pid that ran it"),
)
COLUMN_NAMES = tuple(column.name for column in COLUMNS)


def outcome_class(row: dict) -> str:
    """followed, completed (but not following), or what ended it."""
    if row["followed"]:
        return "followed"
    if row["outcome"] == "completed":
        return "not following"
    return row["failure_reason"] or row["outcome"]
