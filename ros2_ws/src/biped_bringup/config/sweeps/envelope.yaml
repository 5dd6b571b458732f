# The adaptation envelope (paper V-B, last paragraph): how slow, how fast, how sharp a turn
# and how stiff a leader the shipped gait follows, and what gives out first at each edge.
# The default of `biped sweep`. 111 cases of 10 s; each leader starts along +x at the gait's
# speed (0.577 m/s), changes to speed_ratio times it from 1 s to 3 s, and from 3 s on turns
# through turn_angle on turn_radius (left). Units: s, m, deg, N/m, N s/m, N, Hz.
# The robot is its model, its sensors exact, unless a spec sets (see robustness.yaml):
#   velocity_noise [rad/s]: std of Gaussian noise on each joint velocity the controller
#     measures, every tick; impact_velocity_noise [rad/s]: std of the noise added, on top,
#     only to the velocities the controller sets the correction term h_c from at each
#     step's start; mass_error [-]: each link's mass (and inertia) in the plant is
#     1 + mass_error u times the controller's model's, u uniform in [-1, 1] per link;
#     random_seed [-]: an integer, the seed of all three draws.
sweep: envelope
gait: default
duration: 10.0                  # s of sim time per case (about 20 steps)
control_rate: 1000.0            # Hz
follow:                         # a completed case counts as followed when, at the end,
  speed_tolerance: 0.1          #   the biped's stride speed is within 10 % of the leader's
  heading_tolerance: 0.1        #   and its stride direction within 0.1 rad of the path's
base:                           # every case; each grid overrides its own axes
  speed_ratio: 1.0              # the leader's final speed / the gait's
  speed_change_start: 1.0       # s
  speed_change_duration: 2.0    # s
  turn_angle: 0.0               # deg, + to the left
  turn_radius: 3.0              # m
  turn_start: 3.0               # s: when the leader reaches the turn
  stiffness: 10.0               # K_L [N/m] (paper V-B)
  damping: 2.0                  # N_L [N s/m]
  push_x: 0.0                   # N, constant, along +x of odom
  push_y: 0.0                   # N
grids:
  # How slow and how fast, walking straight, and how the leader's stiffness moves the edges.
  - name: speed_stiffness
    grid:
      speed_ratio: [0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0]
      stiffness: [2.5, 5.0, 10.0, 20.0, 40.0]
  # How sharp a turn at each speed: a 30 degree turn on a shrinking radius.
  - name: speed_turn
    fixed: {turn_angle: 30.0}
    grid:
      speed_ratio: [0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0]
      turn_radius: [1.0, 2.0, 3.0, 4.0, 6.0]
  # The turn's two parameters at the gait's own speed.
  - name: turn_sharpness
    grid:
      turn_angle: [15.0, 30.0, 45.0, 90.0]
      turn_radius: [1.0, 2.0, 3.0, 4.0, 6.0]
  # A collaborator leaning on the object: a constant push (+) or pull (-) along the path.
  - name: push
    grid:
      push_x: [-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0]
reference:                      # marked on the maps: the steering scenario's leader
  label: steering scenario (Fig. 2)
  speed_ratio: 1.127            # 0.65 m/s on its fast stretch
  turn_angle: 27.6              # its path turns left by 0.48 rad at most
  turn_radius: 5.7              # m, its path's sharpest
