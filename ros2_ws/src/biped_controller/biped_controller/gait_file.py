"""Read and write gait files (YAML); the layout is documented in ``core/gait.py``."""
from __future__ import annotations

import os
from pathlib import Path

from biped_controller.core.gait import fingerprint, Gait, gait_from_dict, GaitError
from biped_controller.core.schedule import (FORCE_CHANGE_CUE, FORCE_CUE, GaitLibrary,
                                            HYSTERESIS, LIBRARY_FORMAT, MAX_MOVE)
from biped_description.fields import FieldError
from biped_description.yaml_file import read_yaml
import yaml

__all__ = ["load_gait", "load_library", "start_gait_file", "save_gait", "default_gait_file",
           "GaitError"]

#: The default: ``follow_library``, ``follow`` (the paper's gait with its correction term
#: shaped for margin: a slow decay, a bounded post-impact ankle roll under a 5 N lateral push)
#: and its slower siblings from 0.20 m/s, which the law moves along (core/schedule.py); a
#: walk starts on ``follow``. biped_gait.gaits has their recipes; the paper's own gait is
#: ``gaits/nominal.yaml``.
DEFAULT_GAIT = "gaits/follow_library.yaml"


def default_gait_file() -> Path:
    from biped_description.resources import share_path

    return share_path("biped_controller", DEFAULT_GAIT)


def _read(path: Path):
    try:
        return read_yaml(path)
    except FieldError as err:
        raise GaitError(f"{path}: {err}") from None


def load_gait(path: str | Path, check_measured: bool = True) -> Gait:
    """
    Read a gait file as every file the project is given is read.

    YAML 1.2, duplicate keys refused, size capped: ``biped_description.yaml_file``. A gait
    library file gives the gait its walks start with (its start state, its measured speed).

    check_measured: refuse the file if its ``measured`` block does not carry the fingerprint
    of its numbers (``core.gait.fingerprint``): its speed, multipliers and margins would
    describe another gait. False only for a reader that measures the gait anew.
    """
    path = Path(path)
    data = _read(path)
    if isinstance(data, dict) and data.get("format") == LIBRARY_FORMAT:
        return load_library(path).start_gait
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


def member_file(library: Path, name: str) -> Path:
    """Return the file of a library's gait ``name``: NAME.yaml beside the library."""
    return library.parent / (name if name.endswith(".yaml") else f"{name}.yaml")


def gait_files(path: str | Path) -> list[Path]:
    """Return the file and, for a gait library, its gaits' files (what sets its motion)."""
    path = Path(path)
    try:
        data = read_yaml(path)
    except FieldError:
        return [path]           # not a gait file's concern here: read as bytes
    if isinstance(data, dict) and data.get("format") == LIBRARY_FORMAT:
        return [path, *(member_file(path, n) for n in data.get("gaits", [])
                        if isinstance(n, str) and "/" not in n)]
    return [path]


def start_gait_file(path: str | Path) -> Path:
    """Return the file of the gait a walk on ``path`` starts with: a library's start gait."""
    path = Path(path)
    data = _read(path)
    if isinstance(data, dict) and data.get("format") == LIBRARY_FORMAT:
        start = data.get("start")
        if not isinstance(start, str) or "/" in start:
            raise GaitError(f"{path}: start: expected the name of one of its gaits")
        return member_file(path, start)
    return path


def load_library(path: str | Path) -> GaitLibrary:
    """
    Read a gait library file, or a gait file as a library of one.

    A library file (YAML) names gait files beside it, slowest first, and the one a walk
    starts with::

        format: biped-gait-library/1
        name: follow
        gaits: [follow_0.25, follow_0.40, follow_0.58]   # files NAME.yaml beside this one
        start: follow_0.58
        hysteresis: 0.1        # [gaits] the target must be off before the law moves
        force_cue: 0.1         # [m/s per N] weight of the hand force in the cue (default 0)
        max_move: 0.25         # [gaits] the largest move in one step (default 0.25)
        force_change_cue: 0.3  # [m/s per N] weight of its change since the last impact (0)
    """
    path = Path(path)
    data = _read(path)
    if not (isinstance(data, dict) and data.get("format") == LIBRARY_FORMAT):
        return GaitLibrary.of(load_gait(path))
    fields = {"format", "name", "gaits", "start", "hysteresis", "force_cue", "max_move",
              "force_change_cue"}
    unknown = sorted(set(map(str, data)) - fields)
    if unknown:
        raise GaitError(f"{path}: unknown field(s) {', '.join(unknown)}")
    names = data.get("gaits")
    if not (isinstance(names, list) and names and len(names) <= 32
            and all(isinstance(n, str) and n and "/" not in n for n in names)):
        raise GaitError(f"{path}: gaits: expected a list of 1 to 32 gait file names beside it")
    if data.get("start") not in names:
        raise GaitError(f"{path}: start: expected one of the gaits {names}")

    def number(key: str, default: float, expected: str) -> float:
        value = data.get(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise GaitError(f"{path}: {key}: expected a number in {expected}")
        return float(value)

    hysteresis = number("hysteresis", HYSTERESIS, "[0, 0.5)")
    force_cue = number("force_cue", FORCE_CUE, "[0, 1] m/s per N")
    max_move = number("max_move", MAX_MOVE, "(0, 4] gaits")
    force_change_cue = number("force_change_cue", FORCE_CHANGE_CUE, "[0, 1] m/s per N")
    gaits = []
    for name in names:
        file = member_file(path, name)
        if _read(file).get("format") == LIBRARY_FORMAT:
            raise GaitError(f"{path}: gaits: {name} is a library, not a gait")
        gaits.append(load_gait(file))
    try:
        return GaitLibrary(str(data.get("name", path.stem)), tuple(gaits),
                           names.index(data["start"]), hysteresis, force_cue, max_move,
                           force_change_cue)
    except ValueError as err:
        raise GaitError(f"{path}: {err}") from None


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
