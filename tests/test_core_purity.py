"""Every core module imports with rclpy and ROS message packages unavailable."""
import subprocess
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "ros2_ws" / "src"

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


def core_modules():
    modules = []
    for package in ("biped_description", "biped_sim"):
        root = SRC / package
        for path in sorted((root / package).rglob("*.py")):
            if package == "biped_description" or "core" in path.parts:
                parts = path.relative_to(root).with_suffix("").parts
                modules.append(".".join(p for p in parts if p != "__init__"))
    return modules


def test_core_modules_import_without_ros():
    modules = core_modules()
    assert "biped_sim.core.integrator" in modules and "biped_description.model" in modules
    done = subprocess.run([sys.executable, "-c", BLOCKER, *modules], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert int(done.stdout) == len(modules)
