# Parameters of the controller node (docs/interfaces.md). Use: --ros-args --params-file FILE
/**:
  ros__parameters:
    gait: ""        # gait file ("" = the shipped gait)
    robot: ""       # robot parameter YAML ("" = the shipped one)
    eps_l: 0.007    # locomotion feedback (14), dimensionless
    K_l: 1.0
    N_l: 2.0
    M_m: 1.0        # arm impedance (10): kg
    K_m: 20.0       # N/m
    N_m: 4.0        # N s/m
    eps_m: 0.5
