"""The shipped gait is what its recipe produces, and the main job walks it."""
import json
import subprocess
import sys

import numpy as np
import pytest

from biped_controller.gait_file import load_gait
from biped_description.model import load_biped
from biped_gait.gaits import default_gait_path, design_first_walk


@pytest.mark.slow
def test_recipe_regenerates_the_shipped_gait():
    shipped = load_gait(default_gait_path())
    regenerated = design_first_walk(load_biped())
    np.testing.assert_allclose(regenerated.leg, shipped.leg, atol=1e-9)
    np.testing.assert_allclose(regenerated.arm, shipped.arm, atol=1e-12)
    np.testing.assert_allclose(regenerated.start["q"], shipped.start["q"], atol=1e-9)
    np.testing.assert_allclose(regenerated.start["dq"], shipped.start["dq"], atol=1e-9)


def test_main_job_writes_its_summary_steps_and_figures(tmp_path):
    out = tmp_path / "run"
    done = subprocess.run([sys.executable, "-m", "biped_bringup.cli", "run", "--out", str(out),
                           "--duration", "2.0"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] and summary["steps"] >= 3
    steps = [json.loads(line) for line in (out / "steps.jsonl").read_text().splitlines()]
    assert len(steps) == summary["steps"]
    assert {"step", "duration", "step_length", "step_width", "heading", "speed",
            "failure"} <= set(steps[0])
    for name in ("footsteps.png", "theta.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
