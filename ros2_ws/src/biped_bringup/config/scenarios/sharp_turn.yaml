# The leader turns left by 90 degrees on a radius of about 0.4 m at the gait's speed. The
# hand force's moment about the stance ankle exceeds what its 50 N m roll actuator can
# hold: the run ends with torque_limit on the stance ankle roll near 5.8 s (paper V-B, last
# paragraph). Without torque and friction limits the same biped makes the turn.
scenario: sharp_turn
gait: nominal                   # the paper's gait (the default is follow)
duration: 12.0                  # s
control_rate: 1000.0            # Hz
leader:
  stiffness: 10.0               # N/m
  damping: 2.0                  # N s/m
  path:
    waypoints: [[0.31, -0.05], [2.0, -0.05], [3.0, -0.05], [3.4, 0.1], [3.55, 0.5],
                [3.55, 1.0], [3.55, 10.0]]   # m
  speed: [[0.0, 0.577]]         # [s, m/s]
obstacles: []
