# The biped of "Steering a 3D Limit-Cycle Walker for Collaboration with a Leader" (docs/design.md
# section 5). The paper gives no numbers: leg and torso masses are RABBIT's, inertias are those
# of uniform bodies, the hip width is human-like and the arm is light.
#
# Units: SI throughout (kg, m, kg m^2, N m, m/s^2). Frames follow REP 103 (x forward, y left,
# z up). Every inertia is diag(xx, yy, zz) about the body's centre of mass, in a frame whose z
# axis is the body's long axis (for the arm links, which point along x at zero angles, the
# model builder turns it so the long axis lies along x).
schema_version: 1

gravity: 9.81                       # m/s^2, along -z of odom

torso:                              # torso with pelvis; its frame is base_link at the hip midpoint
  mass: 12.0                        # kg
  height: 0.63                      # m
  com_height: 0.24                  # m above the hip midpoint
  inertia: [0.49, 0.42, 0.11]       # kg m^2

hip_width: 0.20                     # m, hips at y = +-hip_width/2 in base_link
body_radius: 0.20                   # m, a vertical cylinder about base_link that holds the torso
                                    # and the legs in plan view: obstacles must stay outside it

thigh:                              # one of two identical thighs, hip to knee
  mass: 6.8                         # kg
  length: 0.40                      # m
  com_from_proximal: 0.11           # m below the hip
  inertia: [0.091, 0.091, 0.005]    # kg m^2

shin:                               # one of two identical shins, knee to point foot
  mass: 3.2                         # kg
  length: 0.40                      # m
  com_from_proximal: 0.24           # m below the knee
  inertia: [0.043, 0.043, 0.002]    # kg m^2

shoulder_position: [0.10, 0.0, 0.45]  # m, in base_link: torso front centre

upper_arm:                          # shoulder (yaw then pitch) to elbow
  mass: 1.5                         # kg
  length: 0.30                      # m
  com_from_proximal: 0.15           # m, mid-link
  inertia: [0.011, 0.011, 0.001]    # kg m^2

forearm:                            # forearm and hand, elbow to the hand point (end effector)
  mass: 1.0                         # kg
  length: 0.30                      # m
  com_from_proximal: 0.15           # m, mid-link
  inertia: [0.0075, 0.0075, 0.0005]  # kg m^2

limits:
  leg_torque: 150.0                 # N m, hips and knees
  foot_roll_torque: 50.0            # N m, the stance foot's roll actuator (q3)
  arm_torque: 30.0                  # N m, shoulder and elbow
  friction_coefficient: 0.6         # Coulomb friction at the feet

# Joint position ranges [rad], [lower, upper], both legs alike: for the URDF (viewers,
# ros2_control); the model and the plant do not use them. The paper and the design table give
# none, so these are human-like ranges wide enough for what the robot does: walking the shipped
# steering and straight scenarios (in one process, through the sensors) the joints stayed within
# the ranges in the comments, far inside these. Signs (REP 103, zero = leg straight down, arm
# straight forward): +x roll moves the left leg outward and the right leg inward, +y pitch swings
# a leg backward, bends a knee backward and lowers the arm, a negative elbow bends the forearm up.
joint_range:
  ankle_roll: [-0.6, 0.6]           # walked: left 0.08 to 0.16, right -0.16 to -0.08
  hip_roll: [-0.6, 0.6]             # walked: left -0.23 to 0.01, right -0.01 to 0.23
  hip_pitch: [-2.0, 0.6]            # walked: -0.47 to 0.04 (swing forward is negative)
  knee: [-0.1, 2.4]                 # walked: 0.01 to 0.78 (a little hyperextension allowed)
  shoulder_yaw: [-1.6, 1.6]         # walked: -0.17 to 0.18
  shoulder_pitch: [-1.6, 2.6]       # walked: 1.23 to 1.40
  elbow: [-2.6, 0.0]                # walked: -1.84 to -1.67
