# trajectory_generator: an endless horizontal circle (a ros__parameters file):
#   trajectory_generator --ros-args --params-file config/trajectory_circle.yaml
/**/trajectory_generator:
  ros__parameters:
    pattern: circle
    frame_convention: enu_flu
    yaw_mode: tangent
    start:
      position: [0.0, 0.0, -2.0]
      yaw: 0.0
    circle:
      radius: 3.0
      speed: 0.5
      clockwise: false
    limits:
      max_speed: 0.8
      max_accel: 0.2
      max_yaw_rate: 0.3
      max_yaw_accel: 0.2
