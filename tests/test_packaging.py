"""
Test that every import of a workspace package is declared where its installers look.

The rule, for each package under ros2_ws/src:

- ``package.xml`` (rosdep, colcon): every import of the package's code is an ``exec_depend``
  or ``depend`` on the import's rosdep key; every import of its tests is a ``test_depend``,
  ``exec_depend`` or ``depend``.
- ``setup.py`` (pip): ``install_requires`` names the PyPI distribution of every import of the
  package's code, except the packages of a ROS install (rclpy, message packages,
  ament_index_python, the ament linters): those come from the ROS install or from the
  ros-jazzy wheels that requirements.lock pins, under names of their own.

A package's tests may import a workspace package that depends on it (they check it against
its users); that one is not declared: colcon orders packages by all their dependencies,
test ones included, and a cycle stops the build.

Imports are read with ``ast`` (module-level and function-level, ``import x`` and
``from x import y``); the standard library, the package itself, relative imports and the
test directory's own helper modules are left out.
"""
import ast
from pathlib import Path
import re
import sys
import xml.etree.ElementTree as ElementTree

import pytest

SRC = Path(__file__).resolve().parents[1] / "ros2_ws" / "src"
WORKSPACE = tuple(sorted(p.name for p in SRC.iterdir() if (p / "package.xml").exists()))

#: Import name -> (rosdep key, PyPI distribution; None for a package of the ROS install).
#: Keys ending in ``-pip`` follow rosdep's naming of libraries that exist on PyPI only;
#: python3-rosbags-pip is in the rosdep database, the others are defined by the workspace's
#: own rosdep source, ros2_ws/rosdep.yaml (ROSDEP_SOURCE).
DEPENDENCIES = {
    "numpy": ("python3-numpy", "numpy"),
    "scipy": ("python3-scipy", "scipy"),
    "cyipopt": ("python3-cyipopt-wheels-pip", "cyipopt-wheels"),
    "yaml": ("python3-yaml", "pyyaml"),
    "matplotlib": ("python3-matplotlib", "matplotlib"),
    "mpl_toolkits": ("python3-matplotlib", "matplotlib"),
    "PIL": ("python3-pil", "pillow"),
    "pytest": ("python3-pytest", "pytest"),
    "pinocchio": ("pinocchio", "pin"),
    "mcap": ("python3-mcap-pip", "mcap"),
    "zstandard": ("python3-zstandard-pip", "zstandard"),
    "mcap_ros2": ("mcap-ros2-support", "mcap-ros2-support"),
    "rosbags": ("python3-rosbags-pip", "rosbags"),
    "foxglove": ("python3-foxglove-sdk-pip", "foxglove-sdk"),
    "websockets": ("python3-websockets", "websockets"),
    "distributed": ("python3-distributed-pip", "distributed"),
    "pyarrow": ("python3-pyarrow-pip", "pyarrow"),
    "rclpy": ("rclpy", None),
    "ament_index_python": ("ament_index_python", None),
    "ament_flake8": ("ament_flake8", None),
    "ament_pep257": ("ament_pep257", None),
    "builtin_interfaces": ("builtin_interfaces", None),
    "rcl_interfaces": ("rcl_interfaces", None),
    "diagnostic_msgs": ("diagnostic_msgs", None),
    "geometry_msgs": ("geometry_msgs", None),
    "nav_msgs": ("nav_msgs", None),
    "rosgraph_msgs": ("rosgraph_msgs", None),
    "sensor_msgs": ("sensor_msgs", None),
    "std_msgs": ("std_msgs", None),
    "tf2_msgs": ("tf2_msgs", None),
    "visualization_msgs": ("visualization_msgs", None),
    **{name: (name, name) for name in WORKSPACE},
}
RUN_TAGS = ("depend", "exec_depend")
TEST_TAGS = (*RUN_TAGS, "test_depend")
ALL_TAGS = (*TEST_TAGS, "build_depend", "buildtool_depend", "build_export_depend")
#: The keys of the workspace's package.xml files that ros/rosdistro defines, read there at
#: commit 8468e88 (2026-08-22): system keys in rosdep/base.yaml and rosdep/python.yaml, ROS
#: packages in jazzy/distribution.yaml. A key added to a package.xml must be found there and
#: added here, or defined in ROSDEP_SOURCE.
ROSDISTRO_KEYS = frozenset({
    # rosdep/base.yaml
    "eigen", "pybind11-dev",
    # rosdep/python.yaml
    "python3-numpy", "python3-scipy", "python3-yaml", "python3-matplotlib", "python3-pil",
    "python3-pytest", "python3-rosbags-pip", "mcap-ros2-support", "python3-websockets",
    # jazzy/distribution.yaml
    "ament_flake8", "ament_pep257", "ament_index_python", "rclpy", "rcl_interfaces",
    "builtin_interfaces", "diagnostic_msgs", "geometry_msgs", "nav_msgs", "rosgraph_msgs",
    "sensor_msgs", "std_msgs", "tf2_msgs", "visualization_msgs", "pinocchio",
})
ROSDEP_SOURCE = SRC.parent / "rosdep.yaml"
LOCK = SRC.parents[1] / "requirements.lock"


