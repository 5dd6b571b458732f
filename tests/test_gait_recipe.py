"""The shipped gait is what its recipe produces, and the main job walks it over DDS."""
import json
import os
import subprocess
import sys

from biped_controller.gait_file import load_gait
from biped_description.model import load_biped
from biped_gait.gaits import design_first_walk, FIRST_WALK, gait_path
import numpy as np
import pytest


@pytest.mark.slow
def test_recipe_regenerates_the_shipped_gait():
    shipped = load_gait(gait_path(FIRST_WALK))
    regenerated = design_first_walk(load_biped())
    np.testing.assert_allclose(regenerated.leg, shipped.leg, atol=1e-9)
    np.testing.assert_allclose(regenerated.arm, shipped.arm, atol=1e-12)
    np.testing.assert_allclose(regenerated.start["q"], shipped.start["q"], atol=1e-9)
    np.testing.assert_allclose(regenerated.start["dq"], shipped.start["dq"], atol=1e-9)


@pytest.mark.slow
def test_main_job_runs_the_nodes_and_writes_its_record_and_summary(tmp_path):
    out = tmp_path / "run"
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    done = subprocess.run([sys.executable, "-m", "biped_bringup.cli", "run", "--out", str(out),
                           "--duration", "2.0"], capture_output=True, text=True, timeout=300,
                          env=env)
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] and summary["steps"] >= 3
    assert summary["final_speed"] == pytest.approx(0.577, abs=0.01)
    assert (out / "run" / "metadata.yaml").exists() and list((out / "run").glob("*.mcap"))
    assert "t =   1.00 s" in done.stderr   # progress while it runs
