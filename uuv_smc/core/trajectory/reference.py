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
The planned reference, :class:`Trajectory`, and how it is built from segments.

A plan is a chain of quintic segments in absolute time (translation and yaw
coefficients, a tilt rotation per segment), optionally followed by an endless
pattern (:class:`uuv_smc.core.trajectory.patterns.PatternTail`).
"""

import math

import numpy as np

from uuv_smc.core.geometry.rotations_batch import quat_exp_many
from uuv_smc.core.geometry.rotations_batch import quat_from_yaw_many
from uuv_smc.core.geometry.rotations_batch import quat_multiply_many
from uuv_smc.core.geometry.rotations_batch import quat_rotate_many
from uuv_smc.core.geometry.rotations_batch import rotate_z_many
from uuv_smc.core.geometry.state import DesiredState
from uuv_smc.core.trajectory.quintic import free_end
from uuv_smc.core.trajectory.quintic import quintic_coeffs


E3 = np.array([0.0, 0.0, 1.0])   # the world z axis (down, NED)


class Trajectory:
    """
    A planned reference: piecewise quintic segments, optionally followed by a pattern.

    Use :func:`~uuv_smc.core.trajectory.plan_trajectory` to build one. Attributes:
    ``t_start`` (s, absolute), ``duration`` (s, ``inf`` for endless patterns), ``t_end``,
    ``limits``, ``pattern``.
    Between ``t_start`` and ``t_end`` the state follows the plan; before ``t_start`` it
    is the state at ``t_start``; after the end of a finite plan it holds the final pose
    with zero velocity and acceleration.
    """

    def __init__(self, pattern, limits, t_start, knots, pos, yaw, tilt, rvec, uvec,
                 final_p, final_q, tail=None):
        self.pattern = pattern
        self.limits = limits
        self.t_start = float(t_start)
        self._knots = knots            # (K+1,) absolute knot times
        self._pos = pos                # (K, 6, 3) coefficients in local time
        self._yaw = yaw                # (K, 6)
        self._tilt = tilt              # (K, 4) A_k
        self._rvec = rvec              # (K, 3) r_k, body axis of A_k
        self._uvec = uvec              # (K, 3) u_k = R(A_k) r_k
        self._final_p = final_p
        self._final_q = final_q
        self._tail = tail
        self.t_end = float(knots[-1]) if len(knots) else self.t_start
        self.duration = math.inf if tail is not None else self.t_end - self.t_start

    @property
    def knot_times(self):
        """Absolute times (s) of the segment boundaries (waypoints are knots)."""
        return self._knots.copy()

    @property
    def endless(self):
        """Whether the plan never ends (an endless pattern follows the lead-in)."""
        return self._tail is not None

    def sample(self, t):
        """
        Return the :class:`DesiredState` at absolute time ``t`` (s).

        Parameters
        ----------
        t : float
            Absolute time (s).

        Returns
        -------
        DesiredState
            Pose, velocities and accelerations of the plan (world NED).

        """
        out = self.sample_many(np.array([float(t)]))
        return DesiredState(p=out['p'][0], q=out['q'][0], v=out['v'][0], w=out['w'][0],
                            a=out['a'][0], alpha=out['alpha'][0])

    def sample_many(self, ts):
        """
        Sample at many absolute times at once.

        Returns
        -------
        dict
            ``t`` (N,), ``p``, ``v``, ``a``, ``w``, ``alpha`` (N, 3), ``q`` (N, 4).

        """
        ts = np.atleast_1d(np.asarray(ts, dtype=float))
        n = ts.shape[0]
        out = {'t': ts, 'p': np.empty((n, 3)), 'v': np.zeros((n, 3)), 'a': np.zeros((n, 3)),
               'q': np.empty((n, 4)), 'w': np.zeros((n, 3)), 'alpha': np.zeros((n, 3))}
        K = self._pos.shape[0]
        if K:
            in_seg = ts < self.t_end
        else:
            in_seg = np.zeros(n, dtype=bool)
        after = ~in_seg
        if in_seg.any():
            self._eval_segments(ts[in_seg], in_seg, out)
        if after.any():
            if self._tail is not None:
                self._tail.evaluate(ts[after] - self.t_end, after, out)
            else:
                out['p'][after] = self._final_p
                out['q'][after] = self._final_q
        return out

    def _eval_segments(self, ts, mask, out):
        """
        Write the states of the quintic segments at times ``ts`` into ``out``.

        Position and yaw are Horner evaluations of the segment polynomials; the attitude is
        ``Qz(psi) * A_k * exp(sigma(s) r_k)`` with the smoothstep ``sigma``, the angular velocity
        ``psi_dot e_z + Rz(psi) u_k sigma_dot`` and the angular acceleration its derivative.

        Parameters
        ----------
        ts : ndarray, shape (N,)
            Absolute times (s) before the end of the segments.
        mask : ndarray of bool
            Rows of ``out`` to fill.
        out : dict
            Arrays of :meth:`sample_many`.

        """
        knots = self._knots
        idx = np.clip(np.searchsorted(knots, ts, side='right') - 1, 0, len(knots) - 2)
        T = knots[idx + 1] - knots[idx]
        tau = np.clip(ts - knots[idx], 0.0, T)
        c = self._pos[idx]                                   # (n, 6, 3)
        tb = tau[:, None]
        p = ((((c[:, 5] * tb + c[:, 4]) * tb + c[:, 3]) * tb + c[:, 2]) * tb + c[:, 1]) * tb \
            + c[:, 0]
        v = (((5.0 * c[:, 5] * tb + 4.0 * c[:, 4]) * tb + 3.0 * c[:, 3]) * tb
             + 2.0 * c[:, 2]) * tb + c[:, 1]
        a = ((20.0 * c[:, 5] * tb + 12.0 * c[:, 4]) * tb + 6.0 * c[:, 3]) * tb + 2.0 * c[:, 2]
        y = self._yaw[idx]                                   # (n, 6)
        psi = ((((y[:, 5] * tau + y[:, 4]) * tau + y[:, 3]) * tau + y[:, 2]) * tau
               + y[:, 1]) * tau + y[:, 0]
        psid = (((5.0 * y[:, 5] * tau + 4.0 * y[:, 4]) * tau + 3.0 * y[:, 3]) * tau
                + 2.0 * y[:, 2]) * tau + y[:, 1]
        psidd = ((20.0 * y[:, 5] * tau + 12.0 * y[:, 4]) * tau + 6.0 * y[:, 3]) * tau \
            + 2.0 * y[:, 2]
        s = np.where(T > 0.0, tau / np.where(T > 0.0, T, 1.0), 1.0)
        sig = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
        sigd = 30.0 * s * s * (1.0 - s) ** 2 / T
        sigdd = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (T * T)
        tilt = quat_multiply_many(self._tilt[idx], quat_exp_many(sig[:, None] * self._rvec[idx]))
        q = quat_multiply_many(quat_from_yaw_many(psi), tilt)
        u = rotate_z_many(psi, self._uvec[idx])
        w = psid[:, None] * E3 + u * sigd[:, None]
        alpha = (psidd[:, None] * E3 + u * sigdd[:, None]
                 + (psid * sigd)[:, None] * np.cross(E3, u))
        out['p'][mask] = p
        out['v'][mask] = v
        out['a'][mask] = a
        out['q'][mask] = q
        out['w'][mask] = w
        out['alpha'][mask] = alpha

    def replan(self, pattern, params, t_now, limits=None):
        """
        Plan a new request that starts from this plan's desired state at ``t_now``.

        Parameters
        ----------
        pattern : str
            One of :data:`PATTERNS`.
        params : dict
            Pattern parameters (see :func:`plan_trajectory`).
        t_now : float
            Absolute time (s) at which the new plan takes over.
        limits : Limits or dict, optional
            Defaults to this plan's limits.

        Returns
        -------
        Trajectory
            The new plan; ``p, v, a, q`` and the yaw rate are continuous at ``t_now``.

        """
        from uuv_smc.core.trajectory.plan import plan_trajectory  # plan imports this module
        start = self.sample(t_now)
        return plan_trajectory(pattern, params, start,
                               self.limits if limits is None else limits, t_start=t_now)


def assemble(pattern, lim, t_start, b, T, tilts, rvec, final_q_tilt, tail=None):
    """
    Build a :class:`Trajectory` from boundary arrays and durations.

    Parameters
    ----------
    pattern : str
        Pattern name.
    lim : Limits
        Kinematic limits.
    t_start : float
        Absolute start time (s).
    b : dict
        Boundary arrays (:func:`~uuv_smc.core.trajectory.quintic.boundaries`); with no
        segment, ``final_p`` and ``final_q`` give the pose held.
    T : ndarray, shape (K,)
        Segment durations (s).
    tilts, rvec : ndarray, shape (K, 4), (K, 3)
        Start tilt and tilt rotation vector of every segment
        (:func:`~uuv_smc.core.trajectory.attitude.chain_tilts`).
    final_q_tilt : ndarray, shape (4,)
        Tilt at the end of the last segment.
    tail : PatternTail, optional
        Endless pattern after the segments.

    Returns
    -------
    Trajectory
        The plan; free end points are resolved with
        :func:`~uuv_smc.core.trajectory.quintic.free_end`.

    """
    K = len(T)
    knots = t_start + np.concatenate([[0.0], np.cumsum(T)])
    p1 = np.where(b['free'][:, None], free_end(b['p0'], b['v0'], b['a0'], T[:, None]),
                  b['p1'])
    y1 = np.where(b['free'], free_end(b['y0'], b['yd0'], b['ydd0'], T), b['y1'])
    pos = quintic_coeffs(b['p0'], b['v0'], b['a0'], p1, b['v1'], b['a1'], T)
    yaw = quintic_coeffs(b['y0'][:, None], b['yd0'][:, None], b['ydd0'][:, None],
                         y1[:, None], b['yd1'][:, None], b['ydd1'][:, None], T)[..., 0]
    uvec = quat_rotate_many(tilts, rvec) if K else np.zeros((0, 3))
    if K:
        final_p = p1[-1]
        final_q = quat_multiply_many(quat_from_yaw_many(y1[-1]), final_q_tilt)
    else:
        final_p = b['final_p']
        final_q = b['final_q']
    return Trajectory(pattern, lim, t_start, knots, pos, yaw, tilts, rvec, uvec,
                      final_p, final_q, tail)


def concat(first, later):
    """
    Return the plan ``first`` followed by ``later``.

    Parameters
    ----------
    first, later : Trajectory
        ``later`` starts where and when ``first`` ends.

    Returns
    -------
    Trajectory
        One plan with the segments of both (and the final pose and tail of ``later``).

    """
    if later._pos.shape[0] == 0:
        return first
    return Trajectory(first.pattern, first.limits, first.t_start,
                      np.concatenate([first._knots, later._knots[1:]]),
                      np.concatenate([first._pos, later._pos]),
                      np.concatenate([first._yaw, later._yaw]),
                      np.concatenate([first._tilt, later._tilt]),
                      np.concatenate([first._rvec, later._rvec]),
                      np.concatenate([first._uvec, later._uvec]),
                      later._final_p, later._final_q, later._tail)
