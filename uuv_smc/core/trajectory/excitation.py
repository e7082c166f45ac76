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
Excitation reference for system identification (``pattern: excitation``).

Around a start pose the reference moves one degree of freedom at a time (surge, sway,
heave along the start heading's body axes, then roll, pitch, yaw about them) and then all
of them together. Each channel is a windowed multi-sine::

    x(t) = A w(t) sum_k sin(omega_k t + phi_k) / omega_k,   w(t) = sin^4(pi t / T)

with ``K`` frequencies spaced logarithmically from ``bandwidth / 8`` to ``bandwidth``
(the vehicle's expected closed-loop bandwidth, rad/s), Schroeder phases
``phi_k = -pi k (k - 1) / K`` for a low crest factor (Schroeder 1970), and equal velocity
amplitude per component (``1 / omega_k``): the low frequencies sweep the speed range
(damping), the high ones the accelerations (inertia). The window makes every segment
start and end at rest with zero acceleration (``w``, ``w'`` and ``w''`` vanish at both
ends), so the segments join with a continuous acceleration. ``A`` is the largest amplitude
for which the sampled speed, acceleration and excursion stay within ``amplitude`` times
the limits (``max_speed``/``max_accel`` for translation, ``max_yaw_rate``/
``max_yaw_accel`` for rotation, ``max_excursion`` metres, ``max_tilt`` radians of
roll/pitch and :data:`YAW_EXCURSION` radians of yaw). In the joint segment each DOF has
its own frequencies (scaled by ``1 + 0.11 i``) so the channels are uncorrelated, and each
channel has ``1/sqrt(3)`` of the budget of its 3-block.
"""

import math

import numpy as np

from uuv_smc.core.errors import TrajectoryError
from uuv_smc.core.geometry.rotations import quat_from_euler, quat_yaw
from uuv_smc.core.geometry.rotations_batch import quat_rotate_many
from uuv_smc.core.geometry.state import DesiredState
from uuv_smc.core.trajectory.quintic import Limits

__all__ = ['ExcitationTrajectory', 'EXCITATION_DOFS', 'EXCITATION_DEFAULTS']

EXCITATION_DOFS = ('surge', 'sway', 'heave', 'roll', 'pitch', 'yaw')
#: Largest yaw excursion from the start heading (rad): slow yaw components need room to
#: reach speeds at which the (mostly quadratic) yaw damping is measurable.
YAW_EXCURSION = 3.0

#: Defaults of the pattern's parameters (SI units, rad).
EXCITATION_DEFAULTS = {
    'dofs': list(EXCITATION_DOFS), 'segment': 40.0, 'joint': 60.0, 'rest': 3.0,
    'bandwidth': 1.5, 'components': 4, 'amplitude': 0.9, 'max_excursion': 2.0,
    'max_tilt': 0.3,
}


def _channel(T, omegas):
    """Return ``f(tau) -> (x, x', x'')`` of the unit-amplitude windowed multi-sine."""
    K = len(omegas)
    phi = np.array([-math.pi * k * (k - 1) / K for k in range(1, K + 1)])
    omegas = np.asarray(omegas, dtype=float)
    c = 1.0 / omegas
    wT = math.pi / T

    def f(tau):
        tau = np.asarray(tau, dtype=float)
        arg = tau[..., None] * omegas + phi
        s = np.sin(arg) @ c
        sd = np.cos(arg) @ (c * omegas)
        sdd = -(np.sin(arg) @ (c * omegas ** 2))
        sn, cs = np.sin(wT * tau), np.cos(wT * tau)
        w = sn ** 4
        wd = 4.0 * wT * sn ** 3 * cs
        wdd = 4.0 * wT * wT * (3.0 * sn * sn * cs * cs - sn ** 4)
        return w * s, wd * s + w * sd, wdd * s + 2.0 * wd * sd + w * sdd
    return f


class ExcitationTrajectory:
    """
    The excitation reference: ``sample(t) -> DesiredState`` (world NED).

    Parameters
    ----------
    start : DesiredState
        Start pose (its position and yaw; roll and pitch of the start are ignored).
        ``yaw`` (rad, NED), when given, replaces the start yaw as the heading whose body
        axes surge, sway and heave move along; ``yaw_mode`` is ignored.
    limits : uuv_smc.core.trajectory.Limits
        Kinematic limits.
    t_start : float
        Absolute start time (s).
    dofs : sequence of str
        DOFs excited in turn (subset of :data:`EXCITATION_DOFS`, in that order).
    segment : float
        Duration of each single-DOF segment (s).
    joint : float
        Duration of the final all-DOF segment (s); 0 for none.
    rest : float
        Rest at the start pose before each segment (s).
    bandwidth : float
        Highest excitation frequency (rad/s), the expected closed-loop bandwidth.
    components : int
        Number of sines per channel.
    amplitude : float
        Fraction of the limits used, in (0, 1].
    max_excursion : float
        Largest displacement from the start position along one axis (m).
    max_tilt : float
        Largest roll or pitch angle (rad), < 1.2.

    """

    pattern = 'excitation'
    endless = False

    def __init__(self, start, limits, t_start=0.0, **params):
        opts = dict(EXCITATION_DEFAULTS)
        unknown = sorted(set(params) - set(opts) - {'yaw_mode', 'yaw'})
        if unknown:
            raise TrajectoryError(f'excitation: unknown parameter(s) {unknown}')
        opts.update({k: v for k, v in params.items() if k not in ('yaw_mode', 'yaw')})
        self.limits = Limits.from_any(limits)
        dofs = list(opts['dofs'])
        bad = [d for d in dofs if d not in EXCITATION_DOFS]
        if bad or len(set(dofs)) != len(dofs):
            raise TrajectoryError(f'excitation.dofs: expected distinct names of '
                                  f'{EXCITATION_DOFS}, got {dofs}')
        for key in ('segment', 'bandwidth', 'amplitude', 'max_excursion', 'max_tilt'):
            v = float(opts[key])
            if not (math.isfinite(v) and v > 0.0):
                raise TrajectoryError(f'excitation.{key}: must be positive, got {v}')
            opts[key] = v
        for key in ('joint', 'rest'):
            v = float(opts[key])
            if not (math.isfinite(v) and v >= 0.0):
                raise TrajectoryError(f'excitation.{key}: must be >= 0, got {v}')
            opts[key] = v
        if opts['amplitude'] > 1.0:
            raise TrajectoryError(f'excitation.amplitude: must be <= 1, got '
                                  f'{opts["amplitude"]}')
        if opts['max_tilt'] >= 1.2:
            raise TrajectoryError('excitation.max_tilt: must be < 1.2 rad')
        K = int(opts['components'])
        if K < 1 or K != opts['components']:
            raise TrajectoryError('excitation.components: must be a positive integer')
        if not dofs and opts['joint'] == 0.0:
            raise TrajectoryError('excitation: nothing to excite (no dofs, no joint segment)')
        self.options = opts
        self.t_start = float(t_start)
        self._p0 = np.array(start.p, dtype=float)
        self._yaw0 = float(params['yaw']) if 'yaw' in params else quat_yaw(start.q)
        c, s = math.cos(self._yaw0), math.sin(self._yaw0)
        self._Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        wmax = opts['bandwidth']
        base = np.geomspace(wmax / 8.0, wmax, K) if K > 1 else np.array([wmax])
        # segments: (t0, T, {dof: (channel, amplitude)})
        self._segments = []
        t = self.t_start
        for i, d in enumerate(dofs):
            t += opts['rest']
            om = base * (1.0 + 0.05 * i)
            self._segments.append((t, opts['segment'], self._plan(
                {d: om}, opts['segment'], 1.0)))
            t += opts['segment']
        if opts['joint'] > 0.0:
            t += opts['rest']
            chans = {d: base * (1.0 + 0.11 * j) for j, d in enumerate(EXCITATION_DOFS)
                     if d in dofs or not dofs}
            self._segments.append((t, opts['joint'], self._plan(
                chans, opts['joint'], 1.0 / math.sqrt(3.0))))
            t += opts['joint']
        self.t_end = t + opts['rest']
        self.duration = self.t_end - self.t_start

    def _plan(self, chans, T, share):
        lim = self.limits
        frac = self.options['amplitude'] * share
        grid = np.linspace(0.0, T, 4001)
        out = {}
        for d, om in chans.items():
            f = _channel(T, om)
            x, xd, xdd = f(grid)
            px, pv, pa = (float(np.max(np.abs(v))) for v in (x, xd, xdd))
            if d in ('surge', 'sway', 'heave'):
                A = frac * min(lim.max_speed / pv, lim.max_accel / pa,
                               self.options['max_excursion'] / px)
            else:
                A = frac * min(lim.max_yaw_rate / pv, lim.max_yaw_accel / pa)
                if d in ('roll', 'pitch'):
                    A = min(A, frac * self.options['max_tilt'] / px)
                else:
                    A = min(A, frac * YAW_EXCURSION / px)
            # the attitude composition couples the rates a little: keep 10 % margin
            out[d] = (f, A * (1.0 if d in ('surge', 'sway', 'heave') else 0.9))
        return out

    def sample(self, t):
        """Return the :class:`DesiredState` at absolute time ``t`` (s)."""
        out = self.sample_many(np.array([float(t)]))
        return DesiredState(p=out['p'][0], q=out['q'][0], v=out['v'][0], w=out['w'][0],
                            a=out['a'][0], alpha=out['alpha'][0])

    def sample_many(self, ts):
        """
        Sample at many absolute times.

        Returns
        -------
        dict
            ``t`` (N,), ``p``, ``v``, ``a``, ``w``, ``alpha`` (N, 3), ``q`` (N, 4), world
            NED (the format of :meth:`uuv_smc.core.trajectory.Trajectory.sample_many`).

        """
        ts = np.atleast_1d(np.asarray(ts, dtype=float))
        n = len(ts)
        ch = {d: np.zeros((3, n)) for d in EXCITATION_DOFS}   # value, rate, accel
        for t0, T, chans in self._segments:
            m = (ts >= t0) & (ts <= t0 + T)
            if not m.any():
                continue
            for d, (f, A) in chans.items():
                x, xd, xdd = f(ts[m] - t0)
                ch[d][0, m] += A * x
                ch[d][1, m] += A * xd
                ch[d][2, m] += A * xdd
        lin = np.stack([ch['surge'], ch['sway'], ch['heave']], axis=-1)   # (3, n, 3)
        p = self._p0 + lin[0] @ self._Rz.T
        v = lin[1] @ self._Rz.T
        a = lin[2] @ self._Rz.T
        phi, th, psi = ch['roll'], ch['pitch'], ch['yaw']
        q = np.array([quat_from_euler(r, pt, self._yaw0 + y)
                      for r, pt, y in zip(phi[0], th[0], psi[0])]).reshape(n, 4)
        # body rates of ZYX Euler angles (Fossen eq. 2.41) and their derivatives
        sp, cp = np.sin(phi[0]), np.cos(phi[0])
        st, ct = np.sin(th[0]), np.cos(th[0])
        dphi, dth, dpsi = phi[1], th[1], psi[1]
        pb = dphi - dpsi * st
        qb = dth * cp + dpsi * ct * sp
        rb = -dth * sp + dpsi * ct * cp
        pbd = phi[2] - psi[2] * st - dpsi * dth * ct
        qbd = (th[2] * cp - dth * dphi * sp + psi[2] * ct * sp - dpsi * dth * st * sp
               + dpsi * dphi * ct * cp)
        rbd = (-th[2] * sp - dth * dphi * cp + psi[2] * ct * cp - dpsi * dth * st * cp
               - dpsi * dphi * ct * sp)
        wb = np.column_stack([pb, qb, rb])
        wbd = np.column_stack([pbd, qbd, rbd])
        w = quat_rotate_many(q, wb)
        alpha = quat_rotate_many(q, wbd)   # d/dt(R w_b) = R w_b' (since w x w = 0)
        return {'t': ts, 'p': p, 'v': v, 'a': a, 'q': q, 'w': w, 'alpha': alpha}

    def replan(self, pattern, params, t_now, limits=None):
        """Plan a new request from this reference's state at ``t_now`` (no jump)."""
        from uuv_smc.core.trajectory.plan import plan_trajectory
        return plan_trajectory(pattern, params, self.sample(t_now),
                               self.limits if limits is None else limits, t_start=t_now)
