# Parameters of the biped_controller node at their defaults. Generated from its parameter table by
# `python -m biped_bringup.parameter_files`: do not edit.
# Use: --ros-args --params-file FILE (docs/interfaces.md, "Parameters").
/**:
  ros__parameters:
    # exit when the plant has been silent this long after tick 0 [s]; [0.01, 1e+06]
    watchdog_timeout: 30.0
    # gait or gait library file ('' = the shipped default, follow_library)
    gait: ""
    # robot parameter YAML ('' = the shipped one)
    robot: ""
    # locomotion feedback (14): time scale of the leg outputs' error; positive [-]
    eps_l: 0.007
    # locomotion feedback (14): proportional gain; positive [-]
    K_l: 1.0
    # locomotion feedback (14): derivative gain; positive [-]
    N_l: 2.0
    # arm impedance (10): mass; positive [kg]
    M_m: 1.0
    # arm impedance (10): stiffness (over eps_m^2); positive [N/m]
    K_m: 20.0
    # arm impedance (10): damping (over eps_m); positive [N s/m]
    N_m: 4.0
    # arm impedance (10): time scale; positive [-]
    eps_m: 0.5
