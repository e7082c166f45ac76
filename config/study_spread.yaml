# uuv_smc_study spread: how each case's plant and sea are drawn from the nominal vehicle.
#   uuv_smc_study --params config/smc_bluerov2_heavy.yaml --spread config/study_spread.yaml ...
# Distributions: {uniform: [low, high]}, {normal: [mean, sigma], clip: [low, high]},
# {choice: [v1, v2, ...]}, {fixed: v} (or a bare number). Relative keys scale a field by
# 1 + x (so x = 0.3 is +30 %); a key left out takes the built-in default, which is this
# file (uuv_smc/core/simulation/spread.py DEFAULT_SPREAD). An unknown key is refused.
spread:
  mass: {uniform: [-0.3, 0.3]}               # m x (1 + x)
  added_mass: {uniform: [-0.3, 0.3]}         # M_A x (1 + x)
  linear_damping: {uniform: [-0.3, 0.3]}     # D_l x (1 + x)
  quadratic_damping: {uniform: [-0.3, 0.3]}  # d_q x (1 + x)
  inertia: {uniform: [-0.3, 0.3]}            # I_g x (1 + x)
  net_buoyancy: {uniform: [-0.05, 0.05]}     # B - W moved by x W (the volume follows)
  cob_offset: {uniform: [0.0, 0.01]}         # m, r_b moved in a random direction
  thruster_lag: {uniform: [0.03, 0.08]}      # s, every thruster's time constant
  current_speed: {uniform: [0.0, 0.5]}       # m/s, random horizontal direction
  current_sigma: {fixed: 0.03}               # m/s, Gauss-Markov sigma (horizontal; z / 3)
  current_time_constant: {fixed: 20.0}       # s
  noise_scale: {uniform: [0.5, 1.5]}         # x the robustness scenario's odometry noise
  control_rate: {choice: [20.0, 50.0, 100.0]}  # Hz
