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
:mod:`uuv_smc.core.geometry.frames`, and rejects what a controller must never act on by raising
:class:`MessageRejected` with a short machine-readable ``reason`` (used for counting):
``'wrong_frame'``, ``'non_finite'``, ``'zero_quaternion'``, ``'empty'``, ``'bad_times'``.
"""

import math

import numpy as np

from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.geometry import frames

#: Nanoseconds per second (ROS stamps are integer nanoseconds).
NS_PER_S = 1_000_000_000
_MIN_QUAT_NORM = 1e-6

#: Largest accepted position coordinate (m): 10 000 km, beyond any vehicle's world frame.
#: Larger values are not a place but an error; accepting them overflows the control law.
MAX_POSITION_M = 1e7
#: Largest accepted velocity or acceleration component (m/s, rad/s, m/s^2, rad/s^2).
MAX_RATE = 1e4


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
    # A leading '/' (ROS 1 tf_prefix style, '/rexrov/base_link') names the same frame.
    if want and got.lstrip('/') != want.lstrip('/'):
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


def check_magnitude(what, arr, bound):
    """Raise :class:`MessageRejected` ``'out_of_range'`` if some ``|arr|`` exceeds ``bound``."""
    largest = float(np.max(np.abs(arr))) if np.size(arr) else 0.0
    if largest > bound:
        raise MessageRejected('out_of_range', f'{what}: |value| {largest:.3g} exceeds '
                                              f'{bound:g}')
    return arr


def odometry_to_state(msg, frame_config, twist_frame='child'):
    """
    Read an ``nav_msgs/Odometry`` into core arrays.

    Parameters
    ----------
    msg : nav_msgs.msg.Odometry or compatible
        Pose of ``child_frame_id`` in ``header.frame_id``, twist in the body frame.
    frame_config : uuv_smc.nodes.common.FrameConfig or compatible
        Convention and expected frame ids (an empty id accepts any; a namespace prefix
        such as ``rexrov/base_link`` is part of the id, a leading ``/`` is ignored).
    twist_frame : str
        ``'child'`` (nav_msgs/Odometry as specified) or ``'world'``: the twist is in
        ``header.frame_id``, as uuv_simulator's and Plankton's ``pose_gt`` publish it; it
        is rotated into the body frame (:func:`uuv_smc.core.geometry.frames.world_twist_to_body`).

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
        Wrong frame ids, non-finite or out-of-range values (:data:`MAX_POSITION_M`,
        :data:`MAX_RATE`) or a zero quaternion.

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
    if twist_frame == 'world':
        nu = frames.world_twist_to_body(nu, q)
    check_magnitude('position', p, MAX_POSITION_M)
    check_magnitude('twist', nu, MAX_RATE)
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


def fill_pose(pose, p, q):
    """Write ``p`` (3,) and ``q`` ``[w, x, y, z]`` (4,) into a ``geometry_msgs/Pose``."""
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in p)
    ori = pose.orientation
    ori.w, ori.x, ori.y, ori.z = (float(v) for v in q)
    return pose


def fill_pose_stamped(msg, t_ns, p, q, frame_config):
    """
    Fill a ``geometry_msgs/PoseStamped`` (in place) from a world-NED pose.

    Parameters
    ----------
    msg : geometry_msgs.msg.PoseStamped
        The message to fill.
    t_ns : int
        Stamp in nanoseconds.
    p, q : ndarray
        Position (NED, m) and quaternion ``[w, x, y, z]`` (FRD to NED).
    frame_config : uuv_smc.nodes.common.FrameConfig
        Convention of the message; ``header.frame_id`` is its world frame.

    Returns
    -------
    geometry_msgs.msg.PoseStamped
        ``msg``.

    """
    p_out, q_out = frames.pose_from_ned_frd(p, q, frame_config.convention)
    fill_stamp(msg.header.stamp, t_ns)
    msg.header.frame_id = frame_config.world_frame
    fill_pose(msg.pose, p_out, q_out)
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
    """
    Fill a ``geometry_msgs/WrenchStamped`` (in place) from an FRD body wrench.

    A plain ``geometry_msgs/Wrench`` (no header) is filled too; ``t_ns`` and the frame id
    are then not written.
    """
    out = frames.wrench_from_frd(tau, frame_config.convention)
    w = msg
    if hasattr(msg, 'header'):
        fill_stamp(msg.header.stamp, t_ns)
        msg.header.frame_id = frame_config.body_frame
        w = msg.wrench
    w.force.x, w.force.y, w.force.z = (float(v) for v in out[:3])
    w.torque.x, w.torque.y, w.torque.z = (float(v) for v in out[3:])
    return msg


