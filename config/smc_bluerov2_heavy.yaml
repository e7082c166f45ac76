# smc_controller parameters for the BlueROV2 Heavy (ROS 2 params file).
#
# The nominal model is deliberately the published WU parameter set
# (config/bluerov2_heavy_wu.yaml), not the VB set the default plant uses: the
# gains below were tuned on that mismatch (docs/theory.md, section 8), so they
# are what a user with an imperfect model should start from.
# To tune gains for your own vehicle file: uuv_smc_tune --params THIS_FILE --out MINE.yaml
# (docs/tuning.md; set vehicle_config to your file first). It writes this file's
# structure with the tuned gains, each with its old value in a comment.
# Switch controllers with -p controller_type:=pid (or inverse_dynamics); every
# type's gains are here. Units: SI (see uuv_smc/core/control/gains.py GAIN_SCHEMAS);
# six-element lists are per DOF [X, Y, Z, K, M, N] (surge .. yaw).
/**:
  ros__parameters:
    vehicle_config: bluerov2_heavy_wu   # nominal model used by the controller
    controller_type: smc                # smc | inverse_dynamics | pid
    smc:                                # also used by inverse_dynamics (delta_a = 0)
      surface: integral                 # s = nu_tilde + 2 Lambda e + Lambda^2 int(e)
      robust_term: super_twisting       # unit_vector | saturation | super_twisting
      lambda: [1.0, 1.0, 1.0, 3.58, 3.58, 2.69]       # 1/s
      k: [2.0, 2.0, 2.0, 5.47, 5.47, 4.1]             # 1/s
      rho: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]             # m/s^2, rad/s^2
      boundary_layer: [0.195, 0.195, 0.195, 0.2, 0.2, 0.2]  # m/s, rad/s
      integral_limit: [2.0, 2.0, 2.0, 0.5, 0.5, 0.5]  # m s, rad s
      sta_k1: [1.09, 1.09, 1.09, 1.95, 1.95, 1.95]
      sta_k2: [4.9, 4.9, 4.9, 0.8, 0.8, 0.8]
      sta_v_limit: [2.0, 2.0, 2.0, 5.0, 5.0, 5.0]     # m/s^2, rad/s^2
      adaptive: false
      adapt_rate: 1.0
      adapt_leakage: 0.1
      adapt_max: 5.0
      rho_mode: direct
      mass_uncertainty: 0.3
      damping_uncertainty: 0.5
      restoring_uncertainty: 0.5
      disturbance_bound: [5.0, 5.0, 5.0, 1.0, 1.0, 1.0]  # N, N m
      approach_fraction: 0.8            # bounded approach: nu_r within 0.8 x the thrust-limited
      velocity_limit: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # speed (0 = auto); docs/theory.md sec. 7
      braking_fraction: 0.5            # error-driven speed <= sqrt(2 a |e_p|), a = 0.5 x the
                                       # thrust-limited deceleration, and the yaw rate alike
                                       # (docs/theory.md eqs. 7.2, 7.6)
      approach_gain: 2.0               # after a bounded approach: this x the law's slope beyond
                                       # approach_radius until within it (docs/theory.md eq. 7.4)
      approach_radius: 0.05            # m: where the tail ends
    pid:
      kp: [168.0, 168.0, 168.0, 49.0, 49.0, 36.8]     # N/m, N m/rad
      ki: [343.0, 343.0, 343.0, 43.9, 43.9, 32.9]     # N/(m s), N m/(rad s)
      kd: [70.0, 70.0, 70.0, 21.0, 21.0, 17.5]        # N s/m, N m s/rad
      integral_limit: [30.0, 30.0, 30.0, 5.0, 5.0, 5.0]  # N, N m
      restoring_feedforward: true
      approach_fraction: 0.8            # bounded approach (docs/theory.md sec. 7)
      velocity_limit: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # m/s, rad/s; 0 = auto
      braking_fraction: 0.5            # error-driven speed <= sqrt(2 a |e_p|), a = 0.5 x the
                                       # thrust-limited deceleration (docs/theory.md eq. 7.2;
                                       # its change of speed fed forward, eq. 7.5)
      approach_gain: 2.0               # after a bounded approach: this x the law's slope beyond
                                       # approach_radius until within it (docs/theory.md eq. 7.4)
      approach_radius: 0.05            # m: where the tail ends
