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
An untimed path as a reference: the nearest point of the polyline through its poses.

A ``nav_msgs/Path`` without increasing pose stamps (a planner's or a user's waypoint
list) says where to go but not when. Scored against it, the reference at a measured
position is the closest point of the polyline through the waypoints (world NED), with
the attitude interpolated (slerp) between the two waypoints of that segment and zero
velocity: the error is the cross-track distance, the along-track error is zero by
construction.
"""

import numpy as np

from uuv_smc.core.errors import TrajectoryError
from uuv_smc.core.geometry.rotations_batch import quat_slerp_many

__all__ = ['PolylineReference']

#: Positions projected at once (bounds the (chunk, segments, 3) temporaries).
_CHUNK = 4096


class PolylineReference:
    """
    Nearest-point reference on the polyline through waypoints (world NED).

    Parameters
    ----------
    p : array_like, shape (M, 3)
        Waypoint positions (m), M >= 1.
    q : array_like, shape (M, 4)
        Waypoint attitudes ``[w, x, y, z]`` (unit, body to world).

    Raises
    ------
    TrajectoryError
        Wrong shapes or non-finite values.

    """

    #: sampled by measured position, not by time (see :meth:`sample_many`)
    geometric = True

    def __init__(self, p, q):
        p = np.array(p, dtype=float).reshape(-1, 3)
        q = np.array(q, dtype=float).reshape(-1, 4)
        if p.shape[0] == 0 or q.shape[0] != p.shape[0]:
            raise TrajectoryError(f'a path needs M >= 1 positions and as many attitudes, got '
                                  f'{p.shape[0]} and {q.shape[0]}')
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
            raise TrajectoryError('path poses must be finite')
        q = q / np.linalg.norm(q, axis=1, keepdims=True)
        for i in range(1, q.shape[0]):
            if np.dot(q[i - 1], q[i]) < 0.0:
                q[i] = -q[i]
        self.p = p
        self.q = q

    def __len__(self):
        return self.p.shape[0]

    def nearest(self, x):
        """
        Return the closest polyline points to positions ``x``.

        Parameters
        ----------
        x : array_like, shape (N, 3)
            Positions (m); a row with NaN gives NaN.

        Returns
        -------
        tuple
            ``(segment (N,) int, s (N,) in [0, 1], point (N, 3))``: the segment
            ``[p[i], p[i + 1]]`` and the fraction along it.

        """
        x = np.asarray(x, dtype=float).reshape(-1, 3)
        n = x.shape[0]
        if self.p.shape[0] == 1:
            return np.zeros(n, dtype=int), np.zeros(n), np.repeat(self.p, n, axis=0)
        a = self.p[:-1]
        d = self.p[1:] - a
        dd = np.einsum('ij,ij->i', d, d)
        dd_safe = np.where(dd > 0.0, dd, 1.0)
        seg = np.empty(n, dtype=int)
        frac = np.empty(n)
        for i in range(0, n, _CHUNK):
            xs = x[i:i + _CHUNK, None, :] - a[None, :, :]             # (c, M-1, 3)
            s = np.clip(np.einsum('cmj,mj->cm', xs, d) / dd_safe, 0.0, 1.0)
            s = np.where(dd > 0.0, s, 0.0)
            gap = xs - s[:, :, None] * d[None, :, :]
            dist = np.einsum('cmj,cmj->cm', gap, gap)
            k = np.argmin(np.where(np.isnan(dist), np.inf, dist), axis=1)
            seg[i:i + _CHUNK] = k
            frac[i:i + _CHUNK] = s[np.arange(k.size), k]
        point = a[seg] + frac[:, None] * d[seg]
        point[~np.all(np.isfinite(x), axis=1)] = np.nan
        return seg, frac, point

    def sample_many(self, ts, p=None):
        """
        Sample at measured positions ``p`` (the times ``ts`` only set the count).

        Returns
        -------
        dict
            ``t``, ``p`` (nearest points), ``q`` (slerp on the segment), and zero
            ``v``, ``w``, ``a``, ``alpha``, like
            :meth:`uuv_smc.core.trajectory.sampled.SampledTrajectory.sample_many`.

        Raises
        ------
        TrajectoryError
            If ``p`` is not given.

        """
        ts = np.atleast_1d(np.asarray(ts, dtype=float)).reshape(-1)
        if p is None:
            raise TrajectoryError('an untimed path is sampled at measured positions (p)')
        seg, frac, point = self.nearest(p)
        n = ts.size
        if self.p.shape[0] == 1:
            q = np.repeat(self.q, n, axis=0)
        else:
            q0, q1 = self.q[seg], self.q[seg + 1]
            theta = np.arccos(np.clip(np.einsum('ij,ij->i', q0, q1), -1.0, 1.0))[:, None]
            q = quat_slerp_many(q0, q1, frac[:, None], theta, np.sin(theta))
        zeros = np.zeros((n, 3))
        return {'t': ts, 'p': point, 'q': q, 'v': zeros, 'w': zeros.copy(),
                'a': zeros.copy(), 'alpha': zeros.copy()}
