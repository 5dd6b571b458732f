"""Find a package's shared files in a source tree, a pip install or a colcon install."""
from __future__ import annotations

from importlib.util import find_spec
from pathlib import Path
import sys


def share_path(package: str, relative: str) -> Path:
    """
    Path of ``relative`` (e.g. ``config/robot.yaml``) in ``package``'s share directory.

    Looks beside the Python package first (source tree and editable installs), then in
    ``<prefix>/share/<package>`` (pip and colcon installs).
    """
    candidates = []
    spec = find_spec(package)
    if spec is not None and spec.origin is not None:
        candidates.append(Path(spec.origin).resolve().parent.parent / relative)
    candidates.append(Path(sys.prefix) / "share" / package / relative)
    try:
        from ament_index_python.packages import get_package_share_directory

        candidates.append(Path(get_package_share_directory(package)) / relative)
    except Exception:  # noqa: BLE001 - ament_index is optional outside a ROS install
        pass
    for candidate in candidates:
        if candidate.exists():
            return candidate
    tried = ", ".join(str(c) for c in candidates)
    raise FileNotFoundError(f"{package}: {relative} not found (looked in {tried})")
