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
Measurement models and the error-state Kalman update (Sola 2017 §7.2; Fossen 2021 §13.3).

Each sensor gives a residual ``r``, a Jacobian ``H`` (with respect to the error state)
and a covariance ``R``:

* imu attitude: ``q_m = q (x) Exp(n_q)``; ``r = Log(q^* (x) q_m)``, ``H = I`` on dtheta;
* imu rate: ``omega_m = omega + b_g + n_w``; ``r = omega_m - omega - b_g``, ``H = I`` on
  domega and on db_g;
* dvl: ``v_m = v + n_v`` (body, over ground); ``r = v_m - v``, ``H = I`` on dv;
* water_track: ``v_m = v - R^T V_c + n_v`` (body, through the water; needs the current
  in the state); ``r = v_m - v + R^T V_c``, ``H = I`` on dv, ``-[R^T V_c]x`` on dtheta
  (``R = R_hat Exp(dtheta)``, so ``R^T V_c = R_hat^T V_c + [R_hat^T V_c]x dtheta``) and
  ``-R^T`` on dV_c; refused while the attitude is not known to
  :data:`WATER_TRACK_MAX_ATTITUDE_SIGMA` (at ``V_c = 0`` the Jacobian has no attitude
  term, so a first sample fused at a wrong heading would settle a wrong current);
* depth: ``z_m = p_z + n_z``; ``r = z_m - p_z``, ``H = e_z`` on dp;
* position_fix: ``p_m = p + n_p`` at the time it describes; ``r = p_m - p``, ``H = I`` on
  dp.

