"""
Every exit code of the project, by meaning: a node's (:class:`ExitCode`) and ``biped``'s.

The values are documented (docs/interfaces.md) and scripts depend on them: they never
change. A node's code and the command's differ in meaning from 3 on: ``biped run`` reads
its plant's code into ``summary.json`` and exits with its own (:class:`CommandExit`).
ROS-free.
"""
from enum import IntEnum


class ExitCode(IntEnum):
    """How a node of a run (the plant, the controller, the leader) ends."""

    #: The plant ran its whole duration; a peer saw the plant's final status.
    FINISHED = 0
    #: The node could not start (a refused parameter, a file it could not read): Python's
    #: status for the uncaught error, whose traceback is in the node's log.
    STARTUP_FAILED = 1
    #: The robot failed a check of the plant (it fell, slipped, ...): status ``failed``.
    FAILED = 2
    #: For the plant, a peer's replies did not come (``peer_silent``) or did not get
    #: through a flood of unsigned messages (``flooded``); for a peer, the plant went silent
    #: past its watchdog.
    PEER_SILENT = 3
    #: A reply the plant cannot use (``bad_input``: non-finite or absurd torques or force).
    BAD_INPUT = 4
    #: An error in the plant's own code (``internal_error``).
    INTERNAL_ERROR = 5
    #: The plant's record could not be written (``record_write_failed``: a full disk, the
    #: file size limit) or finalized.
    RECORD_WRITE_FAILED = 6
    #: ``biped run`` could not tie the node's process to its own life (``PR_SET_PDEATHSIG``
    #: refused), so the node did not start: it could have outlived a killed runner.
    NOT_SUPERVISED = 126
    #: Stopped by a signal (Ctrl-C, SIGTERM): 128 + SIGINT, as a shell reports it.
    INTERRUPTED = 130


class CommandExit(IntEnum):
    """How a ``biped`` command ends."""

    #: Done: a run that completed, a walk without a failure, a gait that meets its aims.
    SUCCESS = 0
    #: Ran but fell short: a run that did not complete (failed, aborted, interrupted), a
    #: walk whose failure check fired, an optimized gait short of its requirements, a replay
    #: whose delivery could not be confirmed.
    NOT_COMPLETED = 1
    #: Refused before anything ran: a bad file, option or domain, named in one line.
    REFUSED = 2
    #: ``biped run``: the run's summary.json or figures could not be written (a full disk,
    #: a read-only folder).
    OUTPUT_NOT_WRITTEN = 3
    #: Interrupted outside a run (e.g. while importing), or a sweep stopped by a signal.
    INTERRUPTED = 130
