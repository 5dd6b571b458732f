# What following a person takes (the targets, and the aims in brackets): turns of
# 30 degrees on 1 m and 90 on 2 m (90 on 1 m) at the gait's speed, straight leaders from
# 0.2 to 1.0 m/s and 1.8x (0.15 to 1.2 m/s), constant lateral pushes of +-5 N (+-10 N);
# and, beyond the targets, +-10 N pushes that rise over 0.5 s instead of at once.
# 20 cases of 15 s on the default gait; `biped sweep targets.yaml --gait nominal` runs them
# on the paper's. Each leader starts along +x at the gait's speed (0.577 m/s), changes to
# speed_ratio times it from 1 s to 3 s, and from 3 s on turns through turn_angle on
# turn_radius (left). Units: s, m, deg, N/m, N s/m, N.
sweep: targets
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
  push_rise: 0.0                # s the push takes to grow to its value (0: at once)
grids:
  - name: turns
    grid:
      turn_angle: [30.0, 90.0]
      turn_radius: [1.0, 2.0, 3.0]
  # 0.15, 0.2, 0.29, 0.4, 0.81, 1.0, 1.04 and 1.2 m/s
  - name: speeds
    grid:
      speed_ratio: [0.26, 0.35, 0.5, 0.7, 1.4, 1.73, 1.8, 2.08]
  - name: lateral_push
    grid:
      push_y: [-10.0, -5.0, 5.0, 10.0]
  - name: lateral_push_rising
    fixed:
      push_rise: 0.5
    grid:
      push_y: [-10.0, 10.0]
