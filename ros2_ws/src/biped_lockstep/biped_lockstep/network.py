"""
The environment of every process a run starts: DDS on this machine only.

``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` keeps discovery on the machine, but Fast DDS
still listens on every interface; the loopback profile (``loopback_fastdds.xml``) makes it
listen on 127.0.0.1 and shared memory only. rmw_fastrtps 8.4 (Jazzy) adds a UDP transport
of its own in LOCALHOST mode (``rmw_fastrtps_shared_cpp/src/participant.cpp``: a
``UDPv4TransportDescriptor`` with no interface list, appended to the profile's transports),
whose two send-only sockets (never read) stay bound to the wildcard and the external
address; a later rmw_fastrtps that reuses the profile's transport would remove them.
Fast DDS makes its shared-memory files readable by every user (boost.interprocess's
default 0644, set with ``fchmod`` whatever the umask); :func:`restrict_shared_memory`
narrows those of a node to its user once they exist. Multi-host use is an explicit opt-in:
start the nodes yourself (docs/deployment.md, "Across hosts").
"""
from __future__ import annotations

import os
from pathlib import Path

LOOPBACK_PROFILE = Path(__file__).with_name("loopback_fastdds.xml")
#: Fast DDS's shared-memory files: a segment, and beside it the lock its creator holds open.
SHARED_MEMORY_PREFIX, OWNER_LOCK_SUFFIX = "/dev/shm/fastrtps_", "_el"


def localhost_environment(domain_id: int, environ=os.environ) -> dict:
    """
    Return ``environ`` for a process of a run on ``domain_id``.

    Localhost discovery, loopback transports, and Fast DDS publishing from the publishing thread
    (``SYNCHRONOUS``, one thread hop less per message, faster: docs/performance.md) unless set
    already.
    """
    env = dict(environ)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(LOOPBACK_PROFILE)
    env.setdefault("RMW_FASTRTPS_PUBLICATION_MODE", "SYNCHRONOUS")
    return env


def restrict_shared_memory(fd_directory: str = "/proc/self/fd") -> list:
    """
    Make the shared-memory files this process created readable and writable by its user only.

    Call it once the process's DDS participant exists (after its first node is made): Fast
    DDS creates its segments then (one per transport and the ports it listens on) and keeps
    each one's lock open for the process's life, which tells the process's own apart from
    its peers'. The run's other nodes are processes of the same user, so they still open
    them. Returns the files narrowed (none where /proc is absent).
    """
    narrowed = []
    try:
        descriptors = os.listdir(fd_directory)
    except OSError:
        return narrowed
    for descriptor in descriptors:
        try:
            target = os.readlink(f"{fd_directory}/{descriptor}")
        except OSError:
            continue
        if target.startswith(SHARED_MEMORY_PREFIX) and target.endswith(OWNER_LOCK_SUFFIX):
            for path in (target, target[:-len(OWNER_LOCK_SUFFIX)]):
                try:
                    os.chmod(path, 0o600)
                    narrowed.append(path)
                except OSError:
                    pass                  # gone already, or not ours
    return narrowed
