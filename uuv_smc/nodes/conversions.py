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
Conversions between ROS messages and the core's arrays, at the ROS boundary only.

Readers accept any object with the fields of the ROS message (rclpy messages, and the
dataclasses the ``rosbags`` library deserialises), so the offline evaluator reuses them
without a ROS installation. Writers fill a message the caller created, except
:func:`make_trajectory_msg`, which builds the nested point messages.

Every reader converts from the message's frame convention to the core's NED/FRD through
:mod:`uuv_smc.core.frames`, and rejects what a controller must never act on by raising
:class:`MessageRejected` with a short machine-readable ``reason`` (used for counting):
``'wrong_frame'``, ``'non_finite'``, ``'zero_quaternion'``, ``'empty'``, ``'bad_times'``.
"""

import math

import numpy as np

from uuv_smc.core import frames
from uuv_smc.core.errors import UuvSmcError

#: Nanoseconds per second (ROS stamps are integer nanoseconds).
NS_PER_S = 1_000_000_000
_MIN_QUAT_NORM = 1e-6


class MessageRejected(UuvSmcError):
    """A message that must not be used, with the reason as :attr:`reason`."""

    def __init__(self, reason, detail):
        super().__init__(f'{reason}: {detail}')
        self.reason = reason


def stamp_to_ns(stamp):
    """Return a ``builtin_interfaces/Time`` as integer nanoseconds."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def fill_stamp(stamp, t_ns):
    """Set a ``builtin_interfaces/Time`` (in place) from integer nanoseconds."""
    t_ns = int(t_ns)
    stamp.sec = t_ns // NS_PER_S
    stamp.nanosec = t_ns % NS_PER_S
    return stamp


def _check_frame(what, got, want):
    if want and got != want:
        raise MessageRejected('wrong_frame', f'{what} is {got!r}, expected {want!r}')


def _unit_quaternion(qx, qy, qz, qw):
    """Return ``[w, x, y, z]`` normalised; reject a zero or non-finite quaternion."""
    norm = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    if not math.isfinite(norm):
        raise MessageRejected('non_finite', 'quaternion has a NaN or Inf')
    if norm < _MIN_QUAT_NORM:
        raise MessageRejected('zero_quaternion', f'quaternion norm {norm:.3g}')
    return np.array([qw, qx, qy, qz]) / norm


def _finite(what, arr):
    if not np.all(np.isfinite(arr)):
        raise MessageRejected('non_finite', f'{what} has a NaN or Inf')
    return arr


def odometry_to_state(msg, frame_config):
    """
    Read an ``nav_msgs/Odometry`` into core arrays.

    Parameters
    ----------
    msg : nav_msgs.msg.Odometry or compatible
        Pose of ``child_frame_id`` in ``header.frame_id``, twist in the body frame.
    frame_config : uuv_smc.nodes.common.FrameConfig or compatible
        Convention and expected frame ids (an empty id accepts any).

    Returns
    -------
    t_ns : int
        ``header.stamp`` in nanoseconds.
    p : ndarray, shape (3,)
        Position in NED (m).
    q : ndarray, shape (4,)
        Unit quaternion ``[w, x, y, z]``, FRD body to NED world.
    nu : ndarray, shape (6,)
        Body velocity in FRD ``[u, v, w, p, q, r]``.

    Raises
    ------
    MessageRejected
        Wrong frame ids, non-finite values or a zero quaternion.

    """
    _check_frame('header.frame_id', msg.header.frame_id, frame_config.world_frame)
    _check_frame('child_frame_id', msg.child_frame_id, frame_config.body_frame)
    pos = msg.pose.pose.position
    ori = msg.pose.pose.orientation
    lin = msg.twist.twist.linear
    ang = msg.twist.twist.angular
    p = _finite('position', np.array([pos.x, pos.y, pos.z], dtype=float))
    q = _unit_quaternion(ori.x, ori.y, ori.z, ori.w)
    nu = _finite('twist', np.array([lin.x, lin.y, lin.z, ang.x, ang.y, ang.z], dtype=float))
    convention = frame_config.convention
    return (stamp_to_ns(msg.header.stamp), frames.world_position_to_ned(p, convention),
            frames.quat_to_ned_frd(q, convention), frames.twist_to_frd(nu, convention))


def fill_odometry(msg, t_ns, p, q, nu, frame_config):
    """
    Fill an ``nav_msgs/Odometry`` (in place) from core arrays in NED/FRD.

    Parameters
    ----------
    msg : nav_msgs.msg.Odometry
        The message to fill.
    t_ns : int
        Stamp in nanoseconds.
    p, q, nu : ndarray
        Position (NED, m), quaternion ``[w, x, y, z]`` (FRD to NED), body twist (FRD).
    frame_config : uuv_smc.nodes.common.FrameConfig
        Convention and frame ids written into the message.

    Returns
    -------
    nav_msgs.msg.Odometry
        ``msg``.

    """
    convention = frame_config.convention
    p_out, q_out = frames.pose_from_ned_frd(p, q, convention)
    nu_out = frames.twist_from_frd(nu, convention)
    fill_stamp(msg.header.stamp, t_ns)
    msg.header.frame_id = frame_config.world_frame
    msg.child_frame_id = frame_config.body_frame
    pose = msg.pose.pose
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in p_out)
    ori = pose.orientation
    ori.w, ori.x, ori.y, ori.z = (float(v) for v in q_out)
    tw = msg.twist.twist
    tw.linear.x, tw.linear.y, tw.linear.z = (float(v) for v in nu_out[:3])
    tw.angular.x, tw.angular.y, tw.angular.z = (float(v) for v in nu_out[3:])
    return msg


