"""
The leader node's parameters, declared once (``biped_lockstep.parameters``).

The node declares them (with the peers' own, ``biped_lockstep.parameters.PEER_PARAMETERS``),
``config/leader.yaml`` and docs/interfaces.md are rendered from them, and the scenario check
holds a scenario's leader to their ranges, so that a scenario that passes it is one the
leader accepts. The defaults are the core's (``LeaderImpedance``, ``CommandLimits``).
ROS-free.
"""
from biped_lockstep.parameters import FloatList, Parameter, ParameterTable
from leader_node.core.commanded import CommandLimits
from leader_node.core.impedance import LeaderImpedance

#: Stiffness K_L [N/m] and damping N_L [N s/m].
GAIN_RANGE = (0.0, 1e4)
#: A speed [m/s]: 10 m/s is a human sprint, far beyond a walk.
SPEED_RANGE = (0.0, 10.0)
#: The commanded leader's limits as parameters: parameter name -> CommandLimits field.
LIMIT_FIELDS = {"max_speed": "max_speed", "max_turn_rate": "max_turn_rate",
                "max_acceleration": "max_acceleration",
                "max_angular_acceleration": "max_angular_acceleration",
                "command_hold": "hold", "fallback_speed": "fallback_speed"}

LEADER_PARAMETERS = ParameterTable(
    Parameter("stiffness", float, LeaderImpedance.stiffness, "N/m", "K_L of the impedance (2)",
              range=GAIN_RANGE),
    Parameter("damping", float, LeaderImpedance.damping, "N s/m", "N_L of the impedance (2)",
              range=GAIN_RANGE),
    Parameter("source", str, "path", "",
              "where p_L comes from: 'path' (waypoints and speed_profile) or 'cmd_vel' "
              "(geometry_msgs/Twist on command_topic)", choices=("path", "cmd_vel")),
    Parameter("waypoints", FloatList, (0.0, 0.0, 100.0, 0.0), "m",
              "path x0, y0, x1, y1, ... in odom, moved to start at the hand"),
    # The start: the speed of the shipped gait, which is also the commanded leader's.
    Parameter("speed_profile", FloatList, (0.0, CommandLimits.fallback_speed), "s, m/s",
              "speed along the path t0, v0, t1, v1, ..."),
    Parameter("command_topic", str, "/cmd_vel", "",
              "with source cmd_vel: geometry_msgs/Twist commands, linear.x [m/s] and "
              "angular.z [rad/s]"),
    Parameter("max_speed", float, CommandLimits.max_speed, "m/s",
              "with source cmd_vel: the fastest the leader walks (never backwards)",
              range=SPEED_RANGE),
    Parameter("max_turn_rate", float, CommandLimits.max_turn_rate, "rad/s",
              "with source cmd_vel: the fastest it turns", range=(0.0, 10.0)),
    Parameter("max_acceleration", float, CommandLimits.max_acceleration, "m/s^2",
              "with source cmd_vel: how fast its speed follows the commands",
              range=(1e-3, 100.0)),
    Parameter("max_angular_acceleration", float, CommandLimits.max_angular_acceleration,
              "rad/s^2", "with source cmd_vel: how fast its turn rate follows them",
              range=(1e-3, 100.0)),
    Parameter("command_hold", float, CommandLimits.hold, "s",
              "with source cmd_vel: how long the last command lasts when the commands stop",
              range=(1e-3, 3600.0)),
    Parameter("fallback_speed", float, CommandLimits.fallback_speed, "m/s",
              "with source cmd_vel: the speed it then ramps to, straight ahead (the gait's); "
              "at most max_speed", range=SPEED_RANGE),
)
