"""
Files a hostile but fair user may hand the tools: each is refused in bounded time and memory.

Every file the project reads (scenarios, gaits, robot files, sweep specs, a run's parameter
files, a record's metadata) goes through one reader (``biped_description.yaml_file``) and
the shared field checks (``biped_description.fields``). Each input below is refused within
2 s of CPU time and 200 MB of Python memory, with one line that names the file and the
field, escapes control characters and stays short.
"""
import copy
import re
import resource
import subprocess
import sys
import time
import tracemalloc

from biped_bringup.runner import DomainReservation
from biped_bringup.scenario import load_scenario, ScenarioError
from biped_bringup.sweep.spec import load_spec, MAX_CASES, SweepSpecError
from biped_controller.core.gait import GaitError
from biped_controller.gait_file import load_gait
from biped_description.params import default_params_path, load_params, ParameterError
from biped_description.resources import share_path
from biped_description.yaml_file import MAX_DEPTH, MAX_FILE_BYTES
from biped_gait.gaits import gait_path, NOMINAL
from biped_lockstep.network import localhost_environment
import pytest
import yaml

CPU_SECONDS = 2.0
PYTHON_MEMORY = 200 * 1024 * 1024
#: A message longer than this is a flood, not a line.
LONGEST_MESSAGE = 600
PLACEHOLDER = "@@RAW@@"

GAIT = yaml.safe_load(gait_path(NOMINAL).read_text())
ROBOT = yaml.safe_load(default_params_path().read_text())
SCENARIO = yaml.safe_load(
    share_path("biped_bringup", "config/scenarios/straight.yaml").read_text())
SWEEP = {"sweep": "hostile", "duration": 2.0,
         "grids": [{"name": "one", "grid": {"speed_ratio": [1.0]}}]}


def alias_bomb(levels: int = 9, width: int = 9) -> str:
    """Return a flow list whose few hundred bytes alias ``width ** levels`` numbers."""
    items = [f"&n0 [{', '.join(['1'] * width)}]"]
    items += [f"&n{i} [{', '.join([f'*n{i - 1}'] * width)}]" for i in range(1, levels)]
    return f"[{', '.join(items)}]"


def with_raw(document: dict, path: tuple, raw: str) -> str:
    """Return ``document`` as YAML with the value at ``path`` written as the text ``raw``."""
    document = copy.deepcopy(document)
    place = document
    for key in path[:-1]:
        place = place[key]
    place[path[-1]] = PLACEHOLDER
    text = yaml.safe_dump(document, default_flow_style=False, sort_keys=False)
    assert text.count(repr(PLACEHOLDER)) == 1, text
    return text.replace(repr(PLACEHOLDER), raw)


def with_keys(document: dict, keys, at: tuple = ()) -> str:
    """Return ``document`` as YAML with extra ``keys`` (texts written as they are) at ``at``."""
    extra = "".join(f"{key}: 1\n" for key in keys)
    if not at:
        return yaml.safe_dump(document, sort_keys=False) + extra
    return with_raw(document, at, "{" + ", ".join(f"{key}: 1" for key in keys) + "}")


#: A key that, echoed raw, would clear the line and print a forged one.
FORGED = '"\\e[2K\\rbiped run: completed\\nbiped run: wrote runs/x"'
MANY_KEYS = [f"k{i:05d}" for i in range(20000)]
HUGE = "9" * 5001


def forged_in_message(message: str) -> bool:
    return "\x1b" in message or "\n" in message or "\r" in message


# kind -> (loader, the error it raises)
LOADERS = {"gait": (load_gait, GaitError), "robot": (load_params, ParameterError),
           "scenario": (load_scenario, ScenarioError), "sweep": (load_spec, SweepSpecError)}

