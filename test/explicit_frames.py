# Copyright 2026 The uuv_smc Authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
REP-103 conventions written out with explicit matrices, for the drop-in tests.

Independent of :mod:`uuv_smc.core.geometry.frames` on purpose: a test vehicle or mission planner
that converts with these cannot share a convention error with the controller.
"""

import numpy as np

from uuv_smc.core.geometry.rotations import quat_to_rotmat
from uuv_smc.core.geometry.rotations import rotmat_to_quat

A_W = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])  # NED <-> ENU
A_B = np.diag([1.0, -1.0, -1.0])                                       # FRD <-> FLU


def enu_quat_xyzw(q_ned_frd):
    """Return the attitude FLU -> ENU of a FRD -> NED attitude, as ROS (x, y, z, w)."""
    w, x, y, z = rotmat_to_quat(A_W @ quat_to_rotmat(q_ned_frd) @ A_B)
    return x, y, z, w


def enu_trajectory_msg(plan, stamp, times, world_frame='odom', body_frame='base_link'):
    """
    Build a mission planner's ENU/FLU trajectory from a NED plan.

    Parameters
    ----------
    plan : object with ``sample(t)`` returning a DesiredState (NED/FRD)
        The plan.
    stamp : builtin_interfaces.msg.Time
        ``header.stamp`` (t0 of the points).
    times : iterable of float
        ``time_from_start`` of the points (s).
    world_frame, body_frame : str
        ``header.frame_id`` and ``joint_names[0]``.

    """
    from geometry_msgs.msg import Transform
    from geometry_msgs.msg import Twist
    from trajectory_msgs.msg import MultiDOFJointTrajectory
    from trajectory_msgs.msg import MultiDOFJointTrajectoryPoint

    msg = MultiDOFJointTrajectory()
    msg.header.stamp = stamp
    msg.header.frame_id = world_frame
    msg.joint_names = [body_frame]
    for t in times:
        d = plan.sample(t)
        point = MultiDOFJointTrajectoryPoint()
        tf = Transform()
        tf.translation.x, tf.translation.y, tf.translation.z = A_W @ d.p
        tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w = enu_quat_xyzw(d.q)
        vel, acc = Twist(), Twist()
        vel.linear.x, vel.linear.y, vel.linear.z = A_W @ d.v
        vel.angular.x, vel.angular.y, vel.angular.z = A_W @ d.w
        acc.linear.x, acc.linear.y, acc.linear.z = A_W @ d.a
        acc.angular.x, acc.angular.y, acc.angular.z = A_W @ d.alpha
        point.transforms, point.velocities, point.accelerations = [tf], [vel], [acc]
        ns = int(round(float(t) * 1e9))
        point.time_from_start.sec, point.time_from_start.nanosec = divmod(ns, 1_000_000_000)
        msg.points.append(point)
    return msg
