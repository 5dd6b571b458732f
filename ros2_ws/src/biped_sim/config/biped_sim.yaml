# Parameters of the biped_sim node at their defaults. Generated from its parameter table by
# `python -m biped_bringup.parameter_files`: do not edit.
# Use: --ros-args --params-file FILE (docs/interfaces.md, "Parameters").
/**:
  ros__parameters:
    # control period [s]; [1e-05, 0.1]
    control_period: 0.001
    # sim time to run [s]; [0.001, 100000]
    duration: 10.0
    # a YAML file with a 'start' block (stance, q, dq), such as a gait file
    # (biped_controller/gaits/nominal.yaml): the initial state; the plant knows no gait; required
    start_state: ""
    # robot parameter YAML ('' = the shipped one)
    robot: ""
    # wait for a reply before re-requesting it [s]; [0.001, 60]
    reply_timeout: 0.25
    # re-requests of one tick's replies before the run aborts [-]; [0, 1000]
    max_retries: 8
    # wait for both peers before tick 0 [s]; [0.1, 3600]
    handshake_timeout: 60.0
    # a larger hand force is refused as bad input [N]; [1, 1e+06]
    max_hand_force: 1000.0
    # pace the ticks to the wall clock (real-time factor 1) and count overruns
    realtime: false
    # rosbag2 directory to record to ('' = no recording)
    output: ""
    # scenario YAML embedded in the recording, whose obstacles are drawn ('' = none)
    scenario_file: ""
    # who answers /hand/odom with /leader/wrench: 'node' (the project's leader node) or 'external'
    # (a device that owes the wrench only); node or external
    leader: "node"
    # a live leader's geometry_msgs/Twist commands, recorded as /cmd_vel as they come, stamped with
    # the current tick ('' = none)
    command_topic: ""
    # the leader input is stale when no command came for this long (the leader's command_hold,
    # whose range this is) [s]; [0.001, 3600]
    command_hold: 1.0
    # stream what is recorded to Foxglove over WebSocket on 127.0.0.1 at this port (0: any free
    # port; -1: off) [-]; [-1, 65535]
    viz_port: -1
    # record and publish /tf and the markers every this much sim time; at least every tick [s];
    # [1e-05, 0.01]
    tf_period: 0.01
    # a file the plant writes each state it enters to, a line each: running once the handshake is
    # done, then finished, failed or aborted; biped run reads it (biped_lockstep.lifecycle; '' =
    # none)
    lifecycle_file: ""
