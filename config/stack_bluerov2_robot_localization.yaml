# Drop-in on a BlueROV2 whose state comes from robot_localization's EKF and whose thruster
# allocator takes a plain body wrench. The conventions of that stack only; give it after
# the controller's own file:
#
#   smc_controller --ros-args --params-file config/smc_bluerov2_heavy.yaml \
#     --params-file config/stack_bluerov2_robot_localization.yaml \
#     -r odom:=/odometry/filtered -r cmd_wrench:=/thrust/wrench_input
#
# (trajectory_generator takes the same file.) What the stack does:
# * /odometry/filtered, nav_msgs/Odometry of robot_localization (REP-103/105): pose of
#   base_link (FLU) in odom (ENU), twist in child_frame_id base_link; its sensors and
#   many drivers publish with the sensor-data QoS (best effort).
# * the allocator's input (here /thrust/wrench_input, as vortex-auv names it):
#   geometry_msgs/Wrench, the body wrench in base_link (FLU), no header.
# On simulated time add use_sim_time: true (the integration test does).
/**:
  ros__parameters:
    frame_convention: enu_flu
    world_frame: odom
    body_frame: base_link
/**/smc_controller:
  ros__parameters:
    odom_twist_frame: child          # REP-103: the twist is in child_frame_id
    odom_reliability: best_effort    # connects to best-effort and reliable publishers
    wrench_output: plain             # geometry_msgs/Wrench
