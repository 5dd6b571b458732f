"""
The Docker image (docker/Dockerfile) installs every runtime dependency at the lock's pins.

No Docker engine is used: the test reads the Dockerfile. The workspace packages' runtime
dependencies are their setup.py ``install_requires``. In the image, FROM ros:jazzy, the ones
ROS's own binaries are built against come from the distribution, as rosdep resolves their
package.xml keys (numpy first: ROS's message packages are compiled against Ubuntu's, which
a numpy from PyPI would replace). Every other one, and everything it needs in turn (read from
this virtualenv's installed metadata), is on the Dockerfile's ``pip3 install`` at exactly the
version requirements.lock pins, installed without dependency resolution, so that the image has
the set CI tests and nothing pip would choose.
"""
from pathlib import Path
import re
import shlex

from packaging.markers import default_environment
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCKERFILE = ROOT / "docker" / "Dockerfile"
LOCK = ROOT / "requirements.lock"
#: PyPI distribution -> the Ubuntu (noble) or ROS package the image takes it from instead.
FROM_DISTRIBUTION = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "pyyaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "pillow": "python3-pil",
    "setuptools": "python3-setuptools",
    "pin": "ros-jazzy-pinocchio",
    "cmeel-eigen": "libeigen3-dev",
    "pybind11": "pybind11-dev",
}
#: The image's Python (Ubuntu 24.04, ros:jazzy), for the dependencies' environment markers.
IMAGE_PYTHON = "3.12"


def instructions(text: str) -> list:
    """Return the Dockerfile's instructions, continuation lines joined, comments left out."""
    joined, out = "", []
    for line in text.splitlines():
        if line.lstrip().startswith("#") and not joined:
            continue
        if line.endswith("\\"):
            joined += line[:-1] + " "
            continue
        if (joined + line).strip():
            out.append(joined + line)
        joined = ""
    return out


def commands(text: str, program: tuple) -> list:
    """Return the argument lists of every ``program`` (e.g. ``("pip3", "install")``) run."""
    found = []
    for instruction in instructions(text):
        if not instruction.startswith("RUN "):
            continue
        for part in re.split(r"&&|;", instruction[4:]):
            words = shlex.split(part)
            if tuple(words[:len(program)]) == program:
                found.append(words[len(program):])
    return found


def locked() -> dict:
    """Return canonical name -> pinned version, from requirements.lock."""
    pins = {}
    for line in LOCK.read_text().splitlines():
        if line and not line.startswith("#"):
            name, version = line.split("==")
            pins[canonicalize_name(name)] = version
    return pins


def runtime_requirements() -> set:
    """Return the canonical names every workspace package's setup.py requires to run."""
    from test_packaging import install_requires, SRC, WORKSPACE

    names = set().union(*(install_requires(SRC / package) for package in WORKSPACE))
    return {canonicalize_name(name) for name in names} - {
        canonicalize_name(package) for package in WORKSPACE}


def needed_from_pypi(roots: set) -> set:
    """Return ``roots`` and what they need, minus what the distribution gives, by metadata."""
    import importlib.metadata as metadata

    environment = dict(default_environment(), python_version=IMAGE_PYTHON,
                       python_full_version=f"{IMAGE_PYTHON}.3", extra="")
    given = {canonicalize_name(name) for name in FROM_DISTRIBUTION}
    found, todo = set(), sorted(roots - given)
    while todo:
        name = todo.pop()
        if name in found:
            continue
        found.add(name)
        for text in metadata.distribution(name).requires or []:
            requirement = Requirement(text)
            if requirement.marker is None or requirement.marker.evaluate(environment):
                child = canonicalize_name(requirement.name)
                if child not in given and child not in found:
                    todo.append(child)
    return found


def pip_pins(text: str) -> dict:
    """Return canonical name -> version of what the Dockerfile's ``pip3 install`` pins."""
    pins = {}
    for arguments in commands(text, ("pip3", "install")):
        assert "--no-deps" in arguments, "pip3 install must not resolve on its own"
        for argument in arguments:
            if not argument.startswith("-"):
                name, separator, version = argument.partition("==")
                assert separator, f"{argument}: not pinned"
                pins[canonicalize_name(name)] = version
    return pins


def apt_packages(text: str) -> set:
    return {word for arguments in commands(text, ("apt-get", "install")) for word in arguments
            if not word.startswith("-")}


def image_problems(text: str) -> list:
    """One line per runtime dependency the Dockerfile ``text`` misses or pins otherwise."""
    pins, lock = pip_pins(text), locked()
    needed = needed_from_pypi(runtime_requirements())
    problems = [f"{name}: not installed by the image" for name in sorted(needed - set(pins))]
    problems += [f"{name}: installed by the image, needed by nothing"
                 for name in sorted(set(pins) - needed)]
    problems += [f"{name}: {pins[name]} in the image, {lock.get(name)} in requirements.lock"
                 for name in sorted(set(pins) & needed) if pins[name] != lock.get(name)]
    return problems


def test_the_image_pins_every_runtime_dependency_as_the_lock_does():
    assert {"foxglove-sdk", "dask", "distributed", "pyarrow", "mcap", "rosbags"} <= (
        needed_from_pypi(runtime_requirements()))
    assert image_problems(DOCKERFILE.read_text()) == []


def test_a_missing_a_stale_and_a_needless_pin_are_each_named():
    text = DOCKERFILE.read_text()
    dask = pip_pins(text)["dask"]
    broken = (re.sub(r"\s+pyarrow==\S+", " ", text).replace(f"dask=={dask}", "dask==2000.1.0")
              .replace("--no-deps", "--no-deps six==1.16.0", 1))
    assert image_problems(broken) == [
        "pyarrow: not installed by the image", "six: installed by the image, needed by nothing",
        f"dask: 2000.1.0 in the image, {dask} in requirements.lock"]


def test_the_image_takes_the_rest_from_the_distribution():
    apt = apt_packages(DOCKERFILE.read_text())
    needed = runtime_requirements()
    assert {FROM_DISTRIBUTION[name] for name in needed if name in FROM_DISTRIBUTION} <= apt
    assert "ros-jazzy-tf2-msgs" in apt


@pytest.mark.parametrize("broken, problem", [
    ("RUN pip3 install --break-system-packages mcap==1.6.0\n", "must not resolve"),
    ("RUN pip3 install --no-deps --break-system-packages mcap\n", "not pinned"),
])
def test_a_pip_line_that_resolves_or_is_unpinned_is_refused(broken, problem):
    with pytest.raises(AssertionError, match=problem):
        pip_pins(broken)
