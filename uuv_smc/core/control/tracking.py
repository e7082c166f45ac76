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
Body-frame tracking errors for the controllers (docs/theory.md, section 2).

Definitions (desired minus actual, expressed in the *current* body frame FRD,
``R = R(q)`` body to world NED, ``q = [w, x, y, z]``):

- position error ``e_p = R^T (p_d - p)`` (theory eq. 2.1);
- attitude error quaternion ``q_e = conj(q) * q_d = [w_e, eps_e]`` and the
  attitude error vector ``e_theta = 2 sgn(w_e) eps_e`` (eq. 2.2); ``q`` and ``-q``
  give the same ``e_theta`` (double cover); the formula is
  :func:`uuv_smc.core.geometry.rotations.error_quaternion` (single-sample form
  :func:`uuv_smc.core.geometry.rotations.attitude_error`);
- desired body velocity ``nu_d = [R^T v_d; R^T w_d]`` and ``nu_tilde = nu_d - nu``
  (eq. 2.3);
- exact error kinematics (eq. 2.4)
  ``e_p_dot = nu_tilde_lin - omega x e_p`` and
  ``e_theta_dot = sgn(w_e) (w_e I - S(eps_e)) nu_tilde_ang``;
- desired body acceleration including the rotation-rate terms (eq. 2.5)
  ``nu_d_dot = [R^T a_d - omega x R^T v_d; R^T alpha_d - omega x R^T w_d]``.

The functions are on the controller's hot path: they work on plain floats and a
few small arrays, and they do not validate their inputs (the controller's
callers do).
"""

from collections import namedtuple
import math

import numpy as np

from uuv_smc.core.geometry.rotations import cross3
from uuv_smc.core.geometry.rotations import error_quaternion

TrackingErrors = namedtuple('TrackingErrors', ['e', 'e_dot', 'nu_tilde', 'nu_d', 'nu_d_dot'])
TrackingErrors.__doc__ = """\
Tracking errors of one instant (all arrays of shape (6,), body frame).

Attributes
----------
e : ndarray
    Pose error ``[e_p (m); e_theta (rad)]``.
e_dot : ndarray
    Exact time derivative of ``e`` for the measured state (m/s, rad/s).
nu_tilde : ndarray
    Velocity error ``nu_d - nu`` (m/s, rad/s).
nu_d : ndarray
    Desired velocity expressed in the current body frame.
nu_d_dot : ndarray
    Time derivative of ``nu_d`` along the motion (m/s^2, rad/s^2).
"""


def tracking_errors(p, q, nu, desired):
    """
    Compute the body-frame tracking errors of theory section 2.

    Parameters
    ----------
    p : array_like, shape (3,)
        Measured position in the world frame NED (m).
    q : array_like, shape (4,)
        Measured attitude ``[w, x, y, z]`` body to world.
    nu : array_like, shape (6,)
        Measured body velocity ``[u, v, w, p, q, r]``.
    desired : uuv_smc.core.geometry.state.DesiredState
        Desired pose, velocities and accelerations in the world frame.

    Returns
    -------
    TrackingErrors
        ``e``, ``e_dot``, ``nu_tilde``, ``nu_d``, ``nu_d_dot`` (theory eqs. 2.1-2.5).

    """
    # Plain float arithmetic: on 3-vectors it is several times faster than numpy.
    w, x, y, z = np.asarray(q, dtype=float).tolist()
    # a zero quaternion gives NaN errors (the controller then outputs zero), not a crash
    n = (w * w + x * x + y * y + z * z) ** 0.5 or math.nan
    w, x, y, z = w / n, x / n, y / n, z / n
    # columns of R (body axes in the world frame); R^T v = (c0 . v, c1 . v, c2 . v)
    c0 = (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y))
    c1 = (2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x))
    c2 = (2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y))

    def rt(v):
        return (c0[0] * v[0] + c0[1] * v[1] + c0[2] * v[2],
                c1[0] * v[0] + c1[1] * v[1] + c1[2] * v[2],
                c2[0] * v[0] + c2[1] * v[1] + c2[2] * v[2])

    nu_l = np.asarray(nu, dtype=float).tolist()
    om = nu_l[3:]
    pd = np.asarray(desired.p, dtype=float).tolist()
    pp = np.asarray(p, dtype=float).tolist()
    e_p = rt((pd[0] - pp[0], pd[1] - pp[1], pd[2] - pp[2]))
    b0, b1, b2, b3 = np.asarray(desired.q, dtype=float).tolist()
    nb = (b0 * b0 + b1 * b1 + b2 * b2 + b3 * b3) ** 0.5 or math.nan
    b0, b1, b2, b3 = b0 / nb, b1 / nb, b2 / nb, b3 / nb
    # q_e = conj(q) * q_d (rotations.error_quaternion, the one attitude-error formula)
    we, ex, ey, ez = error_quaternion(w, x, y, z, b0, b1, b2, b3)
    eps = (ex, ey, ez)
    sgn = 1.0 if we >= 0.0 else -1.0
    vd = rt(np.asarray(desired.v, dtype=float).tolist())
    wd = rt(np.asarray(desired.w, dtype=float).tolist())
    nu_d = vd + wd
    nt = [a - b for a, b in zip(nu_d, nu_l)]
    nta = nt[3:]
    oxe = cross3(om, e_p)
    exn = cross3(eps, nta)
    oxv = cross3(om, vd)
    oxw = cross3(om, wd)
    ad = rt(np.asarray(desired.a, dtype=float).tolist())
    al = rt(np.asarray(desired.alpha, dtype=float).tolist())
    e = np.array(e_p + (2.0 * sgn * eps[0], 2.0 * sgn * eps[1], 2.0 * sgn * eps[2]))
    e_dot = np.array((nt[0] - oxe[0], nt[1] - oxe[1], nt[2] - oxe[2],
                      sgn * (we * nta[0] - exn[0]), sgn * (we * nta[1] - exn[1]),
                      sgn * (we * nta[2] - exn[2])))
    nu_d_dot = np.array((ad[0] - oxv[0], ad[1] - oxv[1], ad[2] - oxv[2],
                         al[0] - oxw[0], al[1] - oxw[1], al[2] - oxw[2]))
    return TrackingErrors(e, e_dot, np.array(nt), np.array(nu_d), nu_d_dot)
