# trajectory_generator: station keeping (a ros__parameters file):
#   trajectory_generator --ros-args --params-file config/trajectory_hold.yaml
# Positions in the world frame of frame_convention (enu_flu: x east, y north, z up),
# angles in rad. A waypoints Path or goal_pose message replans from the current state.
/**/trajectory_generator:
  ros__parameters:
    pattern: hold
    frame_convention: enu_flu
    start:
      position: [0.0, 0.0, -2.0]
      yaw: 0.0
    hold:
      position: [0.0, 0.0, -2.0]
    limits:
      max_speed: 0.5          # m/s
      max_accel: 0.2          # m/s^2
      max_yaw_rate: 0.4       # rad/s
      max_yaw_accel: 0.3      # rad/s^2
    path_yaw_mode: waypoint   # Path poses: full 3D attitude (tangent | fixed)
    sample_period: 0.1        # s between published points