def wrench_to_array(msg, frame_config):
    """
    Read a ``geometry_msgs/WrenchStamped`` into a body wrench in FRD.

    Returns
    -------
    t_ns : int
        ``header.stamp`` in nanoseconds.
    tau : ndarray, shape (6,)
        ``[X, Y, Z, K, M, N]`` in FRD (N, N m).

    Raises
    ------
    MessageRejected
        Wrong ``header.frame_id`` (must be the body frame) or non-finite values.

    """
    _check_frame('header.frame_id', msg.header.frame_id, frame_config.body_frame)
    f = msg.wrench.force
    m = msg.wrench.torque
    tau = _finite('wrench', np.array([f.x, f.y, f.z, m.x, m.y, m.z], dtype=float))
    return stamp_to_ns(msg.header.stamp), frames.wrench_to_frd(tau, frame_config.convention)


def fill_wrench(msg, t_ns, tau, frame_config):
    """Fill a ``geometry_msgs/WrenchStamped`` (in place) from an FRD body wrench."""
    out = frames.wrench_from_frd(tau, frame_config.convention)
    fill_stamp(msg.header.stamp, t_ns)
    msg.header.frame_id = frame_config.body_frame
    w = msg.wrench
    w.force.x, w.force.y, w.force.z = (float(v) for v in out[:3])
    w.torque.x, w.torque.y, w.torque.z = (float(v) for v in out[3:])
    return msg


def trajectory_to_arrays(msg, frame_config):
    """
    Read a ``trajectory_msgs/MultiDOFJointTrajectory`` per the contract's semantics.

    Point ``i`` applies at ``header.stamp + points[i].time_from_start``;
    ``transforms[0]`` is the desired body pose in the world frame, ``velocities[0]`` and
    ``accelerations[0]`` the desired linear and angular velocity and acceleration in the
    world frame. A point without velocities or accelerations reads them as zero.

    Returns
    -------
    dict
        ``t`` (N,) absolute times (s) and ``p``, ``q``, ``v``, ``w``, ``a``, ``alpha``
        as (N, 3) / (N, 4) arrays in the world NED frame; ``t0_ns`` the header stamp.

    Raises
    ------
    MessageRejected
        Wrong frame id or joint name, no points, non-finite values, zero quaternions,
        or times that do not increase strictly.

    """
    _check_frame('header.frame_id', msg.header.frame_id, frame_config.world_frame)
    names = list(msg.joint_names)
    if names and frame_config.body_frame and names[0] != frame_config.body_frame:
        raise MessageRejected(
            'wrong_frame', f'joint_names[0] is {names[0]!r}, expected '
            f'{frame_config.body_frame!r}')
    points = msg.points
    n = len(points)
    if n == 0:
        raise MessageRejected('empty', 'trajectory has no points')
    t0_ns = stamp_to_ns(msg.header.stamp)
    t = np.empty(n)
    p = np.empty((n, 3))
    q = np.empty((n, 4))
    vel = np.zeros((n, 6))
    acc = np.zeros((n, 6))
    for i, point in enumerate(points):
        if not point.transforms:
            raise MessageRejected('empty', f'point {i} has no transform')
        tfs = point.time_from_start
        t[i] = (t0_ns + int(tfs.sec) * NS_PER_S + int(tfs.nanosec)) * 1e-9
        tf = point.transforms[0]
        p[i] = (tf.translation.x, tf.translation.y, tf.translation.z)
        r = tf.rotation
        q[i] = _unit_quaternion(r.x, r.y, r.z, r.w)
        if point.velocities:
            tw = point.velocities[0]
            vel[i] = (tw.linear.x, tw.linear.y, tw.linear.z,
                      tw.angular.x, tw.angular.y, tw.angular.z)
        if point.accelerations:
            tw = point.accelerations[0]
            acc[i] = (tw.linear.x, tw.linear.y, tw.linear.z,
                      tw.angular.x, tw.angular.y, tw.angular.z)
    _finite('trajectory', p)
    _finite('trajectory velocities', vel)
    _finite('trajectory accelerations', acc)
    if n > 1 and not np.all(np.diff(t) > 0.0):
        raise MessageRejected('bad_times', 'time_from_start must increase strictly')
    c = frame_config.convention
    return {
        't0_ns': t0_ns, 't': t,
        'p': frames.world_position_to_ned(p, c), 'q': frames.quat_to_ned_frd(q, c),
        'v': frames.world_vector_to_ned(vel[:, :3], c),
        'w': frames.world_vector_to_ned(vel[:, 3:], c),
        'a': frames.world_vector_to_ned(acc[:, :3], c),
        'alpha': frames.world_vector_to_ned(acc[:, 3:], c),
    }