Components whose variance is at least ``unknown_variance`` are left out (not known).
The update is the Joseph form ``P = (I - K H) P (I - K H)^T + K R K^T``, behind a
chi-square gate on the normalised innovation squared ``r^T S^-1 r``.
"""

import math

import numpy as np

from uuv_smc.core.estimation.errorstate import quat_log
from uuv_smc.core.estimation.errorstate import TH
from uuv_smc.core.estimation.errorstate import V
from uuv_smc.core.estimation.errorstate import W
from uuv_smc.core.geometry.rotations import error_quaternion
from uuv_smc.core.geometry.rotations import quat_to_rotmat
from uuv_smc.core.geometry.rotations import skew
from uuv_smc.core.model.measurements import MEASUREMENT_TYPES

__all__ = ['Rejected', 'sensor_of', 'check_measurement', 'measurement_rows', 'kalman_update',
           'MAX_POSITION', 'MAX_RATE', 'WATER_TRACK_MAX_ATTITUDE_SIGMA']

#: Largest accepted position or depth (m) and velocity or rate (m/s, rad/s).
MAX_POSITION = 1e7
MAX_RATE = 1e4
#: Largest attitude standard deviation (rad, the largest of the three) at which a water
#: track is fused: it refers the body velocity through the water to the world current, so
#: an error of the heading turns the current by as much (0.1 rad: 3 cm/s of a 0.3 m/s
#: current). A filter started on the prior (1 rad) passes it at its first AHRS sample.
WATER_TRACK_MAX_ATTITUDE_SIGMA = 0.1

_SENSOR = {cls: name for name, cls in MEASUREMENT_TYPES.items()}
_RAISE = object()


class Rejected(Exception):
    """A measurement the filter refuses, with a short ``reason`` (counted)."""

    def __init__(self, reason, detail=''):
        super().__init__(f'{reason}: {detail}' if detail else reason)
        self.reason = reason


def sensor_of(measurement, default=_RAISE):
    """
    Return the sensor name of a measurement object.

    An object of no measurement type raises :class:`Rejected`, or gives ``default`` if one
    is given.
    """
    sensor = _SENSOR.get(type(measurement))
    if sensor is None and default is not _RAISE:
        return default
    if sensor is None:
        raise Rejected('unknown_type', f'not a measurement: {type(measurement).__name__}')
    return sensor


def _vector(what, value, n, bound):
    try:
        a = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise Rejected('malformed', f'{what} is not numeric') from None
    if a.shape != (n,):
        raise Rejected('malformed', f'{what}: expected {n} values, got {a.size}')
    if not np.all(np.isfinite(a)):
        raise Rejected('non_finite', f'{what} has a NaN or Inf')
    if bound is not None and np.max(np.abs(a)) > bound:
        raise Rejected('out_of_range', f'{what}: |value| beyond {bound:g}')
    return a


def _covariance(what, value, n, config):
    """Return a symmetric PSD (n, n) covariance with its floor, or raise Rejected."""
    try:
        c = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise Rejected('bad_covariance', f'{what} is not numeric') from None
    if c.shape == () or c.shape == (n,):
        c = np.diag(np.broadcast_to(c, (n,)))
    if c.shape != (n, n):
        raise Rejected('bad_covariance', f'{what}: expected ({n}, {n}), got {c.shape}')
    if not np.all(np.isfinite(c)):
        raise Rejected('bad_covariance', f'{what} has a NaN or Inf')
    c = 0.5 * (c + c.T)
    if np.any(np.diag(c) < 0.0):
        raise Rejected('bad_covariance', f'{what} has a negative variance')
    return c


def check_measurement(m, config):
    """
    Validate a measurement; return ``(sensor, t, values)`` in core arrays.

    Raises
    ------
    Rejected
        ``unknown_type``, ``malformed``, ``non_finite``, ``out_of_range``,
        ``bad_covariance``, or ``no_current`` (a water track, when the disturbance is not
        the current: the velocity through the water has nothing to refer to).

    """
    sensor = sensor_of(m)
    try:
        t = float(m.t)
    except (TypeError, ValueError):
        raise Rejected('malformed', 't is not a number') from None
    if not math.isfinite(t):
        raise Rejected('non_finite', 't is not finite')
    if sensor == 'imu':
        q = _vector('q', m.q, 4, None)
        n = math.sqrt(float(q @ q))
        if not 1e-6 < n < 1e6:
            raise Rejected('zero_quaternion', f'|q| = {n:.3g}')
        values = {'q': q / n, 'omega': _vector('omega', m.omega, 3, MAX_RATE),
                  'cov_q': _covariance('cov_q', m.cov_q, 3, config),
                  'cov_omega': _covariance('cov_omega', m.cov_omega, 3, config)}
    elif sensor in ('dvl', 'water_track'):
        if sensor == 'water_track' and config.disturbance != 'current':
            raise Rejected('no_current', f'a water track needs disturbance: current, not '
                                         f'{config.disturbance}')
        values = {'v': _vector('v', m.v, 3, MAX_RATE),
                  'cov': _covariance('cov', m.cov, 3, config)}
    elif sensor == 'depth':
        values = {'z': _vector('z', [m.z], 1, MAX_POSITION),
                  'cov': _covariance('var', [[m.var]] if np.ndim(m.var) == 0 else m.var,
                                     1, config)}
    else:
        values = {'p': _vector('p', m.p, 3, MAX_POSITION),
                  'cov': _covariance('cov', m.cov, 3, config)}
    return sensor, t, values


def measurement_rows(sensor, values, s, config):
    """
    Return ``(r, H, R)`` of a validated measurement at the filter state ``s``.

    Rows whose variance is at least ``config.unknown_variance`` are dropped; an empty
    ``r`` means nothing of the measurement is known.
    """
    n = s.n
    blocks = []
    if sensor == 'imu':
        dq = _conj_mul(s.q, values['q'])
        H = np.zeros((3, n))
        H[:, TH] = np.eye(3)
        blocks.append((quat_log(dq), H, values['cov_q']))
        H = np.zeros((3, n))
        H[:, W] = np.eye(3)
        if s.b.size:
            H[:, s.B] = np.eye(3)
        blocks.append((values['omega'] - s.nu[3:] - s.b, H, values['cov_omega']))
    elif sensor == 'dvl':
        H = np.zeros((3, n))
        H[:, V] = np.eye(3)
        blocks.append((values['v'] - s.nu[:3], H, values['cov']))
    elif sensor == 'water_track':
        P_th = s.P[TH, TH]
        if float(np.max(np.linalg.eigvalsh(0.5 * (P_th + P_th.T)))) \
                > WATER_TRACK_MAX_ATTITUDE_SIGMA ** 2:
            raise Rejected('attitude_unknown', 'no attitude yet to refer the water track to')
        Rt = quat_to_rotmat(s.q).T
        vc_b = Rt @ s.d
        H = np.zeros((3, n))
        H[:, V] = np.eye(3)
        H[:, TH] = -skew(vc_b)
        H[:, s.D] = -Rt
        blocks.append((values['v'] - (s.nu[:3] - vc_b), H, values['cov']))
    elif sensor == 'depth':
        H = np.zeros((1, n))
        H[0, 2] = 1.0
        blocks.append((values['z'] - s.p[2:3], H, values['cov']))
    else:
        H = np.zeros((3, n))
        H[:, 0:3] = np.eye(3)
        blocks.append((values['p'] - s.p, H, values['cov']))
    rs, Hs, Rs = [], [], []
    for r, H, R in blocks:
        keep = np.diag(R) < config.unknown_variance
        if not np.any(keep):
            continue
        R = R[np.ix_(keep, keep)]
        diag = np.diag(R)
        if np.count_nonzero(R - np.diag(diag)) == 0:
            low = float(np.min(diag))
        else:
            low = float(np.min(np.linalg.eigvalsh(R)))
        if low < -1e-9 * max(1.0, float(np.max(np.diag(R)))):
            raise Rejected('bad_covariance', 'covariance is not positive semi-definite')
        if low < config.min_variance:
            R = R + (config.min_variance - min(low, 0.0)) * np.eye(R.shape[0])
        rs.append(r[keep])
        Hs.append(H[keep])
        Rs.append(R)
    if not rs:
        return np.zeros(0), np.zeros((0, n)), np.zeros((0, 0))
    m = sum(r.size for r in rs)
    R = np.zeros((m, m))
    i = 0
    for block in Rs:
        k = block.shape[0]
        R[i:i + k, i:i + k] = block
        i += k
    return np.concatenate(rs), np.vstack(Hs), R


def _conj_mul(a, b):
    """Return ``conj(a) (x) b`` (:func:`~uuv_smc.core.geometry.rotations.error_quaternion`)."""
    return np.array(error_quaternion(*(float(x) for x in a), *(float(x) for x in b)))


def kalman_update(s, r, H, R, gate=math.inf):
    """
    Fuse ``(r, H, R)`` into ``s`` (in place) unless gated or not finite.

    Parameters
    ----------
    s : uuv_smc.core.estimation.errorstate.FilterState
        The state at the measurement's time.
    r, H, R : ndarray
        Residual (m,), Jacobian (m, n), covariance (m, m).
    gate : float
        Chi-square threshold of ``r^T S^-1 r``; inf: none.

    Returns
    -------
    float
        The normalised innovation squared.

    Raises
    ------
    Rejected
        ``gated`` (beyond the gate) or ``numerical`` (the result would not be finite);
        ``s`` is unchanged then.

    """
    P = s.P
    with np.errstate(all='ignore'):
        PHt = P @ H.T
        S = H @ PHt + R
        S = 0.5 * (S + S.T)
        try:
            L = np.linalg.cholesky(S)
        except np.linalg.LinAlgError:
            raise Rejected('numerical', 'innovation covariance not positive definite') \
                from None
        y = np.linalg.solve(L, r)
        nis = float(y @ y)
        if not math.isfinite(nis):
            raise Rejected('numerical', 'innovation not finite')
        if nis > gate:
            raise Rejected('gated', f'normalised innovation squared {nis:.3g} > {gate:.3g}')
        K = np.linalg.solve(L.T, np.linalg.solve(L, PHt.T)).T
        dx = K @ r
        IKH = np.eye(s.n) - K @ H
        P_new = IKH @ P @ IKH.T + K @ R @ K.T
    if not (np.all(np.isfinite(dx)) and np.all(np.isfinite(P_new))):
        raise Rejected('numerical', 'the update would not be finite')
    trial = s.copy()
    trial.P = 0.5 * (P_new + P_new.T)
    trial.inject(dx)
    if not trial.finite():
        raise Rejected('numerical', 'the corrected state would not be finite')
    s.p, s.q, s.nu, s.d, s.b, s.P = trial.p, trial.q, trial.nu, trial.d, trial.b, trial.P
    s.e = trial.e
    return nis
