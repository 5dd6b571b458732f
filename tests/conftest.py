"""Fixtures shared by the cross-package tests."""
from biped_controller.gait_file import load_gait
from biped_description.model import load_biped
from biped_gait.gaits import gait_path, NOMINAL
import pytest


@pytest.fixture(scope="module")
def biped():
    """Return the shipped robot's model."""
    return load_biped()


@pytest.fixture(scope="module")
def gait():
    """Return the shipped nominal gait, the paper's."""
    return load_gait(gait_path(NOMINAL))
