"""Argument types of the ``biped`` verbs, and what several of them load."""
from __future__ import annotations

import argparse
import math


def load_biped(robot):
    # Imported when used: the models load pinocchio, and every import happens inside main(),
    # where a Ctrl-C ends in one line.
    from biped_description.model import load_biped as load

    return load(robot)


def port(text: str) -> int:
    value = int(text)
    if not 1 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"must be a TCP port, 1 to 65535, got {text}")
    return value


def finite(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text}")
    return value


def positive(text: str) -> float:
    value = float(text)
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return value
