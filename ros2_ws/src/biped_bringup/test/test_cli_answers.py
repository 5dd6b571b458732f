"""
The command line answers: a shipped scenario by its name, a missing run at once, progress.

No test here starts a ROS node.
"""
from pathlib import Path
import subprocess
import sys
import time
from types import SimpleNamespace

from biped_bringup import cli, in_process
from biped_bringup.scenario import load_scenario, ScenarioError, shipped_scenarios
from biped_description.resources import share_path
import pytest

#: A record of 20 ticks (tests/data), enough for every figure and one frame of walk.gif.
RECORD = Path(__file__).resolve().parents[4] / "tests" / "data" / "uncompressed_run"


def shipped_file(name: str) -> Path:
    return share_path("biped_bringup", f"config/scenarios/{name}.yaml")


def test_every_shipped_scenario_is_read_by_its_name(tmp_path, monkeypatch):
    assert shipped_scenarios() == ["live", "sharp_turn", "slow_leader", "steering", "straight"]
    monkeypatch.chdir(tmp_path)            # no file of that name here
    for name in shipped_scenarios():
        for given in (name, f"{name}.yaml"):
            assert load_scenario(given) == load_scenario(shipped_file(name))
    # A file of that name beside the user comes first.
    (tmp_path / "steering.yaml").write_text(shipped_file("straight").read_text())
    assert load_scenario("steering.yaml").name == load_scenario("straight").name
    with pytest.raises(ScenarioError, match=r"steerin: no such file, nor a shipped "
                                            r"scenario \(live, sharp_turn, "):
        load_scenario("steerin")


def test_biped_walk_and_biped_run_take_a_shipped_scenarios_name(tmp_path, monkeypatch,
                                                                capsys):
    walked = []

    def walk_scenario(scenario, **_):
        walked.append(scenario)
        return SimpleNamespace(steps=[], final=SimpleNamespace(t=0.0), wall_time=1.0,
                               failure=None), None
    monkeypatch.setattr(in_process, "walk_scenario", walk_scenario)
    monkeypatch.chdir(tmp_path)
    assert cli.main(["walk", "--scenario", "steering"]) == 0
    assert walked == [load_scenario(shipped_file("steering"))]
    # The live scenario by name, refused for what it is (no --realtime), before any node.
    assert cli.main(["run", "live", "--out", str(tmp_path / "out")]) == 2
    assert "scenario 'live' has a live leader" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("command", ["plot", "play", "recover", "teleop"])
def test_a_missing_run_directory_is_refused_at_once_in_one_line(command, tmp_path, capsys,
                                                                monkeypatch):
    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    missing = tmp_path / "runs" / "mistyped"
    started = time.monotonic()
    assert cli.main([command, str(missing)]) == 2
    assert time.monotonic() - started < 2.0
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"biped {command}: {missing}") and \
        ("no such file or directory" in lines[0] or "no such run directory" in lines[0]), lines


def test_biped_plot_refuses_a_missing_run_before_loading_matplotlib(tmp_path):
    script = ("import sys\nfrom biped_bringup import cli\n"
              f"code = cli.main(['plot', {str(tmp_path / 'missing')!r}])\n"
              "print(code, 'matplotlib' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=60)
    assert done.stdout.split() == ["2", "False"], done.stderr


def test_a_progress_says_a_line_at_most_once_an_interval():
    from biped_record.progress import Progress

    said = []
    progress = Progress(said.append, interval=3600.0)
    progress.now("begins")
    for k in range(1000):
        progress.every(lambda: f"at {k}")
    assert said == ["begins"]
    every_time = Progress(said.append, interval=0.0)
    for k in range(3):
        every_time.every(lambda: f"at {k}")
    assert said == ["begins", "at 0", "at 1", "at 2"]
    Progress(None).now("nobody hears this")       # silent: no say


def test_biped_plot_says_what_it_reads_and_draws(tmp_path, capsys, monkeypatch):
    from biped_record import progress

    monkeypatch.setattr(progress, "INTERVAL", 0.0)     # every chance to say is taken
    assert cli.main(["plot", str(RECORD), "--out", str(tmp_path)]) == 0
    lines = capsys.readouterr().err.splitlines()
    assert all(line.startswith("biped plot: ") for line in lines)
    assert lines[0] == f"biped plot: reading {RECORD / 'run' / 'run.mcap'}"
    said = "\n".join(lines)
    assert "reading the record: t = " in said and "rebuilding the chart state" in said
    assert f"wrote {tmp_path / 'workspace.png'}" in said
    assert "drawing walk.gif: 1 frames" in said and "drawing walk.gif: frame 1 of 1" in said
    assert lines[-1].startswith(f"biped plot: wrote {tmp_path / 'workspace.png'}, ")
