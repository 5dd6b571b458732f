"""
The controller node's parameters, declared once (``biped_lockstep.parameters``).

The node declares them (with the peers' own, ``biped_lockstep.parameters.PEER_PARAMETERS``)
and ``config/biped_controller.yaml`` and docs/interfaces.md are rendered from them. The
gains' defaults are the law's (``biped_controller.core.law.Gains``). ROS-free.
"""
from dataclasses import fields

from biped_controller.core.law import Gains
from biped_lockstep.parameters import Parameter, ParameterTable

#: Unit and meaning of each gain of the law; a gain added to Gains without one here stops
#: this module from importing.
_GAIN_MEANINGS = {
    "eps_l": ("-", "locomotion feedback (14): time scale of the leg outputs' error"),
    "K_l": ("-", "locomotion feedback (14): proportional gain"),
    "N_l": ("-", "locomotion feedback (14): derivative gain"),
    "M_m": ("kg", "arm impedance (10): mass"),
    "K_m": ("N/m", "arm impedance (10): stiffness (over eps_m^2)"),
    "N_m": ("N s/m", "arm impedance (10): damping (over eps_m)"),
    "eps_m": ("-", "arm impedance (10): time scale"),
}
#: The law's gains, in Gains' order.
GAIN_NAMES = tuple(field.name for field in fields(Gains))

CONTROLLER_PARAMETERS = ParameterTable(
    Parameter("gait", str, "", "",
              "gait or gait library file ('' = the shipped default, follow_library)"),
    Parameter("robot", str, "", "", "robot parameter YAML ('' = the shipped one)"),
    *(Parameter(name, float, getattr(Gains, name), _GAIN_MEANINGS[name][0],
                f"{_GAIN_MEANINGS[name][1]}; positive") for name in GAIN_NAMES),
)
