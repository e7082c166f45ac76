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
The ``state_estimator`` node's message readers and its odometry covariance, at the boundary.

Readers turn the sensor messages of the contract into the core measurement types
(:mod:`uuv_smc.core.model.measurements`, NED/FRD) and raise
:class:`uuv_smc.nodes.conversions.MessageRejected` (``wrong_frame``, ``non_finite``,
``zero_quaternion``, ``out_of_range``) for what the filter must never see:

* ``imu`` (``sensor_msgs/Imu``, frame ``imu_frame``, default the body frame): orientation
  (body to world), angular velocity and linear acceleration (specific force) in the body
  frame. sensor_msgs semantics: a covariance whose first element is -1 means the field
  is not provided (its variances become unknown: not fused); all zeros means "unknown
  covariance" (the ``fallback.*`` variance is used). The orientation covariance is read
  as that of the body-frame error rotation vector.
* ``dvl`` (``geometry_msgs/TwistWithCovarianceStamped``, frame ``dvl_frame``, default the
  body frame): the linear part, velocity over ground; its 3x3 covariance block.
* ``water_track`` (the same type and frame): the DVL's velocity through the water.
* ``depth`` (``geometry_msgs/PoseWithCovarianceStamped``, world frame): ``z`` and its
  variance ``covariance[14]``; the rest of the message is not read.
* ``position_fix`` (same type, world frame): the position and its 3x3 covariance block,
  stamped with the time it describes.