def imported_names(path: Path) -> set:
    """Top-level names of the absolute imports anywhere in a Python file."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def third_party_imports(files, own: set) -> dict:
    """Import name -> the files that import it, leaving out the stdlib and ``own``."""
    found = {}
    for path in files:
        for name in imported_names(path) - own - set(sys.stdlib_module_names):
            found.setdefault(name, []).append(path.name)
    return found


def declared_keys(package: Path, tags) -> set:
    """Return the rosdep keys that package.xml declares under ``tags``."""
    root = ElementTree.parse(package / "package.xml").getroot()
    return {element.text.strip() for tag in tags for element in root.iter(tag)}


def normalized(distribution: str) -> str:
    """Return a PyPI name as PEP 503 compares them."""
    return re.sub(r"[-_.]+", "-", distribution).lower()


def install_requires(package: Path) -> set:
    """Return the distributions that setup.py's ``setup(install_requires=[...])`` names."""
    for node in ast.walk(ast.parse((package / "setup.py").read_text())):
        if isinstance(node, ast.keyword) and node.arg == "install_requires":
            return {normalized(re.split(r"[<>=!~;\[ ]", item.value)[0])
                    for item in node.value.elts}
    return set()


def dependents(package: str, workspace: Path) -> set:
    """Return the packages in ``workspace`` that depend on ``package``, directly or not."""
    runs_on = {path.parent.name: declared_keys(path.parent, RUN_TAGS)
               for path in workspace.glob("*/package.xml")}
    found, grown = set(), True
    while grown:
        more = {name for name, keys in runs_on.items() if keys & (found | {package})}
        grown, found = bool(more - found), found | more
    return found


def undeclared(package: Path) -> list:
    """One line per import of ``package`` that its package.xml or setup.py leaves out."""
    problems = []
    code = third_party_imports(sorted((package / package.name).rglob("*.py")), {package.name})
    tests = sorted((package / "test").glob("*.py"))
    helpers = {path.stem for path in tests} | dependents(package.name, package.parent)
    run_keys, test_keys = declared_keys(package, RUN_TAGS), declared_keys(package, TEST_TAGS)
    requires = install_requires(package)
    for found, keys, where in ((code, run_keys, "exec_depend"),
                               (third_party_imports(tests, {package.name} | helpers),
                                test_keys, "test_depend")):
        for name, files in sorted(found.items()):
            if name not in DEPENDENCIES:
                problems.append(f"{name} (imported by {', '.join(files)}) is not in "
                                "DEPENDENCIES: add its rosdep key and PyPI name")
                continue
            key, distribution = DEPENDENCIES[name]
            if key not in keys:
                problems.append(f"package.xml lacks <{where}>{key}</{where}> for {name} "
                                f"({', '.join(files)})")
            if (where == "exec_depend" and distribution is not None
                    and normalized(distribution) not in requires):
                problems.append(f"setup.py install_requires lacks {distribution!r} for {name} "
                                f"({', '.join(files)})")
    return problems