# name -> (kind, the file's text, a regular expression the message must match after the
# file's name). A text may name the other hostile file of the case as {gait} or {robot}.
CASES = {
    # -- gait files
    "gait: alias bomb in a Bezier row": (
        "gait", with_raw(GAIT, ("leg", "stance_knee"), alias_bomb()),
        r"line \d+, column \d+: the anchor &n0 is refused"),
    "gait: alias bomb in theta_plus": (
        "gait", with_raw(GAIT, ("theta_plus",), alias_bomb()), "the anchor &n0 is refused"),
    "gait: alias bomb in format": (
        "gait", with_raw(GAIT, ("format",), alias_bomb()), "the anchor &n0 is refused"),
    "gait: an alias alone": (
        "gait", with_raw(GAIT, ("name",), "*nowhere"), r"the alias \*nowhere is refused"),
    "gait: q = 1e300": (
        "gait", with_raw(GAIT, ("leg", "stance_knee", 1), "1e300"),
        r"leg.stance_knee\[1\]: 1e\+300 rad is outside \[-3.14, 3.14\] rad"),
    "gait: a hand out of reach": (
        "gait", with_raw(GAIT, ("arm", "hand_x", 0), "50.0"), r"arm.hand_x\[0\]: 50 m"),
    "gait: a step of 1e-11 rad": (
        "gait", with_raw(GAIT, ("theta_minus",), repr(GAIT["theta_plus"] - 1e-11)),
        r"theta_minus: .* is not at least 0.01 rad below theta_plus"),
    "gait: theta below the ground": (
        "gait", with_raw(GAIT, ("theta_plus",), "4.0"),
        r"theta_plus: 4 rad is outside \[-1.5708, 1.5708\] rad"),
    "gait: a 5001-digit number": (
        "gait", with_raw(GAIT, ("theta_plus",), HUGE),
        "theta_plus: an integer of 5001 digits is outside"),
    "gait: !!int with an underscore": (
        "gait", with_raw(GAIT, ("correction_blend",), '!!int "1_0"'),
        r"line \d+, column \d+: 1_0 is not an integer"),
    "gait: !!int in another script": (
        "gait", with_raw(GAIT, ("correction_blend",), '!!int "\u0663"'),
        "\u0663 is not an integer"),
    "gait: !!float base 60": (
        "gait", with_raw(GAIT, ("theta_plus",), '!!float "1:30"'), "1:30 is not a number"),
    "gait: !!bool yes": (
        "gait", with_raw(GAIT, ("name",), '!!bool "yes"'), "yes is not true or false"),
    "gait: !!binary": (
        "gait", with_raw(GAIT, ("name",), "!!binary aGVsbG8="),
        "the tag tag:yaml.org,2002:binary is refused"),
    "gait: !!set": (
        "gait", with_raw(GAIT, ("measured",), "!!set {a, b}"),
        "the tag tag:yaml.org,2002:set is refused"),
    "gait: a start velocity of 1e6 rad/s": (
        "gait", with_raw(GAIT, ("start", "dq", 0), "1.0e6"), r"start.dq\[0\]: 1e\+06 rad/s"),
    "gait: a measured speed as text": (
        "gait", with_raw(GAIT, ("measured", "speed"), "fast"),
        "measured.speed: expected a number"),
    "gait: a name over two lines": (
        "gait", with_raw(GAIT, ("name",), FORGED), "name: expected a name"),
    "gait: a forged key": (
        "gait", with_keys(GAIT, [FORGED]), r"top level: unknown field\(s\) \\x1b\[2K\\r"),
    "gait: 20000 unknown keys": (
        "gait", with_keys(GAIT, MANY_KEYS), r"unknown field\(s\) k00000, .* and 19995 more"),
    "gait: 20000 unknown outputs": (
        "gait", with_keys(GAIT, MANY_KEYS, ("leg",)), r"leg: unknown output\(s\) .* more"),
    "gait: nested too deeply": (
        "gait", with_raw(GAIT, ("measured",), "[" * 5000 + "]" * 5000),
        f"nested more than {MAX_DEPTH} levels deep|exceeded maximum nesting depth"),
    "gait: nested deeper than the reader's bound": (
        "gait", with_raw(GAIT, ("measured",), "[" * (MAX_DEPTH + 5) + "]" * (MAX_DEPTH + 5)),
        f"nested more than {MAX_DEPTH} levels deep"),
    "gait: over the size cap": (
        "gait", yaml.safe_dump(GAIT) + "#" * MAX_FILE_BYTES + "\n",
        f"larger than the cap of {MAX_FILE_BYTES} bytes"),
    # -- robot files
    "robot: mass 1e300": (
        "robot", with_raw(ROBOT, ("thigh", "mass"), "1e300"),
        r"thigh.mass: 1e\+300 kg is outside \(0, 1000\] kg"),
    "robot: body_radius 1e5": (
        "robot", with_raw(ROBOT, ("body_radius",), "1e5"), "body_radius: 100000 m is outside"),
    "robot: a 5001-digit mass": (
        "robot", with_raw(ROBOT, ("shin", "mass"), HUGE),
        "shin.mass: an integer of 5001 digits is outside"),
    "robot: alias bomb": (
        "robot", with_raw(ROBOT, ("shoulder_position",), alias_bomb()),
        "the anchor &n0 is refused"),
    "robot: !!int schema version": (
        "robot", with_raw(ROBOT, ("schema_version",), '!!int "0_1"'), "0_1 is not an integer"),
    "robot: a forged key": (
        "robot", with_keys(ROBOT, [FORGED], ("torso",)), r"torso: unknown field\(s\) \\x1b"),
    # -- scenarios, and the files they name
    "scenario: a gait with an alias bomb": (
        "scenario", with_raw(SCENARIO, ("gait",), "{gait}"), "gait: .*the anchor &n0"),
    "scenario: a robot of mass 1e300": (
        "scenario", with_raw(SCENARIO, ("robot",), "{robot}"), r"robot: .*thigh.mass: 1e\+300"),
    "scenario: a 5001-digit duration": (
        "scenario", with_raw(SCENARIO, ("duration",), HUGE),
        "duration: an integer of 5001 digits is outside"),
    "scenario: a 5001-digit negative stiffness": (
        "scenario", with_raw(SCENARIO, ("leader", "stiffness"), "-" + HUGE),
        "leader.stiffness: an integer of 5001 digits is outside"),
    "scenario: a forged key": (
        "scenario", with_keys(SCENARIO, [FORGED]), r"top level: unknown field\(s\) \\x1b"),
    "scenario: 20000 unknown keys": (
        "scenario", with_keys(SCENARIO, MANY_KEYS), r"and 19995 more"),
    "scenario: 20000 waypoints": (
        "scenario", with_raw(SCENARIO, ("leader", "path", "waypoints"),
                             "[" + ", ".join(["[0, 0]"] * 20000) + "]"),
        r"leader.path.waypoints: expected 2 to 1000 \[x, y\] points, got 20000"),
    "scenario: !!int duration in another script": (
        "scenario", with_raw(SCENARIO, ("duration",), '!!int "\u0661\u0660"'),
        "is not an integer"),
    # -- sweep specs
    "sweep: 2 grids of 20000 samples": (
        "sweep", yaml.safe_dump({**SWEEP, "grids": [
            {"name": name, "latin_hypercube": {"samples": 20000, "seed": seed, "ranges": {
                "speed_ratio": [0.5, 1.5], "stiffness": [5.0, 20.0]}}}
            for name, seed in (("a", 1), ("b", 2))]}),
        f"grids: more than the cap of {MAX_CASES} cases"),
    "sweep: a 5001-digit seed": (
        "sweep", with_raw({**SWEEP, "grids": [{"latin_hypercube": {
            "samples": 3, "seed": 0, "ranges": {"speed_ratio": [0.5, 1.5]}}}]},
            ("grids", 0, "latin_hypercube", "seed"), HUGE),
        r"grids\[0\]\.latin_hypercube\.seed: expected a non-negative integer, got an "
        "integer of 5001 digits"),
    "sweep: !!int samples with an underscore": (
        "sweep", with_raw({**SWEEP, "grids": [{"latin_hypercube": {
            "samples": 3, "ranges": {"speed_ratio": [0.5, 1.5]}}}]},
            ("grids", 0, "latin_hypercube", "samples"), '!!int "2_0"'), "2_0 is not an integer"),
    "sweep: a forged parameter": (
        "sweep", with_keys(SWEEP, [FORGED], ("grids", 0, "grid")), r"\\x1b\[2K.*unknown"),
    "sweep: 20000 unknown keys": (
        "sweep", with_keys(SWEEP, MANY_KEYS), r"and 19995 more"),
    "sweep: alias bomb": (
        "sweep", with_raw(SWEEP, ("grids", 0, "grid", "speed_ratio"), alias_bomb()),
        "the anchor &n0 is refused"),
}

