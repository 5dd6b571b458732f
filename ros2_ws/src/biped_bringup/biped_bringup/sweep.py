"""
``biped sweep SPEC``: the adaptation envelope of paper V-B, mapped case by case.

The paper observes that the biped stops following its leader when the leader is much slower
or much faster than the gait, or turns sharply, and that in 3D the conditions cannot be
derived analytically. A sweep measures them: a spec (YAML, see ``config/sweeps/``) lays
grids or Latin hypercubes over the leader's parameters (its final speed as a multiple of the
gait's, a turn's angle and radius, its stiffness K_L and damping N_L, a constant push on the
hand). Every case is a scenario built by ``scenario_from_dict``, so it is checked like a
user's file, and walked by the in-process loop (``in_process.walk_scenario``, equal to the
DDS run). Cases run in parallel on Dask: an embedded ``LocalCluster`` on this machine's
cores, or an existing cluster (``--scheduler``).

Each finished case is appended at once to ``cases.csv`` in the output directory, one line
per case, so a sweep that is interrupted, or whose machine dies, resumes where it stopped:
the cases already in the file are skipped. A case that raises is recorded as ``crashed``; a
case whose worker dies is run again on another worker by the scheduler, and recorded as
``worker_died`` only if its workers keep dying. At the end the rows are also written as
``results.parquet`` (typed, with units), with the envelope figures and a text summary.
"""
from __future__ import annotations

import csv
from dataclasses import dataclass, field
import functools
import hashlib
import io
import itertools
import json
import math
import os
from pathlib import Path
import socket
import sys
import time

from biped_bringup.scenario import scenario_from_dict, ScenarioError
from biped_description.fields import FieldError
# The spec is read as scenarios are: size cap, YAML 1.2 numbers, duplicate keys refused.
from biped_description.yaml_file import parse, read_text
from leader_node.parameters import LEADER_PARAMETERS
import numpy as np

#: The shipped default spec, relative to the package's share directory.
DEFAULT_SPEC = "config/sweeps/envelope.yaml"
#: More cases than this in one spec are refused: the journal is read whole on resume.
MAX_CASES = 20000
MAX_AXIS_VALUES = 1000
MAX_NAME_LENGTH = 100
#: How long [s] to wait for an existing scheduler to answer, and for its first worker.
CONNECT_TIMEOUT = 5.0
WORKER_TIMEOUT = 30.0


class SweepSpecError(ValueError):
    """A sweep spec is malformed; the message names the field and the problem."""


class SweepError(RuntimeError):
    """The sweep cannot run (its results directory, the cluster); the message says why."""


# -- the leader's parameters ------------------------------------------------------------------

@dataclass(frozen=True)
class Parameter:
    """One leader parameter a spec can set or sweep: its unit, range and default."""

    unit: str
    low: float
    high: float
    default: float
    meaning: str
    low_open: bool = False


#: Every parameter of a case. A case's leader starts along +x at the gait's own speed,
#: changes speed to ``speed_ratio`` times it, then turns; its impedance (paper eq. 2) is
#: K_L, N_L, and a constant push may be added to its force.
PARAMETERS = {
    "speed_ratio": Parameter(
        "-", 0.0, 10.0, 1.0, "the leader's final speed over the gait's speed"),
    "speed_change_start": Parameter(
        "s", 0.0, 3600.0, 1.0, "when the leader starts to change its speed"),
    "speed_change_duration": Parameter(
        "s", 0.0, 3600.0, 2.0, "how long the change of speed takes", low_open=True),
    "turn_angle": Parameter(
        "deg", -360.0, 360.0, 0.0, "the turn's angle, + to the left (0: no turn)"),
    "turn_radius": Parameter(
        "m", 0.05, 1000.0, 3.0, "the turn's radius"),
    "turn_start": Parameter(
        "s", 0.0, 3600.0, 3.0, "when the leader reaches the start of the turn"),
    **{name: Parameter(LEADER_PARAMETERS[name].unit, *LEADER_PARAMETERS[name].range,
                       LEADER_PARAMETERS[name].default, f"the leader's {meaning}")
       for name, meaning in (("stiffness", "stiffness K_L"), ("damping", "damping N_L"))},
    "push_x": Parameter(
        "N", -100.0, 100.0, 0.0, "a constant push on the hand along +x of odom"),
    "push_y": Parameter(
        "N", -100.0, 100.0, 0.0, "a constant push on the hand along +y of odom"),
}


# -- the spec ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class Case:
    """
    One case of a sweep.

    Its id (a digest of everything that sets its result), its parameters, the grids it
    belongs to, and the scenario (as ``scenario_from_dict`` takes it).
    """

    case_id: str
    parameters: dict
    grids: tuple
    scenario: dict


@dataclass(frozen=True)
class Grid:
    """
    One entry of a spec's ``grids``, with its cases.

    kind: ``grid`` (every combination of the axes' values) or ``latin_hypercube``; axes: the
    swept parameters, in the spec's order; case_ids: its cases, in order; fixed: the
    parameters it sets apart from the spec's base.
    """

    name: str
    kind: str
    axes: tuple
    case_ids: tuple
    fixed: dict = field(default_factory=dict)


