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
Quaternion algebra and rotation matrices (Fossen 2021, ch. 2).

Quaternions are scalar first, ``q = [w, x, y, z]`` (Fossen's ``[eta, eps1, eps2, eps3]``),
and rotate body vectors into the world frame: ``v_world = R(q) @ v_body``. Products
follow the Hamilton convention, so ``R(q1 * q2) = R(q1) @ R(q2)``.

The scalar functions are written for single vectors: a few scalar operations instead of
``np.cross`` or ``np.linalg`` calls, because they sit in per-message and per-step paths.
Their batched forms over leading axes are in :mod:`uuv_smc.core.geometry.rotations_batch`;
a scalar function and its batched form share one formula. Euler angles (ZYX
roll-pitch-yaw, Fossen eq. 2.18) are for reporting only.

These two modules are the only ones that implement quaternion algebra; the rest of the
package calls them (the hot paths stay scipy-free: ``scipy.spatial.transform.Rotation``
is about 30x slower per call here).
"""

import math

import numpy as np

from uuv_smc.core.errors import FrameError

__all__ = [
    'skew', 'quat_multiply', 'quat_conjugate', 'quat_normalize', 'quat_to_rotmat',
    'rotmat_to_quat', 'quat_from_euler', 'quat_to_euler', 'quat_from_axis_angle',
    'quat_angle', 'quat_slerp', 'quat_rate_matrix', 'quat_rotate', 'quat_identity',
    'quat_yaw', 'wrap_angle', 'error_quaternion', 'attitude_error', 'cross3',
]


def quat_identity():
    """Return the identity quaternion ``[1, 0, 0, 0]``."""
    return np.array([1.0, 0.0, 0.0, 0.0])


def skew(v):
    """
    Return the skew-symmetric cross-product matrix ``S(v)`` (Fossen eq. 2.10).

    Parameters
    ----------
    v : array_like, shape (3,)
        The vector ``a`` in ``S(a) @ b = a x b``.

    Returns
    -------
    ndarray, shape (3, 3)
        ``[[0, -v3, v2], [v3, 0, -v1], [-v2, v1, 0]]``.

    """
    x, y, z = float(v[0]), float(v[1]), float(v[2])
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def cross3(a, b):
    """Return ``a x b`` of two 3-sequences as a tuple (faster than np.cross on 3-vectors)."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def quat_multiply(q1, q2):
    """
    Return the Hamilton product ``q1 * q2`` (Fossen eq. 2.61 form).

    Parameters
    ----------
    q1, q2 : array_like, shape (4,)
        Quaternions ``[w, x, y, z]``.

    Returns
    -------
    ndarray, shape (4,)
        The product; it rotates by ``q2`` first, then by ``q1``.

    """
    a0, a1, a2, a3 = float(q1[0]), float(q1[1]), float(q1[2]), float(q1[3])
    b0, b1, b2, b3 = float(q2[0]), float(q2[1]), float(q2[2]), float(q2[3])
    return np.array(_hamilton(a0, a1, a2, a3, b0, b1, b2, b3))


def _hamilton(a0, a1, a2, a3, b0, b1, b2, b3):
    """Return the components of ``a * b`` (floats or arrays alike; Fossen eq. 2.61)."""
    return (a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
            a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
            a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
            a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0)


def quat_conjugate(q):
    """Return the conjugate ``[w, -x, -y, -z]`` (the inverse of a unit quaternion)."""
    return np.array([float(q[0]), -float(q[1]), -float(q[2]), -float(q[3])])


def quat_normalize(q):
    """
    Return ``q / |q|``.

    Parameters
    ----------
    q : array_like, shape (4,)
        A non-zero, finite quaternion.

    Returns
    -------
    ndarray, shape (4,)
        The unit quaternion.

    Raises
    ------
    FrameError
        If ``q`` does not have 4 elements, is not finite or has (near) zero norm.

    """
    arr = np.asarray(q, dtype=float)
    if arr.shape != (4,):
        raise FrameError(f'quaternion must have shape (4,), got {arr.shape}')
    w, x, y, z = float(arr[0]), float(arr[1]), float(arr[2]), float(arr[3])
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if not math.isfinite(n):
        raise FrameError(f'quaternion is not finite: {arr.tolist()}')
    if n < 1e-12:
        raise FrameError(f'quaternion has zero norm: {arr.tolist()}')
    return np.array([w / n, x / n, y / n, z / n])


def quat_to_rotmat(q):
    """
    Return the rotation matrix ``R(q)`` from body to world (Fossen eq. 2.72).

    Parameters
    ----------
    q : array_like, shape (4,)
        Unit quaternion ``[w, x, y, z]``; it is not renormalised.

    Returns
    -------
    ndarray, shape (3, 3)
        ``R`` with ``v_world = R @ v_body``.

    """
    w, x, y, z = float(q[0]), float(q[1]), float(q[2]), float(q[3])
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    return np.array([
        [1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), 2.0 * (xz + wy)],
        [2.0 * (xy + wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wx)],
        [2.0 * (xz - wy), 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy)],
    ])


