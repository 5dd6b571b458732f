"""
The environment of every process a run starts: DDS on this machine only.

``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` keeps discovery on the machine, but Fast DDS
still listens on every interface; the loopback profile (``loopback_fastdds.xml``) makes it
listen on 127.0.0.1 and shared memory only. rmw_fastrtps 8.4 (Jazzy) adds a UDP transport
of its own in LOCALHOST mode, whose two send-only sockets (never read) stay bound to the
wildcard and the external address; a later rmw_fastrtps that reuses the profile's
transport would remove them. Multi-host use is an explicit opt-in: start the nodes
yourself (README, "Network").
"""
from __future__ import annotations

import os
from pathlib import Path

LOOPBACK_PROFILE = Path(__file__).with_name("loopback_fastdds.xml")


def localhost_environment(domain_id: int, environ=os.environ) -> dict:
    """
    Return ``environ`` for a process of a run on ``domain_id``.

    Localhost discovery, loopback transports, and Fast DDS publishing from the publishing thread
    (``SYNCHRONOUS``, one thread hop less per message, measured faster: README, "Speed") unless set
    already.
    """
    env = dict(environ)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(LOOPBACK_PROFILE)
    env.setdefault("RMW_FASTRTPS_PUBLICATION_MODE", "SYNCHRONOUS")
    return env
