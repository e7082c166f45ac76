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
Build the contract's messages as ``rosbags`` objects from arrays (tests, benchmarks, demo).

These are the messages :class:`uuv_smc.bag.writer.BagWriter` serializes; the rclpy messages
the nodes publish are built in :mod:`uuv_smc.nodes.conversions`.
"""

import numpy as np

from uuv_smc.bag.topics import FLOAT_ARRAY
from uuv_smc.bag.topics import ODOMETRY
from uuv_smc.bag.topics import TRAJECTORY
from uuv_smc.bag.topics import typestore
from uuv_smc.bag.topics import WRENCH


def _time(t):
    ts = typestore()
    ns = int(round(float(t) * 1e9))
    return ts.types['builtin_interfaces/msg/Time'](sec=ns // 1_000_000_000,
                                                   nanosec=ns % 1_000_000_000)


def _duration(t):
    ts = typestore()
    ns = int(round(float(t) * 1e9))
    return ts.types['builtin_interfaces/msg/Duration'](sec=ns // 1_000_000_000,
                                                       nanosec=ns % 1_000_000_000)


def _header(t, frame_id):
    return typestore().types['std_msgs/msg/Header'](stamp=_time(t), frame_id=frame_id)


def _vector3(v, cls='geometry_msgs/msg/Vector3'):
    return typestore().types[cls](x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _quaternion(q_wxyz):
    return typestore().types['geometry_msgs/msg/Quaternion'](
        x=float(q_wxyz[1]), y=float(q_wxyz[2]), z=float(q_wxyz[3]), w=float(q_wxyz[0]))


def _twist(lin, ang):
    return typestore().types['geometry_msgs/msg/Twist'](
        linear=_vector3(lin), angular=_vector3(ang))


def odometry_bag_msg(t, p, q_wxyz, nu, frame_id='odom', child_frame_id='base_link'):
    """
    Build a ``nav_msgs/msg/Odometry`` message.

    Parameters
    ----------
    t : float
        ``header.stamp`` (s).
    p : array_like, shape (3,)
        Position of the body in the world frame (m).
    q_wxyz : array_like, shape (4,)
        Attitude quaternion ``[w, x, y, z]`` (body to world).
    nu : array_like, shape (6,)
        Body twist ``[v; omega]`` (m/s, rad/s).
    frame_id, child_frame_id : str
        World and body frame ids.

    Returns
    -------
    object
        The typestore message.

    """
    types = typestore().types
    pose = types['geometry_msgs/msg/PoseWithCovariance'](
        pose=types['geometry_msgs/msg/Pose'](
            position=_vector3(p, 'geometry_msgs/msg/Point'), orientation=_quaternion(q_wxyz)),
        covariance=np.zeros(36))
    twist = types['geometry_msgs/msg/TwistWithCovariance'](
        twist=_twist(nu[:3], nu[3:6]), covariance=np.zeros(36))
    return types[ODOMETRY](header=_header(t, frame_id), child_frame_id=child_frame_id,
                           pose=pose, twist=twist)


def trajectory_bag_msg(t0, times, p, q_wxyz, v=None, w=None, a=None, alpha=None,
                       frame_id='odom', body_frame='base_link'):
    """
    Build a ``trajectory_msgs/msg/MultiDOFJointTrajectory`` as the contract defines it.

    Parameters
    ----------
    t0 : float
        ``header.stamp`` (s).
    times : array_like, shape (M,)
        ``time_from_start`` of each point (s).
    p, q_wxyz : array_like, shape (M, 3), (M, 4)
        Desired pose of the body in the world frame.
    v, w, a, alpha : array_like, shape (M, 3), optional
        Desired linear/angular velocity and acceleration in the world frame (zero if
        omitted).
    frame_id, body_frame : str
        World frame (header) and the single joint name.

    Returns
    -------
    object
        The typestore message.

    """
    types = typestore().types
    times = np.asarray(times, dtype=float).reshape(-1)
    m = times.size
    zeros = np.zeros((m, 3))
    p = np.asarray(p, dtype=float).reshape(m, 3)
    q_wxyz = np.asarray(q_wxyz, dtype=float).reshape(m, 4)
    v, w, a, alpha = (zeros if x is None else np.asarray(x, dtype=float).reshape(m, 3)
                      for x in (v, w, a, alpha))
    transform = types['geometry_msgs/msg/Transform']
    point = types['trajectory_msgs/msg/MultiDOFJointTrajectoryPoint']
    points = [
        point(transforms=[transform(translation=_vector3(p[i]),
                                    rotation=_quaternion(q_wxyz[i]))],
              velocities=[_twist(v[i], w[i])], accelerations=[_twist(a[i], alpha[i])],
              time_from_start=_duration(times[i]))
        for i in range(m)]
    return types[TRAJECTORY](header=_header(t0, frame_id), joint_names=[body_frame],
                             points=points)


def wrench_bag_msg(t, tau, frame_id='base_link'):
    """Build a ``geometry_msgs/msg/WrenchStamped`` from ``tau = [force; torque]`` (N, N m)."""
    types = typestore().types
    wrench = types['geometry_msgs/msg/Wrench'](force=_vector3(tau[:3]),
                                               torque=_vector3(tau[3:6]))
    return types[WRENCH](header=_header(t, frame_id), wrench=wrench)


def float_array_bag_msg(values):
    """Build a ``std_msgs/msg/Float64MultiArray`` holding ``values`` (empty layout)."""
    types = typestore().types
    layout = types['std_msgs/msg/MultiArrayLayout'](dim=[], data_offset=0)
    return types[FLOAT_ARRAY](layout=layout,
                              data=np.asarray(values, dtype=np.float64).reshape(-1))
