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
The reference of a recorded run: trajectories from samples, sampled as the controller does.

:func:`points_with_derivatives` completes sampled poses (a path, a reference vehicle)
into trajectory points with velocities and accelerations (smoothed derivatives,
:mod:`uuv_smc.core.smoothing`); :func:`reference_at` samples the trajectory in force at
each odometry message.
"""

import numpy as np

from uuv_smc.core import smoothing

#: Keys of the desired-state arrays (:class:`uuv_smc.core.geometry.state.DesiredState` order).
DESIRED_KEYS = ('p', 'q', 'v', 'w', 'a', 'alpha')


def points_with_derivatives(t, p, q, v=None, w=None):
    """
    Return trajectory points with world velocities (given or derived) and accelerations.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Stamps (s), increasing.
    p, q : ndarray
        World NED positions (N, 3) and continuous NED/FRD attitudes (N, 4).
    v, w : ndarray, shape (N, 3), optional
        World NED linear and angular velocities; derived from the poses when omitted.

    Returns
    -------
    dict
        Keyword arguments of :class:`uuv_smc.core.trajectory.sampled.SampledTrajectory`: ``t``,
        ``p``, ``q`` and, from two samples on, ``v``, ``w``, ``a``, ``alpha``.

    """
    if t.size < 2:
        return {'t': t, 'p': p, 'q': q}
    if v is None:
        vel = smoothing.pose_velocities(t, p, q, window=0.0, body=False)
        v, w = vel[:, :3], vel[:, 3:]
    _, a = smoothing.smoothed_derivative(t, v, window=0.0)
    _, alpha = smoothing.smoothed_derivative(t, w, window=0.0)
    return {'t': t, 'p': p, 'q': q, 'v': v, 'w': w, 'a': a, 'alpha': alpha}


def reference_at(trajectories, t, log_t, p=None):
    """
    Sample the trajectory in force at each odometry message, as the controller does.

    Parameters
    ----------
    trajectories : list
        ``(log_t, SampledTrajectory)`` in log-time order; an untimed path
        (:class:`uuv_smc.core.trajectory.polyline.PolylineReference`) is sampled at the measured
        positions ``p`` instead of the stamps.
    t, log_t : ndarray, shape (N,)
        Odometry stamps and log times (s).
    p : ndarray, shape (N, 3), optional
        Measured NED positions (needed by untimed paths only).

    Returns
    -------
    tuple
        ``(index, desired)``: ``index`` (N,) of the trajectory in force (the latest
        received up to the odometry message; ``-1`` before the first one) and
        ``desired``, a dict of NED arrays ``p``, ``q``, ``v``, ``w``, ``a``, ``alpha``
        of shape (N, 3)/(N, 4), sampled at the stamps, NaN where ``index < 0``.

    Notes
    -----
    A trajectory logged at the same time as an odometry message counts as received
    after it: in lockstep simulation both carry the same simulated time, and the
    odometry of a step is published (and answered) before the generator's timer for
    that time fires. Replaying recorded closed loops confirms this order.

    """
    traj_log = np.array([lt for lt, _ in trajectories])
    index = np.searchsorted(traj_log, log_t, side='left') - 1
    n = t.size
    desired = {k: np.full((n, 4 if k == 'q' else 3), np.nan) for k in DESIRED_KEYS}
    for k in np.unique(index[index >= 0]):
        sel = index == k
        traj = trajectories[k][1]
        if getattr(traj, 'geometric', False):
            sampled = traj.sample_many(t[sel], None if p is None else p[sel])
        else:
            sampled = traj.sample_many(t[sel])
        for key in desired:
            desired[key][sel] = np.asarray(sampled[key], dtype=float)
    return index, desired
