# Left and right alike? The turns and the 5 N pushes of targets.yaml, each with its mirror:
# 14 cases of 15 s on the default gait (`--gait nominal`: the paper's). Compare a case's
# min_torque_margin with its mirror's in cases.csv. Each leader starts along +x at the gait's
# speed (0.577 m/s) and from 3 s on turns through turn_angle (+ left, - right) on
# turn_radius. Units: s, m, deg, N/m, N s/m, N.
sweep: sides
gait: default
duration: 15.0                  # s of sim time per case
control_rate: 1000.0            # Hz
follow:                         # followed: at the end, the stride speed within 10 % of the
  speed_tolerance: 0.1          #   leader's and its direction within 0.1 rad of the path's
  heading_tolerance: 0.1
base:
  speed_ratio: 1.0
  speed_change_start: 1.0       # s
  speed_change_duration: 2.0    # s
  turn_angle: 0.0               # deg
  turn_radius: 3.0              # m
  turn_start: 3.0               # s
  stiffness: 10.0               # K_L [N/m]
  damping: 2.0                  # N_L [N s/m]
  push_x: 0.0                   # N
  push_y: 0.0                   # N, constant from the start, + to the left
grids:
  - name: turns
    grid:
      turn_angle: [-90.0, -30.0, 30.0, 90.0]
      turn_radius: [1.0, 2.0, 3.0]
  - name: lateral_push
    grid:
      push_y: [-5.0, 5.0]
