# The leader walks straight along +x at the shipped gait's speed: the biped should follow
# with almost no force. Units: m, s, m/s, N/m, N s/m, Hz.
scenario: straight
gait: default                   # a gait file, a shipped gait's name, or "default" (follow)
duration: 10.0                  # s of sim time
control_rate: 1000.0            # Hz
leader:
  stiffness: 10.0               # K_L [N/m]
  damping: 2.0                  # N_L [N s/m]
  path:
    waypoints: [[0.0, 0.0], [50.0, 0.0]]   # m in odom; the path is moved to start at the hand
  speed: [[0.0, 0.577]]         # [t s, v m/s] along the path
obstacles: []
