# trajectory_generator: an endless figure eight (lemniscate of Gerono), ros__parameters:
#   trajectory_generator --ros-args --params-file config/trajectory_figure_eight.yaml
/**/trajectory_generator:
  ros__parameters:
    pattern: figure_eight
    frame_convention: enu_flu
    yaw_mode: tangent
    start:
      position: [0.0, 0.0, -2.0]
      yaw: 0.0
    figure_eight:
      length: 12.0            # m along the long axis
      width: 6.0              # m across
      speed: 0.5              # largest speed along the curve (m/s)
    limits:
      max_speed: 0.8
      max_accel: 0.2
      max_yaw_rate: 0.4
      max_yaw_accel: 0.3
