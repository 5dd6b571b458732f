# Parameters of the plant node (docs/interfaces.md). Use: --ros-args --params-file FILE
/**:
  ros__parameters:
    control_period: 0.001     # s
    duration: 10.0            # s of sim time
    start_state: ""           # required: a gait file (its start block is the initial state)
    robot: ""                 # robot parameter YAML ("" = the shipped one)
    reply_timeout: 0.25       # s before a missing reply is re-requested
    max_retries: 8            # re-requests before the run aborts
    handshake_timeout: 60.0   # s to wait for both peers before tick 0
    output: ""                # rosbag2 directory to record to ("" = none)
    realtime: false           # pace the ticks to the wall clock and count overruns
