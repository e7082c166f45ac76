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
Reference trajectories: patterns and waypoint plans, smooth and within limits.

Every trajectory is a deterministic function of absolute time ``t`` (s) that returns a
:class:`~uuv_smc.core.state.DesiredState` in the world NED frame.

Method
------
*Translation* is a chain of quintic polynomial segments in time. Segment ``k`` joins the
boundary states ``(p, v, a)`` of its two knots exactly (the quintic Hermite interpolant,
Biagiotti & Melchiorri 2008, sec. 2.1.6), so position, velocity and acceleration are
continuous (C2) at every knot by construction. Waypoints are knots: the path passes
*through* every waypoint (tolerance 0 up to rounding), with the knot velocity along the
bisector of the incoming and outgoing directions, its magnitude reduced with the turning
angle, and zero knot acceleration. The last knot is at rest.

*Time scaling*: the duration of every segment is the smallest one (searched on a
geometric grid, refined by bisection, vectorised over all segments) for which the speed
``|v|``, the acceleration ``|a|``, the angular rate ``|w|`` and the angular acceleration
``|alpha|`` stay below :data:`PLANNING_MARGIN` times the limits on a grid of the segment,
then verified on a six times finer grid (97 points per segment). Paths never backtrack
inside a segment (the progress along the chord stays above its end values). A segment
that cannot meet the limits with its knot speeds has the speeds of its knots halved
(down to zero, rest-to-rest, which is always feasible) -- so the plan is time-optimal
only within this segment structure (100 random waypoints: 0.80 of the rest-to-rest
time).

*Attitude* is ``q = Qz(psi) * A_k * exp(sigma(s) r_k)``: a yaw ``psi(t)`` (quintic with
yaw, yaw rate and yaw acceleration at the knots, so it wraps through +-180 deg without a
jump: ``psi`` is unwrapped, only ``Qz(psi)`` is output) times a roll/pitch ("tilt") part
that turns about a fixed axis with the quintic smoothstep ``sigma`` (rest-to-rest at the
knots). The angular velocity is ``w = psi_dot e_z + Rz(psi) u_k sigma_dot`` with
``u_k = R(A_k) r_k`` and the angular acceleration its exact derivative. Yaw modes:
``fixed`` (a constant yaw), ``tangent`` (the heading of the knot velocity, interpolated
between knots; exact heading of the velocity on the analytic pattern part), ``waypoint``
(per-waypoint yaw, or the full 3D attitude when orientations are given).

*Endless patterns* (circle, helix, figure_eight) are analytic curves ``c(theta)`` run at a
constant phase rate chosen from the limits; a lead-in quintic joins the start state to
an entry point ahead on the curve with the curve's own velocity, acceleration, yaw, yaw
rate and yaw acceleration (a smooth ramp-in, no jump onto the curve).

*Replanning* (:meth:`Trajectory.replan`) starts the new plan from ``self.sample(t_now)``:
position, velocity, acceleration, attitude, yaw rate and yaw acceleration are continuous.
A roll/pitch rate of the old plan at ``t_now`` is not carried over (it is zero at every
knot; only replanning inside a roll/pitch rotation of a full-attitude plan jumps it).
If the new plan's first segment cannot meet the limits from the current state, it begins
by braking to rest (free end point; translation and yaw each with their own shortest
braking quintic) before the first waypoint. Only a start state that itself sits at a
limit while accelerating beyond it can make the braking exceed a limit (it then takes
the least violating duration).

