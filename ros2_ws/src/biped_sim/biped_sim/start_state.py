"""The plant's initial state, read from a gait file or a start-state YAML."""
from __future__ import annotations

from pathlib import Path

from biped_description.fields import FieldError
from biped_description.yaml_file import read_yaml
from biped_sim.core.integrator import PlantState
import numpy as np


def load_start(path: str) -> PlantState:
    """
    Read the ``start`` block (stance, q, dq) of a gait file or a start-state YAML.

    It is read as the gait reader reads it (``biped_description.yaml_file``). Of a gait
    library (``biped-gait-library/1``), the start block is its start gait's.
    """
    try:
        data = read_yaml(path)
        if isinstance(data, dict) and data.get("format") == "biped-gait-library/1":
            name = data.get("start")
            if not isinstance(name, str) or not name or "/" in name:
                raise ValueError(f"{path}: start: expected the name of one of its gaits")
            path = str(Path(path).parent / (name if name.endswith(".yaml") else f"{name}.yaml"))
            data = read_yaml(path)
    except FieldError as err:
        raise ValueError(f"{path}: {err}") from None
    start = data.get("start") if isinstance(data, dict) else None
    if not isinstance(start, dict):
        raise ValueError(f"{path}: no 'start' block with stance, q and dq")
    return PlantState(0.0, start["stance"], np.array(start["q"], float),
                      np.array(start["dq"], float))
