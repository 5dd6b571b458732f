# Parameters of the leader node at their defaults. Generated from its parameter table by
# `python -m biped_bringup.parameter_files`: do not edit.
# Use: --ros-args --params-file FILE (docs/interfaces.md, "Parameters").
/**:
  ros__parameters:
    # exit when the plant has been silent this long after tick 0 [s]; [0.01, 1e+06]
    watchdog_timeout: 30.0
    # K_L of the impedance (2) [N/m]; [0, 10000]
    stiffness: 10.0
    # N_L of the impedance (2) [N s/m]; [0, 10000]
    damping: 2.0
    # where p_L comes from: 'path' (waypoints and speed_profile) or 'cmd_vel' (geometry_msgs/Twist
    # on command_topic); path or cmd_vel
    source: "path"
    # path x0, y0, x1, y1, ... in odom, moved to start at the hand [m]
    waypoints: [0.0, 0.0, 100.0, 0.0]
    # speed along the path t0, v0, t1, v1, ... [s, m/s]
    speed_profile: [0.0, 0.577]
    # with source cmd_vel: geometry_msgs/Twist commands, linear.x [m/s] and angular.z [rad/s]
    command_topic: "/cmd_vel"
    # with source cmd_vel: the fastest the leader walks (never backwards) [m/s]; [0, 10]
    max_speed: 1.0
    # with source cmd_vel: the fastest it turns [rad/s]; [0, 10]
    max_turn_rate: 0.6
    # with source cmd_vel: how fast its speed follows the commands [m/s^2]; [0.001, 100]
    max_acceleration: 0.5
    # with source cmd_vel: how fast its turn rate follows them [rad/s^2]; [0.001, 100]
    max_angular_acceleration: 1.0
    # with source cmd_vel: how long the last command lasts when the commands stop [s]; [0.001,
    # 3600]
    command_hold: 1.0
    # with source cmd_vel: the speed it then ramps to, straight ahead (the gait's); at most
    # max_speed [m/s]; [0, 10]
    fallback_speed: 0.577
