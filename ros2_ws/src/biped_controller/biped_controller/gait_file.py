"""Read and write gait files (YAML); the layout is documented in ``core/gait.py``."""
from __future__ import annotations

import os
from pathlib import Path

from biped_controller.core.gait import fingerprint, Gait, gait_from_dict, GaitError
from biped_description.fields import FieldError
from biped_description.yaml_file import read_yaml
import yaml

__all__ = ["load_gait", "save_gait", "default_gait_file", "GaitError"]

#: The shipped nominal gait (optimized with the heading term; biped_gait.gaits has its recipe).
DEFAULT_GAIT = "gaits/nominal.yaml"


def default_gait_file() -> Path:
    from biped_description.resources import share_path

    return share_path("biped_controller", DEFAULT_GAIT)


def load_gait(path: str | Path, check_measured: bool = True) -> Gait:
    """
    Read a gait file as every file the project is given is read.

    YAML 1.2, duplicate keys refused, size capped: ``biped_description.yaml_file``.

    check_measured: refuse the file if its ``measured`` block does not carry the fingerprint
    of its numbers (``core.gait.fingerprint``): its speed, multipliers and margins would
    describe another gait. False only for a reader that measures the gait anew.
    """
    path = Path(path)
    try:
        data = read_yaml(path)
    except FieldError as err:
        raise GaitError(f"{path}: {err}") from None
    try:
        gait = gait_from_dict(data)
    except GaitError as err:
        raise GaitError(f"{path}: {err}") from err
    if check_measured and gait.measured:
        stamp, own = gait.measured.get("fingerprint"), fingerprint(gait)
        if stamp != own:
            why = ("has no fingerprint, so nothing says it was measured on these numbers"
                   if stamp is None else f"was measured on other numbers (its fingerprint "
                   f"{str(stamp)[:19]}... is not the file's {own[:19]}...)")
            raise GaitError(f"{path}: measured: the block {why}; its speed, multipliers "
                            "and margins cannot be trusted. Measure it again with `biped "
                            f"gait verify --write {path}`")
    return gait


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
