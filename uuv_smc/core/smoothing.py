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
Smoothed derivatives of sampled signals, and velocities from a sequence of poses.

Used where a recording holds poses but no velocities (``geometry_msgs/PoseStamped``
state estimates, timed ``nav_msgs/Path`` references): a local quadratic least-squares
fit over a window of samples around each one (Savitzky-Golay, for possibly irregular
stamps) gives the smoothed value and its first derivative. The body twist then follows
from the kinematics of Fossen (2021), eq. 2.40 (``p_dot = R(q) v``) and eq. 2.86
(``q_dot = 1/2 q * [0; omega]``, body angular velocity).
"""

import numpy as np

from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.geometry.rotations_batch import quat_conjugate_many
from uuv_smc.core.geometry.rotations_batch import quat_multiply_many
from uuv_smc.core.geometry.rotations_batch import quat_rotate_many

__all__ = ['DEFAULT_WINDOW', 'smoothed_derivative', 'continuous_quaternions',
           'pose_velocities']

#: Default fit window (s) of :func:`pose_velocities`.
DEFAULT_WINDOW = 0.5


def smoothed_derivative(t, y, window=DEFAULT_WINDOW, order=2):
    """
    Smooth ``y(t)`` and differentiate it by local polynomial least squares.

    Around each sample ``i`` a polynomial of degree ``order`` in ``t - t[i]`` is fitted
    to the ``2 k + 1`` nearest samples, with ``k`` the number of median sample intervals
    in half the window (at least ``order`` samples each side, the window shifted inwards
    at the ends). Its value and slope at ``t[i]`` are returned.

    Parameters
    ----------
    t : array_like, shape (N,)
        Strictly increasing times (s), N >= 2.
    y : array_like, shape (N,) or (N, d)
        Samples.
    window : float
        Fit window (s); 0 for the smallest window of ``order + 1`` samples (exact
        interpolation of neighbouring samples).
    order : int
        Polynomial degree, reduced to ``N - 1`` for short signals.

    Returns
    -------
    tuple of ndarray
        ``(y_smooth, y_dot)``, shaped like ``y``.

    Raises
    ------
    UuvSmcError
        Fewer than 2 samples, times not strictly increasing or not finite, a negative
        window.

    """
    t = np.asarray(t, dtype=float).reshape(-1)
    y = np.asarray(y, dtype=float)
    flat = y.ndim == 1
    y2 = y.reshape(t.size, -1)
    n = t.size
    if n < 2:
        raise UuvSmcError(f'a derivative needs at least 2 samples, got {n}')
    if not np.all(np.isfinite(t)) or not np.all(np.diff(t) > 0.0):
        raise UuvSmcError('times must be finite and strictly increasing')
    if not window >= 0.0:
        raise UuvSmcError(f'window must be >= 0 s, got {window}')
    order = int(min(order, n - 1))
    dt = float(np.median(np.diff(t)))
    k = max(int(round(0.5 * window / dt)), (order + 1) // 2, 1)
    m = min(2 * k + 1, n)
    first = np.clip(np.arange(n) - m // 2, 0, n - m)
    idx = first[:, None] + np.arange(m)[None, :]
    tau = t[idx] - t[:, None]                                  # (n, m)
    scale = np.max(np.abs(tau), axis=1, keepdims=True)
    s = tau / scale
    vander = s[:, :, None] ** np.arange(order + 1)[None, None, :]    # (n, m, order+1)
    normal = np.einsum('nmi,nmj->nij', vander, vander)
    rhs = np.einsum('nmi,nmd->nid', vander, y2[idx])
    coef = np.linalg.solve(normal, rhs)                         # (n, order+1, d)
    value = coef[:, 0, :]
    slope = coef[:, 1, :] / scale
    if flat:
        return value[:, 0], slope[:, 0]
    return value.reshape(y.shape), slope.reshape(y.shape)


def continuous_quaternions(q):
    """
    Flip signs so consecutive quaternions lie in the same hemisphere (``q`` ~ ``-q``).

    Parameters
    ----------
    q : array_like, shape (N, 4)
        Quaternions ``[w, x, y, z]``.

    Returns
    -------
    ndarray, shape (N, 4)
        The same rotations, ``dot(q[i - 1], q[i]) >= 0``.

    """
    q = np.array(q, dtype=float)
    if q.shape[0] > 1:
        flips = np.einsum('ij,ij->i', q[:-1], q[1:]) < 0.0
        sign = np.concatenate([[1.0], np.where(np.cumsum(flips) % 2 == 1, -1.0, 1.0)])
        q *= sign[:, None]
    return q


def pose_velocities(t, p, q, window=DEFAULT_WINDOW, body=True):
    """
    Velocities of a sampled pose: the smoothed derivative of position and attitude.

    Parameters
    ----------
    t : array_like, shape (N,)
        Strictly increasing times (s).
    p : array_like, shape (N, 3)
        Positions in a world frame (m).
    q : array_like, shape (N, 4)
        Attitudes ``[w, x, y, z]`` (body to that world frame); sign flips are removed.
    window : float
        Fit window of :func:`smoothed_derivative` (s).
    body : bool
        True: the body twist ``[R^T p_dot; omega_body]`` with
        ``omega_body = 2 vec(q^* q_dot)``; False: world-frame ``[p_dot; omega_world]`` with
        ``omega_world = 2 vec(q_dot q^*)``.

    Returns
    -------
    ndarray, shape (N, 6)
        Linear (m/s) and angular (rad/s) velocity.

    Raises
    ------
    UuvSmcError
        As :func:`smoothed_derivative`; or a zero quaternion.

    """
    q = continuous_quaternions(q)
    norm = np.linalg.norm(q, axis=1)
    if not np.all(norm > 0.0):
        raise UuvSmcError('quaternions must be non-zero')
    _, p_dot = smoothed_derivative(t, np.asarray(p, dtype=float), window)
    q_s, q_dot = smoothed_derivative(t, q / norm[:, None], window)
    q_s = q_s / np.linalg.norm(q_s, axis=1, keepdims=True)
    # Remove the radial part of q_dot (the fit does not keep |q| = 1 exactly).
    q_dot = q_dot - np.einsum('ij,ij->i', q_dot, q_s)[:, None] * q_s
    if body:
        lin = quat_rotate_many(quat_conjugate_many(q_s), p_dot)
        ang = 2.0 * quat_multiply_many(quat_conjugate_many(q_s), q_dot)[:, 1:]
    else:
        lin = p_dot
        ang = 2.0 * quat_multiply_many(q_dot, quat_conjugate_many(q_s))[:, 1:]
    return np.concatenate([lin, ang], axis=1)
