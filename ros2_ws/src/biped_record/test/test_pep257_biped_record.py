"""ament_pep257 with the ament convention (summary on the line after the quotes)."""
from pathlib import Path

from ament_pep257.main import main
import pytest

PACKAGE = Path(__file__).resolve().parents[1]


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    rc = main(argv=[str(PACKAGE)])
    assert rc == 0, "Found code style errors / warnings"