@dataclass(frozen=True)
class SweepSpec:
    """
    A parsed, checked sweep: every case's scenario already passed ``scenario_from_dict``.

    gait_speed [m/s]: the gait's measured speed, which ``speed_ratio`` multiplies;
    speed_tolerance [-] and heading_tolerance [rad]: how close the biped's final speed and
    heading must be to the leader's for a completed case to count as followed; reference:
    the parameters of the point the figures mark, with its ``label``.
    """

    name: str
    source: str
    text: str
    gait: str
    gait_speed: float
    duration: float
    control_rate: float
    speed_tolerance: float
    heading_tolerance: float
    base: dict
    grids: tuple
    cases: tuple
    reference: dict | None = None
    by_id: dict = field(default_factory=dict, compare=False, repr=False)


def _where(*parts) -> str:
    return ".".join(str(p) for p in parts if p != "")


def _number(value, where: str, low: float, high: float, unit: str = "",
            low_open: bool = False) -> float:
    unit_text = f" {unit}" if unit and unit != "-" else ""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SweepSpecError(f"{where}: expected a number{unit_text and f' [{unit}]'}, got "
                             f"{value!r:.60}")
    if not math.isfinite(value):
        raise SweepSpecError(f"{where}: expected a finite number, got {value}")
    if value < low or value > high or (low_open and value == low):
        bracket = "(" if low_open else "["
        raise SweepSpecError(f"{where}: {value:g}{unit_text} is outside "
                             f"{bracket}{low:g}, {high:g}]{unit_text}")
    return float(value)


def _mapping(value, where: str) -> dict:
    if not isinstance(value, dict):
        raise SweepSpecError(f"{where}: expected a mapping, got {value!r:.60}")
    return value


def _known(section: dict, allowed, where: str) -> None:
    extra = sorted(str(key) for key in section if key not in allowed)
    if extra:
        raise SweepSpecError(f"{where or 'top level'}: unknown field(s) {', '.join(extra)}"
                             f" (known: {', '.join(allowed)})")


def _parameter(name, value, where: str) -> float:
    if name not in PARAMETERS:
        raise SweepSpecError(f"{where}: unknown parameter {name!r} (known: "
                             f"{', '.join(PARAMETERS)})")
    p = PARAMETERS[name]
    return _number(value, where, p.low, p.high, p.unit, p.low_open)


def _axis(name, where: str) -> str:
    if name not in PARAMETERS:
        raise SweepSpecError(f"{where}: unknown parameter (known: {', '.join(PARAMETERS)})")
    return name


def _name(value, where: str) -> str:
    if not isinstance(value, str) or not 0 < len(value) <= MAX_NAME_LENGTH \
            or not all(c.isalnum() or c in "-_." for c in value):
        raise SweepSpecError(f"{where}: expected a name of 1 to {MAX_NAME_LENGTH} letters, "
                             f"digits, '-', '_' or '.', got {value!r:.60}")
    return value


def _grid_cases(entry, index: int) -> tuple[str, str, tuple, dict, list]:
    """
    Return (name, kind, axes, fixed, [parameter overrides ...]) of one entry of ``grids``.

    fixed: the parameters the grid sets apart from ``base`` without sweeping them.
    """
    where = f"grids[{index}]"
    entry = _mapping(entry, where)
    kinds = [kind for kind in ("grid", "latin_hypercube") if kind in entry]
    if len(kinds) != 1:
        raise SweepSpecError(f"{where}: expected exactly one of grid or latin_hypercube")
    kind = kinds[0]
    _known(entry, ("name", "fixed", kind), where)
    name = _name(entry.get("name", f"grid{index}"), _where(where, "name"))
    fixed = {key: _parameter(key, value, f"{where}.fixed.{key}") for key, value in
             _mapping(entry.get("fixed", {}), f"{where}.fixed").items()}
    body = _mapping(entry[kind], _where(where, kind))
    if kind == "grid":
        if not body:
            raise SweepSpecError(f"{where}.grid: expected at least one parameter")
        axes, values = [], []
        for axis, axis_values in body.items():
            axis_where = _where(where, "grid", axis)
            _axis(axis, axis_where)
            if not isinstance(axis_values, list) or not 0 < len(axis_values) \
                    <= MAX_AXIS_VALUES:
                raise SweepSpecError(f"{axis_where}: expected a list of 1 to "
                                     f"{MAX_AXIS_VALUES} values, got {axis_values!r:.60}")
            checked = [_parameter(axis, v, f"{axis_where}[{i}]")
                       for i, v in enumerate(axis_values)]
            if len(set(checked)) != len(checked):
                raise SweepSpecError(f"{axis_where}: a value is given twice")
            axes.append(axis)
            values.append(checked)
        count = math.prod(len(v) for v in values)
        if count > MAX_CASES:
            raise SweepSpecError(f"{where}.grid: {count} cases, more than the cap of "
                                 f"{MAX_CASES}")
        return name, kind, tuple(axes), fixed, [
            {**fixed, **dict(zip(axes, combination))}
            for combination in itertools.product(*values)]
    _known(body, ("samples", "seed", "ranges"), _where(where, kind))
    samples = body.get("samples")
    if isinstance(samples, bool) or not isinstance(samples, int) \
            or not 1 <= samples <= MAX_CASES:
        raise SweepSpecError(f"{where}.latin_hypercube.samples: expected an integer in "
                             f"[1, {MAX_CASES}], got {samples!r:.60}")
    seed = body.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2 ** 63:
        raise SweepSpecError(f"{where}.latin_hypercube.seed: expected a non-negative "
                             f"integer, got {seed!r:.60}")
    ranges = _mapping(body.get("ranges"), f"{where}.latin_hypercube.ranges")
    if not ranges:
        raise SweepSpecError(f"{where}.latin_hypercube.ranges: expected at least one "
                             "parameter")
    axes, bounds = [], []
    for axis, pair in ranges.items():
        axis_where = _where(where, "latin_hypercube.ranges", axis)
        _axis(axis, axis_where)
        if not isinstance(pair, list) or len(pair) != 2:
            raise SweepSpecError(f"{axis_where}: expected [low, high], got {pair!r:.60}")
        low, high = (_parameter(axis, v, f"{axis_where}[{i}]") for i, v in enumerate(pair))
        if not low < high:
            raise SweepSpecError(f"{axis_where}: expected low < high, got [{low:g}, "
                                 f"{high:g}]")
        axes.append(axis)
        bounds.append((low, high))
    # One sample in each of `samples` equal strata of every axis, the strata paired at
    # random: every value of each axis is covered evenly whatever the number of axes.
    generator = np.random.default_rng(seed)
    columns = []
    for low, high in bounds:
        strata = generator.permutation(samples) + generator.random(samples)
        # Rounded so that the values, and so the case ids, survive a trip through text.
        columns.append([float(f"{low + (high - low) * s / samples:.6g}") for s in strata])
    return name, kind, tuple(axes), fixed, [{**fixed, **dict(zip(axes, row))}
                                            for row in zip(*columns)]


