"""
The files rendered from the nodes' parameter tables (``biped_lockstep.parameters``).

They are each node's shipped YAML config and the table of docs/interfaces.md, "Parameters".

A test keeps the committed files equal to what this renders. Rewrite them with
``.venv/bin/python -m biped_bringup.parameter_files`` from the repository root.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path
import textwrap

from biped_controller.parameters import CONTROLLER_PARAMETERS
from biped_lockstep.parameters import FloatList, Parameter, PEER_PARAMETERS
from biped_sim.parameters import PLANT_PARAMETERS
from leader_node.parameters import LEADER_PARAMETERS

COMMAND = "python -m biped_bringup.parameter_files"
#: node name -> (its package, its config file in the package, its whole table).
NODES = {
    "biped_sim": ("biped_sim", "config/biped_sim.yaml", PLANT_PARAMETERS),
    "biped_controller": ("biped_controller", "config/biped_controller.yaml",
                         PEER_PARAMETERS + CONTROLLER_PARAMETERS),
    "leader": ("leader_node", "config/leader.yaml", PEER_PARAMETERS + LEADER_PARAMETERS),
}
DOCS = Path("docs/interfaces.md")
#: The generated table of DOCS lies between these two lines.
DOCS_BEGIN = (f"<!-- Generated from the nodes' parameter tables by `{COMMAND}`; "
              "do not edit. -->")
DOCS_END = "<!-- End of the generated parameter table. -->"
ROS_TYPES = {bool: "bool", int: "integer", float: "double", str: "string",
             FloatList: "double[]"}


def config_path(node: str) -> Path:
    """Return the node's config file, relative to the repository root."""
    package, relative, _ = NODES[node]
    return Path("ros2_ws/src") / package / relative


def _yaml_value(value) -> str:
    """
    Render a value as ROS's YAML parameter parser reads it back with the parameter's type.

    Floats keep their point, texts are quoted.
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, tuple):
        return f"[{', '.join(repr(v) for v in value)}]"
    return repr(value)


def _limits(parameter: Parameter) -> str:
    if parameter.range is not None:
        return f"[{parameter.range[0]:g}, {parameter.range[1]:g}]"
    if parameter.choices:
        return " or ".join(parameter.choices)
    return ""


def _meaning(parameter: Parameter) -> str:
    return parameter.description + ("" if parameter.read_only else " (may be set while the "
                                    "node runs)")


def render_config(node: str) -> str:
    """Render the node's YAML config: every parameter at its default, each with what it means."""
    _, _, table = NODES[node]
    lines = [f"# Parameters of the {node} node at their defaults. Generated from its "
             f"parameter table by", f"# `{COMMAND}`: do not edit.",
             "# Use: --ros-args --params-file FILE (docs/interfaces.md, \"Parameters\").",
             "/**:", "  ros__parameters:"]
    for parameter in table:
        unit = f" [{parameter.unit}]" if parameter.unit else ""
        limits = _limits(parameter)
        about = (f"{_meaning(parameter)}{unit}{'; ' + limits if limits else ''}"
                 f"{'; required' if parameter.required else ''}")
        lines += textwrap.wrap(about, 99, initial_indent="    # ", subsequent_indent="    # ")
        lines.append(f"    {parameter.name}: {_yaml_value(parameter.default)}")
    return "\n".join(lines) + "\n"


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def render_docs_table() -> str:
    """Render the Markdown table of every node's parameters, between DOCS_BEGIN and DOCS_END."""
    rows = [DOCS_BEGIN, "",
            "| node | parameter | type | default | unit | range | meaning |",
            "|---|---|---|---|---|---|---|"]
    for node, (_, _, table) in NODES.items():
        for i, parameter in enumerate(table):
            default = "required" if parameter.required else \
                f"`{_yaml_value(parameter.default)}`"
            rows.append(f"| {node if i == 0 else ''} | `{parameter.name}` | "
                        f"{ROS_TYPES[parameter.type]} | {default} | {parameter.unit or '–'} | "
                        f"{_cell(_limits(parameter)) or '–'} | {_cell(_meaning(parameter))} |")
    return "\n".join([*rows, "", DOCS_END])


def docs_table(text: str) -> str:
    """Return the generated part of DOCS's text (from DOCS_BEGIN to DOCS_END)."""
    begin, end = text.index(DOCS_BEGIN), text.index(DOCS_END) + len(DOCS_END)
    return text[begin:end]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument("--root", default=".", help="the repository (default: here)")
    root = Path(parser.parse_args(argv).root)
    docs = root / DOCS
    if not docs.is_file():
        parser.error(f"{docs} not found: run from the repository root or give --root")
    for node in NODES:
        (root / config_path(node)).write_text(render_config(node))
    text = docs.read_text()
    docs.write_text(text.replace(docs_table(text), render_docs_table()))


if __name__ == "__main__":
    main()
