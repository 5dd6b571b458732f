"""
Shared by the lint tests of every package and of tests/ and bench/.

``lint_pending`` is the one list of files that the ament linters leave out for now: files
with findings that are being restructured in parallel. Fix a file's findings, then delete
its line here; when the list is empty, delete the fixture and the ``--exclude`` arguments
that pass it.
"""
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent
#: Files with ament_flake8 or ament_pep257 findings still to fix (relative to the root).
LINT_PENDING = ()


@pytest.fixture
def lint_pending() -> list:
    """Return the absolute paths of ``LINT_PENDING``, as the linters' ``--exclude`` takes them."""
    return [str(ROOT / path) for path in LINT_PENDING]