def _gait_speed(gait_file: str, where: str) -> float:
    from biped_controller.gait_file import load_gait

    measured = load_gait(gait_file).measured or {}
    speed = measured.get("speed")
    if not isinstance(speed, (int, float)) or not speed > 0:
        raise SweepSpecError(f"{where}: {gait_file} has no measured speed (run `biped gait "
                             "verify` on it, or `biped gait optimize` to make it)")
    return float(speed)


def _file_digest(path: str) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def distance_travelled(speed_profile: list, t: float) -> float:
    """
    Return how far [m] the leader has gone along its path at time t [s].

    It uses the interpolation of the leader's trajectory (the same object, on a straight
    path).
    """
    from leader_node.core.trajectory import IntendedTrajectory

    return float(IntendedTrajectory([[0.0, 0.0], [1.0, 0.0]], speed_profile, 0.0)(t)
                 .position[0])


def speed_profile(gait_speed: float, p: dict) -> list:
    """[[t, v], ...]: the gait's speed, then ``speed_ratio`` times it."""
    start, end = p["speed_change_start"], p["speed_change_start"] + p["speed_change_duration"]
    final = p["speed_ratio"] * gait_speed
    if start > 0.0:
        return [[0.0, gait_speed], [start, gait_speed], [end, final]]
    return [[0.0, gait_speed], [end, final]]


def turn_path(distance: float, angle: float, radius: float) -> list:
    """
    Return the waypoints [[x, y], ...] [m] of a turn.

    Along +x for ``distance``, then an arc of ``radius`` through ``angle`` [rad] (+ to the
    left), then straight on.

    The leader's path is a cubic spline through the waypoints, so the arc and the metre on
    either side of it are sampled finely (5 degrees of arc, at most 0.1 m) for the spline to
    keep to the arc's curvature; collinear points far before it keep the count small.
    """
    spacing = min(0.1, radius * math.radians(5.0))
    coarse_end = max(0.0, distance - 1.0)
    straight = list(np.arange(0.0, coarse_end, 0.25)) + list(
        np.arange(coarse_end, distance, spacing))
    points = [[float(x), 0.0] for x in straight] + [[float(distance), 0.0]]
    sign, sweep = (1.0 if angle >= 0 else -1.0), abs(angle)
    if sweep > 0.0:
        count = max(2, math.ceil(sweep * radius / spacing))
        for k in range(1, count + 1):
            phi = sweep * k / count
            points.append([distance + radius * math.sin(phi),
                           sign * radius * (1.0 - math.cos(phi))])
    heading = sign * sweep
    end = points[-1]
    for k in range(1, 11):
        along = k * max(spacing, 0.1)
        points.append([end[0] + along * math.cos(heading), end[1] + along * math.sin(heading)])
    return points


def case_scenario(spec_fields: dict, p: dict) -> dict:
    """Return the scenario of one case, as ``scenario_from_dict`` takes it."""
    profile = speed_profile(spec_fields["gait_speed"], p)
    return {
        "scenario": spec_fields["name"],
        "gait": spec_fields["gait"],
        "duration": spec_fields["duration"],
        "control_rate": spec_fields["control_rate"],
        "leader": {
            "stiffness": p["stiffness"], "damping": p["damping"],
            "path": {"waypoints": turn_path(distance_travelled(profile, p["turn_start"]),
                                            math.radians(p["turn_angle"]),
                                            p["turn_radius"])},
            "speed": profile,
        },
        "obstacles": [],
    }


def _case_id(fields: dict, p: dict) -> str:
    """
    Return a digest of what sets a case's result.

    That is the gait file's bytes, rate, duration and the parameters. Resuming skips a case
    only if all of them are the same.
    """
    identity = {"gait": fields["gait_digest"], "control_rate": fields["control_rate"],
                "duration": fields["duration"], **{k: p[k] for k in PARAMETERS}}
    return hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()[:16]


