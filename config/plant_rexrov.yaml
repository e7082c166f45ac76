# plant_simulator parameters for the RexROV work-class ROV (a ros__parameters file):
#   plant_simulator --ros-args --params-file config/plant_rexrov.yaml
# The vehicle is rexrov_gazebo.yaml, uuv_simulator's Gazebo RexROV ([BERG] data); the
# controller's nominal model is rexrov.yaml. Vectors are in the node's frame convention
# (frame_convention; default enu_flu: world ENU, body FLU).
/**:
  ros__parameters:
    vehicle_config: rexrov_gazebo   # the uuv_simulator Gazebo vehicle (the controller: rexrov)
    frame_convention: enu_flu
    world_frame: odom
    body_frame: base_link
    mode: realtime              # realtime | lockstep
    odom_rate: 50.0             # Hz (= control period in lockstep)
    lockstep_timeout: 1.0       # wall s to wait for the cmd_wrench answering an odometry
    input: wrench               # wrench (cmd_wrench) | thrusters (thruster_cmd)
    ideal_actuators: false      # false: allocation, 2 kN thruster saturation and lag
    initial:
      position: [0.0, 0.0, -20.0]       # m, 20 m below the surface (ENU z up)
      orientation: [0.0, 0.0, 0.0]      # roll, pitch, yaw (rad) or quaternion x, y, z, w
      velocity: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # body twist (m/s, rad/s)
    current:
      mean: [0.0, 0.0, 0.0]     # m/s, world frame
      sigma: [0.0, 0.0, 0.0]    # m/s, Gauss-Markov stationary standard deviation
      time_constant: 60.0       # s
    noise:                      # odometry noise standard deviations (0 = exact)
      position_sigma: 0.0       # m
      orientation_sigma: 0.0    # rad
      linear_velocity_sigma: 0.0   # m/s
      angular_velocity_sigma: 0.0  # rad/s
    seed: 0                     # seeds the current and the noise (lockstep: reproducible)
    publish_ground_truth: false # true: noise-free state on ~/ground_truth
