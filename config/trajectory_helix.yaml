# trajectory_generator: an endless descending helix (a ros__parameters file):
#   trajectory_generator --ros-args --params-file config/trajectory_helix.yaml
# Published as a rolling horizon (horizon s, republished every publish_period s).
/**/trajectory_generator:
  ros__parameters:
    pattern: helix
    frame_convention: enu_flu
    yaw_mode: tangent         # heading along the velocity
    start:
      position: [0.0, 0.0, -2.0]
      yaw: 0.0
    helix:
      radius: 4.0             # m
      pitch: 0.5              # m of depth per turn (descending)
      speed: 0.5              # m/s (0 = the speed limit)
      clockwise: true         # seen from above
    limits:
      max_speed: 0.8
      max_accel: 0.2
      max_yaw_rate: 0.3
      max_yaw_accel: 0.2
    horizon: 60.0             # s
    publish_period: 10.0      # s (same header.stamp for every message of one plan)