def _short(p: dict, keys) -> str:
    return ", ".join(f"{k} = {p[k]:g}" for k in keys)


def spec_from_dict(data, source: str = "<spec>", base_dir: Path | None = None,
                   text: str = "") -> SweepSpec:
    """
    Check a spec and build every case's scenario.

    Refuse it, naming the field, if anything is wrong, before any case runs.
    """
    data = _mapping(data, "top level")
    top = ("sweep", "gait", "duration", "control_rate", "follow", "base", "grids",
           "reference")
    _known(data, top, "")
    name = _name(data.get("sweep", "sweep"), "sweep")
    gait = data.get("gait", "default")
    if not isinstance(gait, str) or not gait:
        raise SweepSpecError(f"gait: expected a file name or 'default', got {gait!r:.60}")
    if gait != "default" and base_dir is not None and not Path(gait).is_absolute():
        gait = str((base_dir / gait).resolve())
    if "duration" not in data:
        raise SweepSpecError("duration: missing (sim time of each case [s])")
    # The scenario check (below, per case) holds them to the plant's ranges; here only
    # their type, so that the message names the sweep's field.
    duration = _number(data["duration"], "duration", 0.0, math.inf, "s", low_open=True)
    control_rate = _number(data.get("control_rate", 1000.0), "control_rate", 0.0, math.inf,
                           "Hz", low_open=True)
    follow = _mapping(data.get("follow", {}), "follow")
    _known(follow, ("speed_tolerance", "heading_tolerance"), "follow")
    speed_tolerance = _number(follow.get("speed_tolerance", 0.05), "follow.speed_tolerance",
                              0.0, 10.0, low_open=True)
    heading_tolerance = _number(follow.get("heading_tolerance", 0.1),
                                "follow.heading_tolerance", 0.0, math.pi, "rad",
                                low_open=True)
    base = {key: p.default for key, p in PARAMETERS.items()}
    for key, value in _mapping(data.get("base", {}), "base").items():
        base[key] = _parameter(key, value, f"base.{key}")
    grids_data = data.get("grids")
    if not isinstance(grids_data, list) or not grids_data:
        raise SweepSpecError("grids: expected a list of at least one grid or "
                             "latin_hypercube")
    reference = None
    if "reference" in data:
        ref = _mapping(data["reference"], "reference")
        label = ref.get("label", "reference")
        if not isinstance(label, str) or not 0 < len(label) <= MAX_NAME_LENGTH:
            raise SweepSpecError(f"reference.label: expected a short text, got {label!r:.60}")
        reference = {"label": label, **base}
        for key, value in ref.items():
            if key != "label":
                reference[key] = _parameter(key, value, f"reference.{key}")

    # The gait and its speed, through the scenario reader's own check of the gait field.
    try:
        gait_file = scenario_from_dict(
            {"gait": gait, "duration": 1.0, "control_rate": 1000.0,
             "leader": {"stiffness": 10.0, "damping": 2.0,
                        "path": {"waypoints": [[0.0, 0.0], [1.0, 0.0]]},
                        "speed": [[0.0, 1.0]]}}, base_dir).gait
    except ScenarioError as err:
        raise SweepSpecError(str(err)) from None
    fields = {"name": name, "gait": gait, "duration": duration, "control_rate": control_rate,
              "gait_speed": _gait_speed(gait_file, "gait"), "gait_digest":
              _file_digest(gait_file)}

    grids, cases, names = [], {}, set()
    for i, entry in enumerate(grids_data):
        where = f"grids[{i}]"
        grid_name, kind, axes, fixed, overrides = _grid_cases(entry, i)
        both = sorted(set(fixed) & set(axes))
        if both:
            raise SweepSpecError(f"{where}.fixed: {', '.join(both)} is swept by the grid too")
        if grid_name in names:
            raise SweepSpecError(f"{where}.name: {grid_name!r} names another grid too")
        names.add(grid_name)
        ids = []
        for k, override in enumerate(overrides):
            p = {**base, **override}
            case_id = _case_id(fields, p)
            ids.append(case_id)
            if case_id in cases:
                # The same case in two grids (their crossing) runs once.
                previous = cases[case_id]
                cases[case_id] = Case(case_id, previous.parameters,
                                      previous.grids + (grid_name,), previous.scenario)
                continue
            scenario = case_scenario(fields, p)
            try:
                scenario_from_dict(scenario, base_dir)
            except ScenarioError as err:
                raise SweepSpecError(f"{where} ({grid_name}): case {k} ({_short(p, axes)}) "
                                     f"makes a scenario the plant or leader refuses: "
                                     f"{err}") from None
            cases[case_id] = Case(case_id, p, (grid_name,), scenario)
        grids.append(Grid(grid_name, kind, axes, tuple(ids), fixed))
        if len(cases) > MAX_CASES:
            raise SweepSpecError(f"grids: more than the cap of {MAX_CASES} cases")
    ordered = tuple(cases.values())
    return SweepSpec(name=name, source=source, text=text, gait=gait,
                     gait_speed=fields["gait_speed"], duration=duration,
                     control_rate=control_rate, speed_tolerance=speed_tolerance,
                     heading_tolerance=heading_tolerance, base=base, grids=tuple(grids),
                     cases=ordered, reference=reference,
                     by_id={case.case_id: case for case in ordered})


