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
Time-stamped trajectory points and their interpolation (the contract's semantics).

A :class:`SampledTrajectory` holds N points at strictly increasing absolute times
``t`` (s) with pose, velocity and acceleration in the world NED frame. Sampling at a
time ``t``:

* ``t < t[0]``: the first point, as it is (pose, velocities, accelerations);
* ``t[i] <= t <= t[i+1]``: interpolation between the two points (below);
* ``t > t[-1]``: the last pose held, with zero velocity and acceleration.

Interpolation
-------------
* Position: the quintic Hermite polynomial through ``p, v, a`` at both points, so the
  interpolated position, its derivative (the returned ``v``) and second derivative (the
  returned ``a``) are consistent and continuous (C2) across points. Its error for a
  smooth reference sampled every ``h`` seconds is ``O(h^6)`` away from jerk
  discontinuities of the reference, ``O(h^3)`` next to them.
* Attitude: spherical linear interpolation (slerp, shortest path) of ``q``.
* Angular velocity and acceleration: linear in time.

:meth:`SampledTrajectory.sample` is the scalar fast path (binary search, no
validation) used by the controller at every odometry message;
:meth:`SampledTrajectory.sample_many` is vectorised for offline evaluation.
"""

import bisect
import math

import numpy as np

from uuv_smc.core.errors import TrajectoryError
from uuv_smc.core.geometry.rotations import quat_slerp
from uuv_smc.core.geometry.rotations_batch import quat_slerp_many
from uuv_smc.core.geometry.state import DesiredState
from uuv_smc.core.trajectory.quintic import quintic_normalised

__all__ = ['SampledTrajectory', 'from_trajectory']

_UNIT_TOL = 1e-3


def _array(name, value, shape):
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise TrajectoryError(f'{name} must be numeric')
    if arr.ndim == 1 and len(shape) == 2 and arr.size == shape[1]:
        arr = arr.reshape(1, -1)
    if arr.shape != shape:
        raise TrajectoryError(f'{name} must have shape {shape}, got {arr.shape}')
    if not np.all(np.isfinite(arr)):
        raise TrajectoryError(f'{name} must be finite (NaN or Inf found)')
    return arr


class SampledTrajectory:
    """
    Interpolated time-stamped points in the world NED frame.

    Parameters
    ----------
    t : array_like, shape (N,)
        Absolute times (s), finite and strictly increasing.
    p : array_like, shape (N, 3)
        Positions (m).
    q : array_like, shape (N, 4)
        Unit quaternions ``[w, x, y, z]`` body to world (normalised here; a norm off by
        more than 1e-3 is refused).
    v, w, a, alpha : array_like, shape (N, 3), optional
        Linear and angular velocity (m/s, rad/s) and acceleration (m/s^2, rad/s^2) in
        the world frame; zero when omitted.

    Raises
    ------
    TrajectoryError
        Empty input, wrong shapes, non-finite values, times not strictly increasing or
        non-unit quaternions; the message names the field.

    """

    def __init__(self, t, p, q, v=None, w=None, a=None, alpha=None):
        t = np.array(t, dtype=float).reshape(-1) if np.ndim(t) <= 1 else np.array(t)
        if t.ndim != 1 or t.size == 0:
            raise TrajectoryError('t must be a non-empty 1-D array of times')
        if not np.all(np.isfinite(t)):
            raise TrajectoryError('t must be finite (NaN or Inf found)')
        if t.size > 1 and not np.all(np.diff(t) > 0.0):
            i = int(np.argmin(np.diff(t) > 0.0))
            raise TrajectoryError(
                f't must increase strictly (t[{i}] = {t[i]!r} >= t[{i + 1}] = {t[i + 1]!r})')
        n = t.size
        zeros = np.zeros((n, 3))
        self.t = t
        self.p = _array('p', p, (n, 3))
        q = _array('q', q, (n, 4))
        norms = np.linalg.norm(q, axis=1)
        if np.any(np.abs(norms - 1.0) > _UNIT_TOL):
            i = int(np.argmax(np.abs(norms - 1.0)))
            raise TrajectoryError(f'q[{i}] must be a unit quaternion (norm {norms[i]:.6g})')
        q = q / norms[:, None]
        # Same hemisphere as the previous point, so slerp takes the short way: point i
        # flips when the product of the signs of the dots of the given neighbours up to i
        # is negative (vectorised; a dot of exactly 0 keeps the sequential rule).
        dots = np.einsum('ij,ij->i', q[:-1], q[1:])
        if np.any(dots == 0.0):
            for i in range(1, n):
                if np.dot(q[i - 1], q[i]) < 0.0:
                    q[i] = -q[i]
        elif n > 1:
            flips = np.cumprod(np.where(dots < 0.0, -1.0, 1.0))
            q[1:] *= flips[:, None]
        self.q = q
        self.v = zeros.copy() if v is None else _array('v', v, (n, 3))
        self.w = zeros.copy() if w is None else _array('w', w, (n, 3))
        self.a = zeros.copy() if a is None else _array('a', a, (n, 3))
        self.alpha = zeros.copy() if alpha is None else _array('alpha', alpha, (n, 3))
        self._times = t.tolist()
        if n > 1:
            h = np.diff(t)[:, None]
            self._h = np.diff(t)
            c3, c4, c5 = quintic_normalised(self.p[:-1], self.v[:-1], self.a[:-1],
                                            self.p[1:], self.v[1:], self.a[1:], h)
            # Coefficients in normalised time s = (t - t_i) / h, lowest order first.
            self._coef = np.stack([self.p[:-1], self.v[:-1] * h, 0.5 * self.a[:-1] * h * h,
                                   c3, c4, c5], axis=1)
            dots = np.clip(np.einsum('ij,ij->i', q[:-1], q[1:]), -1.0, 1.0)
            self._theta = np.arccos(dots)
            self._sin = np.sin(self._theta)

    def __len__(self):
        return self.t.size

    @property
    def t_start(self):
        """Time of the first point (s)."""
        return float(self.t[0])

    @property
    def t_end(self):
        """Time of the last point (s)."""
        return float(self.t[-1])

    def sample(self, t):
        """
        Return the :class:`DesiredState` at absolute time ``t`` (s).

        This is the controller's per-message path: a binary search and a few small
        array operations, no validation of ``t`` beyond the float conversion.
        """
        t = float(t)
        times = self._times
        n = len(times)
        if t > times[-1]:
            return DesiredState(p=self.p[-1].copy(), q=self.q[-1].copy())
        if t <= times[0] or n == 1:
            return DesiredState(p=self.p[0].copy(), q=self.q[0].copy(), v=self.v[0].copy(),
                                w=self.w[0].copy(), a=self.a[0].copy(),
                                alpha=self.alpha[0].copy())
        i = bisect.bisect_right(times, t) - 1
        if i >= n - 1:
            i = n - 2
        h = times[i + 1] - times[i]
        s = (t - times[i]) / h
        c = self._coef[i]
        p = ((((c[5] * s + c[4]) * s + c[3]) * s + c[2]) * s + c[1]) * s + c[0]
        v = ((((5.0 * c[5] * s + 4.0 * c[4]) * s + 3.0 * c[3]) * s + 2.0 * c[2]) * s
             + c[1]) / h
        a = (((20.0 * c[5] * s + 12.0 * c[4]) * s + 6.0 * c[3]) * s + 2.0 * c[2]) / (h * h)
        q = quat_slerp(self.q[i], self.q[i + 1], s, self._theta[i], self._sin[i])
        w = self.w[i] + s * (self.w[i + 1] - self.w[i])
        alpha = self.alpha[i] + s * (self.alpha[i + 1] - self.alpha[i])
        return DesiredState(p=p, q=q, v=v, w=w, a=a, alpha=alpha)

    def sample_many(self, ts):
        """
        Sample at many absolute times at once (vectorised).

        Parameters
        ----------
        ts : array_like, shape (M,)
            Times (s), any order.

        Returns
        -------
        dict
            ``t`` (M,), ``p``, ``v``, ``a``, ``w``, ``alpha`` (M, 3), ``q`` (M, 4).

        """
        ts = np.atleast_1d(np.asarray(ts, dtype=float)).reshape(-1)
        m = ts.size
        n = self.t.size
        before = ts <= self.t[0]
        after = ts > self.t[-1]
        out = {'t': ts}
        for name in ('p', 'q', 'v', 'w', 'a', 'alpha'):
            arr = getattr(self, name)
            res = np.empty((m, arr.shape[1]))
            res[:] = arr[0]
            out[name] = res
        for name in ('v', 'w', 'a', 'alpha'):
            out[name][after] = 0.0
        out['p'][after] = self.p[-1]
        out['q'][after] = self.q[-1]
        mid = ~before & ~after
        if n == 1 or not mid.any():
            return out
        tm = ts[mid]
        i = np.clip(np.searchsorted(self.t, tm, side='right') - 1, 0, n - 2)
        h = self._h[i]
        s = ((tm - self.t[i]) / h)[:, None]
        hb = h[:, None]
        c = self._coef[i]
        out['p'][mid] = ((((c[:, 5] * s + c[:, 4]) * s + c[:, 3]) * s + c[:, 2]) * s
                         + c[:, 1]) * s + c[:, 0]
        out['v'][mid] = ((((5.0 * c[:, 5] * s + 4.0 * c[:, 4]) * s + 3.0 * c[:, 3]) * s
                          + 2.0 * c[:, 2]) * s + c[:, 1]) / hb
        out['a'][mid] = (((20.0 * c[:, 5] * s + 12.0 * c[:, 4]) * s + 6.0 * c[:, 3]) * s
                         + 2.0 * c[:, 2]) / (hb * hb)
        out['q'][mid] = quat_slerp_many(self.q[i], self.q[i + 1], s, self._theta[i][:, None],
                                        self._sin[i][:, None])
        for name in ('w', 'alpha'):
            arr = getattr(self, name)
            out[name][mid] = arr[i] + s * (arr[i + 1] - arr[i])
        return out


def from_trajectory(traj, t0, t_start, t_end, dt, grid_origin=None):
    """
    Sample a trajectory densely into a :class:`SampledTrajectory`.

    Parameters
    ----------
    traj : object
        Anything with ``sample_many(ts)`` returning the dict of
        :meth:`uuv_smc.core.trajectory.Trajectory.sample_many`.
    t0 : float
        Offset (s) added to the trajectory's times: the point of trajectory time ``tau``
        is placed at ``t0 + tau`` (0 for trajectories planned in absolute time).
    t_start, t_end : float
        Trajectory time interval to sample (s), ``t_end >= t_start``; both ends are
        points.
    dt : float
        Spacing of the points (s), > 0; the last interval may be shorter.
    grid_origin : float, optional
        Put the points on the global grid ``grid_origin + k dt`` (``t_start`` must lie on
        it), computed from the integer ``k``: overlapping windows of one plan then carry
        bit-identical points, whatever their start (rolling horizons).

    Returns
    -------
    SampledTrajectory
        The points.

    Raises
    ------
    TrajectoryError
        Non-finite times, ``t_end < t_start`` or ``dt <= 0``.

    """
    t0, t_start, t_end, dt = (float(x) for x in (t0, t_start, t_end, dt))
    for name, value in (('t0', t0), ('t_start', t_start), ('t_end', t_end), ('dt', dt)):
        if not math.isfinite(value):
            raise TrajectoryError(f'{name} must be finite, got {value}')
    if dt <= 0.0:
        raise TrajectoryError(f'dt must be > 0, got {dt}')
    if t_end < t_start:
        raise TrajectoryError(f't_end ({t_end}) must be >= t_start ({t_start})')
    n = int(math.floor((t_end - t_start) / dt + 1e-9)) + 1
    if grid_origin is None:
        ts = t_start + dt * np.arange(n)
    else:
        k0 = int(round((t_start - float(grid_origin)) / dt))
        ts = float(grid_origin) + dt * np.arange(k0, k0 + n)
    if t_end - ts[-1] > 1e-6 * dt:
        ts = np.append(ts, t_end)
    out = traj.sample_many(ts)
    return SampledTrajectory(t0 + ts, out['p'], out['q'], out['v'], out['w'], out['a'],
                             out['alpha'])
