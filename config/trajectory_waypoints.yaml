# trajectory_generator: a square of waypoints with per-waypoint yaw (ros__parameters file):
#   trajectory_generator --ros-args --params-file config/trajectory_waypoints.yaml
# Positions [x, y, z] flattened, world frame of frame_convention (enu_flu: z up), yaws in
# rad about the world up axis. The path passes through every waypoint; the plan stops at
# the last one and holds it.
/**/trajectory_generator:
  ros__parameters:
    pattern: waypoints
    frame_convention: enu_flu
    yaw_mode: waypoint        # fixed | tangent | waypoint
    start:
      position: [0.0, 0.0, -2.0]
      yaw: 0.0
    waypoints:
      positions: [10.0, 0.0, -2.0,
                  10.0, 10.0, -3.0,
                  0.0, 10.0, -3.0,
                  0.0, 0.0, -2.0]
      yaws: [0.0, 1.5708, 3.1416, -1.5708]
    limits:
      max_speed: 0.6
      max_accel: 0.2
      max_yaw_rate: 0.4
      max_yaw_accel: 0.3
