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
Batched quaternion algebra over leading axes (``(..., 4)`` quaternions, ``(..., 3)`` vectors).

The ``*_many`` forms of :mod:`uuv_smc.core.geometry.rotations`, for the planner and the
offline metrics; each shares its formula with the scalar function it batches (the
Hamilton product and the error quaternion are imported from there).
"""

import numpy as np

from uuv_smc.core.geometry.rotations import _hamilton
from uuv_smc.core.geometry.rotations import error_quaternion

__all__ = [
    'quat_multiply_many', 'quat_conjugate_many', 'quat_from_yaw_many', 'quat_exp_many',
    'quat_log_many', 'quat_rotate_many', 'rotate_z_many', 'quat_slerp_many',
    'attitude_error_many', 'attitude_angle_many',
]


def quat_multiply_many(a, b):
    """
    Return the Hamilton products ``a * b`` over leading axes (batched :func:`quat_multiply`).

    Parameters
    ----------
    a, b : ndarray, shape (..., 4)
        Quaternions ``[w, x, y, z]`` (broadcast against each other).

    Returns
    -------
    ndarray, shape (..., 4)
        The products.

    """
    return np.stack(_hamilton(a[..., 0], a[..., 1], a[..., 2], a[..., 3],
                              b[..., 0], b[..., 1], b[..., 2], b[..., 3]), axis=-1)


def quat_conjugate_many(q):
    """
    Return the conjugates ``[w, -x, -y, -z]`` over leading axes.

    Parameters
    ----------
    q : ndarray, shape (..., 4)
        Quaternions.

    Returns
    -------
    ndarray, shape (..., 4)
        The conjugates (inverses of unit quaternions).

    """
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_from_yaw_many(psi):
    """
    Return the quaternions ``Qz(psi)`` of rotations about the z axis.

    Parameters
    ----------
    psi : float or array_like, shape (...)
        Yaw angles (rad).

    Returns
    -------
    ndarray, shape (..., 4)
        ``[cos(psi / 2), 0, 0, sin(psi / 2)]``.

    """
    psi = np.asarray(psi, dtype=float)
    z = np.zeros_like(psi)
    return np.stack([np.cos(0.5 * psi), z, z, np.sin(0.5 * psi)], axis=-1)


def quat_exp_many(r):
    """
    Return the quaternions of rotation vectors (the exponential map, Fossen eq. 2.64).

    Parameters
    ----------
    r : ndarray, shape (..., 3)
        Rotation vectors ``angle * axis`` (rad).

    Returns
    -------
    ndarray, shape (..., 4)
        ``[cos(|r| / 2), sin(|r| / 2) r / |r|]`` (the identity for ``|r| <= 1e-12``).

    """
    angle = np.linalg.norm(r, axis=-1)
    half = 0.5 * angle
    with np.errstate(invalid='ignore', divide='ignore'):
        k = np.where(angle > 1e-12, np.sin(half) / np.where(angle > 1e-12, angle, 1.0), 0.5)
    return np.concatenate([np.cos(half)[..., None], k[..., None] * r], axis=-1)


def quat_log_many(q):
    """
    Return the rotation vectors of unit quaternions (inverse of :func:`quat_exp_many`).

    Parameters
    ----------
    q : ndarray, shape (..., 4)
        Unit quaternions; ``q`` and ``-q`` give the same result.

    Returns
    -------
    ndarray, shape (..., 3)
        ``angle * axis`` of the shortest rotation, ``angle`` in ``[0, pi]``.

    """
    q = np.where(q[..., :1] < 0.0, -q, q)
    vn = np.linalg.norm(q[..., 1:], axis=-1)
    angle = 2.0 * np.arctan2(vn, q[..., 0])
    k = np.where(vn > 1e-12, angle / np.where(vn > 1e-12, vn, 1.0), 2.0)
    return k[..., None] * q[..., 1:]


def quat_rotate_many(q, v):
    """
    Return ``R(q) v`` over leading axes (batched :func:`quat_rotate`).

    Parameters
    ----------
    q : ndarray, shape (..., 4)
        Unit quaternions.
    v : ndarray, shape (..., 3)
        Body-frame vectors.

    Returns
    -------
    ndarray, shape (..., 3)
        ``v + 2 w (e x v) + 2 e x (e x v)`` with ``e`` the vector part.

    """
    w = q[..., :1]
    u = q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def rotate_z_many(psi, v):
    """
    Return ``Rz(psi) v``, the vectors turned by the yaw angles ``psi``.

    Parameters
    ----------
    psi : float or ndarray, shape (...)
        Yaw angles (rad).
    v : ndarray, shape (..., 3)
        Vectors.

    Returns
    -------
    ndarray, shape (..., 3)
        ``[c x - s y, s x + c y, z]`` with ``c, s = cos(psi), sin(psi)``.

    """
    c = np.cos(psi)
    s = np.sin(psi)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1],
                     v[..., 2]], axis=-1)


def quat_slerp_many(q0, q1, s, theta, sin_theta):
    """
    Return the slerps of many quaternion pairs (batched :func:`quat_slerp`).

    Parameters
    ----------
    q0, q1 : ndarray, shape (N, 4)
        Unit quaternions with ``q0 . q1 >= 0`` (same hemisphere).
    s : ndarray, shape (N, 1)
        Interpolation parameters.
    theta, sin_theta : ndarray, shape (N, 1)
        ``acos(q0 . q1)`` and its sine.

    Returns
    -------
    ndarray, shape (N, 4)
        The normalised interpolants (linear blend where ``theta < 1e-6``).

    """
    small = theta < 1e-6
    safe = np.where(small, 1.0, sin_theta)
    w0 = np.where(small, 1.0 - s, np.sin((1.0 - s) * theta) / safe)
    w1 = np.where(small, s, np.sin(s * theta) / safe)
    q = w0 * q0 + w1 * q1
    return q / np.linalg.norm(q, axis=1)[:, None]


def attitude_error_many(q, q_d):
    """
    Return the error quaternions ``conj(q) * q_d`` of many samples (normalised inputs).

    Parameters
    ----------
    q, q_d : ndarray, shape (N, 4)
        Actual and desired attitudes, unit quaternions.

    Returns
    -------
    w_e : ndarray, shape (N,)
        Scalar parts.
    eps_e : ndarray, shape (N, 3)
        Vector parts (body frame); the attitude error vector is ``2 sgn(w_e) eps_e``.

    """
    w, x, y, z = error_quaternion(q[:, 0], q[:, 1], q[:, 2], q[:, 3],
                                  q_d[:, 0], q_d[:, 1], q_d[:, 2], q_d[:, 3])
    return w, np.stack([x, y, z], axis=-1)


def attitude_angle_many(q, q_d):
    """
    Return the angles of the rotations between actual and desired attitudes.

    Parameters
    ----------
    q, q_d : ndarray, shape (N, 4)
        Unit quaternions.

    Returns
    -------
    ndarray, shape (N,)
        ``2 atan2(|eps_e|, |w_e|)`` of :func:`attitude_error_many`, in ``[0, pi]`` (rad),
        the batched :func:`quat_angle`.

    """
    w, eps = attitude_error_many(q, q_d)
    return 2.0 * np.arctan2(np.linalg.norm(eps, axis=1), np.abs(w))
