# trajectory_generator: a survey lawnmower (boustrophedon), a ros__parameters file:
#   trajectory_generator --ros-args --params-file config/trajectory_lawnmower.yaml
# Rows along `heading` from `origin` (default: the start pose); turns of turn_radius
# (<= row_spacing / 2) joined by a straight leg when smaller.
/**/trajectory_generator:
  ros__parameters:
    pattern: lawnmower
    frame_convention: enu_flu
    yaw_mode: tangent
    start:
      position: [0.0, 0.0, -3.0]
      yaw: 0.0
    lawnmower:
      rows: 4
      row_length: 20.0        # m
      row_spacing: 5.0        # m
      turn_radius: 2.5        # m
      side: left              # next rows on the left of the first one
    limits:
      max_speed: 0.6
      max_accel: 0.2
      max_yaw_rate: 0.4
      max_yaw_accel: 0.3
