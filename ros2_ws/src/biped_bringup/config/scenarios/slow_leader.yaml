# The leader slows from the gait's speed to 0.2 m/s within a second: the biped cannot
# complete its steps (paper V-B, last paragraph) and the run ends with theta_stalled.
scenario: slow_leader
gait: nominal                   # the paper's gait (the default is follow)
duration: 8.0                   # s
control_rate: 1000.0            # Hz
leader:
  stiffness: 10.0               # N/m
  damping: 2.0                  # N s/m
  path:
    waypoints: [[0.0, 0.0], [50.0, 0.0]]   # m
  speed: [[0.0, 0.577], [1.0, 0.2]]        # [s, m/s]
obstacles: []