Covariances are rotated with the frame change (``C' = S C S^T``). The writer
:func:`odometry_covariances` gives the ``nav_msgs/Odometry`` covariances (36 values each)
of a :class:`uuv_smc.core.estimation.NavState`: the pose's in the world frame (rotation
error about the world axes), the twist's in the body frame.
"""

import numpy as np

from uuv_smc.core.geometry import frames
from uuv_smc.core.geometry.rotations import quat_to_rotmat
from uuv_smc.core.model.measurements import DepthMeasurement
from uuv_smc.core.model.measurements import DvlMeasurement
from uuv_smc.core.model.measurements import ImuMeasurement
from uuv_smc.core.model.measurements import PositionFix
from uuv_smc.core.model.measurements import WaterTrackMeasurement
from uuv_smc.nodes import conversions
from uuv_smc.nodes.conversions import MessageRejected

__all__ = ['imu_to_measurement', 'dvl_to_measurement', 'water_track_to_measurement',
           'depth_to_measurement', 'fix_to_measurement', 'odometry_covariances',
           'UNKNOWN_VARIANCE']

#: The variance written for a component a message does not provide (the filter's
#: ``unknown_variance`` default is 1e6: such components are not fused).
UNKNOWN_VARIANCE = 1e12


def _matrix(func, convention):
    """Return the 3x3 matrix of a linear frame conversion ``func(v, convention)``."""
    return np.column_stack([func(e, convention) for e in np.eye(3)])


def _finite(what, arr):
    if not np.all(np.isfinite(arr)):
        raise MessageRejected('non_finite', f'{what} has a NaN or Inf')
    return arr


def _cov3(what, values, offset, stride, fallback, T):
    """Return a 3x3 block of a row-major covariance, rotated; fallback if all zero."""
    full = np.asarray(values, dtype=float).reshape(-1)
    if full.size < offset + 2 * stride + 3:
        raise MessageRejected('malformed', f'{what}: {full.size} values')
    rows = [full[offset + i * stride:offset + i * stride + 3] for i in range(3)]
    c = np.array(rows)
    if not np.all(np.isfinite(c)):
        raise MessageRejected('non_finite', f'{what} has a NaN or Inf')
    if not np.any(c):
        return np.eye(3) * fallback
    return T @ c @ T.T


def imu_to_measurement(msg, frame_config, imu_frame, fallback):
    """
    Read a ``sensor_msgs/Imu`` into an :class:`ImuMeasurement` (t in seconds).

    Parameters
    ----------
    msg : sensor_msgs.msg.Imu
        The message.
    frame_config : uuv_smc.nodes.common.FrameConfig
        Convention (the body axes of the message).
    imu_frame : str
        Expected ``header.frame_id``.
    fallback : dict
        ``orientation`` and ``angular_velocity`` variances used when a covariance is all
        zeros.

    Returns
    -------
    t_ns : int
        The stamp.
    ImuMeasurement
        The sample in FRD / NED.

    """
    conversions._check_frame('header.frame_id', msg.header.frame_id, imu_frame)
    conv = frame_config.convention
    B = _matrix(frames.body_vector_to_frd, conv)
    t_ns = conversions.stamp_to_ns(msg.header.stamp)
    if float(msg.orientation_covariance[0]) == -1.0:
        q = np.array([1.0, 0.0, 0.0, 0.0])
        cov_q = np.eye(3) * UNKNOWN_VARIANCE
    else:
        o = msg.orientation
        q = frames.quat_to_ned_frd(conversions._unit_quaternion(o.x, o.y, o.z, o.w), conv)
        cov_q = _cov3('orientation_covariance', msg.orientation_covariance, 0, 3,
                      fallback['orientation'], B)
    w = msg.angular_velocity
    omega = _finite('angular_velocity', np.array([w.x, w.y, w.z], dtype=float))
    conversions.check_magnitude('angular_velocity', omega, conversions.MAX_RATE)
    if float(msg.angular_velocity_covariance[0]) == -1.0:
        omega = np.zeros(3)
        cov_w = np.eye(3) * UNKNOWN_VARIANCE
    else:
        cov_w = _cov3('angular_velocity_covariance', msg.angular_velocity_covariance, 0, 3,
                      fallback['angular_velocity'], B)
    a = msg.linear_acceleration
    f = np.array([a.x, a.y, a.z], dtype=float)
    f = B @ f if np.all(np.isfinite(f)) else np.zeros(3)   # not fused: never refuses
    return t_ns, ImuMeasurement(t_ns * 1e-9, q, B @ omega, f, cov_q=cov_q, cov_omega=cov_w,
                                cov_f=np.eye(3) * UNKNOWN_VARIANCE)


def dvl_to_measurement(msg, frame_config, dvl_frame, fallback, kind=DvlMeasurement):
    """
    Read a ``TwistWithCovarianceStamped`` (DVL) into ``(t_ns, DvlMeasurement)``.

    ``kind`` is the measurement type built (:func:`water_track_to_measurement`).
    """
    conversions._check_frame('header.frame_id', msg.header.frame_id, dvl_frame)
    conv = frame_config.convention
    B = _matrix(frames.body_vector_to_frd, conv)
    lin = msg.twist.twist.linear
    v = _finite('velocity', np.array([lin.x, lin.y, lin.z], dtype=float))
    conversions.check_magnitude('velocity', v, conversions.MAX_RATE)
    cov = _cov3('covariance', msg.twist.covariance, 0, 6, fallback, B)
    t_ns = conversions.stamp_to_ns(msg.header.stamp)
    return t_ns, kind(t_ns * 1e-9, B @ v, cov)


def water_track_to_measurement(msg, frame_config, dvl_frame, fallback):
    """Read a water-track ``TwistWithCovarianceStamped`` into ``(t_ns, WaterTrackMeasurement)``."""
    return dvl_to_measurement(msg, frame_config, dvl_frame, fallback, WaterTrackMeasurement)


def _pose_position(msg, frame_config):
    conversions._check_frame('header.frame_id', msg.header.frame_id,
                             frame_config.world_frame)
    pos = msg.pose.pose.position
    p = _finite('position', np.array([pos.x, pos.y, pos.z], dtype=float))
    conversions.check_magnitude('position', p, conversions.MAX_POSITION_M)
    return frames.world_position_to_ned(p, frame_config.convention)


def depth_to_measurement(msg, frame_config, fallback):
    """Read a depth ``PoseWithCovarianceStamped`` into ``(t_ns, DepthMeasurement)``."""
    conversions._check_frame('header.frame_id', msg.header.frame_id,
                             frame_config.world_frame)
    z = float(msg.pose.pose.position.z)
    if not np.isfinite(z):
        raise MessageRejected('non_finite', 'z has a NaN or Inf')
    conversions.check_magnitude('z', np.array([z]), conversions.MAX_POSITION_M)
    z_ned = float(frames.world_position_to_ned([0.0, 0.0, z], frame_config.convention)[2])
    var = float(msg.pose.covariance[14])
    if not np.isfinite(var):
        raise MessageRejected('non_finite', 'covariance[14] has a NaN or Inf')
    t_ns = conversions.stamp_to_ns(msg.header.stamp)
    return t_ns, DepthMeasurement(t_ns * 1e-9, z_ned, fallback if var == 0.0 else var)


def fix_to_measurement(msg, frame_config, fallback):
    """Read a ``position_fix`` ``PoseWithCovarianceStamped`` into ``(t_ns, PositionFix)``."""
    p = _pose_position(msg, frame_config)
    S = _matrix(frames.world_vector_to_ned, frame_config.convention)
    cov = _cov3('covariance', msg.pose.covariance, 0, 6, fallback, S)
    t_ns = conversions.stamp_to_ns(msg.header.stamp)
    return t_ns, PositionFix(t_ns * 1e-9, p, cov)


def odometry_covariances(nav, convention):
    """
    Return the pose and twist covariances (36 floats each) of a NavState in ``convention``.

    Pose ``[x, y, z, rot_x, rot_y, rot_z]``: position and attitude error in the world frame
    (the body-frame error rotated by ``R(q)``). Twist ``[v, omega]`` in the body frame.
    """
    S = _matrix(frames.world_vector_from_ned, convention)
    B = _matrix(frames.body_vector_from_frd, convention)
    R = quat_to_rotmat(nav.q)
    P = nav.cov
    J = np.zeros((6, 12))
    J[:3, :3] = S
    J[3:, 3:6] = S @ R
    pose = J @ P @ J.T
    J = np.zeros((6, 12))
    J[:3, 6:9] = B
    J[3:, 9:12] = B
    twist = J @ P @ J.T
    pose = 0.5 * (pose + pose.T)
    twist = 0.5 * (twist + twist.T)
    return pose.reshape(-1).tolist(), twist.reshape(-1).tolist()
