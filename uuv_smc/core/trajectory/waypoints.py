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
The planners: quintic segments through waypoints, and the lead-in onto a pattern.

Knot velocities follow the bisector of the polyline (:func:`knot_speeds`); segment
durations are the shortest feasible ones (:func:`~uuv_smc.core.trajectory.quintic.\
min_durations`); a start that cannot be followed within the limits brakes first
(:func:`~uuv_smc.core.trajectory.braking.brake_then`).
"""

import math

import numpy as np

from uuv_smc.core.errors import TrajectoryError
from uuv_smc.core.geometry.rotations import wrap_angle
from uuv_smc.core.trajectory.attitude import chain_tilts
from uuv_smc.core.trajectory.attitude import split_attitude
from uuv_smc.core.trajectory.braking import brake_then
from uuv_smc.core.trajectory.braking import first_state
from uuv_smc.core.trajectory.braking import set_first
from uuv_smc.core.trajectory.patterns import HeadingTable
from uuv_smc.core.trajectory.patterns import pattern_rate
from uuv_smc.core.trajectory.patterns import PatternTail
from uuv_smc.core.trajectory.quintic import boundaries
from uuv_smc.core.trajectory.quintic import min_durations
from uuv_smc.core.trajectory.reference import assemble


def knot_speeds(P, lim):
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


def tangent_yaws(P, dirs, psi0):
    """
    Return the knot headings of the tangent yaw mode.

    Parameters
    ----------
    P : ndarray, shape (n, 3)
        Knot positions (the start first).
    dirs : ndarray, shape (n, 3)
        Knot directions of :func:`knot_speeds`.
    psi0 : float
        Start yaw (rad, unwrapped).

    Returns
    -------
    ndarray, shape (n,)
        Unwrapped headings: of the knot direction, else of the incoming segment, else
        the previous heading.

    """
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
        yaws[k] = yaws[k - 1] + float(wrap_angle(raw - yaws[k - 1]))
    return yaws


def plan_waypoints(pattern, start, positions, lim, t_start, yaw_mode, yaw_fixed,
                   yaws=None, orientations=None, psi_hint=None):
    """
    Plan quintic segments from ``start`` through ``positions`` to rest.

    Parameters
    ----------
    pattern : str
        Pattern name stored in the plan.
    start : DesiredState
        Validated start state.
    positions : ndarray, shape (N, 3)
        Waypoints (m, NED); each is a knot.
    lim : Limits
        Kinematic limits.
    t_start : float
        Absolute time (s) of ``start``.
    yaw_mode : str
        ``'fixed'``, ``'tangent'`` or ``'waypoint'``.
    yaw_fixed : float
        Yaw of the fixed mode (rad).
    yaws : ndarray, shape (N,), optional
        Per-waypoint yaw (waypoint mode).
    orientations : ndarray, shape (N, 4), optional
        Per-waypoint attitude (waypoint mode; takes precedence over ``yaws``).
    psi_hint : float, optional
        Unwrapped yaw the start's yaw is moved towards.

    Returns
    -------
    Trajectory
        Knots at the waypoints, the shortest feasible segment durations; knot speeds are
        halved where a segment cannot meet the limits, and a start that cannot be
        followed brakes first.

    """
    psi0, tilt0 = split_attitude(start.q, psi_hint)
    P = np.vstack([start.p[None, :], positions])
    n = len(P)
    # Knot attitudes: unwrapped yaw and a tilt quaternion per knot.
    Y = np.empty(n)
    Y[0] = psi0
    A = np.tile(np.array([1.0, 0.0, 0.0, 0.0]), (n, 1))
    A[0] = tilt0
    V, Acc, dirs = knot_speeds(P, lim)
    if yaw_mode == 'tangent':
        Y[:] = tangent_yaws(P, dirs, psi0)
    elif yaw_mode == 'waypoint' and orientations is not None:
        for k in range(1, n):
            Y[k], A[k] = split_attitude(orientations[k - 1], psi_hint=Y[k - 1])
    elif yaw_mode == 'waypoint' and yaws is not None:
        for k in range(1, n):
            Y[k] = Y[k - 1] + float(wrap_angle(yaws[k - 1] - Y[k - 1]))
    else:
        for k in range(1, n):
            Y[k] = Y[k - 1] + float(wrap_angle(yaw_fixed - Y[k - 1]))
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
        b = boundaries(0)
        b['final_p'] = start.p.copy()
        b['final_q'] = start.q.copy()
        return assemble(pattern, lim, t_start, b, np.zeros(0), np.zeros((0, 4)),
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
        tilts, rvec, final_tilt = chain_tilts(A)
    else:
        tilts, rvec, final_tilt = np.zeros((0, 4)), np.zeros((0, 3)), A[0]
    b = boundaries(K)
    b['p0'][:] = P[:-1]
    b['p1'][:] = P[1:]
    b['y0'][:] = Y[:-1]
    b['y1'][:] = Y[1:]
    b['theta'][:] = np.linalg.norm(rvec, axis=1)
    first = first_state(start)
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
        set_first(b, first)
        # Only the segments whose boundary states changed are searched again.
        T[todo] = min_durations({key: val[todo] for key, val in b.items()}, lim)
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
        return brake_then(pattern, start, lim, t_start, lambda rest, t1, psi: plan_waypoints(
            pattern, rest, positions, lim, t1, yaw_mode, yaw_fixed, yaws, orientations, psi),
            psi_hint=psi_hint)
    if np.isnan(T).any():   # pragma: no cover - rest-to-rest interior segments always fit
        raise TrajectoryError('cannot plan the waypoints within the limits')
    return assemble(pattern, lim, t_start, b, T, tilts, rvec, final_tilt)


def plan_pattern(pattern, geometry, start, lim, t_start, speed, yaw_mode, yaw_fixed,
                 psi_hint=None):
    """
    Plan the lead-in quintic from ``start`` onto an endless pattern curve.

    Parameters
    ----------
    pattern : str
        Pattern name.
    geometry : Circle or FigureEight
        The curve.
    start : DesiredState
        Validated start state.
    lim : Limits
        Kinematic limits.
    t_start : float
        Absolute time (s) of ``start``.
    speed : float
        Requested speed on the curve (m/s).
    yaw_mode : str
        ``'tangent'`` (``'waypoint'`` is taken as tangent) or ``'fixed'``.
    yaw_fixed : float
        Yaw of the fixed mode (rad).
    psi_hint : float, optional
        Unwrapped yaw the start's yaw is moved towards.

    Returns
    -------
    Trajectory
        One lead-in segment to the first feasible entry point ahead of the nearest point
        of the curve (matching its velocity, acceleration, yaw, yaw rate and yaw
        acceleration), then the :class:`~uuv_smc.core.trajectory.patterns.PatternTail`.

    Raises
    ------
    TrajectoryError
        No entry point is reachable within the limits from rest.

    """
    if yaw_mode == 'waypoint':
        yaw_mode = 'tangent'
    omega = pattern_rate(geometry, lim, speed, yaw_mode)
    table = HeadingTable(geometry)
    theta = np.linspace(0.0, 2.0 * math.pi, 721)
    pts, d1, _, _ = geometry.evaluate(theta)
    i0 = int(np.argmin(np.linalg.norm(pts - start.p, axis=1)))
    arc_rate = np.linalg.norm(d1, axis=1).mean()
    psi0, tilt0 = split_attitude(start.q, psi_hint)
    vmax = float(np.linalg.norm(d1, axis=1).max() * omega)
    dist = float(np.linalg.norm(pts[i0] - start.p))
    lead = 1.5 * vmax * vmax / lim.max_accel + 0.5 * dist + np.linalg.norm(start.v) * 2.0
    first = first_state(start)
    tilts, rvec, _ = chain_tilts(np.array([tilt0, [1.0, 0.0, 0.0, 0.0]]))
    # Entry candidates: phases ahead of the nearest point, for two lead-in lengths, each
    # a full turn in 24 steps; the first feasible one (least phase advance) is taken.
    steps = np.arange(24) * (2.0 * math.pi / 24.0)
    theta_c = np.concatenate([theta[i0] + lead / arc_rate + steps,
                              theta[i0] + 3.0 * lead / arc_rate + steps])
    tail = PatternTail(geometry, 0.0, omega, yaw_mode, 0.0, 0.0, table)
    p, v, a, _, psi, psid, psidd = tail.kinematics(theta_c)
    if yaw_mode == 'tangent':
        offset = 2.0 * math.pi * np.round((psi0 - psi) / (2.0 * math.pi))
    else:
        offset = np.zeros_like(psi)
        psi = np.full(psi.shape, psi0 + float(wrap_angle(yaw_fixed - psi0)))
    n = len(theta_c)
    b = boundaries(n)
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
    T = min_durations(b, lim)
    ok = np.nonzero(~np.isnan(T))[0]
    if ok.size:
        i = int(ok[0])
        tail.theta0 = float(theta_c[i])
        tail.yaw_offset = float(offset[i])
        tail.yaw_fixed = float(psi[i])
        one = {key: val[i:i + 1] for key, val in b.items()}
        return assemble(pattern, lim, t_start, one, T[i:i + 1], tilts, rvec,
                        np.array([1.0, 0.0, 0.0, 0.0]), tail=tail)
    moving = (np.any(start.v != 0.0) or np.any(start.a != 0.0) or start.w[2] != 0.0
              or start.alpha[2] != 0.0)
    if not moving:
        raise TrajectoryError(
            f'cannot enter the {pattern} within the limits from {start.p.tolist()}: '
            'reduce the speed or enlarge the pattern')
    # Moving too fast towards a bad place: brake first, then plan again from rest.
    return brake_then(pattern, start, lim, t_start, lambda rest, t1, psi: plan_pattern(
        pattern, geometry, rest, lim, t1, speed, yaw_mode, yaw_fixed, psi_hint=psi),
        psi_hint=psi_hint)
