"""A live leader's commands as the plant hears them: what is recorded, when the input is stale."""
import struct

from biped_sim.live_commands import ABSURD_COMMAND, LiveCommands

MS = 1_000_000


def twist(speed: float, turn_rate: float) -> bytes:
    """Return a serialized geometry_msgs/Twist (little-endian CDR): linear.x, angular.z."""
    return b"\x00\x01\x00\x00" + struct.pack("<6d", speed, 0.0, 0.0, 0.0, 0.0, turn_rate)


def test_the_latest_command_of_a_tick_is_taken_once_and_every_one_heard_is_counted():
    commands = LiveCommands(hold=1.0)
    assert commands.take(0) is None and commands.stale(0)
    for speed in (0.1, 0.2, 0.3):
        commands.hear(twist(speed, 0.0))
    assert commands.take(5 * MS) == twist(0.3, 0.0)
    assert commands.take(6 * MS) is None
    assert (commands.heard, commands.recorded, commands.last_live_ns) == (3, 1, 5 * MS)


def test_the_input_goes_stale_past_the_hold_after_the_last_live_command():
    commands = LiveCommands(hold=0.5)
    commands.hear(twist(0.5, 0.1))
    commands.take(100 * MS)
    assert not commands.stale(600 * MS)
    assert commands.stale(601 * MS)


def test_an_absurd_or_broken_command_is_recorded_but_keeps_no_input_live():
    commands = LiveCommands(hold=1.0)
    for data in (twist(ABSURD_COMMAND[0] * 2, 0.0), twist(0.0, float("nan")), b"\x00\x01"):
        commands.hear(data)
        assert commands.take(0) == data
    assert commands.recorded == 3 and commands.last_live_ns is None and commands.stale(0)
