"""The option rules of ``biped walk``: what a scenario sets cannot also be given."""
from biped_bringup.cli import main
from biped_bringup.in_process import refuse_walk_options
import pytest


def test_a_scenario_walk_names_every_option_it_cannot_take(capsys):
    code = main(["walk", "--scenario", "steering.yaml", "--dt", "0.002", "--steps", "3"])
    assert code == 2
    message = capsys.readouterr().err
    assert "--dt and --steps do not apply" in message
    assert "--gait" not in message


def test_a_scenario_walk_takes_no_force_even_a_zero_one():
    with pytest.raises(ValueError, match="--force does not apply"):
        refuse_walk_options({"force": [0.0, 0.0, 0.0], "gait": None})


def test_options_left_unset_pass():
    refuse_walk_options({"gait": None, "robot": None, "dt": None})


def test_a_force_that_is_not_finite_is_refused_while_parsing(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["walk", "--force", "1", "nan", "0"])
    assert exit_.value.code == 2
    assert "--force: must be a finite number, got nan" in capsys.readouterr().err


def test_a_ctrl_c_during_the_imports_prints_one_line_and_no_traceback():
    """The Ctrl-C comes while pinocchio is being imported: deterministic, not a race."""
    import subprocess
    import sys

    script = """
import importlib.abc, sys

class CtrlC(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "pinocchio":
            raise KeyboardInterrupt
sys.meta_path.insert(0, CtrlC())
from biped_bringup.cli import main
assert "pinocchio" not in sys.modules and "numpy" not in sys.modules
sys.exit(main(["walk", "--steps", "1"]))
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 130, done.stderr
    assert done.stderr.splitlines() == ["biped: interrupted"], done.stderr
