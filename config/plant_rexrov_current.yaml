# plant_simulator parameters: RexROV in a 0.3 m/s ocean current with odometry noise -- the
# same sea as plant_bluerov2_heavy_current.yaml, for the 1.9 t work-class vehicle:
#   plant_simulator --ros-args --params-file config/plant_rexrov_current.yaml
# Vectors are in the node's frame convention (default enu_flu: world ENU, body FLU).
/**:
  ros__parameters:
    vehicle_config: rexrov_gazebo   # the uuv_simulator Gazebo vehicle (the controller: rexrov)
    frame_convention: enu_flu
    world_frame: odom
    body_frame: base_link
    mode: lockstep              # realtime | lockstep
    odom_rate: 50.0             # Hz (= control period in lockstep)
    lockstep_timeout: 1.0       # wall s to wait for the cmd_wrench answering an odometry
    input: wrench               # wrench (cmd_wrench) | thrusters (thruster_cmd)
    ideal_actuators: false      # false: allocation, 2 kN thruster saturation and lag
    initial:
      position: [0.0, 0.0, -20.0]       # m, 20 m below the surface (ENU z up)
      orientation: [0.0, 0.0, 0.0]      # roll, pitch, yaw (rad) or quaternion x, y, z, w
      velocity: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # body twist (m/s, rad/s)
    current:
      mean: [0.2121, 0.2121, 0.0]  # m/s, world ENU: 0.3 m/s towards the north-east
      sigma: [0.03, 0.03, 0.01]  # m/s, Gauss-Markov stationary standard deviation
      time_constant: 20.0       # s
    noise:                      # odometry noise standard deviations (0 = exact)
      position_sigma: 0.005  # m
      orientation_sigma: 0.008727  # rad (0.5 deg)
      linear_velocity_sigma: 0.01  # m/s
      angular_velocity_sigma: 0.017453  # rad/s (1 deg/s)
    seed: 0                     # seeds the current and the noise (lockstep: reproducible)
    publish_ground_truth: false # true: noise-free state on ~/ground_truth
