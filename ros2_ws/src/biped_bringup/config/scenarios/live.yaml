# A person leads: steer the biped live with `biped teleop` (or any geometry_msgs/Twist
# source on /cmd_vel) between the two obstacles of the steering experiment.
#   .venv/bin/biped run --realtime --compose live --out runs/live
#   .venv/bin/biped teleop runs/live      (in another terminal)
# The leader starts at the gait's speed along +x. With no command for `hold` seconds it
# keeps walking straight ahead at the gait's speed. Units: m, s, m/s, rad/s, N/m, N s/m, Hz.
scenario: live
gait: default
duration: 600.0                 # s of sim time; Ctrl-C ends the run earlier
control_rate: 1000.0            # Hz
leader:
  source: cmd_vel
  stiffness: 10.0               # K_L [N/m] (paper V-B)
  damping: 2.0                  # N_L [N s/m]
  commands:
    topic: /cmd_vel             # linear.x [m/s], angular.z [rad/s]
    max_speed: 0.75             # m/s
    max_turn_rate: 0.4          # rad/s
    max_acceleration: 0.2       # m/s^2
    max_angular_acceleration: 0.4   # rad/s^2
    hold: 1.0                   # s the last command lasts when the commands stop
    # fallback_speed: the gait's measured speed unless given [m/s]
obstacles:
  - circle: {center: [7.3, -0.1], radius: 0.7}
  - circle: {center: [6.8, 1.85], radius: 0.6}
