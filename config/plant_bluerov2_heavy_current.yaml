# plant_simulator parameters: BlueROV2 Heavy ([VB]) in a 0.3 m/s ocean current with odometry
# noise -- the robustness scenario of the demo and of the controller tests
# (uuv_smc.core.simulation.closed_loop.ROBUSTNESS_CURRENT / ROBUSTNESS_NOISE hold the same values):
#   plant_simulator --ros-args --params-file config/plant_bluerov2_heavy_current.yaml
# Vectors are in the node's frame convention (default enu_flu: world ENU, body FLU).
/**:
  ros__parameters:
    vehicle_config: bluerov2_heavy
    frame_convention: enu_flu
    world_frame: odom
    body_frame: base_link
    mode: lockstep              # realtime | lockstep
    odom_rate: 50.0             # Hz (= control period in lockstep)
    lockstep_timeout: 1.0       # wall s to wait for the cmd_wrench answering an odometry
    input: wrench               # wrench (cmd_wrench) | thrusters (thruster_cmd)
    ideal_actuators: false      # false: allocation, T200 saturation and lag
    initial:
      position: [0.0, 0.0, -2.0]        # m, 2 m below the surface (ENU z up)
      orientation: [0.0, 0.0, 0.0]      # roll, pitch, yaw (rad) or quaternion x, y, z, w
      velocity: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # body twist (m/s, rad/s)
    current:
      mean: [0.2121, 0.2121, 0.0]  # m/s, world ENU: 0.3 m/s towards the north-east
      sigma: [0.03, 0.03, 0.01]  # m/s, Gauss-Markov stationary standard deviation
      time_constant: 20.0       # s
    noise:                      # odometry noise standard deviations (0 = exact)
      position_sigma: 0.005  # m (a DVL/USBL-aided navigation filter)
      orientation_sigma: 0.008727  # rad (0.5 deg)
      linear_velocity_sigma: 0.01  # m/s
      angular_velocity_sigma: 0.017453  # rad/s (1 deg/s)
    seed: 0