def make_trajectory_msg(t0_ns, time_from_start, p, q, v, w, a, alpha, frame_config):
    """
    Build a ``trajectory_msgs/MultiDOFJointTrajectory`` from world-NED arrays.

    Parameters
    ----------
    t0_ns : int
        ``header.stamp`` (nanoseconds).
    time_from_start : ndarray, shape (N,)
        Offsets of the points from ``t0`` (s), strictly increasing.
    p, q, v, w, a, alpha : ndarray
        (N, 3) / (N, 4) desired pose, velocity and acceleration in world NED.
    frame_config : uuv_smc.nodes.common.FrameConfig
        Convention of the message and its frame ids (``joint_names = [body_frame]``).

    Returns
    -------
    trajectory_msgs.msg.MultiDOFJointTrajectory
        The message.

    """
    from geometry_msgs.msg import Transform
    from geometry_msgs.msg import Twist
    from trajectory_msgs.msg import MultiDOFJointTrajectory
    from trajectory_msgs.msg import MultiDOFJointTrajectoryPoint

    c = frame_config.convention
    p_out, q_out = frames.pose_from_ned_frd(p, q, c)
    v_out = frames.world_vector_from_ned(v, c)
    w_out = frames.world_vector_from_ned(w, c)
    a_out = frames.world_vector_from_ned(a, c)
    al_out = frames.world_vector_from_ned(alpha, c)
    msg = MultiDOFJointTrajectory()
    fill_stamp(msg.header.stamp, t0_ns)
    msg.header.frame_id = frame_config.world_frame
    msg.joint_names = [frame_config.body_frame]
    points = []
    for i, offset in enumerate(np.asarray(time_from_start, dtype=float)):
        point = MultiDOFJointTrajectoryPoint()
        tf = Transform()
        tf.translation.x, tf.translation.y, tf.translation.z = (float(x) for x in p_out[i])
        tf.rotation.w, tf.rotation.x, tf.rotation.y, tf.rotation.z = (
            float(x) for x in q_out[i])
        vel = Twist()
        vel.linear.x, vel.linear.y, vel.linear.z = (float(x) for x in v_out[i])
        vel.angular.x, vel.angular.y, vel.angular.z = (float(x) for x in w_out[i])
        acc = Twist()
        acc.linear.x, acc.linear.y, acc.linear.z = (float(x) for x in a_out[i])
        acc.angular.x, acc.angular.y, acc.angular.z = (float(x) for x in al_out[i])
        point.transforms = [tf]
        point.velocities = [vel]
        point.accelerations = [acc]
        offset_ns = int(round(offset * 1e9))
        point.time_from_start.sec = offset_ns // NS_PER_S
        point.time_from_start.nanosec = offset_ns % NS_PER_S
        points.append(point)
    msg.points = points
    return msg


def pose_to_ned(pose, frame_config):
    """Read a ``geometry_msgs/Pose`` into ``(p, q)`` in NED/FRD; rejects bad values."""
    pos = pose.position
    ori = pose.orientation
    p = _finite('position', np.array([pos.x, pos.y, pos.z], dtype=float))
    q = _unit_quaternion(ori.x, ori.y, ori.z, ori.w)
    return frames.pose_to_ned_frd(p, q, frame_config.convention)


def path_to_poses(msg, frame_config):
    """
    Read a ``nav_msgs/Path`` into waypoint arrays.

    Returns
    -------
    p : ndarray, shape (N, 3)
        Waypoint positions in NED (m).
    q : ndarray, shape (N, 4)
        Waypoint attitudes ``[w, x, y, z]`` (FRD to NED).

    Raises
    ------
    MessageRejected
        No poses, a wrong frame id (path header or any pose header that is set),
        non-finite values or a zero quaternion.

    """
    _check_frame('header.frame_id', msg.header.frame_id, frame_config.world_frame)
    if not msg.poses:
        raise MessageRejected('empty', 'path has no poses')
    p = np.empty((len(msg.poses), 3))
    q = np.empty((len(msg.poses), 4))
    for i, stamped in enumerate(msg.poses):
        if stamped.header.frame_id:
            _check_frame(f'poses[{i}].header.frame_id', stamped.header.frame_id,
                         frame_config.world_frame)
        p[i], q[i] = pose_to_ned(stamped.pose, frame_config)
    return p, q


def pose_stamped_to_pose(msg, frame_config):
    """Read a ``geometry_msgs/PoseStamped`` goal into ``(p, q)`` in NED/FRD."""
    _check_frame('header.frame_id', msg.header.frame_id, frame_config.world_frame)
    return pose_to_ned(msg.pose, frame_config)
