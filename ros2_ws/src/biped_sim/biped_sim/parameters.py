"""
The plant node's parameters, declared once (``biped_lockstep.parameters``).

The node declares them, ``config/biped_sim.yaml`` and docs/interfaces.md are rendered from
them, and the scenario check holds a scenario's duration and control rate to their ranges,
so that a scenario that passes it is one the plant accepts. ROS-free.
"""
from biped_lockstep.parameters import Parameter, ParameterTable

PLANT_PARAMETERS = ParameterTable(
    # 100 kHz to 10 Hz.
    Parameter("control_period", float, 0.001, "s", "control period", range=(1e-5, 0.1)),
    Parameter("duration", float, 10.0, "s", "sim time to run", range=(1e-3, 1e5)),
    Parameter("start_state", str, "", "",
              "a YAML file with a 'start' block (stance, q, dq), such as a gait file "
              "(biped_controller/gaits/nominal.yaml): the initial state; the plant knows "
              "no gait", required=True),
    Parameter("robot", str, "", "", "robot parameter YAML ('' = the shipped one)"),
    Parameter("reply_timeout", float, 0.25, "s", "wait for a reply before re-requesting it",
              range=(1e-3, 60.0)),
    Parameter("max_retries", int, 8, "-", "re-requests of one tick's replies before the run "
              "aborts", range=(0, 1000)),
    Parameter("handshake_timeout", float, 60.0, "s", "wait for both peers before tick 0",
              range=(0.1, 3600.0)),
    Parameter("max_hand_force", float, 1000.0, "N",
              "a larger hand force is refused as bad input", range=(1.0, 1e6)),
    Parameter("realtime", bool, False, "",
              "pace the ticks to the wall clock (real-time factor 1) and count overruns"),
    Parameter("output", str, "", "", "rosbag2 directory to record to ('' = no recording)"),
    Parameter("scenario_file", str, "", "",
              "scenario YAML embedded in the recording, whose obstacles are drawn "
              "('' = none)"),
    Parameter("leader", str, "node", "",
              "who answers /hand/odom with /leader/wrench: 'node' (the project's leader "
              "node) or 'external' (a device that owes the wrench only)",
              choices=("node", "external")),
    Parameter("command_topic", str, "", "",
              "a live leader's geometry_msgs/Twist commands, recorded as /cmd_vel as they "
              "come, stamped with the current tick ('' = none)"),
    Parameter("command_hold", float, 1.0, "s",
              "the leader input is stale when no command came for this long (the leader's "
              "command_hold, whose range this is)", range=(1e-3, 3600.0)),
    Parameter("viz_port", int, -1, "-",
              "stream what is recorded to Foxglove over WebSocket on 127.0.0.1 at this port "
              "(0: any free port; -1: off)", range=(-1, 65535)),
    Parameter("tf_period", float, 0.01, "s",
              "record and publish /tf and the markers every this much sim time; at least "
              "every tick", range=(1e-5, 0.01)),
    Parameter("lifecycle_file", str, "", "",
              "a file the plant writes each state it enters to, a line each: running once "
              "the handshake is done, then finished, failed or aborted; biped run reads it "
              "(biped_lockstep.lifecycle; '' = none)"),
)