def quat_rotate(q, v):
    """
    Return ``R(q) @ v`` without forming the matrix.

    Parameters
    ----------
    q : array_like, shape (4,)
        Unit quaternion ``[w, x, y, z]``.
    v : array_like, shape (3,)
        A body-frame vector.

    Returns
    -------
    ndarray, shape (3,)
        The vector in the world frame.

    """
    w, x, y, z = float(q[0]), float(q[1]), float(q[2]), float(q[3])
    a, b, c = float(v[0]), float(v[1]), float(v[2])
    # v' = v + 2 w (e x v) + 2 e x (e x v), e = (x, y, z)
    tx = 2.0 * (y * c - z * b)
    ty = 2.0 * (z * a - x * c)
    tz = 2.0 * (x * b - y * a)
    return np.array([
        a + w * tx + (y * tz - z * ty),
        b + w * ty + (z * tx - x * tz),
        c + w * tz + (x * ty - y * tx),
    ])


def rotmat_to_quat(R):
    """
    Return the unit quaternion of a rotation matrix (Shepperd's method, Fossen §2.2.3).

    Parameters
    ----------
    R : array_like, shape (3, 3)
        A proper rotation matrix (body to world).

    Returns
    -------
    ndarray, shape (4,)
        ``[w, x, y, z]`` with ``w >= 0``.

    Raises
    ------
    FrameError
        If ``R`` is not a finite 3x3 matrix.

    """
    m = np.asarray(R, dtype=float)
    if m.shape != (3, 3) or not np.all(np.isfinite(m)):
        raise FrameError(f'rotation matrix must be a finite (3, 3) array, got {m.shape}')
    m00, m01, m02 = m[0, 0], m[0, 1], m[0, 2]
    m10, m11, m12 = m[1, 0], m[1, 1], m[1, 2]
    m20, m21, m22 = m[2, 0], m[2, 1], m[2, 2]
    tr = m00 + m11 + m22
    if tr >= m00 and tr >= m11 and tr >= m22:
        s = 2.0 * math.sqrt(max(1.0 + tr, 0.0))
        q = (0.25 * s, (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s)
    elif m00 >= m11 and m00 >= m22:
        s = 2.0 * math.sqrt(max(1.0 + m00 - m11 - m22, 0.0))
        q = ((m21 - m12) / s, 0.25 * s, (m01 + m10) / s, (m02 + m20) / s)
    elif m11 >= m22:
        s = 2.0 * math.sqrt(max(1.0 + m11 - m00 - m22, 0.0))
        q = ((m02 - m20) / s, (m01 + m10) / s, 0.25 * s, (m12 + m21) / s)
    else:
        s = 2.0 * math.sqrt(max(1.0 + m22 - m00 - m11, 0.0))
        q = ((m10 - m01) / s, (m02 + m20) / s, (m12 + m21) / s, 0.25 * s)
    out = quat_normalize(q)
    if out[0] < 0.0:
        out = -out
    return out


def quat_from_euler(roll, pitch, yaw):
    """
    Return the quaternion of ZYX Euler angles, ``R = Rz(yaw) Ry(pitch) Rx(roll)``.

    Parameters
    ----------
    roll, pitch, yaw : float
        Angles phi, theta, psi (rad), Fossen eq. 2.18.

    Returns
    -------
    ndarray, shape (4,)
        ``[w, x, y, z]``.

    """
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return np.array([
        cy * cp * cr + sy * sp * sr,
        cy * cp * sr - sy * sp * cr,
        cy * sp * cr + sy * cp * sr,
        sy * cp * cr - cy * sp * sr,
    ])


def quat_to_euler(q):
    """
    Return ZYX Euler angles ``(roll, pitch, yaw)`` of a quaternion (reporting only).

    Parameters
    ----------
    q : array_like, shape (4,)
        Unit quaternion ``[w, x, y, z]``.

    Returns
    -------
    tuple of float
        ``(roll, pitch, yaw)`` in rad; pitch in ``[-pi/2, pi/2]`` (singular at the ends,
        which is why the control code never uses these).

    """
    w, x, y, z = float(q[0]), float(q[1]), float(q[2]), float(q[3])
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    sp = 2.0 * (w * y - z * x)
    pitch = math.asin(max(-1.0, min(1.0, sp)))
    return roll, pitch, quat_yaw(q)


def quat_from_axis_angle(axis, angle):
    """
    Return the quaternion of a rotation by ``angle`` about ``axis`` (Fossen eq. 2.64).

    Parameters
    ----------
    axis : array_like, shape (3,)
        Rotation axis; normalised here. Ignored when ``angle`` is zero.
    angle : float
        Rotation angle (rad).

    Returns
    -------
    ndarray, shape (4,)
        ``[cos(angle/2), sin(angle/2) * axis]``.

    Raises
    ------
    FrameError
        If the axis is zero or not finite while the angle is non-zero.

    """
    angle = float(angle)
    if angle == 0.0:
        return quat_identity()
    ax, ay, az = float(axis[0]), float(axis[1]), float(axis[2])
    n = math.sqrt(ax * ax + ay * ay + az * az)
    if not math.isfinite(n) or n < 1e-12 or not math.isfinite(angle):
        raise FrameError(f'axis must be a finite non-zero 3-vector, got {[ax, ay, az]}')
    s = math.sin(0.5 * angle) / n
    return np.array([math.cos(0.5 * angle), ax * s, ay * s, az * s])


def error_quaternion(a0, a1, a2, a3, b0, b1, b2, b3):
    """
    Return the components of ``conj(a) * b`` (the attitude error quaternion).

    The one formula of the attitude error (docs/theory.md eq. 2.2): the controller, the
    metrics and :func:`quat_angle` all call it. It works on floats (the controller's
    per-message path) and on arrays alike (the batched forms).

    Parameters
    ----------
    a0, a1, a2, a3 : float or ndarray
        Components ``[w, x, y, z]`` of the actual attitude ``a``.
    b0, b1, b2, b3 : float or ndarray
        Components of the desired attitude ``b``.

    Returns
    -------
    tuple
        ``(w_e, x_e, y_e, z_e)``; for unit inputs ``w_e = cos(angle / 2)``.

    """
    return (a0 * b0 + a1 * b1 + a2 * b2 + a3 * b3,
            a0 * b1 - a1 * b0 - a2 * b3 + a3 * b2,
            a0 * b2 + a1 * b3 - a2 * b0 - a3 * b1,
            a0 * b3 - a1 * b2 + a2 * b1 - a3 * b0)


def attitude_error(q, q_d):
    """
    Return ``(w_e, eps_e, e_theta)`` for the error quaternion ``conj(q) * q_d``.

    Parameters
    ----------
    q, q_d : array_like, shape (4,)
        Actual and desired attitude ``[w, x, y, z]`` (normalised here).

    Returns
    -------
    w_e : float
        Scalar part of ``q_e`` (its sign is the hemisphere, never used alone).
    eps_e : ndarray, shape (3,)
        Vector part of ``q_e`` (current body frame).
    e_theta : ndarray, shape (3,)
        ``2 sgn(w_e) eps_e`` (docs/theory.md eq. 2.2), with ``sgn(0) = +1``.

    """
    a0, a1, a2, a3 = q
    b0, b1, b2, b3 = q_d
    na = (a0 * a0 + a1 * a1 + a2 * a2 + a3 * a3) ** 0.5
    nb = (b0 * b0 + b1 * b1 + b2 * b2 + b3 * b3) ** 0.5
    w, x, y, z = error_quaternion(a0, a1, a2, a3, b0, b1, b2, b3)
    w, x, y, z = w / (na * nb), x / (na * nb), y / (na * nb), z / (na * nb)
    sgn = 1.0 if w >= 0.0 else -1.0
    eps = np.array((x, y, z))
    return w, eps, (2.0 * sgn) * eps


def quat_angle(q1, q2):
    """
    Return the angle of the rotation taking ``q1`` to ``q2``.

    Parameters
    ----------
    q1, q2 : array_like, shape (4,)
        Unit quaternions.

    Returns
    -------
    float
        ``2 atan2(|eps_e|, |w_e|)`` of :func:`error_quaternion`, in ``[0, pi]`` (rad);
        ``q`` and ``-q`` are the same attitude.

    """
    d = error_quaternion(float(q1[0]), float(q1[1]), float(q1[2]), float(q1[3]),
                         float(q2[0]), float(q2[1]), float(q2[2]), float(q2[3]))
    vn = math.sqrt(d[1] * d[1] + d[2] * d[2] + d[3] * d[3])
    return 2.0 * math.atan2(vn, abs(d[0]))


def quat_slerp(q0, q1, s, theta=None, sin_theta=None):
    """
    Interpolate spherically from ``q0`` (``s = 0``) to ``q1`` (``s = 1``), shortest path.

    Parameters
    ----------
    q0, q1 : array_like, shape (4,)
        Unit quaternions.
    s : float
        Interpolation parameter, normally in ``[0, 1]``.
    theta, sin_theta : float, optional
        The angle ``acos(q0 . q1)`` between the two (half the rotation angle) and its
        sine, when the caller has them (then ``q0 . q1 >= 0`` is the caller's promise:
        :class:`uuv_smc.core.trajectory.sampled.SampledTrajectory` precomputes both per interval).

    Returns
    -------
    ndarray, shape (4,)
        ``(sin((1 - s) theta) q0 + sin(s theta) q1) / sin(theta)``, normalised; the
        linear blend below ``theta = 1e-6``.

    """
    a = np.asarray(q0, dtype=float)
    b = np.asarray(q1, dtype=float)
    if theta is None:
        dot = float(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3])
        if dot < 0.0:
            b = -b
            dot = -dot
        theta = math.acos(min(dot, 1.0))
        sin_theta = math.sin(theta)
    if theta < 1e-6:
        q = a + s * (b - a)
    else:
        q = (math.sin((1.0 - s) * theta) / sin_theta) * a \
            + (math.sin(s * theta) / sin_theta) * b
    return q / math.sqrt(float(q @ q))


