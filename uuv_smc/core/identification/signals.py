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
The signals of an identification run: resampling, Savitzky-Golay smoothing, the wrench.

Derivatives come from a Savitzky-Golay filter (zero phase, ``scipy.signal.savgol_filter``)
on a uniform grid; the wrench is smoothed by the same filter so both sides see the same
frequency response. :func:`applied_wrench` rebuilds the wrench the thrusters delivered
from the recorded commands.
"""

import math

import numpy as np

from uuv_smc.core.identification.result import IdentificationError
from uuv_smc.core.smoothing import continuous_quaternions

__all__ = ['resample', 'smooth', 'applied_wrench']


def resample(t, dt, *series, quaternion=None):
    """
    Resample time series onto a uniform grid (linear interpolation).

    Parameters
    ----------
    t : array_like, shape (N,)
        Strictly increasing sample times (s).
    dt : float
        Grid spacing (s).
    *series : array_like, shape (N, k)
        Series to interpolate.
    quaternion : array_like, shape (N, 4), optional
        Unit quaternions: made sign-continuous, interpolated, renormalised.

    Returns
    -------
    tuple
        ``(t_grid, series..., [quaternion])``.

    """
    t = np.asarray(t, dtype=float)
    grid = t[0] + dt * np.arange(int(math.floor((t[-1] - t[0]) / dt + 1e-9)) + 1)
    out = [grid]
    for s in series:
        s = np.asarray(s, dtype=float)
        out.append(np.column_stack([np.interp(grid, t, s[:, j]) for j in range(s.shape[1])]))
    if quaternion is not None:
        q = continuous_quaternions(quaternion)
        qi = np.column_stack([np.interp(grid, t, q[:, j]) for j in range(4)])
        out.append(qi / np.linalg.norm(qi, axis=1)[:, None])
    return tuple(out)


def smooth(x, dt, window, order=3, deriv=0):
    """
    Return the Savitzky-Golay smoothed signal or derivative along axis 0.

    Parameters
    ----------
    x : array_like, shape (N, k)
        Uniformly sampled signal.
    dt : float
        Sample spacing (s).
    window : float
        Filter window (s); rounded to an odd number of samples >= order + 2.
    order : int
        Polynomial order.
    deriv : int
        0 for the smoothed signal, 1 for its time derivative.

    Returns
    -------
    ndarray, shape (N, k)

    """
    from scipy.signal import savgol_filter
    n = max(order + 2, int(round(window / dt)))
    n += 1 - n % 2
    return savgol_filter(np.asarray(x, dtype=float), n, order, deriv=deriv, delta=dt,
                         axis=0, mode='interp')


def _savgol_gain(dt, window, order=3, deriv=0):
    """Return the white-noise gain ``sqrt(sum c_k^2)`` of :func:`smooth`'s filter."""
    from scipy.signal import savgol_coeffs
    n = max(order + 2, int(round(window / dt)))
    n += 1 - n % 2
    return float(np.linalg.norm(savgol_coeffs(n, order, deriv=deriv, delta=dt)))


def applied_wrench(t, t_cmd, cmd, thrusters, kind='wrench'):
    """
    Return the body wrench the thrusters delivered at the times ``t``.

    Each command is held until the next one (zero-order hold, as the vehicle applies it);
    a wrench command goes through the pseudo-inverse allocation with direction-preserving
    scaling, each thrust through its saturation and first-order lag
    (:class:`uuv_smc.core.model.thrusters.ThrusterBank`, exact discretisation).

    Parameters
    ----------
    t : array_like, shape (N,)
        Times at which the wrench is wanted (s), increasing.
    t_cmd : array_like, shape (K,)
        Command times (s), increasing.
    cmd : array_like, shape (K, 6) or (K, n)
        Commanded body wrench (FRD) or per-thruster thrusts (N).
    thrusters : sequence of Thruster
        The layout (limits and time constants).
    kind : str
        ``'wrench'`` or ``'thrust'``.

    Returns
    -------
    ndarray, shape (N, 6)
        The delivered wrench (N, N m).

    """
    from uuv_smc.core.model.thrusters import ThrusterAllocator, ThrusterBank
    alloc = ThrusterAllocator(thrusters)
    bank = ThrusterBank(thrusters)
    t = np.asarray(t, dtype=float)
    t_cmd = np.asarray(t_cmd, dtype=float)
    cmd = np.asarray(cmd, dtype=float)
    if kind == 'wrench':
        thrust_cmd = np.array([alloc.allocate(c) for c in cmd]) if len(cmd) else cmd
    elif kind == 'thrust':
        if cmd.shape[1] != alloc.n:
            raise IdentificationError(
                f'thruster_cmd: {cmd.shape[1]} values per message, the layout has '
                f'{alloc.n} thrusters')
        thrust_cmd = cmd
    else:
        raise IdentificationError(f'kind: expected wrench or thrust, got {kind!r}')
    # event times: command changes and output samples, processed in time order
    out = np.zeros((len(t), 6))
    k = 0
    u = np.zeros(alloc.n)
    t_now = t[0] if len(t) else 0.0
    for i, ti in enumerate(t):
        while k < len(t_cmd) and t_cmd[k] <= ti + 1e-9:
            if t_cmd[k] > t_now:
                bank.step(u, t_cmd[k] - t_now)
                t_now = t_cmd[k]
            u = thrust_cmd[k]
            k += 1
        if ti > t_now:
            bank.step(u, ti - t_now)
            t_now = ti
        out[i] = alloc.wrench(bank.state)
    return out
