"""
The robot parameter file is read and checked as a scenario is (``yaml_file``, ``fields``).

A malformed one is refused with one line naming the file and the field.
"""
import re

from biped_description.params import default_params_path, load_params, ParameterError
import pytest

GOOD = default_params_path().read_text()


def edited(old: str, new: str) -> str:
    assert old in GOOD, old
    return GOOD.replace(old, new, 1)


MALFORMED = {
    "not a mapping": ("- 1\n", "top level: expected a mapping of fields"),
    "unknown field": (GOOD + "wheels: 4\n", "top level: unknown field.* wheels"),
    "unknown torso field": (edited("torso:", "torso:\n  colour: red"),
                            "torso: unknown field.* colour"),
    "wrong version": (edited("schema_version: 1", "schema_version: 2"),
                      "schema_version: expected 1, got 2"),
    "missing gravity": (edited("gravity: 9.81", ""), "gravity: missing"),
    "missing section": (GOOD.split("limits:")[0], "limits: missing"),
    "section not a mapping": (GOOD.split("limits:")[0] + "limits: 3\n",
                              "limits: expected a mapping, got 3"),
    "mass as text": (edited("mass: 12.0", "mass: heavy"),
                     r"torso.mass: expected a number \[kg\], got 'heavy'"),
    "negative length": (edited("length: 0.40", "length: -0.4"),
                        r"thigh.length: -0.4 m is outside \(0, 5\] m"),
    "infinite gravity": (edited("gravity: 9.81", "gravity: .inf"),
                         "gravity: expected a finite number, got inf"),
    "inertia of two": (edited("inertia: [0.49, 0.42, 0.11]", "inertia: [0.49, 0.42]"),
                       r"torso.inertia: expected a list of 3 numbers \[kg m\^2\]"),
    "zero inertia": (edited("inertia: [0.49, 0.42, 0.11]", "inertia: [0.49, 0, 0.11]"),
                     r"torso.inertia\[1\]: 0 kg m\^2 is outside \(0, 1000\]"),
    "shoulder a boolean": (edited("shoulder_position: [0.10, 0.0, 0.45]",
                                  "shoulder_position: [0.10, true, 0.45]"),
                           r"shoulder_position\[1\]: expected a number \[m\]"),
    "COM beyond the link": (edited("com_from_proximal: 0.24", "com_from_proximal: 0.5"),
                            "shin.com_from_proximal: 0.5 m is beyond the link's length"),
    "duplicate key": (edited("hip_width: 0.20", "hip_width: 0.20\nhip_width: 0.30"),
                      "hip_width: duplicate key on line"),
    "YAML 1.1 number": (edited("gravity: 9.81", "gravity: 981e-2"), None),
    "implausible mass": (edited("mass: 6.8", "mass: 1e300"),
                         r"thigh.mass: 1e\+300 kg is outside \(0, 1000\] kg"),
    "implausible body radius": (edited("body_radius: 0.20", "body_radius: 1e5"),
                                r"body_radius: 100000 m is outside \(0, 5\] m"),
    "body radius longer than the leg": (
        edited("body_radius: 0.20", "body_radius: 2.0"),
        r"body_radius: 2 m is outside \[0.1, 0.8\] m, from half the hip width"),
    "body radius inside the hips": (edited("body_radius: 0.20", "body_radius: 0.05"),
                                    r"body_radius: 0.05 m is outside \[0.1, 0.8\] m"),
    "inertia no body has": (edited("inertia: [0.49, 0.42, 0.11]", "inertia: [0.49, 0.2, 0.11]"),
                            r"torso.inertia\[0\]: 0.49 kg m\^2 exceeds the sum of the other"),
    "COM above the torso": (edited("com_height: 0.24", "com_height: 0.7"),
                            "torso.com_height: 0.7 m is above the torso's height"),
    "implausible gravity": (edited("gravity: 9.81", "gravity: 1e6"),
                            r"gravity: 1e\+06 m/s\^2 is outside \(0, 100\]"),
    "implausible torque": (edited("leg_torque: 150.0", "leg_torque: 1e9"),
                           r"limits.leg_torque: 1e\+09 N m is outside \(0, 10000\] N m"),
    "joint range missing a joint": (edited("  elbow: [-2.6, 0.0]", ""),
                                    "joint_range.elbow: missing"),
    "joint range reversed": (edited("knee: [-0.1, 2.4]", "knee: [2.4, -0.1]"),
                             "joint_range.knee: the lower end 2.4 rad is not below the upper"),
    "joint range beyond a half turn": (
        edited("hip_pitch: [-2.0, 0.6]", "hip_pitch: [-4.0, 0.6]"),
        r"joint_range.hip_pitch\[0\]: -4 rad is outside \[-3.14159, 3.14159\] rad"),
    "joint range of an unknown joint": (edited("joint_range:", "joint_range:\n  wrist: [0, 1]"),
                                        "joint_range: unknown field.* wrist"),
}


@pytest.mark.parametrize("content, message", MALFORMED.values(), ids=MALFORMED.keys())
def test_a_malformed_robot_file_is_refused_naming_the_file_and_the_field(tmp_path, content,
                                                                         message):
    path = tmp_path / "robot.yaml"
    path.write_text(content)
    if message is None:          # read as YAML 1.2 reads it: a number, not text
        assert load_params(path).gravity == pytest.approx(9.81)
        return
    with pytest.raises(ParameterError) as refused:
        load_params(path)
    text = str(refused.value)
    assert text.startswith(f"{path}: ") and "\n" not in text, text
    assert re.search(message, text), text


def test_a_robot_file_that_is_not_a_regular_file_is_refused_unread():
    with pytest.raises(ParameterError, match=r"/dev/zero: not a regular file \(a device\)"):
        load_params("/dev/zero")
