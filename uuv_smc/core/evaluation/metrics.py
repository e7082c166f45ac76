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
Tracking and control-effort metrics computed from arrays (arrays in, dict out).

Definitions (``e_p(t) = p(t) - p_d(t)`` in the world frame, ``theta(t)`` the angle of the
rotation from the desired to the actual attitude, ``tau_k`` the commanded body wrench):

* RMSE: ``sqrt(mean ||e_p||^2)`` over the samples (3D) and ``sqrt(mean e_i^2)`` per axis;
  attitude RMS ``sqrt(mean theta^2)``. Samples are weighted equally (odometry is periodic).
* IAE ``= int ||e_p|| dt`` (m s) and ITAE ``= int (t - t_0) ||e_p|| dt`` (m s^2),
  trapezoidal rule; the same for ``theta`` (rad s, rad s^2).
* Settling time: measured from the last change of the reference (a step, or the end of a
  motion after which the reference holds) until ``||e_p||`` and ``theta`` enter and stay
  in the band ``max(band_abs, band_rel * initial error)`` (2 % by default, Ogata's
  criterion, with an absolute floor for noise). ``nan`` if the reference never comes to
  rest or the error never stays in the band.
* Control effort: ``int ||F|| dt`` (N s) and ``int ||M|| dt`` (N m s), RMS force and moment.
* Chattering index: ``sum_k ||tau_k - tau_{k-1}||`` over the 6-vector (N and N m summed
  numerically, as in the issue), its mean per step, and the force/moment parts separately.
  A smooth command gives about its total variation; switching raises it by orders of
  magnitude.
* Time at saturation: total hold time ``t_{k+1} - t_k`` of samples with some
  ``|tau_i| >= (1 - rel_tol) * limit_i``. Limits are given, or detected as a plateau: an
  axis whose maximum magnitude is reached (within ``1e-6`` relative) by at least
  ``max(3, 0.5 %)`` of the samples.
