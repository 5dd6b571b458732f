"""Fixtures shared by biped_bringup's tests."""
import pytest


@pytest.fixture()
def ros_domain(monkeypatch):
    """Initialize rclpy on a domain of its own, localhost only, for one test."""
    import rclpy

    from biped_bringup.runner import DomainReservation

    with DomainReservation() as reservation:
        monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        monkeypatch.setenv("ROS_DOMAIN_ID", str(reservation.domain_id))
        rclpy.init()
        try:
            yield
        finally:
            rclpy.shutdown()
