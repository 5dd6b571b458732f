# Parameters of the leader node (docs/interfaces.md). Use: --ros-args --params-file FILE
/**:
  ros__parameters:
    stiffness: 10.0                      # K_L [N/m]
    damping: 2.0                         # N_L [N s/m]
    waypoints: [0.0, 0.0, 100.0, 0.0]    # x0, y0, x1, y1, ... [m] in odom
    speed_profile: [0.0, 0.577]          # t0, v0, t1, v1, ... [s, m/s]
