"""
Who is heard: the messages of a run carry a tag keyed by the run's own secret.

DDS hears every process on a domain, and without its security plugins it cannot say who
sent a message. So the nodes of one run share a secret key (32 random bytes that
``biped run`` makes for each run and gives its nodes in the environment, ``BIPED_RUN_KEY``
in hex; never sent over DDS, never written to a file). Every message a node publishes
carries a trailer after its CDR payload: zeros up to a multiple of 4 bytes, a 15-byte keyed
BLAKE2b tag of (topic, payload), and the count of those zeros (Fast DDS pads some payloads
to a multiple of 4, which would hide a tag at the very end). A CDR reader stops at the end
of the message, so any ROS subscriber reads a signed message as usual. A node accepts a
message only if its tag verifies, strips the tag, and counts the others as refused. The
topic is in the tag, so that a message of this run cannot be replayed on another topic of
the same type (``/joint_states`` as ``/joint_commands``); a replay on the same topic is a
repeat, which the stamps already make harmless.

``/clock`` is not signed: its type has a fixed size, so Fast DDS refuses longer payloads,
and no node of the run acts on it.

A node without a key (started by hand without ``BIPED_RUN_KEY``) hears every process on
its domain and signs nothing, as a plain ROS node does. The topics listed in
``BIPED_OPEN_TOPICS`` (comma-separated) are heard unsigned: ``biped run`` opens
``/leader/wrench`` when the leader is a device outside the project (docs/interfaces.md,
"An external leader"). What is heard there must be a well-formed message of the topic's
type: anything else (8 bytes, another type, garbage) is refused and counted under the
topic with ``MALFORMED`` after it, before any code reads it, so that a bad payload from
outside can neither crash a node nor be blamed on a peer.
"""
from __future__ import annotations

import hashlib
import hmac
import os
import secrets

from biped_record.refusals import refused_text

#: The environment variable that holds a run's key (hex).
KEY_VARIABLE = "BIPED_RUN_KEY"
#: The environment variable that lists the topics heard unsigned.
OPEN_TOPICS_VARIABLE = "BIPED_OPEN_TOPICS"
KEY_BYTES = 32
TAG_BYTES = 15
TRAILER_BYTES = TAG_BYTES + 1
#: Topics whose messages carry no tag (see the module's docstring).
UNSIGNED = frozenset({"/clock"})
#: How a refusal of a malformed message on an open topic is counted: "<topic> (malformed)".
MALFORMED = " (malformed)"
NOT_SIGNED = "not signed with this run's key (another process on the domain)"


def new_key() -> str:
    """Return a fresh run key, hex."""
    return secrets.token_hex(KEY_BYTES)


class RunKeyError(ValueError):
    """The run key in the environment is malformed."""


class Trust:
    """
    Signs what a node publishes and checks what it hears under one run key.

    With no key, it does neither.
    """

    def __init__(self, key: bytes | None, on_first_refusal=None, open_topics=(),
                 well_formed=None):
        """
        Use ``key`` (None: sign and check nothing).

        on_first_refusal(topic, why): called when a topic's first message is refused;
        open_topics: heard unsigned, if ``well_formed(topic, data)`` (default:
        ``biped_record.messages.well_formed``).
        """
        self.key = key
        self.open_topics = frozenset(open_topics)
        self.on_first_refusal = on_first_refusal or (lambda topic, why: None)
        if well_formed is None and self.open_topics:
            from biped_record.messages import well_formed
        self.well_formed = well_formed
        #: topic -> messages refused (a missing or wrong tag).
        self.refused: dict = {}
        self.refused_total = 0
        self._keyed = {}

    @classmethod
    def from_environment(cls, on_first_refusal=None, environ=os.environ) -> "Trust":
        text = environ.get(KEY_VARIABLE, "")
        open_topics = [topic for topic in environ.get(OPEN_TOPICS_VARIABLE, "").split(",")
                       if topic]
        if not text:
            return cls(None, on_first_refusal, open_topics)
        try:
            key = bytes.fromhex(text)
        except ValueError:
            key = b""
        if len(key) != KEY_BYTES:
            raise RunKeyError(f"{KEY_VARIABLE} must be {KEY_BYTES} bytes in hex "
                              f"({2 * KEY_BYTES} hex digits), got {len(text)} characters")
        return cls(key, on_first_refusal, open_topics)

    @property
    def enabled(self) -> bool:
        return self.key is not None

    def _tag(self, topic: str, payload: bytes) -> bytes:
        keyed = self._keyed.get(topic)
        if keyed is None:
            keyed = self._keyed[topic] = hashlib.blake2b(
                topic.encode() + b"\0", key=self.key, digest_size=TAG_BYTES)
        digest = keyed.copy()
        digest.update(payload)
        return digest.digest()

    def sign(self, topic: str, payload: bytes) -> bytes:
        """Return the bytes to publish for ``payload`` on ``topic``."""
        if self.key is None or topic in UNSIGNED:
            return payload
        pad = -len(payload) % 4
        return payload + bytes(pad) + self._tag(topic, payload) + bytes((pad,))

    def accept(self, topic: str, data: bytes) -> bytes | None:
        """
        Return the payload of a message heard on ``topic``.

        None (counted) if it is not signed with this run's key.
        """
        if topic in self.open_topics:
            if self.well_formed(topic, data):
                return data
            return self._refuse(topic + MALFORMED, f"that are no {topic} message "
                                "(a malformed payload from outside the run)")
        if self.key is None or topic in UNSIGNED:
            return data
        if len(data) >= TRAILER_BYTES + 4 and data[-1] < 4:
            payload = data[:len(data) - TRAILER_BYTES - data[-1]]
            if hmac.compare_digest(data[-TRAILER_BYTES:-1], self._tag(topic, payload)):
                return payload
        return self._refuse(topic, NOT_SIGNED)

    def _refuse(self, counted_as: str, why: str) -> None:
        self.refused_total += 1
        count = self.refused[counted_as] = self.refused.get(counted_as, 0) + 1
        if count == 1:
            self.on_first_refusal(counted_as, why)
        return None

    def refused_text(self) -> str:
        """'' or e.g. '/joint_commands 5000, /leader/wrench 3'."""
        return refused_text(self.refused)