Limits are Euclidean norms of world-frame vectors (:class:`Limits`).
"""

from dataclasses import dataclass
import math

import numpy as np

from uuv_smc.core.errors import TrajectoryError
from uuv_smc.core.rotations import quat_normalize
from uuv_smc.core.state import DesiredState

__all__ = ['Limits', 'PATTERNS', 'YAW_MODES', 'Trajectory', 'make_trajectory',
           'PLANNING_MARGIN']

PATTERNS = ('hold', 'waypoints', 'circle', 'helix', 'lawnmower', 'figure_eight')
YAW_MODES = ('fixed', 'tangent', 'waypoint')

PLANNING_MARGIN = 0.98
"""Fraction of every limit the planner aims at (the verification grid is finite)."""

_S_COARSE = np.linspace(0.0, 1.0, 17)
_S_FINE = np.linspace(0.0, 1.0, 97)
_GRID = np.geomspace(0.02, 20.0, 20)
_BISECT_STEPS = 7
_RELEASE_S = 0.25                  # s, acceleration release before braking (see _release)
_SIGMA_DOT_MAX = 1.875             # max of d sigma / ds for the quintic smoothstep
_SIGMA_DDOT_MAX = 10.0 / math.sqrt(3.0)   # max |d^2 sigma / ds^2| = 5.7735
_E3 = np.array([0.0, 0.0, 1.0])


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
        """Return ``limits`` as :class:`Limits` (``None``: defaults; dict: by field)."""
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


# --------------------------------------------------------------------------- quaternions
# Vectorised helpers over leading axes; the public scalar API is in rotations.py.

def _qmul(a, b):
    a0, a1, a2, a3 = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    b0, b1, b2, b3 = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
                     a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
                     a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
                     a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0], axis=-1)


def _qconj(q):
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def _qz(psi):
    psi = np.asarray(psi, dtype=float)
    z = np.zeros_like(psi)
    return np.stack([np.cos(0.5 * psi), z, z, np.sin(0.5 * psi)], axis=-1)


def _qexp(r):
    """Quaternion of rotation vector(s) ``r`` (..., 3)."""
    angle = np.linalg.norm(r, axis=-1)
    half = 0.5 * angle
    with np.errstate(invalid='ignore', divide='ignore'):
        k = np.where(angle > 1e-12, np.sin(half) / np.where(angle > 1e-12, angle, 1.0), 0.5)
    return np.concatenate([np.cos(half)[..., None], k[..., None] * r], axis=-1)


def _qlog(q):
    """Rotation vector of the shortest rotation represented by ``q`` (sign-free)."""
    q = np.where(q[..., :1] < 0.0, -q, q)
    vn = np.linalg.norm(q[..., 1:], axis=-1)
    angle = 2.0 * np.arctan2(vn, q[..., 0])
    k = np.where(vn > 1e-12, angle / np.where(vn > 1e-12, vn, 1.0), 2.0)
    return k[..., None] * q[..., 1:]


def _qrot(q, v):
    """Rotate vector(s) ``v`` by quaternion(s) ``q`` (``R(q) v``)."""
    w = q[..., :1]
    u = q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def _rotz(psi, v):
    c = np.cos(psi)
    s = np.sin(psi)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1],
                     v[..., 2]], axis=-1)


def _yaw(q):
    w, x, y, z = (float(c) for c in q)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _wrap(angle):
    return (np.asarray(angle) + math.pi) % (2.0 * math.pi) - math.pi


def _split_attitude(q, psi_hint=None):
    """
    Split ``q = Qz(psi) * A`` with ``A`` a roll/pitch part having ``A[0] >= 0``.

    ``psi`` is the ZYX yaw, moved by multiples of 2 pi towards ``psi_hint``; the exact
    sign of ``q`` is kept (``Qz(psi) * A == q``, not ``-q``).
    """
    q = np.asarray(q, dtype=float)
    psi = _yaw(q)
    if psi_hint is not None:
        psi = psi_hint + float(_wrap(psi - psi_hint))
    tilt = _qmul(_qconj(_qz(psi)), q)
    if tilt[0] < 0.0:
        psi += 2.0 * math.pi if (psi_hint is None or psi <= psi_hint) else -2.0 * math.pi
        tilt = _qmul(_qconj(_qz(psi)), q)
    return psi, tilt


# ------------------------------------------------------------------------ quintic tools

def quintic_normalised(x0, v0, a0, x1, v1, a1, T):
    """Return ``C3, C4, C5`` with ``x(s T) = x0 + v0 T s + a0 T^2 s^2 / 2 + C3 s^3 ...``."""
    h = x1 - x0 - v0 * T - 0.5 * a0 * T * T
    dv = (v1 - v0 - a0 * T) * T
    da = (a1 - a0) * T * T
    return (10.0 * h - 4.0 * dv + 0.5 * da, -15.0 * h + 7.0 * dv - da,
            6.0 * h - 3.0 * dv + 0.5 * da)


def _quintic_coeffs(x0, v0, a0, x1, v1, a1, T):
    """Return polynomial coefficients ``(..., 6, d)`` in local time, lowest order first."""
    Tb = T[..., None]
    c3, c4, c5 = quintic_normalised(x0, v0, a0, x1, v1, a1, Tb)
    return np.stack([x0, v0, 0.5 * a0, c3 / Tb ** 3, c4 / Tb ** 4, c5 / Tb ** 5], axis=-2)


def _free_end(x0, v0, a0, T):
    """End point of the braking quintic to rest (cubic velocity profile)."""
    return x0 + v0 * (T / 2.0) + a0 * (T * T / 12.0)


def _feasible(b, T, lim, s_grid):
    """
    Check the limits of every segment for candidate durations.

    ``b`` holds the boundary arrays with segments on axis 0; ``T`` is (K, M). Returns a
    (K, M) boolean array and the (K, M) worst ratio of value to limit.
    """
    K, M = T.shape
    s = s_grid[None, None, :, None]
    Tp = T[:, :, None, None]
    pb = {k: b[k][:, None, None, :] for k in ('p0', 'v0', 'a0', 'p1', 'v1', 'a1')}
    p1 = np.where(b['free'][:, None, None, None], _free_end(pb['p0'], pb['v0'], pb['a0'], Tp),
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
    y1 = np.where(b['free'][:, None, None], _free_end(yb['y0'], yb['yd0'], yb['ydd0'], Ty),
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


def _reference_durations(b, lim):
    """Return a (K,) time scale per segment (rest-to-rest time, braking time)."""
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


def _min_durations(b, lim):
    """
    Return the smallest feasible duration of every segment (nan where none is found).

    Vectorised over segments: a geometric grid around the reference duration, then
    bisection between the last infeasible and the first feasible grid value, then a
    check on a finer grid that lengthens the segment by 1 % steps if needed.
    """
    K = b['p0'].shape[0]
    if K == 0:
        return np.zeros(0)
    ref = _reference_durations(b, lim)
    grid = ref[:, None] * _GRID[None, :]
    ok, _ = _feasible(b, grid, lim, _S_COARSE)
    any_ok = ok.any(axis=1)
    first = np.where(any_ok, ok.argmax(axis=1), 0)
    hi = grid[np.arange(K), first]
    lo = np.where(first > 0, grid[np.arange(K), np.maximum(first - 1, 0)], hi)
    need = any_ok & (first > 0)
    for _ in range(_BISECT_STEPS):
        if not need.any():
            break
        mid = 0.5 * (lo + hi)
        okm, _ = _feasible(b, mid[:, None], lim, _S_COARSE)
        okm = okm[:, 0]
        hi = np.where(need & okm, mid, hi)
        lo = np.where(need & ~okm, mid, lo)
    T = np.where(any_ok, hi, np.nan)
    for _ in range(20):
        _, ratio = _feasible(b, np.where(any_ok, T, 1.0)[:, None], lim, _S_FINE)
        bad = any_ok & (ratio[:, 0] > 1.0 - 1e-9)
        if not bad.any():
            break
        T = np.where(bad, T * 1.01, T)
    else:
        T = np.where(bad, np.nan, T)
    return T


# -------------------------------------------------------------------------- trajectory

class Trajectory:
    """
    A planned reference: piecewise quintic segments, optionally followed by a pattern.

    Use :func:`make_trajectory` to build one. Attributes: ``t_start`` (s, absolute),
    ``duration`` (s, ``inf`` for endless patterns), ``t_end``, ``limits``, ``pattern``.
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
        """Return the :class:`DesiredState` at absolute time ``t`` (s)."""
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
        q = _qmul(_qz(psi), _qmul(self._tilt[idx], _qexp(sig[:, None] * self._rvec[idx])))
        u = _rotz(psi, self._uvec[idx])
        w = psid[:, None] * _E3 + u * sigd[:, None]
        alpha = (psidd[:, None] * _E3 + u * sigdd[:, None]
                 + (psid * sigd)[:, None] * np.cross(_E3, u))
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
            Pattern parameters (see :func:`make_trajectory`).
        t_now : float
            Absolute time (s) at which the new plan takes over.
        limits : Limits or dict, optional
            Defaults to this plan's limits.

        Returns
        -------
        Trajectory
            The new plan; ``p, v, a, q`` and the yaw rate are continuous at ``t_now``.

        """
        start = self.sample(t_now)
        return make_trajectory(pattern, params, start,
                               self.limits if limits is None else limits, t_start=t_now)


class _PatternTail:
    """An analytic periodic curve ``c(theta)`` run at constant phase rate ``omega``."""

    def __init__(self, geometry, theta0, omega, yaw_mode, yaw_fixed, yaw_offset, table):
        self.geometry = geometry
        self.theta0 = theta0
        self.omega = omega
        self.yaw_mode = yaw_mode
        self.yaw_fixed = yaw_fixed
        self.yaw_offset = yaw_offset
        self.table = table

    def kinematics(self, theta):
        """Return p, v, a, jerk and yaw, yaw rate, yaw acceleration at phases ``theta``."""
        p, d1, d2, d3 = self.geometry.evaluate(theta)
        om = self.omega
        v, a, j = d1 * om, d2 * om * om, d3 * om ** 3
        if self.yaw_mode == 'tangent':
            psi, psid, psidd = _heading_kinematics(v, a, j)
            psi = self.table.unwrap(theta, psi) + self.yaw_offset
        else:
            psi = np.full(theta.shape, self.yaw_fixed)
            psid = np.zeros(theta.shape)
            psidd = np.zeros(theta.shape)
        return p, v, a, j, psi, psid, psidd

    def evaluate(self, tau, mask, out):
        theta = self.theta0 + self.omega * tau
        p, v, a, _, psi, psid, psidd = self.kinematics(theta)
        out['p'][mask] = p
        out['v'][mask] = v
        out['a'][mask] = a
        out['q'][mask] = _qz(psi)
        out['w'][mask] = psid[:, None] * _E3
        out['alpha'][mask] = psidd[:, None] * _E3


def _heading_kinematics(v, a, j):
    """Heading of the horizontal velocity and its first two time derivatives."""
    vx, vy, ax, ay, jx, jy = v[:, 0], v[:, 1], a[:, 0], a[:, 1], j[:, 0], j[:, 1]
    n = vx * vx + vy * vy
    num = vx * ay - vy * ax
    psi = np.arctan2(vy, vx)
    psid = num / n
    psidd = ((vx * jy - vy * jx) * n - num * 2.0 * (vx * ax + vy * ay)) / (n * n)
    return psi, psid, psidd


class _HeadingTable:
    """Continuous (unwrapped) heading over the phase, to pick the 2 pi branch."""

    def __init__(self, geometry):
        self.theta = np.linspace(0.0, 2.0 * math.pi, 1441)
        _, d1, d2, d3 = geometry.evaluate(self.theta)
        psi, _, _ = _heading_kinematics(d1, d2, d3)
        self.psi = np.unwrap(psi)
        self.delta = self.psi[-1] - self.psi[0]

    def unwrap(self, theta, psi_wrapped):
        turns = np.floor(theta / (2.0 * math.pi))
        ref = np.interp(theta - turns * 2.0 * math.pi, self.theta, self.psi) \
            + turns * self.delta
        return psi_wrapped + 2.0 * math.pi * np.round((ref - psi_wrapped) / (2.0 * math.pi))


class _Circle:
    """Circle or helix about a vertical axis; ``sense`` +1 is clockwise seen from above."""

    def __init__(self, center, radius, sense, pitch=0.0):
        self.center = center
        self.radius = radius
        self.sense = sense
        self.pitch = pitch

    def evaluate(self, theta):
        r, s = self.radius, self.sense
        c, sn = np.cos(s * theta), np.sin(s * theta)
        z = np.zeros_like(theta)
        kz = self.pitch / (2.0 * math.pi)
        p = self.center + np.stack([r * c, r * sn, kz * theta], axis=-1)
        d1 = np.stack([-r * s * sn, r * s * c, z + kz], axis=-1)
        d2 = np.stack([-r * c, -r * sn, z], axis=-1)
        d3 = np.stack([r * s * sn, -r * s * c, z], axis=-1)
        return p, d1, d2, d3


class _FigureEight:
    """Lemniscate of Gerono: ``x = L/2 sin(theta)``, ``y = W/2 sin(2 theta)``, rotated."""

    def __init__(self, center, length, width, heading):
        self.center = center
        self.hx = 0.5 * length
        self.hy = 0.5 * width
        self.heading = heading

    def evaluate(self, theta):
        hx, hy = self.hx, self.hy
        s1, c1 = np.sin(theta), np.cos(theta)
        s2, c2 = np.sin(2.0 * theta), np.cos(2.0 * theta)
        z = np.zeros_like(theta)
        local = [np.stack([hx * s1, hy * s2, z], axis=-1),
                 np.stack([hx * c1, 2.0 * hy * c2, z], axis=-1),
                 np.stack([-hx * s1, -4.0 * hy * s2, z], axis=-1),
                 np.stack([-hx * c1, -8.0 * hy * c2, z], axis=-1)]
        out = [_rotz(self.heading, x) for x in local]
        out[0] = out[0] + self.center
        return tuple(out)


# ---------------------------------------------------------------------- parameter tools

def _param_float(params, name, default=None, positive=False, nonneg=False):
    value = params.get(name, default)
    if value is None:
        raise TrajectoryError(f'missing pattern parameter {name!r}')
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise TrajectoryError(f'parameter {name!r} must be a number, got {value!r}')
    if not math.isfinite(value):
        raise TrajectoryError(f'parameter {name!r} must be finite, got {value}')
    if positive and value <= 0.0:
        raise TrajectoryError(f'parameter {name!r} must be > 0, got {value}')
    if nonneg and value < 0.0:
        raise TrajectoryError(f'parameter {name!r} must be >= 0, got {value}')
    return value


def _param_array(params, name, shape, default=None):
    value = params.get(name, default)
    if value is None:
        return None
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise TrajectoryError(f'parameter {name!r} must be numeric, got {value!r}')
    if shape[0] == -1:
        if arr.size == 0 or arr.size % int(np.prod(shape[1:])):
            raise TrajectoryError(
                f'parameter {name!r} must hold a multiple of {int(np.prod(shape[1:]))} '
                f'values, got {arr.size}')
        arr = arr.reshape((-1,) + tuple(shape[1:]))
    elif arr.size != int(np.prod(shape)):
        raise TrajectoryError(f'parameter {name!r} must have {int(np.prod(shape))} values, '
                              f'got {arr.size}')
    else:
        arr = arr.reshape(shape)
    if not np.all(np.isfinite(arr)):
        raise TrajectoryError(f'parameter {name!r} must be finite')
    return arr


def _check_start(start):
    if not isinstance(start, DesiredState):
        raise TrajectoryError(f'start must be a DesiredState, got {type(start)}')
    for name in ('p', 'q', 'v', 'w', 'a', 'alpha'):
        if not np.all(np.isfinite(getattr(start, name))):
            raise TrajectoryError(f'start.{name} must be finite')
    try:
        q = quat_normalize(start.q)
    except ValueError as exc:
        raise TrajectoryError(f'start.q: {exc}')
    return DesiredState(p=start.p, q=q, v=start.v, w=start.w, a=start.a, alpha=start.alpha)


# ------------------------------------------------------------------------------ planning

def _boundaries(n):
    return {'p0': np.zeros((n, 3)), 'v0': np.zeros((n, 3)), 'a0': np.zeros((n, 3)),
            'p1': np.zeros((n, 3)), 'v1': np.zeros((n, 3)), 'a1': np.zeros((n, 3)),
            'y0': np.zeros(n), 'yd0': np.zeros(n), 'ydd0': np.zeros(n),
            'y1': np.zeros(n), 'yd1': np.zeros(n), 'ydd1': np.zeros(n),
            'theta': np.zeros(n), 'free': np.zeros(n, dtype=bool)}


def _chain_tilts(A):
    """Return tilt start quaternions (K,4), rotation vectors r_k and end quaternion."""
    A = np.array(A, dtype=float)
    if np.all(A == np.array([1.0, 0.0, 0.0, 0.0])):   # yaw only: no tilt anywhere
        return A[:-1].copy(), np.zeros((len(A) - 1, 3)), A[-1].copy()
    starts = np.empty((len(A) - 1, 4))
    rvec = np.empty((len(A) - 1, 3))
    cur = A[0]
    for k in range(len(A) - 1):
        starts[k] = cur
        rvec[k] = _qlog(_qmul(_qconj(cur), A[k + 1]))
        cur = _qmul(cur, _qexp(rvec[k]))
    return starts, rvec, cur


def _assemble(pattern, lim, t_start, b, T, tilts, rvec, final_q_tilt, tail=None):
    """Build a :class:`Trajectory` from boundary arrays and durations."""
    K = len(T)
    knots = t_start + np.concatenate([[0.0], np.cumsum(T)])
    p1 = np.where(b['free'][:, None], _free_end(b['p0'], b['v0'], b['a0'], T[:, None]),
                  b['p1'])
    y1 = np.where(b['free'], _free_end(b['y0'], b['yd0'], b['ydd0'], T), b['y1'])
    pos = _quintic_coeffs(b['p0'], b['v0'], b['a0'], p1, b['v1'], b['a1'], T)
    yaw = _quintic_coeffs(b['y0'][:, None], b['yd0'][:, None], b['ydd0'][:, None],
                          y1[:, None], b['yd1'][:, None], b['ydd1'][:, None], T)[..., 0]
    uvec = _qrot(tilts, rvec) if K else np.zeros((0, 3))
    if K:
        final_p = p1[-1]
        final_q = _qmul(_qz(y1[-1]), final_q_tilt)
    else:
        final_p = b['final_p']
        final_q = b['final_q']
    return Trajectory(pattern, lim, t_start, knots, pos, yaw, tilts, rvec, uvec,
                      final_p, final_q, tail)


def _knot_speeds(P, lim):
    """
    Heuristic knot velocities and accelerations for the interior knots of polyline ``P``.

    Velocity along the bisector of the incoming and outgoing unit directions; the
    acceleration is centripetal, ``|v|^2 kappa`` with the curvature ``kappa`` of the
    circle through the knot and its neighbours, so waypoints sampled on an arc are
    followed at constant speed. The speed is reduced so that ``|v|^2 kappa`` stays below
    half the acceleration limit and by the factor ``(1 + cos(turn angle)) / 2``.
    """
    n = len(P)
    V = np.zeros((n, 3))
    Acc = np.zeros((n, 3))
    dirs = np.zeros((n, 3))
    if n < 3:
        return V, Acc, dirs
    d_in = P[1:-1] - P[:-2]
    d_out = P[2:] - P[1:-1]
    l_in = np.linalg.norm(d_in, axis=1)
    l_out = np.linalg.norm(d_out, axis=1)
    ok = (l_in > 1e-9) & (l_out > 1e-9)
    e_in = d_in / np.where(ok, l_in, 1.0)[:, None]
    e_out = d_out / np.where(ok, l_out, 1.0)[:, None]
    bis = e_in + e_out
    nb = np.linalg.norm(bis, axis=1)
    cosang = np.clip(np.einsum('ij,ij->i', e_in, e_out), -1.0, 1.0)
    sinang = np.linalg.norm(np.cross(e_in, e_out), axis=1)
    direction = bis / np.where(nb > 1e-9, nb, 1.0)[:, None]
    chord = np.linalg.norm(P[2:] - P[:-2], axis=1)
    kappa = 2.0 * sinang / np.maximum(chord, 1e-9)
    speed = np.minimum(0.9 * lim.max_speed,
                       np.sqrt(0.5 * lim.max_accel / np.maximum(kappa, 1e-9)))
    speed = speed * (1.0 + cosang) / 2.0
    speed = np.where(ok & (nb > 1e-6), speed, 0.0)
    normal = e_out - e_in
    normal = normal - np.einsum('ij,ij->i', normal, direction)[:, None] * direction
    nn = np.linalg.norm(normal, axis=1)
    normal = normal / np.where(nn > 1e-12, nn, 1.0)[:, None]
    V[1:-1] = direction * speed[:, None]
    Acc[1:-1] = normal * (speed * speed * kappa * (nn > 1e-12))[:, None]
    dirs[1:-1] = np.where((nb > 1e-6)[:, None], direction, e_out)
    return V, Acc, dirs


def _tangent_yaws(P, dirs, psi0):
    """Knot headings for the tangent mode: knot direction, else segment direction."""
    n = len(P)
    yaws = np.empty(n)
    yaws[0] = psi0
    for k in range(1, n):
        d = dirs[k] if k < n - 1 else np.zeros(3)
        if math.hypot(d[0], d[1]) < 1e-6:
            d = P[k] - P[k - 1]
        if math.hypot(d[0], d[1]) < 1e-6:
            yaws[k] = yaws[k - 1]
            continue
        raw = math.atan2(d[1], d[0])
        yaws[k] = yaws[k - 1] + float(_wrap(raw - yaws[k - 1]))
    return yaws


def _plan_waypoints(pattern, start, positions, lim, t_start, yaw_mode, yaw_fixed,
                    yaws=None, orientations=None, psi_hint=None):
    """Plan quintic segments from ``start`` through ``positions`` (N, 3) to rest."""
    psi0, tilt0 = _split_attitude(start.q, psi_hint)
    P = np.vstack([start.p[None, :], positions])
    n = len(P)
    # Knot attitudes: unwrapped yaw and a tilt quaternion per knot.
    Y = np.empty(n)
    Y[0] = psi0
    A = np.tile(np.array([1.0, 0.0, 0.0, 0.0]), (n, 1))
    A[0] = tilt0
    V, Acc, dirs = _knot_speeds(P, lim)
    if yaw_mode == 'tangent':
        Y[:] = _tangent_yaws(P, dirs, psi0)
    elif yaw_mode == 'waypoint' and orientations is not None:
        for k in range(1, n):
            Y[k], A[k] = _split_attitude(orientations[k - 1], psi_hint=Y[k - 1])
    elif yaw_mode == 'waypoint' and yaws is not None:
        for k in range(1, n):
            Y[k] = Y[k - 1] + float(_wrap(yaws[k - 1] - Y[k - 1]))
    else:
        for k in range(1, n):
            Y[k] = Y[k - 1] + float(_wrap(yaw_fixed - Y[k - 1]))
    # Drop knots identical to their predecessor in position and attitude.
    moving = (np.linalg.norm(start.v) > 0 or np.linalg.norm(start.a) > 0
              or abs(start.w[2]) > 0 or abs(start.alpha[2]) > 0)
    keep = [0]
    for k in range(1, n):
        j = keep[-1]
        if (np.linalg.norm(P[k] - P[j]) > 1e-9 or abs(Y[k] - Y[j]) > 1e-9
                or np.linalg.norm(A[k] - A[j]) > 1e-9 or (j == 0 and moving)):
            keep.append(k)
    if len(keep) == 1 and not moving:
        b = _boundaries(0)
        b['final_p'] = start.p.copy()
        b['final_q'] = start.q.copy()
        return _assemble(pattern, lim, t_start, b, np.zeros(0), np.zeros((0, 4)),
                         np.zeros((0, 3)), None)
    P, V, Acc, Y, A = P[keep], V[keep], Acc[keep], Y[keep], A[keep]
    V[-1] = 0.0
    Acc[-1] = 0.0
    Yd = np.zeros(len(P))
    if yaw_mode == 'tangent':
        h2 = V[:, 0] ** 2 + V[:, 1] ** 2
        Yd = np.where(h2 > 1e-6, (V[:, 0] * Acc[:, 1] - V[:, 1] * Acc[:, 0])
                      / np.maximum(h2, 1e-6), 0.0)
    n = len(P)
    K = n - 1
    if K:
        tilts, rvec, final_tilt = _chain_tilts(A)
    else:
        tilts, rvec, final_tilt = np.zeros((0, 4)), np.zeros((0, 3)), A[0]
    b = _boundaries(K)
    b['p0'][:] = P[:-1]
    b['p1'][:] = P[1:]
    b['y0'][:] = Y[:-1]
    b['y1'][:] = Y[1:]
    b['theta'][:] = np.linalg.norm(rvec, axis=1)
    first = _first_state(start)
    speeds_scale = np.ones(n)
    T = np.full(K, np.nan)
    todo = np.arange(K)
    for _ in range(8):
        f = speeds_scale[:, None]
        b['v0'][:] = (V * f)[:-1]
        b['v1'][:] = (V * f)[1:]
        b['a0'][:] = (Acc * f * f)[:-1]
        b['a1'][:] = (Acc * f * f)[1:]
        b['yd0'][:] = (Yd * speeds_scale)[:-1]
        b['yd1'][:] = (Yd * speeds_scale)[1:]
        _set_first(b, first)
        # Only the segments whose boundary states changed are searched again.
        T[todo] = _min_durations({key: val[todo] for key, val in b.items()}, lim)
        bad = np.nonzero(np.isnan(T))[0]
        if not bad.size:
            break
        changed = set()
        for k in bad:
            for j in (k, k + 1):
                if 0 < j < n - 1 and speeds_scale[j] > 0.0:
                    speeds_scale[j] = 0.0 if speeds_scale[j] < 0.05 else speeds_scale[j] * 0.5
                    changed.update((j - 1, j))
        if not changed:
            break
        todo = np.array(sorted(changed), dtype=int)
    if np.isnan(T[0]):
        return _brake_then(pattern, start, lim, t_start, lambda rest, t1, psi: _plan_waypoints(
            pattern, rest, positions, lim, t1, yaw_mode, yaw_fixed, yaws, orientations, psi),
            psi_hint=psi_hint)
    if np.isnan(T).any():   # pragma: no cover - rest-to-rest interior segments always fit
        raise TrajectoryError('cannot plan the waypoints within the limits')
    return _assemble(pattern, lim, t_start, b, T, tilts, rvec, final_tilt)


def _first_state(start):
    return {'v0': start.v.copy(), 'a0': start.a.copy(), 'yd0': float(start.w[2]),
            'ydd0': float(start.alpha[2])}


def _set_first(b, first):
    if b['p0'].shape[0]:
        b['v0'][0] = first['v0']
        b['a0'][0] = first['a0']
        b['yd0'][0] = first['yd0']
        b['ydd0'][0] = first['ydd0']


def _least_violating(b, lim):
    """Smallest feasible duration, else the grid duration that violates the least."""
    T = _min_durations(b, lim)
    if np.isnan(T[0]):
        # The start state cannot be braked within the limits (it is at a limit and
        # accelerating beyond it): take the least violating duration.
        grid = _reference_durations(b, lim)[:, None] * _GRID[None, :]
        _, ratio = _feasible(b, grid, lim, _S_FINE)
        T = grid[:, int(np.argmin(ratio[0]))]
    return float(T[0])


def _poly_state(c, tau):
    """Value, first and second derivative of coefficient rows ``c`` (6, d) at ``tau``."""
    k = np.arange(6)
    tk = tau ** np.maximum(k - 2, 0)
    x = sum(c[i] * tau ** i for i in range(6))
    v = sum(i * c[i] * tau ** (i - 1) for i in range(1, 6))
    a = sum(i * (i - 1) * c[i] * tk[i] for i in range(2, 6))
    return x, v, a


def _concat(first, later):
    """Return ``first`` followed by ``later`` (which starts where ``first`` ends)."""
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


def _release(pattern, start, lim, t_start, psi_hint=None):
    """
    Ramp the start's accelerations linearly to zero over :data:`_RELEASE_S`.

    The segment is the cubic ``a(t) = a0 (1 - t/tau)`` (translation and yaw): velocity
    changes by ``a0 tau / 2`` only, so a start accelerating outwards near a limit stays
    within it, and braking from the end state (zero acceleration) is monotone. Used when
    no single braking quintic from ``start`` respects the limits.

    Returns
    -------
    tuple
        ``(trajectory, end_state, psi_end)``.

    """
    psi0, tilt0 = _split_attitude(start.q, psi_hint)
    first = _first_state(start)
    tau = _RELEASE_S
    b = _boundaries(1)
    b['p0'][0], b['v0'][0], b['a0'][0] = start.p, first['v0'], first['a0']
    b['p1'][0] = start.p + first['v0'] * tau + first['a0'] * (tau * tau / 3.0)
    b['v1'][0] = first['v0'] + first['a0'] * (0.5 * tau)
    b['y0'][0], b['yd0'][0], b['ydd0'][0] = psi0, first['yd0'], first['ydd0']
    b['y1'][0] = psi0 + first['yd0'] * tau + first['ydd0'] * (tau * tau / 3.0)
    b['yd1'][0] = first['yd0'] + first['ydd0'] * (0.5 * tau)
    traj = _assemble(pattern, lim, t_start, b, np.array([tau]), tilt0[None, :],
                     np.zeros((1, 3)), tilt0)
    psi1 = float(b['y1'][0])
    end = DesiredState(p=b['p1'][0], q=_qmul(_qz(psi1), tilt0), v=b['v1'][0],
                       w=(0.0, 0.0, float(b['yd1'][0])))
    return traj, end, psi1


def _braking(pattern, start, lim, t_start, psi_hint=None):
    """
    Plan the braking of ``start`` to rest (free end point), translation and yaw apart.

    Each channel gets its own shortest braking quintic (cubic velocity profile); the
    plan has two segments, split where the quicker channel is at rest. A start whose
    braking quintic cannot respect the limits (accelerating outwards near one) is
    first released (:func:`_release`).

    Returns
    -------
    tuple
        ``(trajectory, p_stop, psi_stop, tilt)``.

    """
    psi0, tilt0 = _split_attitude(start.q, psi_hint)
    first = _first_state(start)
    bp = _boundaries(1)
    bp['p0'][0] = start.p
    bp['free'][0] = True
    bp['v0'][0], bp['a0'][0] = first['v0'], first['a0']
    by = _boundaries(1)
    by['free'][0] = True
    by['y0'][0], by['yd0'][0], by['ydd0'][0] = psi0, first['yd0'], first['ydd0']
    pos_moving = np.any(first['v0'] != 0.0) or np.any(first['a0'] != 0.0)
    yaw_moving = first['yd0'] != 0.0 or first['ydd0'] != 0.0
    accelerating = np.any(first['a0'] != 0.0) or first['ydd0'] != 0.0
    if accelerating and ((pos_moving and np.isnan(_min_durations(bp, lim)[0])) or
                         (yaw_moving and np.isnan(_min_durations(by, lim)[0]))):
        release, end, psi1 = _release(pattern, start, lim, t_start, psi_hint)
        brake, p_stop, y_stop, tilt = _braking(pattern, end, lim, release.t_end, psi1)
        return _concat(release, brake), p_stop, y_stop, tilt
    Tp = _least_violating(bp, lim) if pos_moving else 0.0
    Ty = _least_violating(by, lim) if yaw_moving else 0.0
    p_stop = _free_end(start.p, first['v0'], first['a0'], Tp)
    y_stop = float(_free_end(psi0, first['yd0'], first['ydd0'], Ty))
    cp = _quintic_coeffs(start.p[None], first['v0'][None], first['a0'][None], p_stop[None],
                         np.zeros((1, 3)), np.zeros((1, 3)), np.array([max(Tp, 1e-9)]))[0]
    cy = _quintic_coeffs(np.array([[psi0]]), np.array([[first['yd0']]]),
                         np.array([[first['ydd0']]]), np.array([[y_stop]]), np.zeros((1, 1)),
                         np.zeros((1, 1)), np.array([max(Ty, 1e-9)]))[0]
    T1, T2 = sorted((Tp, Ty))
    if T1 < 1e-6 or T2 - T1 < 1e-6:
        splits = [T2]
    else:
        splits = [T1, T2]
    b = _boundaries(len(splits))
    t_prev = 0.0
    for k, t_k in enumerate(splits):
        for chan, coef, T_c in (('p', cp, Tp), ('y', cy, Ty)):
            x0, v0, a0 = _poly_state(coef, min(t_prev, T_c))
            x1, v1, a1 = _poly_state(coef, min(t_k, T_c))
            if chan == 'p':
                b['p0'][k], b['v0'][k], b['a0'][k] = x0, v0, a0
                b['p1'][k], b['v1'][k], b['a1'][k] = x1, v1, a1
            else:
                b['y0'][k], b['yd0'][k], b['ydd0'][k] = x0[0], v0[0], a0[0]
                b['y1'][k], b['yd1'][k], b['ydd1'][k] = x1[0], v1[0], a1[0]
        t_prev = t_k
    _set_first(b, first)
    b['p0'][0] = start.p
    b['y0'][0] = psi0
    T = np.diff(np.concatenate([[0.0], splits]))
    tilts = np.tile(tilt0, (len(splits), 1))
    traj = _assemble(pattern, lim, t_start, b, T, tilts, np.zeros((len(splits), 3)), tilt0)
    return traj, p_stop, y_stop, tilt0


def _brake_then(pattern, start, lim, t_start, plan_rest, psi_hint=None):
    """Prepend braking to rest; ``plan_rest(rest, t1, psi)`` plans what follows."""
    brake, p_stop, y_stop, tilt0 = _braking(pattern, start, lim, t_start, psi_hint)
    if plan_rest is None:
        return brake
    rest = DesiredState(p=p_stop, q=_qmul(_qz(y_stop), tilt0))
    return _concat(brake, plan_rest(rest, brake.t_end, y_stop))


def _pattern_rate(geometry, lim, speed, yaw_mode):
    """Largest phase rate with speed <= ``speed`` and every limit met (with margin)."""
    theta = np.linspace(0.0, 2.0 * math.pi, 1441)
    _, d1, d2, d3 = geometry.evaluate(theta)
    m = PLANNING_MARGIN
    n1 = np.linalg.norm(d1, axis=1).max()
    n2 = np.linalg.norm(d2, axis=1).max()
    rates = [min(speed, m * lim.max_speed) / n1, math.sqrt(m * lim.max_accel / n2)]
    if yaw_mode == 'tangent':
        _, yd, ydd = _heading_kinematics(d1, d2, d3)
        rates.append(m * lim.max_yaw_rate / max(np.abs(yd).max(), 1e-12))
        rates.append(math.sqrt(m * lim.max_yaw_accel / max(np.abs(ydd).max(), 1e-12)))
    return min(rates)


def _plan_pattern(pattern, geometry, start, lim, t_start, speed, yaw_mode, yaw_fixed,
                  psi_hint=None):
    """Lead-in quintic from ``start`` to an entry point ahead on ``geometry``."""
    if yaw_mode == 'waypoint':
        yaw_mode = 'tangent'
    omega = _pattern_rate(geometry, lim, speed, yaw_mode)
    table = _HeadingTable(geometry)
    theta = np.linspace(0.0, 2.0 * math.pi, 721)
    pts, d1, _, _ = geometry.evaluate(theta)
    i0 = int(np.argmin(np.linalg.norm(pts - start.p, axis=1)))
    arc_rate = np.linalg.norm(d1, axis=1).mean()
    psi0, tilt0 = _split_attitude(start.q, psi_hint)
    vmax = float(np.linalg.norm(d1, axis=1).max() * omega)
    dist = float(np.linalg.norm(pts[i0] - start.p))
    lead = 1.5 * vmax * vmax / lim.max_accel + 0.5 * dist + np.linalg.norm(start.v) * 2.0
    first = _first_state(start)
    tilts, rvec, _ = _chain_tilts(np.array([tilt0, [1.0, 0.0, 0.0, 0.0]]))
    # Entry candidates: phases ahead of the nearest point, for two lead-in lengths, each
    # a full turn in 24 steps; the first feasible one (least phase advance) is taken.
    steps = np.arange(24) * (2.0 * math.pi / 24.0)
    theta_c = np.concatenate([theta[i0] + lead / arc_rate + steps,
                              theta[i0] + 3.0 * lead / arc_rate + steps])
    tail = _PatternTail(geometry, 0.0, omega, yaw_mode, 0.0, 0.0, table)
    p, v, a, _, psi, psid, psidd = tail.kinematics(theta_c)
    if yaw_mode == 'tangent':
        offset = 2.0 * math.pi * np.round((psi0 - psi) / (2.0 * math.pi))
    else:
        offset = np.zeros_like(psi)
        psi = np.full(psi.shape, psi0 + float(_wrap(yaw_fixed - psi0)))
    n = len(theta_c)
    b = _boundaries(n)
    b['p0'][:] = start.p
    b['p1'][:] = p
    b['v1'][:] = v
    b['a1'][:] = a
    b['y0'][:] = psi0
    b['y1'][:] = psi + offset
    b['yd1'][:] = psid
    b['ydd1'][:] = psidd
    b['theta'][:] = np.linalg.norm(rvec[0])
    b['v0'][:] = first['v0']
    b['a0'][:] = first['a0']
    b['yd0'][:] = first['yd0']
    b['ydd0'][:] = first['ydd0']
    T = _min_durations(b, lim)
    ok = np.nonzero(~np.isnan(T))[0]
    if ok.size:
        i = int(ok[0])
        tail.theta0 = float(theta_c[i])
        tail.yaw_offset = float(offset[i])
        tail.yaw_fixed = float(psi[i])
        one = {key: val[i:i + 1] for key, val in b.items()}
        return _assemble(pattern, lim, t_start, one, T[i:i + 1], tilts, rvec,
                         np.array([1.0, 0.0, 0.0, 0.0]), tail=tail)
    moving = (np.any(start.v != 0.0) or np.any(start.a != 0.0) or start.w[2] != 0.0
              or start.alpha[2] != 0.0)
    if not moving:
        raise TrajectoryError(
            f'cannot enter the {pattern} within the limits from {start.p.tolist()}: '
            'reduce the speed or enlarge the pattern')
    # Moving too fast towards a bad place: brake first, then plan again from rest.
    return _brake_then(pattern, start, lim, t_start, lambda rest, t1, psi: _plan_pattern(
        pattern, geometry, rest, lim, t1, speed, yaw_mode, yaw_fixed, psi_hint=psi),
        psi_hint=psi_hint)


def _lawnmower_points(params, start, yaw0):
    rows = int(_param_float(params, 'rows', 4, positive=True))
    if rows != _param_float(params, 'rows', 4):
        raise TrajectoryError("parameter 'rows' must be an integer")
    length = _param_float(params, 'row_length', 20.0, positive=True)
    spacing = _param_float(params, 'row_spacing', 5.0, positive=True)
    radius = _param_float(params, 'turn_radius', 0.5 * spacing, positive=True)
    if radius > 0.5 * spacing + 1e-9:
        raise TrajectoryError(
            f"parameter 'turn_radius' ({radius}) must be <= row_spacing / 2 ({spacing / 2})")
    heading = _param_float(params, 'heading', yaw0)
    side = params.get('side', 'right')
    if side not in ('right', 'left'):
        raise TrajectoryError(f"parameter 'side' must be right or left, got {side!r}")
    sgn = 1.0 if side == 'right' else -1.0
    origin = _param_array(params, 'origin', (3,), default=start.p)
    pts = [np.array([0.0, 0.0])]
    n_arc = 4   # points per quarter circle (22.5 deg steps)
    for i in range(rows):
        y = sgn * i * spacing
        direction = 1.0 if i % 2 == 0 else -1.0
        x_end = length if direction > 0 else 0.0
        pts.append(np.array([x_end, y]))
        if i == rows - 1:
            break
        # Turn: quarter circle, straight, quarter circle, towards the next row.
        cx = x_end
        c1 = np.array([cx, y + sgn * radius])
        for j in range(1, n_arc + 1):
            ang = j * (math.pi / 2.0) / n_arc
            pts.append(c1 + np.array([direction * radius * math.sin(ang),
                                      -sgn * radius * math.cos(ang)]))
        y_next = sgn * (i + 1) * spacing
        c2 = np.array([cx, y_next - sgn * radius])
        if abs(spacing - 2.0 * radius) > 1e-9:
            pts.append(c2 + np.array([direction * radius, 0.0]))
        for j in range(1, n_arc + 1):
            ang = math.pi / 2.0 + j * (math.pi / 2.0) / n_arc
            pts.append(c2 + np.array([direction * radius * math.sin(ang),
                                      -sgn * radius * math.cos(ang)]))
    local = np.array(pts)
    xy = np.column_stack([local, np.zeros(len(local))])
    world = _rotz(heading, xy) + origin
    return world[1:] if np.linalg.norm(world[0] - start.p) < 1e-9 else world


def make_trajectory(pattern, params, start, limits=None, t_start=0.0):
    """
    Plan a trajectory.

    Parameters
    ----------
    pattern : str
        One of :data:`PATTERNS`.
    params : dict
        Pattern parameters (world NED, SI units, angles in rad). Common: ``yaw_mode``
        (:data:`YAW_MODES`; default ``tangent`` for circle/helix/figure_eight/lawnmower,
        ``waypoint`` for waypoints/hold), ``yaw`` (fixed yaw, default the start yaw).

        * ``hold``: ``position`` (3,), ``orientation`` (4,) or ``yaw``; default: stop
          smoothly and hold where the start state comes to rest.
        * ``waypoints``: ``positions`` (N, 3); optional ``yaws`` (N,) or
          ``orientations`` (N, 4) used in the ``waypoint`` yaw mode.
        * ``circle`` / ``helix``: ``radius``; optional ``center`` (3,) (default: the
          start lies on the circle, heading along it), ``speed`` (m/s, default the
          speed limit), ``clockwise`` (seen from above, default true); helix: ``pitch``
          (m of depth per turn, positive descends).
        * ``figure_eight``: ``length``, ``width``; optional ``center`` (default the
          start), ``heading`` (of the long axis, default the start yaw), ``speed``.
        * ``lawnmower``: ``rows``, ``row_length``, ``row_spacing``, ``turn_radius``
          (<= spacing / 2), optional ``heading``, ``origin``, ``side`` (right/left).
    start : DesiredState
        State the plan starts from (use the current desired state when replanning).
    limits : Limits or dict, optional
        Kinematic limits (defaults of :class:`Limits`).
    t_start : float
        Absolute time (s) of the start state.

    Returns
    -------
    Trajectory
        The plan.

    Raises
    ------
    TrajectoryError
        Unknown pattern or yaw mode, missing or invalid parameters, invalid limits.

    """
    lim = Limits.from_any(limits)
    if pattern not in PATTERNS:
        raise TrajectoryError(f'pattern must be one of {PATTERNS}, got {pattern!r}')
    if not isinstance(params, dict):
        raise TrajectoryError(f'params must be a dict, got {type(params)}')
    t_start = float(t_start)
    if not math.isfinite(t_start):
        raise TrajectoryError(f't_start must be finite, got {t_start}')
    start = _check_start(start)
    default_mode = 'waypoint' if pattern in ('hold', 'waypoints') else 'tangent'
    yaw_mode = params.get('yaw_mode', default_mode)
    if yaw_mode not in YAW_MODES:
        raise TrajectoryError(f'yaw_mode must be one of {YAW_MODES}, got {yaw_mode!r}')
    psi0 = _yaw(start.q)
    yaw_fixed = _param_float(params, 'yaw', psi0)
    if pattern == 'hold':
        pos = _param_array(params, 'position', (3,))
        ori = _param_array(params, 'orientation', (4,))
        if ori is not None:
            ori = _unit(ori, 'orientation')
        if pos is None and ori is None and 'yaw' not in params:
            moving = (np.linalg.norm(start.v) > 0 or np.linalg.norm(start.a) > 0
                      or abs(start.w[2]) > 0 or abs(start.alpha[2]) > 0)
            if not moving:
                return _plan_waypoints(pattern, start, start.p[None, :], lim, t_start,
                                       'fixed', psi0)
            return _brake_then(pattern, start, lim, t_start, None)
        pos = start.p if pos is None else pos
        mode = 'waypoint' if ori is not None else 'fixed'
        return _plan_waypoints(pattern, start, pos[None, :], lim, t_start, mode, yaw_fixed,
                               orientations=None if ori is None else ori[None, :])
    if pattern == 'waypoints':
        positions = _param_array(params, 'positions', (-1, 3))
        if positions is None:
            raise TrajectoryError("missing pattern parameter 'positions'")
        yaws = _param_array(params, 'yaws', (len(positions),))
        ori = _param_array(params, 'orientations', (len(positions), 4))
        if ori is not None:
            ori = np.array([_unit(o, f'orientations[{i}]') for i, o in enumerate(ori)])
        if yaw_mode == 'waypoint' and yaws is None and ori is None:
            yaw_mode = 'fixed'
        return _plan_waypoints(pattern, start, positions, lim, t_start, yaw_mode, yaw_fixed,
                               yaws=yaws, orientations=ori)
    if pattern == 'lawnmower':
        points = _lawnmower_points(params, start, psi0)
        mode = 'tangent' if yaw_mode == 'waypoint' else yaw_mode
        return _plan_waypoints(pattern, start, points, lim, t_start, mode, yaw_fixed)
    speed = _param_float(params, 'speed', lim.max_speed, positive=True)
    if pattern in ('circle', 'helix'):
        radius = _param_float(params, 'radius', 5.0, positive=True)
        sense = 1.0 if bool(params.get('clockwise', True)) else -1.0
        pitch = _param_float(params, 'pitch', 1.0) if pattern == 'helix' else 0.0
        center = _param_array(params, 'center', (3,))
        if center is None:
            side = psi0 + sense * math.pi / 2.0
            center = start.p + radius * np.array([math.cos(side), math.sin(side), 0.0])
        # Phase origin: the point of the circle at depth center[2] on the x axis.
        geometry = _Circle(center, radius, sense, pitch)
    else:
        length = _param_float(params, 'length', 10.0, positive=True)
        width = _param_float(params, 'width', 5.0, positive=True)
        heading = _param_float(params, 'heading', psi0)
        center = _param_array(params, 'center', (3,), default=start.p)
        geometry = _FigureEight(center, length, width, heading)
    return _plan_pattern(pattern, geometry, start, lim, t_start, speed, yaw_mode, yaw_fixed)


def _unit(q, name):
    n = float(np.linalg.norm(q))
    if n < 1e-6:
        raise TrajectoryError(f'{name} must be a non-zero quaternion')
    return np.asarray(q, dtype=float) / n