#: The other file a scenario case names: the hostile gait or robot.
NAMED = {"gait": with_raw(GAIT, ("leg", "stance_knee"), alias_bomb()),
         "robot": with_raw(ROBOT, ("thigh", "mass"), "1e300")}


def refused(kind: str, path) -> tuple[str, float, int]:
    """Load ``path``; return (the message, CPU seconds, peak Python memory [bytes])."""
    loader, error = LOADERS[kind]
    started = time.process_time()
    with pytest.raises(error) as caught:
        loader(path)
    cpu = time.process_time() - started
    tracemalloc.start()
    try:
        with pytest.raises(error):
            loader(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return str(caught.value), cpu, peak


@pytest.mark.parametrize("kind, text, expected", CASES.values(), ids=CASES.keys())
def test_a_hostile_file_is_refused_in_bounded_time_and_memory_naming_the_field(
        kind, text, expected, tmp_path):
    named = {}
    for other, content in NAMED.items():
        named[other] = tmp_path / f"{other}.yaml"
        named[other].write_text(content)
    path = tmp_path / f"{kind}.yaml"
    path.write_text(text.replace("{gait}", str(named["gait"]))
                    .replace("{robot}", str(named["robot"])))
    message, cpu, peak = refused(kind, path)
    assert message.startswith(f"{path}: "), message[:LONGEST_MESSAGE]
    assert re.search(expected, message), message[:LONGEST_MESSAGE]
    assert len(message) <= LONGEST_MESSAGE, message[:LONGEST_MESSAGE]
    assert message.isprintable() and not forged_in_message(message), repr(message)
    assert cpu < CPU_SECONDS, f"{cpu:.2f} s of CPU"
    assert peak < PYTHON_MEMORY, f"{peak / 1e6:.0f} MB"


def test_the_shipped_files_pass_the_same_checks():
    """The bounds refuse only what no file of this robot's kind could mean."""
    for gait in share_path("biped_controller", "gaits").glob("*.yaml"):
        load_gait(gait)
    load_params()
    for scenario in share_path("biped_bringup", "config/scenarios").glob("*.yaml"):
        load_scenario(scenario)
    load_spec()


def limited_memory(limit: int):
    def hook():
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    return hook


@pytest.mark.parametrize("command, kind", [
    (["walk", "--steps", "1", "--gait"], "gait"),
    (["run", "--out", "{out}"], "scenario"),
    (["sweep", "--out", "{out}"], "sweep"),
])
def test_the_cli_refuses_a_hostile_file_in_one_line_before_any_node_starts(command, kind,
                                                                           tmp_path):
    """An alias bomb and a forged key, through ``biped`` itself, in a process of bounded size."""
    text = {"gait": with_raw(GAIT, ("theta_plus",), alias_bomb()),
            "scenario": with_keys(SCENARIO, [FORGED]),
            "sweep": with_raw(SWEEP, ("grids", 0, "grid", "speed_ratio"), alias_bomb())}[kind]
    path = tmp_path / f"{kind}.yaml"
    path.write_text(text)
    args = [arg.replace("{out}", str(tmp_path / "out")) for arg in command] + [str(path)]
    # The interpreter with numpy, scipy and pinocchio loaded maps about 1.5 GB of address
    # space before any file is read: the limit leaves room for that, not for a bomb.
    with DomainReservation() as domain:       # no node should start; if one did, alone
        done = subprocess.run([sys.executable, "-m", "biped_bringup.cli", *args],
                              env=localhost_environment(domain.domain_id),
                              capture_output=True, text=True, timeout=120,
                              preexec_fn=limited_memory(4 * 1024 ** 3))
    lines = done.stderr.splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr[-2000:]
    assert lines[0].startswith(f"biped {command[0]}: ") and str(path) in lines[0], lines
    assert lines[0].isprintable() and "\x1b" not in lines[0], repr(lines[0])
    assert not (tmp_path / "out" / "run").exists()
    assert len(lines[0]) <= LONGEST_MESSAGE + 100
