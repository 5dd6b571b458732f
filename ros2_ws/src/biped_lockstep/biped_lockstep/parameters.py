"""
Node parameters, each declared once, as generate_parameter_library does.

There is a table per node (``biped_sim.parameters``, ``biped_controller.parameters``,
``leader_node.parameters``), and :data:`PEER_PARAMETERS` here for what the controller and
the leader share.

From a table the node declares its parameters (``biped_lockstep.declaration``), the shipped
YAML configs and the table in docs/interfaces.md are rendered
(``biped_bringup.parameter_files``, a test keeps them equal), and the scenario reader takes
the ranges it holds a scenario to (``biped_bringup.scenario``). ROS-free.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

#: A list of numbers (a ROS double array).
FloatList = tuple[float, ...]
TYPES = (bool, int, float, str, FloatList)


@dataclass(frozen=True)
class Parameter:
    """
    One parameter of a node's table.

    name (REP style, lower case), type (one of :data:`TYPES`), default, unit ('' for text
    and flags, '-' for a pure number), description, and either range (low, high: closed, in
    the unit) or choices (the texts it may take). required: the default ('') is no value and
    the node refuses to start without one. read_only: set at start only.
    """

    name: str
    type: type  # noqa: A003 - a field of the row, not the builtin
    default: bool | int | float | str | FloatList
    unit: str
    description: str
    range: tuple[float, float] | None = None  # noqa: A003 - a field of the row, not the builtin
    choices: tuple[str, ...] = ()
    required: bool = False
    read_only: bool = True

    def __post_init__(self):
        if self.type not in TYPES:
            raise TypeError(f"parameter {self.name}: type {self.type} is not one of {TYPES}")
        scalar = self.type if self.type is not FloatList else tuple
        if type(self.default) is not scalar or (self.type is FloatList and not all(
                type(v) is float for v in self.default)):
            raise TypeError(f"parameter {self.name}: default {self.default!r} is not a "
                            f"{self.type}")
        if self.range is not None:
            low, high = self.range
            if self.type not in (int, float) or not math.isfinite(low) or \
                    not math.isfinite(high) or not low <= self.default <= high:
                raise ValueError(f"parameter {self.name}: range {self.range} does not hold "
                                 f"the default {self.default!r}")
        if self.choices and (self.type is not str or self.default not in self.choices):
            raise ValueError(f"parameter {self.name}: choices {self.choices} do not hold "
                             f"the default {self.default!r}")

    def checked(self, value):
        """
        Return ``value`` as given to the node, in this parameter's Python type.

        Raise ValueError if it is not one of the choices, or if a required parameter has
        none.
        """
        if self.type is FloatList:
            value = tuple(float(v) for v in value)
        if self.required and value == self.default:
            raise ValueError(f"parameter {self.name} is required: {self.description}")
        if self.choices and value not in self.choices:
            raise ValueError(f"parameter {self.name}: expected one of "
                             f"{', '.join(self.choices)}, got {value!r}")
        return value


class ParameterTable(tuple):
    """A node's parameters, in order, each name once; ``table[name]`` is one of them."""

    def __new__(cls, *parameters: Parameter):
        names = [p.name for p in parameters]
        twice = sorted({name for name in names if names.count(name) > 1})
        if twice:
            raise ValueError(f"parameters declared twice: {', '.join(twice)}")
        return super().__new__(cls, parameters)

    def __getitem__(self, key):
        if isinstance(key, str):
            for parameter in self:
                if parameter.name == key:
                    return parameter
            raise KeyError(key)
        return super().__getitem__(key)

    def __add__(self, other: ParameterTable) -> ParameterTable:
        return ParameterTable(*self, *other)

    def defaults(self) -> dict:
        return {p.name: p.default for p in self}


#: The parameters of every node that answers the plant's ticks (``biped_lockstep.peer``).
PEER_PARAMETERS = ParameterTable(
    Parameter("watchdog_timeout", float, 30.0, "s",
              "exit when the plant has been silent this long after tick 0",
              range=(0.01, 1e6)),
)
