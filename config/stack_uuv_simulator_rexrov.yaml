# Drop-in on uuv_simulator's / Plankton's RexROV (Gazebo), as those simulators ship it.
# The conventions of that stack only; give it after the controller's own file:
#
#   smc_controller --ros-args --params-file config/smc_rexrov.yaml \
#     --params-file config/stack_uuv_simulator_rexrov.yaml \
#     -r odom:=/rexrov/pose_gt -r cmd_wrench:=/rexrov/thruster_manager/input_stamped
#
# (trajectory_generator takes the same file, so its plans carry the same frame ids.)
# What the stack does, from its sources:
# * /rexrov/pose_gt, nav_msgs/Odometry of uuv_sensor_ros_plugins' PoseGTROSPlugin:
#   header.frame_id 'world' (Gazebo world, ENU), child_frame_id = the link name
#   'rexrov/base_link' (FLU), pose of the link, and the twist = the link's world-frame
#   linear and angular velocity (not in child_frame_id as nav_msgs/Odometry specifies);
#   published reliable.
# * /rexrov/thruster_manager/input_stamped, geometry_msgs/WrenchStamped: the body wrench
#   in base_link (FLU) that uuv_thruster_manager allocates to the thrusters.
# * Gazebo publishes /clock: every node runs on simulated time.
/**:
  ros__parameters:
    use_sim_time: true
    frame_convention: enu_flu        # Gazebo world ENU, base_link FLU
    world_frame: world               # pose_gt header.frame_id
    body_frame: rexrov/base_link     # pose_gt child_frame_id; the wrench's frame_id
/**/smc_controller:
  ros__parameters:
    odom_twist_frame: world          # pose_gt's twist is in the world frame
    odom_reliability: reliable       # pose_gt is published reliable; no message may be lost
    wrench_output: stamped           # thruster_manager/input_stamped is a WrenchStamped