"""

import numpy as np

from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.geometry.rotations_batch import attitude_angle_many

__all__ = [
    'position_errors', 'attitude_errors', 'integral_errors', 'settling_time',
    'chattering_index', 'saturation', 'tracking_metrics', 'wrench_metrics',
]


def _array(x, name, width=None):
    arr = np.asarray(x, dtype=float)
    if width is None:
        if arr.ndim != 1:
            raise UuvSmcError(f'{name} must have shape (N,), got {arr.shape}')
    elif arr.ndim != 2 or arr.shape[1] != width:
        raise UuvSmcError(f'{name} must have shape (N, {width}), got {arr.shape}')
    if not np.all(np.isfinite(arr)):
        raise UuvSmcError(f'{name} holds non-finite values')
    return arr


def _check_time(t, n, name='t'):
    t = _array(t, name)
    if t.size != n:
        raise UuvSmcError(f'{name} has {t.size} samples, expected {n}')
    if t.size > 1 and np.any(np.diff(t) < 0.0):
        raise UuvSmcError(f'{name} must be non-decreasing')
    return t


def position_errors(p, p_d):
    """
    Return the position errors ``p - p_d``.

    Parameters
    ----------
    p, p_d : array_like, shape (N, 3)
        Actual and desired positions (m), same frame.

    Returns
    -------
    ndarray, shape (N, 3)
        The errors (m).

    """
    p = _array(p, 'p', 3)
    p_d = _array(p_d, 'p_d', 3)
    if p.shape != p_d.shape:
        raise UuvSmcError(f'p_d has shape {p_d.shape}, expected {p.shape}')
    return p - p_d


def attitude_errors(q, q_d):
    """
    Return the angle of the rotation between actual and desired attitudes.

    ``theta = 2 atan2(||eps_e||, |w_e|)`` of the error quaternion ``conj(q) * q_d``
    (Fossen 2021, eq. 2.69 with the sign ambiguity of quaternions removed), the formula of
    the controller (:func:`uuv_smc.core.geometry.rotations_batch.attitude_angle_many`).

    Parameters
    ----------
    q, q_d : array_like, shape (N, 4)
        Unit quaternions ``[w, x, y, z]``; normalised here.

    Returns
    -------
    ndarray, shape (N,)
        Angles in ``[0, pi]`` (rad).

    """
    q = _array(q, 'q', 4)
    q_d = _array(q_d, 'q_d', 4)
    if q.shape != q_d.shape:
        raise UuvSmcError(f'q_d has shape {q_d.shape}, expected {q.shape}')
    nq = np.linalg.norm(q, axis=1)
    nd = np.linalg.norm(q_d, axis=1)
    if np.any(nq < 1e-12) or np.any(nd < 1e-12):
        raise UuvSmcError('q and q_d must not hold zero quaternions')
    return attitude_angle_many(q / nq[:, None], q_d / nd[:, None])


def integral_errors(t, err):
    """
    Return ``(IAE, ITAE)`` of a scalar error magnitude.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times (s), non-decreasing.
    err : array_like, shape (N,)
        Error magnitude (any unit ``u``).

    Returns
    -------
    tuple of float
        ``int |e| dt`` (u s) and ``int (t - t[0]) |e| dt`` (u s^2), trapezoidal rule;
        zeros for fewer than two samples.

    """
    err = np.abs(_array(err, 'err'))
    t = _check_time(t, err.size)
    if t.size < 2:
        return 0.0, 0.0
    dt = np.diff(t)
    iae = float(np.sum(0.5 * (err[1:] + err[:-1]) * dt))
    te = (t - t[0]) * err
    itae = float(np.sum(0.5 * (te[1:] + te[:-1]) * dt))
    return iae, itae


def _rest_index(p_d, q_d, tol_p=1e-9, tol_q=1e-9):
    """Index of the first sample of the final constant stretch of the reference."""
    n = p_d.shape[0]
    if n < 2:
        return 0
    moved = np.linalg.norm(np.diff(p_d, axis=0), axis=1) > tol_p
    if q_d is not None:
        dq = np.abs(np.einsum('ij,ij->i', q_d[1:], q_d[:-1]))
        nq = np.linalg.norm(q_d[1:], axis=1) * np.linalg.norm(q_d[:-1], axis=1)
        moved |= (1.0 - dq / nq) > tol_q
    changes = np.flatnonzero(moved)
    return 0 if changes.size == 0 else int(changes[-1]) + 1


def settling_time(t, e_pos, p_d, e_att=None, q_d=None, band_abs=0.05, band_rel=0.02,
                  band_att_abs=np.deg2rad(2.0), min_rest=1.0):
    """
    Return the settling time after the reference's last change (see the module notes).

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times (s).
    e_pos : array_like, shape (N,)
        Position error magnitude ``||e_p||`` (m).
    p_d : array_like, shape (N, 3)
        Desired positions (m), to find when the reference comes to rest.
    e_att : array_like, shape (N,), optional
        Attitude error angle (rad); included in the criterion when given.
    q_d : array_like, shape (N, 4), optional
        Desired attitudes, to find when the reference comes to rest.
    band_abs : float
        Absolute floor of the position band (m).
    band_rel : float
        Band as a fraction of the error at the start of the rest.
    band_att_abs : float
        Absolute floor of the attitude band (rad).
    min_rest : float
        The reference must stay at rest at least this long (s), else ``nan``.

    Returns
    -------
    dict
        ``settling_time_s`` (nan when not defined), ``reference_rest_s`` (time the rest
        starts, relative to ``t[0]``), ``settle_band_m``, ``settled`` (bool).

    """
    e_pos = np.abs(_array(e_pos, 'e_pos'))
    n = e_pos.size
    t = _check_time(t, n)
    p_d = _array(p_d, 'p_d', 3)
    if q_d is not None:
        q_d = _array(q_d, 'q_d', 4)
    if e_att is not None:
        e_att = np.abs(_array(e_att, 'e_att'))
    if min(band_abs, band_rel, band_att_abs) < 0.0:
        raise UuvSmcError('settling bands must be non-negative')
    out = {'settling_time_s': float('nan'), 'reference_rest_s': float('nan'),
           'settle_band_m': float('nan'), 'settled': False}
    if n < 2:
        return out
    k = _rest_index(p_d, q_d)
    if t[-1] - t[k] < min_rest:
        return out
    band = max(band_abs, band_rel * e_pos[k])
    inside = e_pos[k:] <= band
    if e_att is not None:
        inside &= e_att[k:] <= max(band_att_abs, band_rel * e_att[k])
    out['reference_rest_s'] = float(t[k] - t[0])
    out['settle_band_m'] = float(band)
    if not inside[-1]:
        return out
    outside = np.flatnonzero(~inside)
    j = k if outside.size == 0 else k + int(outside[-1]) + 1
    out['settling_time_s'] = float(t[j] - t[k])
    out['settled'] = True
    return out


def chattering_index(tau):
    """
    Return the chattering index of a wrench sequence (see the module notes).

    Parameters
    ----------
    tau : array_like, shape (N, 6)
        Commanded wrenches ``[X, Y, Z, K, M, N]`` (N, N m), in command order.

    Returns
    -------
    dict
        ``chattering`` (sum of ``||delta tau||``), ``chattering_mean`` (per step),
        ``chattering_force_N``, ``chattering_torque_Nm``.

    """
    tau = _array(tau, 'tau', 6)
    if tau.shape[0] < 2:
        return {'chattering': 0.0, 'chattering_mean': 0.0, 'chattering_force_N': 0.0,
                'chattering_torque_Nm': 0.0}
    d = np.diff(tau, axis=0)
    total = np.linalg.norm(d, axis=1)
    return {'chattering': float(total.sum()), 'chattering_mean': float(total.mean()),
            'chattering_force_N': float(np.linalg.norm(d[:, :3], axis=1).sum()),
            'chattering_torque_Nm': float(np.linalg.norm(d[:, 3:], axis=1).sum())}


def _hold_times(t):
    dt = np.zeros_like(t)
    if t.size > 1:
        dt[:-1] = np.diff(t)
    return dt


#: Detected limits: at least this fraction of the samples must lie ...
SATURATION_BELOW_FRACTION = 0.05
#: ... below this fraction of the plateau for the plateau to count as a clip.
SATURATION_BELOW_LEVEL = 0.9


def saturation(t, tau, limits=None, rel_tol=1e-3):
    """
    Return the time the wrench spent at saturation.

    Parameters
    ----------
    t : array_like, shape (N,)
        Command times (s).
    tau : array_like, shape (N, 6)
        Commanded wrenches.
    limits : array_like, shape (6,), optional
        Per-axis magnitude limits (N, N m); ``inf`` or ``0`` for an axis without limit.
        Detected from plateaus when omitted: the peak magnitude held by at least 0.5 %
        (and 3) of the samples, with at least :data:`SATURATION_BELOW_FRACTION` of them
        below :data:`SATURATION_BELOW_LEVEL` times it (a constant is not a clip).
    rel_tol : float
        A component is saturated when ``|tau_i| >= (1 - rel_tol) * limit_i``.

    Returns
    -------
    dict
        ``saturation_time_s``, ``saturation_fraction`` (of the command duration),
        ``saturation_limits`` (list of 6, ``None`` for axes without limit) and
        ``saturation_limits_source`` (``'given'`` or ``'detected'``).

    """
    tau = _array(tau, 'tau', 6)
    t = _check_time(t, tau.shape[0])
    mag = np.abs(tau)
    if limits is None:
        source = 'detected'
        lim = np.full(6, np.inf)
        n = tau.shape[0]
        need = max(3, int(np.ceil(0.005 * n)))
        peak = mag.max(axis=0) if n else np.zeros(6)
        for i in range(6):
            at_peak = np.count_nonzero(mag[:, i] >= peak[i] * (1 - 1e-6))
            # A plateau is a clip only if the command also moves clearly below it: a
            # constant command (a steady offset at 1 % of the thrusters' limit, say) is
            # not saturation, whatever its value.
            below = np.count_nonzero(mag[:, i] < SATURATION_BELOW_LEVEL * peak[i])
            if peak[i] > 0.0 and at_peak >= need and below >= SATURATION_BELOW_FRACTION * n:
                lim[i] = peak[i]
    else:
        source = 'given'
        lim = np.asarray(limits, dtype=float).reshape(-1)
        if lim.size != 6 or not np.all(np.isfinite(lim) | (lim == np.inf)) \
                or np.any(lim < 0.0):
            raise UuvSmcError('wrench limits must be 6 non-negative values')
        lim = np.where(lim == 0.0, np.inf, lim)
    sat = np.any(mag >= (1.0 - rel_tol) * lim[None, :], axis=1)
    dt = _hold_times(t)
    total = float(t[-1] - t[0]) if t.size > 1 else 0.0
    time_sat = float(np.sum(dt[sat]))
    return {'saturation_time_s': time_sat,
            'saturation_fraction': time_sat / total if total > 0.0 else 0.0,
            'saturation_limits': [None if not np.isfinite(x) else float(x) for x in lim],
            'saturation_limits_source': source}


def tracking_metrics(t, p, q, p_d, q_d, band_abs=0.05, band_rel=0.02):
    """
    Return the tracking metrics of a run.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample (odometry) times (s), non-decreasing.
    p, q : array_like, shape (N, 3), (N, 4)
        Actual positions (m) and attitudes ``[w, x, y, z]``.
    p_d, q_d : array_like, shape (N, 3), (N, 4)
        Desired positions and attitudes at the same times, same frames.
    band_abs, band_rel : float
        Settling band (see :func:`settling_time`).

    Returns
    -------
    dict
        ``samples``, ``duration_s``, ``position_rmse_m``, ``position_rmse_{x,y,z}_m``,
        ``position_max_m``, ``position_mean_m``, ``attitude_rmse_deg``,
        ``attitude_max_deg``, ``iae_position_ms``, ``itae_position_ms2``,
        ``iae_attitude_rads``, ``itae_attitude_rads2``, plus the keys of
        :func:`settling_time`. Units are in the names (deg only for attitude RMS/max).

    """
    e = position_errors(p, p_d)
    n = e.shape[0]
    if n == 0:
        raise UuvSmcError('p must hold at least one sample')
    t = _check_time(t, n)
    theta = attitude_errors(q, q_d)
    if theta.size != n:
        raise UuvSmcError(f'q has {theta.size} samples, expected {n}')
    en = np.linalg.norm(e, axis=1)
    rmse_axis = np.sqrt(np.mean(e * e, axis=0))
    iae, itae = integral_errors(t, en)
    iae_a, itae_a = integral_errors(t, theta)
    out = {
        'samples': int(n),
        'duration_s': float(t[-1] - t[0]),
        'position_rmse_m': float(np.sqrt(np.mean(en * en))),
        'position_rmse_x_m': float(rmse_axis[0]),
        'position_rmse_y_m': float(rmse_axis[1]),
        'position_rmse_z_m': float(rmse_axis[2]),
        'position_max_m': float(en.max()),
        'position_mean_m': float(en.mean()),
        'attitude_rmse_deg': float(np.rad2deg(np.sqrt(np.mean(theta * theta)))),
        'attitude_max_deg': float(np.rad2deg(theta.max())),
        'iae_position_ms': iae,
        'itae_position_ms2': itae,
        'iae_attitude_rads': iae_a,
        'itae_attitude_rads2': itae_a,
    }
    out.update(settling_time(t, en, p_d, theta, q_d, band_abs=band_abs, band_rel=band_rel))
    return out


def wrench_metrics(t, tau, limits=None):
    """
    Return control effort, chattering and saturation metrics of a wrench sequence.

    Parameters
    ----------
    t : array_like, shape (N,)
        Command times (s).
    tau : array_like, shape (N, 6)
        Commanded body wrenches ``[X, Y, Z, K, M, N]`` (N, N m).
    limits : array_like, shape (6,), optional
        Per-axis limits for :func:`saturation` (detected when omitted).

    Returns
    -------
    dict
        ``commands``, ``effort_force_Ns``, ``effort_torque_Nms``, ``force_rms_N``,
        ``torque_rms_Nm`` and the keys of :func:`chattering_index` and
        :func:`saturation`.

    """
    tau = _array(tau, 'tau', 6)
    n = tau.shape[0]
    if n == 0:
        raise UuvSmcError('tau must hold at least one sample')
    t = _check_time(t, n)
    fn = np.linalg.norm(tau[:, :3], axis=1)
    mn = np.linalg.norm(tau[:, 3:], axis=1)
    ef, _ = integral_errors(t, fn)
    em, _ = integral_errors(t, mn)
    out = {'commands': int(n), 'effort_force_Ns': ef, 'effort_torque_Nms': em,
           'force_rms_N': float(np.sqrt(np.mean(fn * fn))),
           'torque_rms_Nm': float(np.sqrt(np.mean(mn * mn)))}
    out.update(chattering_index(tau))
    out.update(saturation(t, tau, limits))
    return out
