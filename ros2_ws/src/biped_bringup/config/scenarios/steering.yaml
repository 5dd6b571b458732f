# The steering experiment of the paper (section V-B, Fig. 2), the default of `biped run`.
# The leader starts at the shipped gait's speed along +x, speeds up by 13 %, turns left by
# about 0.5 rad through a 0.7 m passage between two obstacles, turns back to +x and slows to
# its starting speed. The last 13 s (about 25 steps) let the biped settle on a forced cycle.
# Units: m, s, m/s, N/m, N s/m, Hz.
scenario: steering
gait: nominal                   # the paper's gait (the default is follow)
duration: 30.0                  # s of sim time (60 steps)
control_rate: 1000.0            # Hz
leader:
  stiffness: 10.0               # K_L [N/m] (paper V-B)
  damping: 2.0                  # N_L [N s/m]
  path:
    # m in odom; the first point is where the biped's hand starts
    waypoints: [[0.31, -0.05], [2.0, -0.05], [4.0, -0.05], [5.5, 0.3], [7.0, 1.0],
                [8.5, 1.7], [10.0, 2.05], [11.5, 2.15], [14.0, 2.15], [30.0, 2.15]]
  # [t s, v m/s]: the gait's speed, up to 0.65 m/s from 3 s to 6 s, back down from 13 s to 16 s
  speed: [[0.0, 0.577], [3.0, 0.577], [6.0, 0.65], [13.0, 0.65], [16.0, 0.577]]
obstacles:                      # the passage between them is 0.71 m wide
  - circle: {center: [7.3, -0.1], radius: 0.7}
  - circle: {center: [6.8, 1.85], radius: 0.6}