def quat_yaw(q):
    """
    Return the ZYX yaw ``psi`` of a quaternion (Fossen eq. 2.18), in ``(-pi, pi]``.

    Parameters
    ----------
    q : array_like, shape (4,)
        Unit quaternion ``[w, x, y, z]``.

    Returns
    -------
    float
        ``atan2(2 (w z + x y), 1 - 2 (y^2 + z^2))`` (rad), the yaw of
        :func:`quat_to_euler`.

    """
    w, x, y, z = float(q[0]), float(q[1]), float(q[2]), float(q[3])
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def wrap_angle(angle):
    """
    Return ``angle`` wrapped into ``[-pi, pi)``.

    Parameters
    ----------
    angle : float or array_like
        Angle(s) (rad).

    Returns
    -------
    ndarray
        ``(angle + pi) mod 2 pi - pi``, elementwise (a 0-d array for a scalar).

    """
    return (np.asarray(angle) + math.pi) % (2.0 * math.pi) - math.pi


def quat_rate_matrix(q):
    """
    Return ``T(q)`` with ``q_dot = T(q) @ omega`` (Fossen 2021, eq. 2.57).

    Parameters
    ----------
    q : array_like, shape (4,)
        Unit quaternion ``[eta, eps1, eps2, eps3]``.

    Returns
    -------
    ndarray, shape (4, 3)
        ``0.5 * [[-eps^T], [eta I + S(eps)]]``; ``omega`` is the body angular velocity.

    """
    w, x, y, z = 0.5 * float(q[0]), 0.5 * float(q[1]), 0.5 * float(q[2]), 0.5 * float(q[3])
    return np.array([
        [-x, -y, -z],
        [w, -z, y],
        [z, w, -x],
        [-y, x, w],
    ])
