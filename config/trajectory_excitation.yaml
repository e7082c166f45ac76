# trajectory_generator: the excitation run recorded for identify_vehicle (a ros__parameters
# file; docs/identification.md):
#   trajectory_generator --ros-args --params-file config/trajectory_excitation.yaml
# Fly it with a model-free controller (controller_type: pid) and record odom and
# cmd_wrench (or thruster_cmd). Each DOF in turn, then all together, around the start
# pose: windowed multi-sines within the limits below (6 x (3 + 40) + 3 + 60 + 3 = 324 s).
# Choose the limits and max_excursion for the space you have; bandwidth is the highest
# excitation frequency (rad/s), about the closed-loop bandwidth of the PID.
/**/trajectory_generator:
  ros__parameters:
    pattern: excitation
    frame_convention: enu_flu
    start:
      position: [0.0, 0.0, -5.0]
      yaw: 0.0
    excitation:
      dofs: [surge, sway, heave, roll, pitch, yaw]
      segment: 40.0           # s per DOF
      joint: 60.0             # s of all DOFs together (0 = none)
      rest: 3.0               # s at rest before each segment
      bandwidth: 1.5          # rad/s, highest excitation frequency
      components: 4           # sines per channel (bandwidth/8 .. bandwidth)
      amplitude: 0.9          # fraction of the limits used
      max_excursion: 2.0      # m from the start along one axis
      max_tilt: 0.3           # rad of roll/pitch
    limits:
      max_speed: 0.8
      max_accel: 0.5
      max_yaw_rate: 0.8
      max_yaw_accel: 1.0
    sample_period: 0.1        # s