def load_spec(path: str | Path | None = None) -> SweepSpec:
    """Read and check a sweep spec (default: the shipped envelope spec)."""
    from biped_description.resources import share_path

    path = Path(path) if path else share_path("biped_bringup", DEFAULT_SPEC)
    try:
        text = read_text(path)
        data = parse(text)
        if data is None:
            raise SweepSpecError("empty: no fields")
        return spec_from_dict(data, str(path.resolve()), path.resolve().parent, text)
    except (FieldError, SweepSpecError) as err:
        raise SweepSpecError(f"{path}: {err}") from None


# -- one case ---------------------------------------------------------------------------------

class PushedLeader:
    """
    A leader whose force on the hand has a constant push [N] (odom axes) added.

    That is what a collaborator leaning on the object does while steering. Everything else
    is the wrapped leader's.
    """

    def __init__(self, leader, push):
        self.leader = leader
        self.push = np.array([push[0], push[1], 0.0], dtype=float)

    def force(self, t: float, hand_position, hand_velocity) -> np.ndarray:
        return self.leader.force(t, hand_position, hand_velocity) + self.push

    def intended(self, t: float, hand_position):
        return self.leader.intended(t, hand_position)


@functools.lru_cache(maxsize=1)
def _biped():
    from biped_description.model import load_biped

    return load_biped()


#: Failures found before the tick's end state exists: that tick has no ground reaction.
_NO_END_STATE = ("torque_limit", "impact_impulse", "no_liftoff")


def margins(biped, result) -> dict:
    """
    Return the smallest margin over the walk of each check the plant makes every tick.

    They are what the plant checked, recomputed from the recorded series
    (``walk(record=True)``).

    torque [N m]: limit - |torque| over joints and ticks (and the joint); friction [N]:
    mu F_z - |F_xy| of the ground reaction at each tick's end; normal force [N]: F_z there;
    theta rate [rad/s]: -dtheta/dt there; hand force [N]: the largest |F_e|.
    """
    from biped_description.joints import PHYSICAL_JOINTS, joint_torque_limits
    from biped_description.kinematics import theta_rate
    from biped_sim.core.integrator import HybridPlant, PlantState

    series = result.series
    torques, forces = series["joint_torques"], series["force"]
    limits = joint_torque_limits(biped.params)
    slack = limits - np.abs(torques)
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
        friction.append(mu * grf[2] - math.hypot(grf[0], grf[1]))
        normal.append(grf[2])
        rate.append(-theta_rate(dq))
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
            leader = PushedLeader(scenario_leader(scenario), (p["push_x"], p["push_y"]))
        result, leader = walk_scenario(scenario, biped, record=True, leader=leader)
        failure = result.failure
        row.update(outcome="completed" if failure is None else "failed",
                   failure_reason=failure.reason.value if failure else "",
                   failure_time=failure.time if failure else math.nan,
                   failure_message=failure.message if failure else "",
                   steps=sum(1 for step in result.steps if step.failure is None),
                   sim_time=float(result.final.t))
        row.update(following(result, leader, payload["speed_tolerance"],
                             payload["heading_tolerance"]))
        row.update(margins(biped, result))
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


# -- the results ------------------------------------------------------------------------------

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
_KINDS = {column.name: column.kind for column in COLUMNS}


def _to_text(kind: str, value) -> str:
    if kind == "float":
        return "" if value is None or math.isnan(value) else repr(float(value))
    if kind == "bool":
        return "true" if value else "false"
    return str(value)


def _from_text(kind: str, text: str):
    if kind == "float":
        return math.nan if text == "" else float(text)
    if kind == "int":
        return int(text) if text else 0
    if kind == "bool":
        if text not in ("true", "false"):
            raise ValueError(f"expected true or false, got {text!r}")
        return text == "true"
    return text


class Journal:
    """
    ``cases.csv``: one line per finished case, appended and flushed to disk as it finishes.

    Nothing finished is thus lost when the sweep stops, however it stops.

    A line is written with a single ``write`` of the whole line; a power cut can still
    leave the last one cut short, and opening the journal drops such a tail.
    """

    def __init__(self, path: Path):
        self.path = path
        self.rows = {}
        header = ",".join(COLUMN_NAMES) + "\n"
        if not path.exists() or path.stat().st_size == 0:
            path.write_text(header)
        else:
            self._read(header)
        self._file = open(path, "a", encoding="utf-8", newline="")

    def _read(self, header: str) -> None:
        content = self.path.read_text(encoding="utf-8")
        if not content.startswith(header):
            raise SweepError(f"{self.path}: its columns are not this version's "
                             f"({content.splitlines()[0][:80]}...); choose another --out")
        complete = content[:content.rfind("\n") + 1]
        if len(complete) != len(content):
            with open(self.path, "r+", encoding="utf-8") as file:
                file.truncate(len(complete.encode("utf-8")))
        for number, values in enumerate(csv.reader(io.StringIO(complete[len(header):])), 2):
            if len(values) != len(COLUMN_NAMES):
                raise SweepError(f"{self.path}: line {number} has {len(values)} fields, not "
                                 f"{len(COLUMN_NAMES)}; move the file away to start again")
            try:
                row = {name: _from_text(_KINDS[name], text)
                       for name, text in zip(COLUMN_NAMES, values)}
            except ValueError as err:
                raise SweepError(f"{self.path}: line {number}: {err}") from None
            self.rows[row["case_id"]] = row

    def append(self, row: dict) -> None:
        buffer = io.StringIO()
        csv.writer(buffer, lineterminator="\n").writerow(
            [_to_text(_KINDS[name], row[name]) for name in COLUMN_NAMES])
        self._file.write(buffer.getvalue())
        self._file.flush()
        os.fsync(self._file.fileno())
        self.rows[row["case_id"]] = row

    def close(self) -> None:
        self._file.close()


