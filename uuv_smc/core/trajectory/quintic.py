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
Quintic segments and their time scaling within kinematic limits.

A segment joins two boundary states ``(x, x_dot, x_ddot)`` (translation, 3-D, and
yaw, 1-D) with the quintic Hermite interpolant (Biagiotti & Melchiorri 2008,
sec. 2.1.6). :func:`min_durations` finds, for many segments at once, the shortest
duration for which speed, acceleration, angular rate and angular acceleration stay
within :data:`PLANNING_MARGIN` times the :class:`Limits`.
"""

from dataclasses import dataclass
import math

import numpy as np

from uuv_smc.core.errors import TrajectoryError

PLANNING_MARGIN = 0.98
"""Fraction of every limit the planner aims at (the verification grid is finite)."""
_S_COARSE = np.linspace(0.0, 1.0, 17)
_S_FINE = np.linspace(0.0, 1.0, 97)
_GRID = np.geomspace(0.02, 20.0, 20)
_BISECT_STEPS = 7
_SIGMA_DOT_MAX = 1.875             # max of d sigma / ds for the quintic smoothstep
_SIGMA_DDOT_MAX = 10.0 / math.sqrt(3.0)   # max |d^2 sigma / ds^2| = 5.7735


@dataclass(frozen=True)
class Limits:
    """
    Kinematic limits of a reference (all strictly positive, SI units).

    Attributes
    ----------
    max_speed : float
        Bound of ``|v|`` (m/s).
    max_accel : float
        Bound of ``|a|`` (m/s^2).
    max_yaw_rate : float
        Bound of the angular rate ``|w|`` (rad/s); equals the yaw rate in the yaw modes.
    max_yaw_accel : float
        Bound of the angular acceleration ``|alpha|`` (rad/s^2).

    """

    max_speed: float = 1.0
    max_accel: float = 0.3
    max_yaw_rate: float = 0.5
    max_yaw_accel: float = 0.5

    def __post_init__(self):
        for name in ('max_speed', 'max_accel', 'max_yaw_rate', 'max_yaw_accel'):
            value = getattr(self, name)
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise TrajectoryError(f'limits.{name} must be a number, got {value!r}')
            if not math.isfinite(value) or value <= 0.0:
                raise TrajectoryError(f'limits.{name} must be finite and > 0, got {value}')
            object.__setattr__(self, name, value)

    @classmethod
    def from_any(cls, limits):
        """
        Return ``limits`` as :class:`Limits`.

        Parameters
        ----------
        limits : Limits, dict or None
            ``None``: the defaults; a dict: fields by name.

        Returns
        -------
        Limits
            The limits.

        Raises
        ------
        TrajectoryError
            Unknown field names or another type.

        """
        if limits is None:
            return cls()
        if isinstance(limits, cls):
            return limits
        if isinstance(limits, dict):
            unknown = sorted(set(limits) - set(cls.__dataclass_fields__))
            if unknown:
                raise TrajectoryError(f'unknown limits field(s): {unknown}')
            return cls(**limits)
        raise TrajectoryError(f'limits must be a Limits or a dict, got {type(limits)}')


def quintic_normalised(x0, v0, a0, x1, v1, a1, T):
    """
    Return the higher coefficients of the quintic joining two boundary states.

    ``x(s T) = x0 + v0 T s + a0 T^2 s^2 / 2 + C3 s^3 + C4 s^4 + C5 s^5`` for
    ``s in [0, 1]`` meets ``(x0, v0, a0)`` at ``s = 0`` and ``(x1, v1, a1)`` at ``s = 1``
    (quintic Hermite interpolant, Biagiotti & Melchiorri 2008, sec. 2.1.6).

    Parameters
    ----------
    x0, v0, a0, x1, v1, a1 : float or ndarray
        Boundary value, rate and second rate (broadcast together).
    T : float or ndarray
        Duration (s).

    Returns
    -------
    tuple
        ``(C3, C4, C5)`` in normalised time.

    """
    h = x1 - x0 - v0 * T - 0.5 * a0 * T * T
    dv = (v1 - v0 - a0 * T) * T
    da = (a1 - a0) * T * T
    return (10.0 * h - 4.0 * dv + 0.5 * da, -15.0 * h + 7.0 * dv - da,
            6.0 * h - 3.0 * dv + 0.5 * da)


def quintic_coeffs(x0, v0, a0, x1, v1, a1, T):
    """
    Return the polynomial coefficients of quintic segments in local time.

    Parameters
    ----------
    x0, v0, a0, x1, v1, a1 : ndarray, shape (K, d)
        Boundary states of ``K`` segments of dimension ``d``.
    T : ndarray, shape (K,)
        Durations (s).

    Returns
    -------
    ndarray, shape (K, 6, d)
        ``c`` with ``x(tau) = sum_i c[i] tau^i``, lowest order first.

    """
    Tb = T[..., None]
    c3, c4, c5 = quintic_normalised(x0, v0, a0, x1, v1, a1, Tb)
    return np.stack([x0, v0, 0.5 * a0, c3 / Tb ** 3, c4 / Tb ** 4, c5 / Tb ** 5], axis=-2)


def free_end(x0, v0, a0, T):
    """
    Return the end point of the braking quintic to rest (cubic velocity profile).

    Parameters
    ----------
    x0, v0, a0 : float or ndarray
        Start value, rate and second rate.
    T : float or ndarray
        Braking duration (s).

    Returns
    -------
    float or ndarray
        ``x0 + v0 T / 2 + a0 T^2 / 12``: the point reached when the rate follows the cubic
        Hermite profile from ``(v0, a0)`` to rest in ``T``.

    """
    return x0 + v0 * (T / 2.0) + a0 * (T * T / 12.0)


def poly_state(c, tau):
    """
    Return the value and first two derivatives of a polynomial at ``tau``.

    Parameters
    ----------
    c : ndarray, shape (6, d)
        Coefficients, lowest order first (:func:`quintic_coeffs`).
    tau : float
        Local time (s).

    Returns
    -------
    tuple of ndarray, shape (d,)
        ``x(tau), x'(tau), x''(tau)``.

    """
    k = np.arange(6)
    tk = tau ** np.maximum(k - 2, 0)
    x = sum(c[i] * tau ** i for i in range(6))
    v = sum(i * c[i] * tau ** (i - 1) for i in range(1, 6))
    a = sum(i * (i - 1) * c[i] * tk[i] for i in range(2, 6))
    return x, v, a


def boundaries(n):
    """
    Return zeroed boundary arrays for ``n`` segments.

    Parameters
    ----------
    n : int
        Number of segments.

    Returns
    -------
    dict
        ``p0, v0, a0, p1, v1, a1`` (n, 3) translation states at both ends, ``y0, yd0,
        ydd0, y1, yd1, ydd1`` (n,) yaw states, ``theta`` (n,) tilt angle of each segment,
        ``free`` (n,) bool: the end position and yaw are free (braking to rest).

    """
    return {'p0': np.zeros((n, 3)), 'v0': np.zeros((n, 3)), 'a0': np.zeros((n, 3)),
            'p1': np.zeros((n, 3)), 'v1': np.zeros((n, 3)), 'a1': np.zeros((n, 3)),
            'y0': np.zeros(n), 'yd0': np.zeros(n), 'ydd0': np.zeros(n),
            'y1': np.zeros(n), 'yd1': np.zeros(n), 'ydd1': np.zeros(n),
            'theta': np.zeros(n), 'free': np.zeros(n, dtype=bool)}


def feasible(b, T, lim, s_grid):
    """
    Check the limits of every segment for candidate durations.

    ``b`` holds the boundary arrays with segments on axis 0; ``T`` is (K, M). Returns a
    (K, M) boolean array and the (K, M) worst ratio of value to limit.
    """
    K, M = T.shape
    s = s_grid[None, None, :, None]
    Tp = T[:, :, None, None]
    pb = {k: b[k][:, None, None, :] for k in ('p0', 'v0', 'a0', 'p1', 'v1', 'a1')}
    p1 = np.where(b['free'][:, None, None, None], free_end(pb['p0'], pb['v0'], pb['a0'], Tp),
                  pb['p1'])
    c3, c4, c5 = quintic_normalised(pb['p0'], pb['v0'], pb['a0'], p1, pb['v1'], pb['a1'], Tp)
    s2 = s * s
    vel = pb['v0'] + pb['a0'] * Tp * s + (3.0 * c3 * s2 + 4.0 * c4 * s2 * s
                                          + 5.0 * c5 * s2 * s2) / Tp
    acc = pb['a0'] + (6.0 * c3 * s + 12.0 * c4 * s2 + 20.0 * c5 * s2 * s) / (Tp * Tp)
    speed = np.sqrt(np.einsum('kmsd,kmsd->kms', vel, vel)).max(axis=2)
    # No backtracking: the progress along the chord never falls below its end values.
    chord = p1 - pb['p0']
    prog = np.einsum('kmsd,kmsd->kms', vel, chord).min(axis=2)
    floor = np.minimum(0.0, np.minimum(np.einsum('kmsd,kmsd->kms', pb['v0'], chord),
                                       np.einsum('kmsd,kmsd->kms', pb['v1'], chord))[..., 0])
    backtrack = prog < floor - 1e-9 * (1.0 + np.abs(floor))
    accel = np.sqrt(np.einsum('kmsd,kmsd->kms', acc, acc)).max(axis=2)
    ys = s[..., 0]
    Ty = T[:, :, None]
    yb = {k: b[k][:, None, None] for k in ('y0', 'yd0', 'ydd0', 'y1', 'yd1', 'ydd1')}
    y1 = np.where(b['free'][:, None, None], free_end(yb['y0'], yb['yd0'], yb['ydd0'], Ty),
                  yb['y1'])
    d3, d4, d5 = quintic_normalised(yb['y0'], yb['yd0'], yb['ydd0'], y1, yb['yd1'],
                                    yb['ydd1'], Ty)
    ys2 = ys * ys
    yd = np.abs(yb['yd0'] + yb['ydd0'] * Ty * ys
                + (3.0 * d3 * ys2 + 4.0 * d4 * ys2 * ys + 5.0 * d5 * ys2 * ys2) / Ty)
    ydd = np.abs(yb['ydd0'] + (6.0 * d3 * ys + 12.0 * d4 * ys2 + 20.0 * d5 * ys2 * ys)
                 / (Ty * Ty))
    th = b['theta'][:, None, None]
    sd = th * 30.0 * ys2 * (1.0 - ys) ** 2 / Ty
    sdd = th * np.abs(60.0 * ys * (1.0 - ys) * (1.0 - 2.0 * ys)) / (Ty * Ty)
    rate = (yd + sd).max(axis=2)
    racc = (ydd + sdd + yd * sd).max(axis=2)
    ratio = np.maximum.reduce([speed / lim.max_speed, accel / lim.max_accel,
                               rate / lim.max_yaw_rate, racc / lim.max_yaw_accel])
    ratio = np.where(backtrack & ~b['free'][:, None], np.maximum(ratio, 1.0 + 1e-6), ratio)
    return ratio <= PLANNING_MARGIN, ratio


def reference_durations(b, lim):
    """
    Return a time scale per segment to centre the duration search on.

    Parameters
    ----------
    b : dict
        Boundary arrays (:func:`boundaries`).
    lim : Limits
        Kinematic limits.

    Returns
    -------
    ndarray, shape (K,)
        The largest of the rest-to-rest times of distance and yaw angle under each limit,
        the times to change the boundary speeds and rates at the acceleration limits, and
        10 ms.

    """
    d = np.linalg.norm(b['p1'] - b['p0'], axis=1)
    dy = np.abs(b['y1'] - b['y0']) + b['theta']
    speed = (np.linalg.norm(b['v0'], axis=1) + np.linalg.norm(b['v1'], axis=1))
    acc = np.linalg.norm(b['a0'], axis=1) + np.linalg.norm(b['a1'], axis=1)
    yrate = np.abs(b['yd0']) + np.abs(b['yd1'])
    t = np.maximum.reduce([
        _SIGMA_DOT_MAX * d / lim.max_speed, np.sqrt(_SIGMA_DDOT_MAX * d / lim.max_accel),
        _SIGMA_DOT_MAX * dy / lim.max_yaw_rate,
        np.sqrt(_SIGMA_DDOT_MAX * dy / lim.max_yaw_accel),
        speed / lim.max_accel, acc / lim.max_accel * 2.0, yrate / lim.max_yaw_accel,
        np.full(d.shape, 1e-2)])
    return t


def min_durations(b, lim):
    """
    Return the smallest feasible duration of every segment (nan where none is found).

    Vectorised over segments: a geometric grid around the reference duration, then
    bisection between the last infeasible and the first feasible grid value, then a
    check on a finer grid that lengthens the segment by 1 % steps if needed.
    """
    K = b['p0'].shape[0]
    if K == 0:
        return np.zeros(0)
    ref = reference_durations(b, lim)
    grid = ref[:, None] * _GRID[None, :]
    ok, _ = feasible(b, grid, lim, _S_COARSE)
    any_ok = ok.any(axis=1)
    first = np.where(any_ok, ok.argmax(axis=1), 0)
    hi = grid[np.arange(K), first]
    lo = np.where(first > 0, grid[np.arange(K), np.maximum(first - 1, 0)], hi)
    need = any_ok & (first > 0)
    for _ in range(_BISECT_STEPS):
        if not need.any():
            break
        mid = 0.5 * (lo + hi)
        okm, _ = feasible(b, mid[:, None], lim, _S_COARSE)
        okm = okm[:, 0]
        hi = np.where(need & okm, mid, hi)
        lo = np.where(need & ~okm, mid, lo)
    T = np.where(any_ok, hi, np.nan)
    for _ in range(20):
        _, ratio = feasible(b, np.where(any_ok, T, 1.0)[:, None], lim, _S_FINE)
        bad = any_ok & (ratio[:, 0] > 1.0 - 1e-9)
        if not bad.any():
            break
        T = np.where(bad, T * 1.01, T)
    else:
        T = np.where(bad, np.nan, T)
    return T


def least_violating(b, lim):
    """
    Return the smallest feasible duration of one segment, else the least violating one.

    Parameters
    ----------
    b : dict
        Boundary arrays of a single segment.
    lim : Limits
        Kinematic limits.

    Returns
    -------
    float
        :func:`min_durations` when it finds one; otherwise (a start at a limit and
        accelerating beyond it) the grid duration with the smallest worst ratio of value
        to limit.

    """
    T = min_durations(b, lim)
    if np.isnan(T[0]):
        # The start state cannot be braked within the limits (it is at a limit and
        # accelerating beyond it): take the least violating duration.
        grid = reference_durations(b, lim)[:, None] * _GRID[None, :]
        _, ratio = feasible(b, grid, lim, _S_FINE)
        T = grid[:, int(np.argmin(ratio[0]))]
    return float(T[0])
