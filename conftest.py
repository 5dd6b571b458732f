"""
Fixtures every test may use, and a ROS domain of its own for every run a test starts.

`biped run` joins an exported ``ROS_DOMAIN_ID`` (as ROS 2 tools do), and CI exports one for
any stray process; without it here, each run the tests start reserves a free domain, and a
test that wants a given one sets it itself (``ros_domain``, for rclpy in the test's process).
"""
import os

import pytest

os.environ.pop("ROS_DOMAIN_ID", None)


@pytest.fixture()
def ros_domain(monkeypatch):
    """Initialize rclpy in this process on a domain of its own, localhost only; its id."""
    import rclpy

    from biped_bringup.runner import DomainReservation

    with DomainReservation() as reservation:
        monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        monkeypatch.setenv("ROS_DOMAIN_ID", str(reservation.domain_id))
        rclpy.init()
        try:
            yield reservation.domain_id
        finally:
            rclpy.shutdown()


@pytest.fixture(scope="module")
def biped():
    """Return the shipped robot's model."""
    from biped_description.model import load_biped

    return load_biped()


@pytest.fixture(scope="module")
def gait():
    """Return the shipped nominal gait, the paper's."""
    from biped_controller.gait_file import load_gait
    from biped_gait.gaits import gait_path, NOMINAL

    return load_gait(gait_path(NOMINAL))
