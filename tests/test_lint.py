"""Run ament_flake8 and ament_pep257 on tests/ and bench/, as the packages' lint tests do."""
from pathlib import Path

from ament_flake8.main import main_with_errors
from ament_pep257.main import main as pep257_main
import pytest

ROOT = Path(__file__).resolve().parents[1]
CHECKED = [str(ROOT / "tests"), str(ROOT / "bench")]


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8(monkeypatch):
    # ament_flake8 looks for AMENT_IGNORE markers under the working directory.
    monkeypatch.chdir(ROOT / "tests")
    rc, errors = main_with_errors(argv=[*CHECKED])
    assert rc == 0, f"Found {len(errors)} code style errors / warnings:\n" + "\n".join(errors)


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    rc = pep257_main(argv=[*CHECKED])
    assert rc == 0, "Found code style errors / warnings"
