"""Run keys: what one run signs, only that run accepts, on that topic, unaltered."""
from biped_lockstep.trust import KEY_VARIABLE, new_key, RunKeyError, TRAILER_BYTES, Trust
import pytest

PAYLOAD = bytes(range(7)) * 40


def trust(key_hex: str | None = None) -> Trust:
    return Trust.from_environment(environ={KEY_VARIABLE: key_hex or new_key()})


@pytest.mark.parametrize("length", [1, 2, 3, 4, 193, len(PAYLOAD)])
def test_a_signed_message_is_accepted_as_its_payload_and_ends_aligned(length):
    run = trust()
    payload = PAYLOAD[:length]
    signed = run.sign("/joint_commands", payload)
    # Fast DDS pads some payloads to a multiple of 4: a signed one needs no padding.
    assert len(signed) % 4 == 0 and len(signed) - len(payload) - TRAILER_BYTES < 4
    assert run.accept("/joint_commands", signed) == payload
    assert run.refused == {}


def test_another_key_an_altered_byte_another_topic_or_no_tag_is_refused_and_counted():
    key = new_key()
    run, other = trust(key), trust()
    signed = run.sign("/joint_commands", PAYLOAD)
    flipped = bytearray(signed)
    flipped[40] ^= 1
    first = []
    receiver = Trust.from_environment(lambda topic, why: first.append(topic),
                                      {KEY_VARIABLE: key})
    for topic, data in (("/joint_commands", other.sign("/joint_commands", PAYLOAD)),
                        ("/joint_commands", bytes(flipped)),
                        ("/joint_states", signed),
                        ("/joint_commands", PAYLOAD),
                        ("/joint_commands", b"")):
        assert receiver.accept(topic, data) is None
    assert receiver.refused == {"/joint_commands": 4, "/joint_states": 1}
    assert first == ["/joint_commands", "/joint_states"]
    assert receiver.refused_text() == "/joint_commands 4, /joint_states 1"


def test_clock_is_not_signed_and_without_a_key_nothing_is():
    run = trust()
    assert run.sign("/clock", PAYLOAD) == PAYLOAD and run.accept("/clock", PAYLOAD) == PAYLOAD
    plain = Trust.from_environment(environ={})
    assert not plain.enabled
    assert plain.sign("/joint_commands", PAYLOAD) == PAYLOAD
    assert plain.accept("/joint_commands", PAYLOAD) == PAYLOAD


@pytest.mark.parametrize("text", ["zz" * 32, "ab" * 31, "ab" * 33, "not hex"])
def test_a_malformed_key_is_refused_naming_the_variable(text):
    with pytest.raises(RunKeyError, match=KEY_VARIABLE):
        Trust.from_environment(environ={KEY_VARIABLE: text})


def test_what_is_no_message_of_an_open_topic_is_refused_and_counted_as_malformed():
    from biped_record import messages
    from biped_lockstep.trust import MALFORMED, Trust
    import numpy as np

    first = []
    trust = Trust(bytes(32), lambda topic, why: first.append((topic, why)),
                  open_topics=["/leader/wrench"])
    good = messages.wrench_message(5_000_000, np.array([1.0, 2.0, 3.0]))
    assert trust.accept("/leader/wrench", good) == good          # unsigned, well-formed
    for bad in (bytes(8), good[:24], good[:12] + b"\xff" * 200, b""):
        assert trust.accept("/leader/wrench", bad) is None
    assert trust.refused == {"/leader/wrench" + MALFORMED: 4}
    assert first == [("/leader/wrench (malformed)",
                      "that are no /leader/wrench message (a malformed payload from outside "
                      "the run)")]
    assert trust.refused_text() == "/leader/wrench (malformed) 4"
