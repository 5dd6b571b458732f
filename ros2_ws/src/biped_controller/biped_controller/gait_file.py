"""Read and write gait files (YAML); the layout is documented in ``core/gait.py``."""
from __future__ import annotations

import os
from pathlib import Path

from biped_controller.core.gait import Gait, gait_from_dict, GaitError
from biped_description.fields import FieldError
from biped_description.yaml_file import read_yaml
import yaml

__all__ = ["load_gait", "save_gait", "default_gait_file", "GaitError"]

#: The shipped nominal gait (optimized with the heading term; biped_gait.gaits has its recipe).
DEFAULT_GAIT = "gaits/nominal.yaml"


def default_gait_file() -> Path:
    from biped_description.resources import share_path

    return share_path("biped_controller", DEFAULT_GAIT)


def load_gait(path: str | Path) -> Gait:
    """
    Read a gait file as every file the project is given is read.

    YAML 1.2, duplicate keys refused, size capped: ``biped_description.yaml_file``.
    """
    path = Path(path)
    try:
        data = read_yaml(path)
    except FieldError as err:
        raise GaitError(f"{path}: {err}") from None
    try:
        return gait_from_dict(data)
    except GaitError as err:
        raise GaitError(f"{path}: {err}") from err


def check_writable(path: str | Path) -> Path:
    """
    Return ``path`` if a gait file can be written there.

    Checked before long work whose result is that file; OSError says why not.
    """
    path = Path(path)
    if not path.parent.is_dir() or not os.access(path.parent, os.W_OK):
        raise OSError(f"cannot write {path}: {path.parent} is not a writable directory")
    return path


def save_gait(gait: Gait, path: str | Path) -> None:
    Path(path).write_text("# Gait file; layout documented in biped_controller/core/gait.py\n"
                          + yaml.safe_dump(gait.to_dict(), sort_keys=False))
