"""
Declaring a node's parameter table (``biped_lockstep.parameters``) on the node.

Each parameter gets a ParameterDescriptor from its row: the description with its unit,
read-only, the range (which ROS enforces on every value it is given), the choices as an
additional constraint (checked here, ROS has no such descriptor).
"""
from __future__ import annotations

from types import SimpleNamespace

from biped_lockstep.parameters import FloatList, Parameter, ParameterTable
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node


def descriptor(parameter: Parameter) -> ParameterDescriptor:
    unit = f" [{parameter.unit}]" if parameter.unit else ""
    constraints = []
    if parameter.choices:
        constraints.append(f"one of: {', '.join(parameter.choices)}")
    if parameter.required:
        constraints.append("required")
    ranges = {}
    if parameter.range is not None:
        low, high = parameter.range
        ranges = ({"floating_point_range": [FloatingPointRange(from_value=low, to_value=high)]}
                  if parameter.type is float else
                  {"integer_range": [IntegerRange(from_value=int(low), to_value=int(high))]})
    return ParameterDescriptor(description=parameter.description + unit,
                               additional_constraints="; ".join(constraints),
                               read_only=parameter.read_only, **ranges)


def declare(node: Node, table: ParameterTable) -> SimpleNamespace:
    """
    Declare every parameter of ``table`` on ``node``; return their values, by name.

    The values are in the table's Python types. ValueError names a parameter whose value is
    refused.
    """
    values = {}
    for parameter in table:
        default = (list(parameter.default) if parameter.type is FloatList
                   else parameter.default)
        value = node.declare_parameter(parameter.name, default, descriptor(parameter)).value
        values[parameter.name] = parameter.checked(value)
    return SimpleNamespace(**values)
