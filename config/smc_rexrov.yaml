# smc_controller parameters for the RexROV work-class ROV (ROS 2 params file):
#   smc_controller --ros-args --params-file config/smc_rexrov.yaml
#
# Nominal model: config/rexrov.yaml. The SMC gains are per unit of acceleration, so the
# structure is the BlueROV2's; the bandwidths are lower because the same odometry noise
# on a 2.6 t (with added mass) vehicle costs ~100x the wrench. Checked in the closed-loop
# harness (docs/theory.md, sec. 8) with a deliberately wrong nominal (diagonal added mass
# x0.8, damping x0.6, mass x0.95), 0.3 m/s current and the odometry noise of the
# robustness scenario: helix (r 4 m, 80 s) RMSE 3.7 mm for smc vs 9.3 mm for pid at the
# same chattering (~250 N/step at 50 Hz); station keeping 3.6 vs 2.8 mm.
/**:
  ros__parameters:
    vehicle_config: rexrov              # nominal model used by the controller
    controller_type: smc                # smc | inverse_dynamics | pid
    smc:                                # also used by inverse_dynamics (delta_a = 0)
      surface: integral
      robust_term: super_twisting
      lambda: [0.5, 0.5, 0.5, 1.5, 1.5, 1.5]          # 1/s
      k: [0.7, 0.7, 0.7, 1.0, 1.0, 1.0]               # 1/s
      rho: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]             # m/s^2, rad/s^2
      boundary_layer: [0.1, 0.1, 0.1, 0.2, 0.2, 0.2]  # m/s, rad/s
      integral_limit: [4.0, 4.0, 4.0, 1.0, 1.0, 1.0]  # m s, rad s
      sta_k1: [0.2, 0.2, 0.2, 0.2, 0.2, 0.2]
      sta_k2: [0.3, 0.3, 0.3, 0.2, 0.2, 0.2]
      sta_v_limit: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]     # m/s^2, rad/s^2
      adaptive: false
      adapt_rate: 1.0
      adapt_leakage: 0.1
      adapt_max: 5.0
      rho_mode: direct
      mass_uncertainty: 0.3
      damping_uncertainty: 0.5
      restoring_uncertainty: 0.5
      disturbance_bound: [500.0, 500.0, 500.0, 200.0, 200.0, 200.0]  # N, N m
      start_estimate: 0.3               # s: estimate a weight/buoyancy error at start (0 = off)
                                        # (theory eq. 6.4; a window of >= 5 thruster lags)
    pid:
      kp: [6000.0, 6000.0, 6000.0, 4000.0, 4000.0, 4000.0]    # N/m, N m/rad
      ki: [1500.0, 1500.0, 1500.0, 800.0, 800.0, 800.0]       # N/(m s), N m/(rad s)
      kd: [8000.0, 8000.0, 8000.0, 2500.0, 2500.0, 2500.0]    # N s/m, N m s/rad
      integral_limit: [1000.0, 1000.0, 1000.0, 500.0, 500.0, 500.0]  # N, N m
      restoring_feedforward: true
