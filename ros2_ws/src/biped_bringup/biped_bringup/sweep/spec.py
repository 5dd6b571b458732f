"""
The spec of a ``biped sweep``: which leaders to walk behind, as checked cases.

A spec (YAML, see ``config/sweeps/``) lays grids or Latin hypercubes over the leader's
parameters (:data:`PARAMETERS`: its final speed as a multiple of the gait's, a turn's angle
and radius, its stiffness K_L and damping N_L, a push on the hand) and over what a
real robot adds: noise on the joint velocities the controller measures, on every tick and
at each step's start, and link masses off the controller's model, drawn from a seed. Every case is
a scenario built by ``scenario_from_dict``, so it is checked like a user's file.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import hashlib
import itertools
import json
import math
from pathlib import Path

from biped_bringup.scenario import scenario_from_dict, ScenarioError, shipped_gait
from biped_description.fields import FieldError, listed, mapping, number, printable, shown
# The spec is read as scenarios are: size cap, YAML 1.2 numbers, duplicate keys refused.
from biped_description.yaml_file import parse, read_text
from leader_node.parameters import LEADER_PARAMETERS
import numpy as np

#: The shipped default spec, relative to the package's share directory.
DEFAULT_SPEC = "config/sweeps/envelope.yaml"
#: More cases than this in one spec are refused: the journal is read whole on resume.
MAX_CASES = 20000
MAX_GRIDS = 100
MAX_AXIS_VALUES = 1000
MAX_NAME_LENGTH = 100


class SweepSpecError(ValueError):
    """A sweep spec is malformed; the message names the field and the problem."""


# -- the leader's parameters ------------------------------------------------------------------

@dataclass(frozen=True)
class CaseParameter:
    """
    One parameter of a case, which a spec can set or sweep: its unit, range and default.

    Not a node's parameter (``biped_lockstep.parameters.Parameter``): the sweep makes a
    case's leader, pushes and noise from these.
    """

    unit: str
    low: float
    high: float
    default: float
    meaning: str
    low_open: bool = False
    integer: bool = False


#: Every parameter of a case. A case's leader starts along +x at the gait's own speed,
#: changes speed to ``speed_ratio`` times it, then turns; its impedance (paper eq. 2) is
#: K_L, N_L, and a push may be added to its force (constant once it has risen).
PARAMETERS = {
    "speed_ratio": CaseParameter(
        "-", 0.0, 10.0, 1.0, "the leader's final speed over the gait's speed"),
    "speed_change_start": CaseParameter(
        "s", 0.0, 3600.0, 1.0, "when the leader starts to change its speed"),
    "speed_change_duration": CaseParameter(
        "s", 0.0, 3600.0, 2.0, "how long the change of speed takes", low_open=True),
    "turn_angle": CaseParameter(
        "deg", -360.0, 360.0, 0.0, "the turn's angle, + to the left (0: no turn)"),
    "turn_radius": CaseParameter(
        "m", 0.05, 1000.0, 3.0, "the turn's radius"),
    "turn_start": CaseParameter(
        "s", 0.0, 3600.0, 3.0, "when the leader reaches the start of the turn"),
    **{name: CaseParameter(LEADER_PARAMETERS[name].unit, *LEADER_PARAMETERS[name].range,
                           LEADER_PARAMETERS[name].default, f"the leader's {meaning}")
       for name, meaning in (("stiffness", "stiffness K_L"), ("damping", "damping N_L"))},
    "push_x": CaseParameter(
        "N", -100.0, 100.0, 0.0, "a constant push on the hand along +x of odom"),
    "push_y": CaseParameter(
        "N", -100.0, 100.0, 0.0, "a constant push on the hand along +y of odom"),
    "push_rise": CaseParameter(
        "s", 0.0, 3600.0, 0.0, "how long the push takes to grow from zero to its value, "
        "linearly from the start (0: all of it at once)"),
    # What a real robot adds (biped_gait.robustness), drawn from random_seed.
    "velocity_noise": CaseParameter(
        "rad/s", 0.0, 10.0, 0.0, "standard deviation of Gaussian noise on each joint "
        "velocity the controller measures, every tick"),
    "impact_velocity_noise": CaseParameter(
        "rad/s", 0.0, 10.0, 0.0, "standard deviation of Gaussian noise on the joint "
        "velocities the controller sets the correction term h_c from at each step's start, "
        "and on nothing else"),
    "mass_error": CaseParameter(
        "-", 0.0, 0.5, 0.0, "the plant's link masses are off the controller's model by up "
        "to this fraction: each scaled by 1 + mass_error u, u uniform in [-1, 1] per link"),
    "random_seed": CaseParameter(
        "-", 0.0, 2.0 ** 31 - 1.0, 0.0, "seed of the case's noise and link mass factors (an "
        "integer): the same seed, the same draws", integer=True),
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
    # A part may be a key of the file: escaped, so that it cannot break the message's line.
    return ".".join(printable(p, 40) for p in parts if p != "")


def _number(value, where: str, low: float, high: float, unit: str = "",
            low_open: bool = False) -> float:
    # A pure number's unit "-" is left out of the message, as for the scenario's fields.
    return number(value, where, low, high, "" if unit == "-" else unit, low_open)


def _known(section: dict, allowed, where: str) -> None:
    extra = sorted(key if isinstance(key, str) else shown(key)
                   for key in section if key not in allowed)
    if extra:
        raise SweepSpecError(f"{where or 'top level'}: unknown field(s) {listed(extra)}"
                             f" (known: {', '.join(allowed)})")


def _parameter(name, value, where: str) -> float:
    if name not in PARAMETERS:
        raise SweepSpecError(f"{where}: unknown parameter {shown(name)} (known: "
                             f"{', '.join(PARAMETERS)})")
    p = PARAMETERS[name]
    checked = _number(value, where, p.low, p.high, p.unit, p.low_open)
    if p.integer and checked != int(checked):
        raise SweepSpecError(f"{where}: expected an integer, got {value!r:.60}")
    return checked


def _axis(name, where: str) -> str:
    if name not in PARAMETERS:
        raise SweepSpecError(f"{where}: unknown parameter (known: {', '.join(PARAMETERS)})")
    return name


def _name(value, where: str) -> str:
    if not isinstance(value, str) or not 0 < len(value) <= MAX_NAME_LENGTH \
            or not all(c.isalnum() or c in "-_." for c in value):
        raise SweepSpecError(f"{where}: expected a name of 1 to {MAX_NAME_LENGTH} letters, "
                             f"digits, '-', '_' or '.', got {shown(value)}")
    return value


def _grid_cases(entry, index: int) -> tuple[str, str, tuple, dict, list]:
    """
    Return (name, kind, axes, fixed, [parameter overrides ...]) of one entry of ``grids``.

    fixed: the parameters the grid sets apart from ``base`` without sweeping them.
    """
    where = f"grids[{index}]"
    entry = mapping(entry, where)
    kinds = [kind for kind in ("grid", "latin_hypercube") if kind in entry]
    if len(kinds) != 1:
        raise SweepSpecError(f"{where}: expected exactly one of grid or latin_hypercube")
    kind = kinds[0]
    _known(entry, ("name", "fixed", kind), where)
    name = _name(entry.get("name", f"grid{index}"), _where(where, "name"))
    fixed = {key: _parameter(key, value, _where(where, "fixed", key)) for key, value in
             mapping(entry.get("fixed", {}), f"{where}.fixed").items()}
    body = mapping(entry[kind], _where(where, kind))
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
                                     f"{MAX_AXIS_VALUES} values, got {shown(axis_values)}")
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
                             f"[1, {MAX_CASES}], got {shown(samples)}")
    seed = body.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2 ** 63:
        raise SweepSpecError(f"{where}.latin_hypercube.seed: expected a non-negative "
                             f"integer, got {shown(seed)}")
    ranges = mapping(body.get("ranges"), f"{where}.latin_hypercube.ranges")
    if not ranges:
        raise SweepSpecError(f"{where}.latin_hypercube.ranges: expected at least one "
                             "parameter")
    axes, bounds = [], []
    for axis, pair in ranges.items():
        axis_where = _where(where, "latin_hypercube.ranges", axis)
        _axis(axis, axis_where)
        if PARAMETERS[axis].integer:
            raise SweepSpecError(f"{axis_where}: an integer parameter is not sampled; give "
                                 "its values in a grid")
        if not isinstance(pair, list) or len(pair) != 2:
            raise SweepSpecError(f"{axis_where}: expected [low, high], got {shown(pair)}")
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


def file_digest(path: str) -> str:
    """Return a digest of a file's bytes; of a gait library's, with its gaits' too."""
    from biped_controller.gait_file import gait_files

    digest = hashlib.sha256()
    for file in gait_files(path):
        digest.update(Path(file).read_bytes())
    return digest.hexdigest()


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
    data = mapping(data, "top level")
    top = ("sweep", "gait", "duration", "control_rate", "follow", "base", "grids",
           "reference")
    _known(data, top, "")
    name = _name(data.get("sweep", "sweep"), "sweep")
    gait = data.get("gait", "default")
    if not isinstance(gait, str) or not gait:
        raise SweepSpecError(f"gait: expected a file name, a shipped gait's name or 'default', "
                             f"got {shown(gait)}")
    if gait != "default" and base_dir is not None and not Path(gait).is_absolute():
        beside = (base_dir / gait).resolve()
        shipped = None if beside.exists() else shipped_gait(gait)
        gait = str(shipped if shipped is not None else beside)
    if "duration" not in data:
        raise SweepSpecError("duration: missing (sim time of each case [s])")
    # The scenario check (below, per case) holds them to the plant's ranges; here only
    # their type, so that the message names the sweep's field.
    duration = _number(data["duration"], "duration", 0.0, math.inf, "s", low_open=True)
    control_rate = _number(data.get("control_rate", 1000.0), "control_rate", 0.0, math.inf,
                           "Hz", low_open=True)
    follow = mapping(data.get("follow", {}), "follow")
    _known(follow, ("speed_tolerance", "heading_tolerance"), "follow")
    speed_tolerance = _number(follow.get("speed_tolerance", 0.05), "follow.speed_tolerance",
                              0.0, 10.0, low_open=True)
    heading_tolerance = _number(follow.get("heading_tolerance", 0.1),
                                "follow.heading_tolerance", 0.0, math.pi, "rad",
                                low_open=True)
    base = {key: p.default for key, p in PARAMETERS.items()}
    for key, value in mapping(data.get("base", {}), "base").items():
        base[key] = _parameter(key, value, _where("base", key))
    grids_data = data.get("grids")
    if not isinstance(grids_data, list) or not grids_data:
        raise SweepSpecError("grids: expected a list of at least one grid or "
                             "latin_hypercube")
    reference = None
    if "reference" in data:
        ref = mapping(data["reference"], "reference")
        label = ref.get("label", "reference")
        if not isinstance(label, str) or not 0 < len(label) <= MAX_NAME_LENGTH:
            raise SweepSpecError(f"reference.label: expected a short text, got {shown(label)}")
        reference = {"label": label, **base}
        for key, value in ref.items():
            if key != "label":
                reference[key] = _parameter(key, value, _where("reference", key))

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
              file_digest(gait_file)}

    if len(grids_data) > MAX_GRIDS:
        raise SweepSpecError(f"grids: {len(grids_data)} grids, more than the cap of "
                             f"{MAX_GRIDS}")
    # Every grid's cases are made and counted before any is checked: checking one takes
    # milliseconds (it builds the case's scenario as a user's file is built), so a short
    # spec of too many cases must be refused by its count first.
    laid_out, names, unique = [], set(), set()
    for i, entry in enumerate(grids_data):
        where = f"grids[{i}]"
        grid_name, kind, axes, fixed, overrides = _grid_cases(entry, i)
        both = sorted(set(fixed) & set(axes))
        if both:
            raise SweepSpecError(f"{where}.fixed: {', '.join(both)} is swept by the grid too")
        if grid_name in names:
            raise SweepSpecError(f"{where}.name: {grid_name!r} names another grid "
                                 "too")
        names.add(grid_name)
        ids = [_case_id(fields, {**base, **override}) for override in overrides]
        unique.update(ids)
        if len(unique) > MAX_CASES:
            raise SweepSpecError(f"grids: more than the cap of {MAX_CASES} cases (the first "
                                 f"{i + 1} grid(s) make {len(unique)})")
        laid_out.append((where, grid_name, kind, axes, fixed, overrides, ids))

    grids, cases = [], {}
    for where, grid_name, kind, axes, fixed, overrides, ids in laid_out:
        for k, (override, case_id) in enumerate(zip(overrides, ids)):
            p = {**base, **override}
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
    ordered = tuple(cases.values())
    return SweepSpec(name=name, source=source, text=text, gait=gait,
                     gait_speed=fields["gait_speed"], duration=duration,
                     control_rate=control_rate, speed_tolerance=speed_tolerance,
                     heading_tolerance=heading_tolerance, base=base, grids=tuple(grids),
                     cases=ordered, reference=reference,
                     by_id={case.case_id: case for case in ordered})


def load_spec(path: str | Path | None = None, gait: str | None = None) -> SweepSpec:
    """
    Read and check a sweep spec (default: the shipped envelope spec).

    gait: instead of the spec's own, a gait file or a shipped gait's name; the sweep's name
    then ends with the gait's (``envelope-nominal``), so that its results go apart.
    """
    from biped_description.resources import share_path

    path = Path(path) if path else share_path("biped_bringup", DEFAULT_SPEC)
    try:
        text = read_text(path)
        data = parse(text)
        if data is None:
            raise SweepSpecError("empty: no fields")
        if gait is not None and isinstance(data, dict):
            data = {**data, "gait": gait,
                    "sweep": f"{data.get('sweep', path.stem)}-{Path(gait).stem}"}
        return spec_from_dict(data, str(path.resolve()), path.resolve().parent, text)
    except (FieldError, SweepSpecError) as err:
        raise SweepSpecError(f"{path}: {err}") from None