def trajectory_to_arrays(msg, frame_config, max_points=None):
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
        Wrong frame id or joint name, no points (or more than ``max_points``),
        non-finite or out-of-range values (:data:`MAX_POSITION_M`, :data:`MAX_RATE`),
        zero quaternions, or times that do not increase strictly.

    """
    points = msg.points
    n = len(points)
    _trajectory_header(msg.header.frame_id, list(msg.joint_names), n, frame_config,
                       max_points)
    t0_ns = stamp_to_ns(msg.header.stamp)
    offset_ns = np.empty(n, dtype=np.int64)
    tf = np.empty((n, 7))
    vel = np.zeros((n, 6))
    acc = np.zeros((n, 6))
    for i, point in enumerate(points):
        if not point.transforms:
            raise MessageRejected('empty', f'point {i} has no transform')
        tfs = point.time_from_start
        offset_ns[i] = int(tfs.sec) * NS_PER_S + int(tfs.nanosec)
        tr = point.transforms[0]
        r = tr.rotation
        tf[i] = (tr.translation.x, tr.translation.y, tr.translation.z, r.x, r.y, r.z, r.w)
        if point.velocities:
            tw = point.velocities[0]
            vel[i] = (tw.linear.x, tw.linear.y, tw.linear.z,
                      tw.angular.x, tw.angular.y, tw.angular.z)
        if point.accelerations:
            tw = point.accelerations[0]
            acc[i] = (tw.linear.x, tw.linear.y, tw.linear.z,
                      tw.angular.x, tw.angular.y, tw.angular.z)
    return _trajectory_arrays(t0_ns, offset_ns, tf, vel, acc, frame_config)


def _trajectory_header(frame_id, joint_names, n, frame_config, max_points):
    _check_frame('header.frame_id', frame_id, frame_config.world_frame)
    if joint_names:
        _check_frame('joint_names[0]', joint_names[0], frame_config.body_frame)
    if n == 0:
        raise MessageRejected('empty', 'trajectory has no points')
    if max_points is not None and n > max_points:
        raise MessageRejected('too_long', f'{n} points, more than max_trajectory_points '
                                          f'{max_points}')


def _trajectory_arrays(t0_ns, offset_ns, tf, vel, acc, frame_config):
    """Check and convert the raw per-point arrays of a trajectory (shared by both readers)."""
    _finite('trajectory', tf[:, :3])
    _finite('trajectory velocities', vel)
    _finite('trajectory accelerations', acc)
    check_magnitude('trajectory positions', tf[:, :3], MAX_POSITION_M)
    check_magnitude('trajectory velocities and accelerations', np.hstack((vel, acc)),
                    MAX_RATE)
    quat = tf[:, [6, 3, 4, 5]]  # [w, x, y, z]
    norm = np.sqrt(np.sum(quat * quat, axis=1))
    if not np.all(np.isfinite(norm)):
        raise MessageRejected('non_finite', 'trajectory quaternion has a NaN or Inf')
    if np.any(norm < _MIN_QUAT_NORM):
        raise MessageRejected('zero_quaternion', f'trajectory quaternion norm {norm.min():.3g}')
    q = quat / norm[:, None]
    t = (t0_ns + offset_ns) * 1e-9
    if len(t) > 1 and not np.all(np.diff(offset_ns) > 0):
        raise MessageRejected('bad_times', 'time_from_start must increase strictly')
    p = tf[:, :3]
    c = frame_config.convention
    return {
        't0_ns': t0_ns, 't': t,
        'p': frames.world_position_to_ned(p, c), 'q': frames.quat_to_ned_frd(q, c),
        'v': frames.world_vector_to_ned(vel[:, :3], c),
        'w': frames.world_vector_to_ned(vel[:, 3:], c),
        'a': frames.world_vector_to_ned(acc[:, :3], c),
        'alpha': frames.world_vector_to_ned(acc[:, 3:], c),
    }


def trajectory_cdr_to_arrays(data, frame_config, max_points=None):
    """
    Read a serialized (CDR) trajectory as :func:`trajectory_to_arrays` reads the message.

    The point count is read first, so a trajectory longer than ``max_points`` is refused
    without deserializing it; the one-transform-per-point layout is read with numpy
    (:mod:`uuv_smc.nodes.trajectory_cdr`), any other layout through rclpy.

    Raises
    ------
    MessageRejected
        As :func:`trajectory_to_arrays`, ``'too_long'`` above ``max_points``, and
        ``'malformed'`` for bytes that are not a trajectory.

    """
    from uuv_smc.nodes import trajectory_cdr

    try:
        if max_points is not None and trajectory_cdr.point_count(data) > max_points:
            raise MessageRejected(
                'too_long', f'{trajectory_cdr.point_count(data)} points, more than '
                            f'max_trajectory_points {max_points}')
        parsed = trajectory_cdr.parse_trajectory(data)
    except ValueError as exc:
        raise MessageRejected('malformed', str(exc)) from None
    if parsed is None:
        from rclpy.serialization import deserialize_message
        from trajectory_msgs.msg import MultiDOFJointTrajectory
        try:
            msg = deserialize_message(data, MultiDOFJointTrajectory)
        except Exception as exc:  # noqa: B902 - rclpy raises its own error types here
            raise MessageRejected('malformed', f'cannot deserialize: {exc}') from None
        return trajectory_to_arrays(msg, frame_config, max_points)
    _trajectory_header(parsed['frame_id'], parsed['joint_names'], parsed['n'],
                       frame_config, max_points)
    return _trajectory_arrays(parsed['stamp_ns'], parsed['offset_ns'], parsed['tf'],
                              parsed['vel'], parsed['acc'], frame_config)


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


def make_trajectory_cdr(t0_ns, time_from_start, p, q, v, w, a, alpha, frame_config):
    """
    Serialize the trajectory :func:`make_trajectory_msg` would build, without its objects.

    Same parameters; returns the CDR bytes a publisher of ``MultiDOFJointTrajectory``
    sends as they are (``publisher.publish(data)``). A 20000-point plan takes milliseconds
    instead of seconds (:mod:`uuv_smc.nodes.trajectory_cdr`).

    Raises
    ------
    ValueError
        If the stamp or an offset does not fit the message's 32-bit seconds field.

    """
    from uuv_smc.nodes import trajectory_cdr

    c = frame_config.convention
    p_out, q_out = frames.pose_from_ned_frd(p, q, c)
    n = len(p_out)
    tf = np.empty((n, 7))
    tf[:, :3] = p_out
    tf[:, 3:6] = q_out[:, 1:]
    tf[:, 6] = q_out[:, 0]
    vel = np.hstack((frames.world_vector_from_ned(v, c), frames.world_vector_from_ned(w, c)))
    acc = np.hstack((frames.world_vector_from_ned(a, c),
                     frames.world_vector_from_ned(alpha, c)))
    offset = np.asarray(time_from_start, dtype=float) * 1e9
    if offset.size and not np.all(np.abs(offset) < 2.0 ** 63):
        raise ValueError('time_from_start does not fit a 32-bit seconds field')
    return trajectory_cdr.serialize_trajectory(
        int(t0_ns), frame_config.world_frame, [frame_config.body_frame],
        np.round(offset).astype(np.int64), tf, vel, acc)


def pose_to_ned(pose, frame_config):
    """Read a ``geometry_msgs/Pose`` into ``(p, q)`` in NED/FRD; rejects bad values."""
    pos = pose.position
    ori = pose.orientation
    p = _finite('position', np.array([pos.x, pos.y, pos.z], dtype=float))
    check_magnitude('position', p, MAX_POSITION_M)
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
