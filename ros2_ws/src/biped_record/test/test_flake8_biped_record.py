"""ament_flake8 with its shipped configuration (99 columns, Google import order)."""
from pathlib import Path

from ament_flake8.main import main_with_errors
import pytest

PACKAGE = Path(__file__).resolve().parents[1]


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8(monkeypatch):
    # ament_flake8 looks for AMENT_IGNORE markers under the working directory.
    monkeypatch.chdir(PACKAGE)
    rc, errors = main_with_errors(argv=[str(PACKAGE)])
    assert rc == 0, f"Found {len(errors)} code style errors / warnings:\n" + "\n".join(errors)
