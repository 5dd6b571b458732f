"""
Every node parameter is declared once, in its node's table.

The shipped configs and the table of docs/interfaces.md are what the tables render, a node
started with its config gets every default, and the tables import without ROS.
"""
from pathlib import Path
import subprocess
import sys

from biped_bringup import parameter_files
from biped_bringup.parameter_files import config_path, docs_table, NODES, render_config
from biped_controller.gait_file import default_gait_file
import pytest

ROOT = Path(__file__).resolve().parents[4]
STALE = (f"is stale: run .venv/bin/{parameter_files.COMMAND} from the repository root "
         "(it rewrites the configs and the table of docs/interfaces.md)")


@pytest.mark.parametrize("node", NODES)
def test_the_shipped_config_is_what_the_table_renders(node):
    assert (ROOT / config_path(node)).read_text() == render_config(node), \
        f"{config_path(node)} {STALE}"


def test_the_docs_table_is_what_the_tables_render():
    text = (ROOT / parameter_files.DOCS).read_text()
    assert docs_table(text) == parameter_files.render_docs_table(), \
        f"the parameter table of {parameter_files.DOCS} {STALE}"


def test_the_tables_import_without_ros():
    blocker = ("import importlib.abc, sys\n"
               "class Block(importlib.abc.MetaPathFinder):\n"
               "    def find_spec(self, name, path=None, target=None):\n"
               "        if name.split('.')[0] in ('rclpy', 'rcl_interfaces'):\n"
               "            raise ImportError(name)\n"
               "sys.meta_path.insert(0, Block())\n"
               "import biped_sim.parameters, biped_controller.parameters, "
               "leader_node.parameters, biped_lockstep.parameters, "
               "biped_bringup.parameter_files\n")
    done = subprocess.run([sys.executable, "-c", blocker], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr


def test_what_the_plant_and_the_leader_share_has_one_range():
    from biped_sim.parameters import PLANT_PARAMETERS
    from leader_node.parameters import LEADER_PARAMETERS

    assert PLANT_PARAMETERS["command_hold"].range == LEADER_PARAMETERS["command_hold"].range


def test_a_node_started_with_its_config_has_every_default(ros_domain):
    from rclpy.parameter import Parameter

    from biped_controller.node import ControllerNode
    from biped_sim.node import PlantNode
    from leader_node.node import LeaderNode

    classes = {"biped_sim": PlantNode, "biped_controller": ControllerNode,
               "leader": LeaderNode}
    for node_name, node_class in classes.items():
        # The plant knows no gait: its one required parameter comes on top of the file.
        overrides = ([Parameter("start_state", value=str(default_gait_file()))]
                     if node_name == "biped_sim" else [])
        node = node_class(cli_args=["--ros-args", "--params-file",
                                    str(ROOT / config_path(node_name))],
                          parameter_overrides=overrides)
        try:
            table = NODES[node_name][2]
            # Every value came from the file (a file ROS cannot read fails above).
            assert {p.name for p in table} <= set(node._parameter_overrides)
            for parameter in table:
                value = node.get_parameter(parameter.name).value
                if parameter.required:
                    continue
                assert (tuple(value) if isinstance(parameter.default, tuple) else value) \
                    == parameter.default, (node_name, parameter.name)
                described = node.describe_parameter(parameter.name)
                assert described.read_only == parameter.read_only
                if parameter.range is not None:
                    declared = (described.floating_point_range or described.integer_range)[0]
                    assert (declared.from_value, declared.to_value) == parameter.range
        finally:
            if node_name == "biped_sim":
                node.events.shutdown()
            node.destroy_node()


def test_a_whole_number_of_seconds_reaches_the_plant_as_its_double_parameter(ros_domain,
                                                                             tmp_path):
    from rclpy.parameter import Parameter

    from biped_bringup.runner import node_parameters
    from biped_bringup.scenario import load_scenario
    from biped_sim.node import PlantNode

    given = node_parameters(load_scenario(), tmp_path / "run", 5)["biped_sim"]
    assert isinstance(given["duration"], float)
    plant = PlantNode(parameter_overrides=[Parameter(name, value=given[name])
                                           for name in ("start_state", "duration")])
    try:
        assert plant.duration == 5.0
    finally:
        plant.events.shutdown()
        plant.destroy_node()
