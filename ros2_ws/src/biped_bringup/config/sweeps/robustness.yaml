# How much sensor noise and model error the shipped gait's controller stands, walking
# straight behind a leader at the gait's speed (0.577 m/s, K_L = 10 N/m).
# Units: s, Hz, rad/s, N/m, N s/m; mass_error and random_seed are pure numbers.
#   velocity_noise [rad/s]: standard deviation of Gaussian noise added to each of the 11
#     joint velocities the controller measures, on every tick;
#   impact_velocity_noise [rad/s]: standard deviation of Gaussian noise added, on top, only
#     to the joint velocities the controller computes the correction term h_c from at the
#     first tick of each step (the post-impact state); the law's torques on that tick use
#     the velocities without it;
#   mass_error [-]: the plant's robot is not the controller's model: each link's mass (and
#     its rotational inertia, the shape kept) is 1 + mass_error u times the model's, u drawn
#     uniformly in [-1, 1] for each of the 7 links;
#   random_seed [-]: an integer, the seed of the noise and of the link factors; each seed is
#     one realization, so several seeds per value give the spread. The same case (same seed)
#     always walks the same way.
sweep: robustness
gait: default
duration: 10.0                  # s of sim time per case
control_rate: 1000.0            # Hz
follow:
  speed_tolerance: 0.1
  heading_tolerance: 0.1
base:
  speed_ratio: 1.0
  stiffness: 10.0               # K_L [N/m]
  damping: 2.0                  # N_L [N s/m]
grids:
  # Noise on every tick: the law's derivative gain N_l / eps_l (286 1/s) turns a rate error
  # into an acceleration demand, which the stance ankle roll carries.
  - name: velocity_noise
    grid:
      velocity_noise: [0.0, 0.0005, 0.001, 0.002, 0.003, 0.005]
      random_seed: [0, 1, 2]
  # Noise only where h_c is set: the post-impact velocity.
  - name: impact_velocity_noise
    grid:
      impact_velocity_noise: [0.0, 0.003, 0.01, 0.03, 0.1]
      random_seed: [0, 1, 2]
  # Links up to 10 % off the model.
  - name: mass_error
    grid:
      mass_error: [0.0, 0.025, 0.05, 0.1]
      random_seed: [0, 1, 2]