def write_parquet(rows: list, path: Path) -> None:
    """Write the rows as a typed Parquet table, each column's unit and meaning in its metadata."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    types = {"str": pa.string(), "float": pa.float64(), "int": pa.int64(),
             "bool": pa.bool_()}
    schema = pa.schema([pa.field(c.name, types[c.kind], metadata={
        "unit": c.unit, "meaning": c.meaning}) for c in COLUMNS])
    table = pa.Table.from_pylist(rows, schema=schema)
    temporary = path.with_suffix(".parquet.partial")
    pq.write_table(table, temporary)
    temporary.replace(path)


def read_results(out: str | Path) -> list:
    """Read the rows of a sweep's results directory (its journal, which is always complete)."""
    journal_path = Path(out) / "cases.csv"
    if not journal_path.exists():
        raise SweepError(f"{out}: no cases.csv (not a sweep's results directory)")
    journal = Journal(journal_path)
    journal.close()
    return list(journal.rows.values())


# -- progress ---------------------------------------------------------------------------------

def _duration_text(seconds: float) -> str:
    seconds = int(round(seconds))
    return f"{seconds // 60}m{seconds % 60:02d}s" if seconds >= 60 else f"{seconds}s"


class Progress:
    """
    A progress line on stderr: cases done, failures so far, elapsed time and time left.

    On a terminal it redraws one line; otherwise it prints a line every 5% or 30 s.
    """

    def __init__(self, total: int, skipped: int, stream=None, enabled: bool = True):
        self.total, self.done, self.failed, self.not_followed = total, 0, 0, 0
        self.skipped = skipped
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.tty = enabled and hasattr(self.stream, "isatty") and self.stream.isatty()
        self.started = time.monotonic()
        self._printed_at, self._printed_done = 0.0, -1

    def add(self, row: dict) -> None:
        self.done += 1
        self.failed += row["outcome"] != "completed"
        self.not_followed += not row["followed"]
        self.show()

    def text(self) -> str:
        elapsed = time.monotonic() - self.started
        left = (f"about {_duration_text(elapsed / self.done * (self.total - self.done))} "
                "left" if self.done else "time left: after the first case")
        width = 24
        filled = width * self.done // max(self.total, 1)
        return (f"biped sweep: [{'#' * filled}{'.' * (width - filled)}] {self.done}/"
                f"{self.total} cases, {self.failed} failed, {self.not_followed} not "
                f"followed, {_duration_text(elapsed)} elapsed, {left}")

    def show(self, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if self.tty:
            if force or now - self._printed_at >= 0.5 or self.done != self._printed_done:
                self.stream.write("\r" + self.text() + "\033[K")
                self.stream.flush()
                self._printed_at, self._printed_done = now, self.done
            return
        step = max(1, self.total // 20)
        if self.done != self._printed_done and (force or self.done % step == 0
                                                or self.done == self.total
                                                or now - self._printed_at >= 30.0):
            print(self.text(), file=self.stream, flush=True)
            self._printed_at, self._printed_done = now, self.done

    def close(self) -> None:
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()


# -- running ----------------------------------------------------------------------------------

def _say(text: str, quiet: bool = False) -> None:
    if not quiet:
        print(text, file=sys.stderr, flush=True)


def _run_serial(payloads, record) -> None:
    for payload in payloads:
        record(run_case(payload))


def _probe_worker() -> dict:
    """Probe what a worker can run: import the sweep's code and find the default gait."""
    from biped_controller.gait_file import default_gait_file

    return {"python": sys.version.split()[0], "gait_digest": _file_digest(
        str(default_gait_file()))}


def _run_on_dask(client, payloads, record, progress, quiet: bool) -> None:
    from distributed import wait
    from distributed.client import FutureCancelledError

    futures = {}
    for payload in payloads:
        future = client.submit(run_case, payload, key=f"biped-case-{payload['case_id']}",
                               pure=False)
        futures[future] = payload
    pending = set(futures)
    quiet_since = None
    while pending:
        try:
            finished, pending = wait(pending, timeout=1.0, return_when="FIRST_COMPLETED")
        except TimeoutError:
            finished = set()
        for future in finished:
            payload = futures.pop(future)
            if future.status == "finished":
                record(future.result())
                continue
            try:
                error = future.exception()
            except FutureCancelledError as err:
                raise SweepError(f"the cluster cancelled case {payload['case_id']} (lost "
                                 f"the scheduler?): {err}") from None
            if type(error).__name__ == "KilledWorker":
                record(lost_case_row(payload, "worker_died", str(error)))
            else:
                record(lost_case_row(payload, "crashed", f"{type(error).__name__}: {error}"))
        progress.show()
        workers = len(client.nthreads()) if pending else 1
        if workers == 0:
            quiet_since = quiet_since or time.monotonic()
            if time.monotonic() - quiet_since > WORKER_TIMEOUT:
                raise SweepError(f"the cluster has had no worker for {WORKER_TIMEOUT:g} s; "
                                 "start some (`dask worker ADDRESS --nthreads 1`) and run "
                                 "the same command again to resume")
        else:
            quiet_since = None


def connect(scheduler: str, timeout: float = CONNECT_TIMEOUT):
    """
    Connect a client to the scheduler at ``scheduler``.

    The scheduler must answer within ``timeout`` [s] and have a worker that runs this
    project's code within WORKER_TIMEOUT.
    """
    from distributed import Client

    address = scheduler if "://" in scheduler else f"tcp://{scheduler}"
    try:
        client = Client(address, timeout=timeout)
    except (OSError, TimeoutError) as err:
        raise SweepError(f"--scheduler {scheduler}: no Dask scheduler answered within "
                         f"{timeout:g} s ({' '.join(str(err).split())}); start one with "
                         "`dask scheduler`, or leave out --scheduler to run on this "
                         "machine's cores") from None
    except ValueError as err:
        raise SweepError(f"--scheduler {scheduler}: not an address ({err}); expected "
                         "tcp://HOST:PORT") from None
    try:
        client.wait_for_workers(1, timeout=WORKER_TIMEOUT)
    except TimeoutError:
        client.close()
        raise SweepError(f"--scheduler {scheduler}: the scheduler answers but has no worker "
                         f"after {WORKER_TIMEOUT:g} s; start some with `dask worker "
                         f"{address} --nthreads 1`") from None
    return client


def local_cluster(workers: int):
    """
    Start an embedded cluster on this machine, on loopback only, without a dashboard.

    It has ``workers`` processes of one thread each (the walk is pure Python, so threads
    would only take turns).
    """
    import logging

    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address=None,
                           silence_logs=logging.ERROR)
    return cluster, Client(cluster)


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") \
        else os.cpu_count() or 1


@dataclass
class SweepReport:
    """
    What a sweep did.

    Cases in the spec, found done, run now; the rows in spec order; the files written; the
    wall time [s] of the run.
    """

    total: int
    skipped: int
    ran: int
    rows: list
    files: list
    wall_time: float
    envelope: list = field(default_factory=list)


def run_sweep(spec: SweepSpec, out: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, serial: bool = False, client=None,
              retry_crashed: bool = False, figures: bool = True, quiet: bool = False,
              on_row=None) -> SweepReport:
    """
    Run the cases of ``spec`` not yet in ``out/cases.csv`` and write the results.

    serial: in this process, one after another, without Dask; client: an existing
    ``distributed.Client`` to use (else ``scheduler``'s, else an embedded cluster of
    ``workers`` processes, one per core by default); retry_crashed: run again the cases
    recorded as crashed or worker_died; on_row(row): called after each case is recorded.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if spec.text and not (out / "spec.yaml").exists():
        (out / "spec.yaml").write_text(spec.text)
    journal = Journal(out / "cases.csv")
    started = time.perf_counter()
    try:
        redo = ("crashed", "worker_died") if retry_crashed else ()
        todo = [case for case in spec.cases if case.case_id not in journal.rows
                or journal.rows[case.case_id]["outcome"] in redo]
        skipped = len(spec.cases) - len(todo)
        progress = Progress(len(todo), skipped, enabled=not quiet)

        def record(row):
            journal.append(row)
            progress.add(row)
            if on_row is not None:
                on_row(row)

        payloads = [case_payload(spec, case) for case in todo]
        if skipped:
            _say(f"biped sweep: {skipped} of {len(spec.cases)} cases already in "
                 f"{journal.path}; running the other {len(todo)}", quiet)
        if payloads and serial:
            _say(f"biped sweep: {len(payloads)} cases, one after another in this process",
                 quiet)
            _run_serial(payloads, record)
        elif payloads:
            cluster = None
            if client is not None:
                own_client = False
            elif scheduler:
                client, own_client = connect(scheduler), True
            else:
                count = workers or default_workers()
                _say(f"biped sweep: starting a local Dask cluster of {count} worker "
                     f"process{'es' if count > 1 else ''} on 127.0.0.1", quiet)
                cluster, client = local_cluster(count)
                own_client = True
            try:
                probes = client.run(_probe_worker)
                digest = _probe_worker()["gait_digest"]
                if spec.gait == "default" and any(
                        probe["gait_digest"] != digest for probe in probes.values()):
                    raise SweepError("the workers' default gait differs from this "
                                     "machine's; install the same commit on every host")
                _say(f"biped sweep: {len(payloads)} cases on {len(probes)} workers "
                     f"({client.scheduler.address})", quiet)
                _run_on_dask(client, payloads, record, progress, quiet)
            finally:
                if own_client:
                    client.close()
                if cluster is not None:
                    cluster.close()
        progress.show(force=True)
        progress.close()
    finally:
        journal.close()
    wall = time.perf_counter() - started
    rows = [journal.rows[case.case_id] for case in spec.cases if case.case_id in journal.rows]
    files = [out / "cases.csv"]
    write_parquet(rows, out / "results.parquet")
    files.append(out / "results.parquet")
    envelope = describe_envelope(spec, rows)
    (out / "envelope.txt").write_text("\n".join(envelope) + "\n")
    files.append(out / "envelope.txt")
    if figures:
        from biped_bringup.sweep_figures import make_sweep_figures

        files += make_sweep_figures(spec, rows, out)
    return SweepReport(len(spec.cases), skipped, len(todo), rows, files, wall, envelope)


# -- what the results say ---------------------------------------------------------------------

def outcome_class(row: dict) -> str:
    """followed, completed (but not following), or what ended it."""
    if row["followed"]:
        return "followed"
    if row["outcome"] == "completed":
        return "not following"
    return row["failure_reason"] or row["outcome"]


def describe_envelope(spec: SweepSpec, rows: list) -> list:
    """
    Describe the envelope in lines of text.

    For each grid over speed_ratio and one other parameter: the band of speed ratios
    followed at each value of the other, and what ended the cases just outside it; and for
    each value of speed_ratio, the other parameter's followed range.
    """
    by_id = {row["case_id"]: row for row in rows}
    lines = []
    for grid in spec.grids:
        if grid.kind != "grid" or len(grid.axes) != 2 or "speed_ratio" not in grid.axes:
            continue
        other = grid.axes[1] if grid.axes[0] == "speed_ratio" else grid.axes[0]
        unit = PARAMETERS[other].unit
        cells = [(spec.by_id[i].parameters, by_id.get(i)) for i in grid.case_ids]
        lines.append(f"{grid.name}: speed_ratio x {other}")
        for value in sorted({p[other] for p, _ in cells}):
            line = sorted((p["speed_ratio"], row) for p, row in cells if p[other] == value
                          and row is not None)
            followed = [ratio for ratio, row in line if row["followed"]]
            text = f"  {other} = {value:g} {unit}: "
            if not followed:
                text += "followed at no speed ratio (" + ", ".join(
                    f"{ratio:g}: {outcome_class(row)}" for ratio, row in line) + ")"
            else:
                low, high = min(followed), max(followed)
                below = [row for ratio, row in line if ratio < low]
                above = [row for ratio, row in line if ratio > high]
                gaps = [ratio for ratio, row in line if low < ratio < high
                        and not row["followed"]]
                text += (f"followed for speed ratios {low:g} to {high:g} ("
                         f"{low * spec.gait_speed:.3f} to {high * spec.gait_speed:.3f} m/s)"
                         if low < high else f"followed at speed ratio {low:g} only")
                if below:
                    text += f"; below, {_edge(below[-1])}"
                if above:
                    text += f"; above, {_edge(above[0])}"
                if gaps:
                    text += f"; not followed inside the band at {', '.join(map(str, gaps))}"
            lines.append(text)
    return lines


def _edge(row: dict) -> str:
    what = outcome_class(row)
    if row["outcome"] == "failed":
        where = row["failure_message"].split(" torque")[0] if what == "torque_limit" else ""
        return (f"{row['speed_ratio']:g}: {what}{f' ({where})' if where else ''} at "
                f"{row['failure_time']:.2f} s")
    return f"{row['speed_ratio']:g}: {what}"


# -- the command ------------------------------------------------------------------------------

def sweep_command(args) -> int:
    """``biped sweep``: check the spec, run what is left of it, write the results."""
    import signal

    if args.workers is not None and args.workers < 1:
        print(f"biped sweep: --workers must be at least 1, got {args.workers}",
              file=sys.stderr)
        return 2
    if args.serial and (args.scheduler or args.workers):
        print("biped sweep: --serial runs in this process; --scheduler and --workers do "
              "not apply", file=sys.stderr)
        return 2
    spec = load_spec(args.spec)   # refused here, before any case starts
    out = Path(args.out) if args.out else Path("sweeps") / spec.name
    _say(f"biped sweep: {spec.name}: {len(spec.cases)} cases of {spec.duration:g} s "
         f"({len(spec.grids)} grid{'s' if len(spec.grids) > 1 else ''}), results in {out}")

    def stop(*_):
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, stop)
    try:
        report = run_sweep(spec, out, workers=args.workers, scheduler=args.scheduler,
                           serial=args.serial, retry_crashed=args.retry_crashed,
                           figures=not args.no_figures)
    except KeyboardInterrupt:
        print(f"\nbiped sweep: interrupted; the finished cases are in {out / 'cases.csv'}; "
              "run the same command again to go on", file=sys.stderr)
        return 130
    except SweepError as err:
        print(f"biped sweep: {err}", file=sys.stderr)
        return 2
    rows = report.rows
    counts = {}
    for row in rows:
        counts[outcome_class(row)] = counts.get(outcome_class(row), 0) + 1
    rate = f", {60.0 * report.ran / report.wall_time:.1f} cases/min" if report.ran else ""
    _say(f"biped sweep: {report.ran} cases run in {report.wall_time:.0f} s{rate}, "
         f"{report.skipped} found done; " + ", ".join(
             f"{count} {name}" for name, count in sorted(counts.items(),
                                                         key=lambda kv: -kv[1])))
    for line in report.envelope:
        print(line)
    _say("biped sweep: wrote " + ", ".join(str(path) for path in report.files))
    return 0
