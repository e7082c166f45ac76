# smc_controller parameters for the RexROV work-class ROV (ROS 2 params file):
#   smc_controller --ros-args --params-file config/smc_rexrov.yaml
#
# Nominal model: config/rexrov.yaml (uuv_simulator's controller model); the simulated
# vehicle is config/rexrov_gazebo.yaml (uuv_simulator's Gazebo model: its damping differs
# from the nominal's by -1 % to +34 %, roll linear damping the most). The SMC gains are per unit of acceleration, so the structure is
# the BlueROV2's; the bandwidths are lower because the same odometry noise on a 2.6 t
# (with added mass) vehicle costs ~100x the wrench. Tuned with the procedure of
# docs/theory.md sec. 8 on this plant/nominal pair
# (python bench/tune_controllers.py --vehicle rexrov smc_sta pid inverse_dynamics,
# results in bench/tuned_gains_rexrov.jsonl): 0.3 m/s current, the robustness scenario's
# odometry noise, chattering budget 300 N/step at 50 Hz. Mean of seeds 0-2
# (--vehicle rexrov --table): helix RMSE 3.2 mm for smc vs 3.6 mm for pid, station
# keeping 2.9 vs 2.2 mm, both at ~296 N/step; inverse_dynamics with the smc gains 42 mm.
# To retune (this vehicle over a spread of plants and seas, or your own vehicle file):
# uuv_smc_tune --params config/smc_rexrov.yaml --out MINE.yaml (docs/tuning.md), the one
# tuner; bench/tune_controllers.py only reproduces the record above.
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
      sta_k1: [0.28, 0.28, 0.28, 0.2, 0.2, 0.2]
      sta_k2: [0.588, 0.588, 0.588, 0.392, 0.392, 0.392]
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
      approach_fraction: 0.8            # bounded approach: nu_r within 0.8 x the thrust-limited
      velocity_limit: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # speed (0 = auto); docs/theory.md sec. 7
      braking_fraction: 0.5            # error-driven speed <= sqrt(2 a |e_p|), a = 0.5 x the
                                       # thrust-limited deceleration, and the yaw rate alike
                                       # (docs/theory.md eqs. 7.2, 7.6)
      approach_gain: 2.0               # after a bounded approach: this x the law's slope beyond
                                       # approach_radius until within it (docs/theory.md eq. 7.4)
      approach_radius: 0.05            # m: where the tail ends
      start_estimate: 0.3               # s: estimate a weight/buoyancy error at start (0 = off)
                                        # (theory eq. 6.4; a window of >= 5 thruster lags)
    pid:
      kp: [16800.0, 16800.0, 16800.0, 7840.0, 7840.0, 7840.0]  # N/m, N m/rad
      ki: [8230.0, 8230.0, 8230.0, 4390.0, 4390.0, 4390.0]    # N/(m s), N m/(rad s)
      kd: [8000.0, 8000.0, 8000.0, 1750.0, 1750.0, 1750.0]    # N s/m, N m s/rad
      integral_limit: [1000.0, 1000.0, 1000.0, 500.0, 500.0, 500.0]  # N, N m
      restoring_feedforward: true
      coriolis_feedforward: true        # the Munk moment at speed (docs/theory.md sec. 7.2)
      approach_fraction: 0.5            # start of the approach; the governor raises it
      velocity_limit: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # m/s, rad/s; 0 = auto
      braking_fraction: 0.5            # error-driven speed <= sqrt(2 a |e_p|), a = 0.5 x the
                                       # thrust-limited deceleration (docs/theory.md eq. 7.2;
                                       # its change of speed fed forward, eq. 7.5)
      approach_gain: 2.0               # after a bounded approach: this x the law's slope beyond
                                       # approach_radius until within it (docs/theory.md eq. 7.4)
      approach_radius: 0.05            # m: where the tail ends
