"""
Every core/ module imports only the standard library, numpy, scipy, pinocchio and the description.

None can reach rclpy or ROS message packages even indirectly, and neither can any module of
biped_record (the record, read by tools without ROS).
"""
import ast
from pathlib import Path
import subprocess
import sys

SRC = Path(__file__).resolve().parents[1] / "ros2_ws" / "src"
CORES = ("biped_sim", "biped_controller", "leader_node")
ALLOWED = {"numpy", "scipy", "pinocchio", "biped_description"}

BLOCKER = """
import importlib.abc, sys
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        root = name.split(".")[0]
        if root in ("rclpy", "rosidl_runtime_py") or root.endswith("_msgs"):
            raise ImportError(f"core code must not import {name}")
        return None
sys.meta_path.insert(0, Block())
import importlib
for module in sys.argv[1:]:
    importlib.import_module(module)
print(len(sys.argv) - 1)
"""


def module_name(package: str, path: Path) -> str:
    parts = path.relative_to(SRC / package).with_suffix("").parts
    return ".".join(p for p in parts if p != "__init__")


def core_files():
    return {package: sorted((SRC / package / package / "core").rglob("*.py"))
            for package in CORES}


def imported_roots(path: Path) -> set:
    roots = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            roots |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            roots.add(node.module.split(".")[0])
    return roots - {"__future__"}


def test_core_modules_import_only_what_they_may():
    stdlib = set(sys.stdlib_module_names)
    for package, files in core_files().items():
        assert files, package
        for path in files:
            foreign = imported_roots(path) - stdlib - ALLOWED - {package}
            assert not foreign, f"{path.relative_to(SRC)} imports {sorted(foreign)}"


def test_core_modules_import_without_ros():
    modules = [module_name(p, f) for p, files in core_files().items() for f in files]
    description = SRC / "biped_description" / "biped_description"
    modules += [module_name("biped_description", f) for f in sorted(description.glob("*.py"))]
    assert "biped_sim.core.integrator" in modules and "biped_controller.core.law" in modules
    done = subprocess.run([sys.executable, "-c", BLOCKER, *modules], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert int(done.stdout) == len(modules)


def test_the_record_package_imports_without_ros():
    """biped_record is read by tools with no ROS install: no module of it reaches rclpy."""
    package = SRC / "biped_record" / "biped_record"
    modules = [module_name("biped_record", f) for f in sorted(package.glob("*.py"))]
    assert "biped_record.writer" in modules and "biped_record.summary" in modules
    done = subprocess.run([sys.executable, "-c", BLOCKER, *modules], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert int(done.stdout) == len(modules)