@pytest.mark.parametrize("name", WORKSPACE)
def test_every_import_of_a_package_is_declared(name):
    assert undeclared(SRC / name) == []


def test_the_message_packages_named_in_topics_are_declared_by_the_lockstep_layer():
    # topics.message_class imports them by name, where ast does not see an import.
    from biped_record.topics import TYPES

    packages = {kind.split("/")[0] for kind in TYPES.values()}
    assert packages - declared_keys(SRC / "biped_lockstep", RUN_TAGS) == set()


def test_an_undeclared_import_fails(tmp_path):
    package = tmp_path / "demo_pkg"
    (package / "demo_pkg").mkdir(parents=True)
    (package / "test").mkdir()
    (package / "package.xml").write_text(
        "<package format='3'><name>demo_pkg</name>"
        "<exec_depend>python3-numpy</exec_depend><exec_depend>rclpy</exec_depend>"
        "<test_depend>python3-pytest</test_depend></package>")
    (package / "setup.py").write_text(
        "from setuptools import setup\nsetup(name='demo_pkg', install_requires=['numpy'])\n")
    (package / "demo_pkg" / "__init__.py").write_text(
        "import json\nimport numpy as np\nimport rclpy\nfrom demo_pkg import core\n"
        "from . import other\n\n\ndef later():\n    from scipy.linalg import solve\n"
        "    import yaml.constructor\n    import unknown_lib\n")
    (package / "test" / "helper.py").write_text("")
    (package / "test" / "test_demo.py").write_text(
        "import helper\nimport pytest\nfrom geometry_msgs.msg import Twist\nimport demo_user\n")
    (tmp_path / "demo_user").mkdir()
    (tmp_path / "demo_user" / "package.xml").write_text(
        "<package format='3'><name>demo_user</name><exec_depend>demo_pkg</exec_depend></package>")
    assert undeclared(package) == [
        "package.xml lacks <exec_depend>python3-scipy</exec_depend> for scipy (__init__.py)",
        "setup.py install_requires lacks 'scipy' for scipy (__init__.py)",
        "unknown_lib (imported by __init__.py) is not in DEPENDENCIES: add its rosdep key "
        "and PyPI name",
        "package.xml lacks <exec_depend>python3-yaml</exec_depend> for yaml (__init__.py)",
        "setup.py install_requires lacks 'pyyaml' for yaml (__init__.py)",
        "package.xml lacks <test_depend>geometry_msgs</test_depend> for geometry_msgs "
        "(test_demo.py)",
    ]


def locked_distributions() -> set:
    """Return the PEP 503 names that requirements.lock pins."""
    return {normalized(line.split("==")[0]) for line in LOCK.read_text().splitlines()
            if line and not line.startswith("#")}


def test_every_rosdep_key_resolves_from_rosdistro_or_the_shipped_source():
    import yaml

    source = yaml.safe_load(ROSDEP_SOURCE.read_text())
    used = set().union(*(declared_keys(SRC / name, ALL_TAGS) for name in WORKSPACE))
    unresolved = used - set(WORKSPACE) - ROSDISTRO_KEYS - set(source)
    assert unresolved == set(), "define these in ros2_ws/rosdep.yaml or check them in rosdistro"
    assert set(source) <= used, "ros2_ws/rosdep.yaml defines keys no package.xml uses"
    assert not set(source) & ROSDISTRO_KEYS, "a shipped key would shadow rosdistro's"
    locked = locked_distributions()
    for key, rule in source.items():
        packages = rule["*"]["pip"]["packages"]
        assert packages and {normalized(name) for name in packages} <= locked, key
