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
Braking to rest from a moving start state (free end point), translation and yaw apart.

Used when a new plan cannot start from the current state within the limits
(replanning at speed): the plan then begins by braking, see :func:`brake_then`.
"""

import numpy as np

from uuv_smc.core.geometry.rotations_batch import quat_from_yaw_many
from uuv_smc.core.geometry.rotations_batch import quat_multiply_many
from uuv_smc.core.geometry.state import DesiredState
from uuv_smc.core.trajectory.attitude import split_attitude
from uuv_smc.core.trajectory.quintic import boundaries
from uuv_smc.core.trajectory.quintic import free_end
from uuv_smc.core.trajectory.quintic import least_violating
from uuv_smc.core.trajectory.quintic import min_durations
from uuv_smc.core.trajectory.quintic import poly_state
from uuv_smc.core.trajectory.quintic import quintic_coeffs
from uuv_smc.core.trajectory.reference import assemble
from uuv_smc.core.trajectory.reference import concat

_RELEASE_S = 0.25                  # s, release_accelerations before braking


def first_state(start):
    """
    Return the start's boundary rates for the first segment.

    Parameters
    ----------
    start : DesiredState
        The (validated) start state.

    Returns
    -------
    dict
        ``v0``, ``a0`` (3,) velocity and acceleration, ``yd0``, ``ydd0`` yaw rate and yaw
        acceleration (the z components of ``w`` and ``alpha``).

    """
    return {'v0': start.v.copy(), 'a0': start.a.copy(), 'yd0': float(start.w[2]),
            'ydd0': float(start.alpha[2])}


def set_first(b, first):
    """
    Write the start rates of :func:`first_state` into the first segment of ``b``.

    Parameters
    ----------
    b : dict
        Boundary arrays (:func:`~uuv_smc.core.trajectory.quintic.boundaries`); changed in
        place, nothing when it holds no segment.
    first : dict
        The output of :func:`first_state`.

    """
    if b['p0'].shape[0]:
        b['v0'][0] = first['v0']
        b['a0'][0] = first['a0']
        b['yd0'][0] = first['yd0']
        b['ydd0'][0] = first['ydd0']


def release_accelerations(pattern, start, lim, t_start, psi_hint=None):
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
    psi0, tilt0 = split_attitude(start.q, psi_hint)
    first = first_state(start)
    tau = _RELEASE_S
    b = boundaries(1)
    b['p0'][0], b['v0'][0], b['a0'][0] = start.p, first['v0'], first['a0']
    b['p1'][0] = start.p + first['v0'] * tau + first['a0'] * (tau * tau / 3.0)
    b['v1'][0] = first['v0'] + first['a0'] * (0.5 * tau)
    b['y0'][0], b['yd0'][0], b['ydd0'][0] = psi0, first['yd0'], first['ydd0']
    b['y1'][0] = psi0 + first['yd0'] * tau + first['ydd0'] * (tau * tau / 3.0)
    b['yd1'][0] = first['yd0'] + first['ydd0'] * (0.5 * tau)
    traj = assemble(pattern, lim, t_start, b, np.array([tau]), tilt0[None, :],
                    np.zeros((1, 3)), tilt0)
    psi1 = float(b['y1'][0])
    q1 = quat_multiply_many(quat_from_yaw_many(psi1), tilt0)
    end = DesiredState(p=b['p1'][0], q=q1, v=b['v1'][0],
                       w=(0.0, 0.0, float(b['yd1'][0])))
    return traj, end, psi1


def braking(pattern, start, lim, t_start, psi_hint=None):
    """
    Plan the braking of ``start`` to rest (free end point), translation and yaw apart.

    Each channel gets its own shortest braking quintic (cubic velocity profile); the
    plan has two segments, split where the quicker channel is at rest. A start whose
    braking quintic cannot respect the limits (accelerating outwards near one) is
    first released (:func:`release_accelerations`).

    Returns
    -------
    tuple
        ``(trajectory, p_stop, psi_stop, tilt)``.

    """
    psi0, tilt0 = split_attitude(start.q, psi_hint)
    first = first_state(start)
    bp = boundaries(1)
    bp['p0'][0] = start.p
    bp['free'][0] = True
    bp['v0'][0], bp['a0'][0] = first['v0'], first['a0']
    by = boundaries(1)
    by['free'][0] = True
    by['y0'][0], by['yd0'][0], by['ydd0'][0] = psi0, first['yd0'], first['ydd0']
    pos_moving = np.any(first['v0'] != 0.0) or np.any(first['a0'] != 0.0)
    yaw_moving = first['yd0'] != 0.0 or first['ydd0'] != 0.0
    accelerating = np.any(first['a0'] != 0.0) or first['ydd0'] != 0.0
    if accelerating and ((pos_moving and np.isnan(min_durations(bp, lim)[0])) or
                         (yaw_moving and np.isnan(min_durations(by, lim)[0]))):
        release, end, psi1 = release_accelerations(pattern, start, lim, t_start, psi_hint)
        brake, p_stop, y_stop, tilt = braking(pattern, end, lim, release.t_end, psi1)
        return concat(release, brake), p_stop, y_stop, tilt
    Tp = least_violating(bp, lim) if pos_moving else 0.0
    Ty = least_violating(by, lim) if yaw_moving else 0.0
    p_stop = free_end(start.p, first['v0'], first['a0'], Tp)
    y_stop = float(free_end(psi0, first['yd0'], first['ydd0'], Ty))
    cp = quintic_coeffs(start.p[None], first['v0'][None], first['a0'][None], p_stop[None],
                        np.zeros((1, 3)), np.zeros((1, 3)), np.array([max(Tp, 1e-9)]))[0]
    cy = quintic_coeffs(np.array([[psi0]]), np.array([[first['yd0']]]),
                        np.array([[first['ydd0']]]), np.array([[y_stop]]), np.zeros((1, 1)),
                        np.zeros((1, 1)), np.array([max(Ty, 1e-9)]))[0]
    T1, T2 = sorted((Tp, Ty))
    if T1 < 1e-6 or T2 - T1 < 1e-6:
        splits = [T2]
    else:
        splits = [T1, T2]
    b = boundaries(len(splits))
    t_prev = 0.0
    for k, t_k in enumerate(splits):
        for chan, coef, T_c in (('p', cp, Tp), ('y', cy, Ty)):
            x0, v0, a0 = poly_state(coef, min(t_prev, T_c))
            x1, v1, a1 = poly_state(coef, min(t_k, T_c))
            if chan == 'p':
                b['p0'][k], b['v0'][k], b['a0'][k] = x0, v0, a0
                b['p1'][k], b['v1'][k], b['a1'][k] = x1, v1, a1
            else:
                b['y0'][k], b['yd0'][k], b['ydd0'][k] = x0[0], v0[0], a0[0]
                b['y1'][k], b['yd1'][k], b['ydd1'][k] = x1[0], v1[0], a1[0]
        t_prev = t_k
    set_first(b, first)
    b['p0'][0] = start.p
    b['y0'][0] = psi0
    T = np.diff(np.concatenate([[0.0], splits]))
    tilts = np.tile(tilt0, (len(splits), 1))
    traj = assemble(pattern, lim, t_start, b, T, tilts, np.zeros((len(splits), 3)), tilt0)
    return traj, p_stop, y_stop, tilt0


def brake_then(pattern, start, lim, t_start, plan_rest, psi_hint=None):
    """
    Prepend braking to rest to the plan built by ``plan_rest``.

    Parameters
    ----------
    pattern : str
        Pattern name stored in the plan.
    start : DesiredState
        The moving start state.
    lim : Limits
        Kinematic limits.
    t_start : float
        Absolute time (s) of ``start``.
    plan_rest : callable or None
        ``plan_rest(rest, t1, psi)`` plans from the rest state ``rest`` at time ``t1`` with
        unwrapped yaw ``psi``; ``None``: the plan ends at rest (``hold`` without a target).
    psi_hint : float, optional
        Unwrapped yaw the start's yaw is moved towards (multiples of 2 pi).

    Returns
    -------
    Trajectory
        The braking segments followed by the rest of the plan.

    """
    brake, p_stop, y_stop, tilt0 = braking(pattern, start, lim, t_start, psi_hint)
    if plan_rest is None:
        return brake
    rest = DesiredState(p=p_stop, q=quat_multiply_many(quat_from_yaw_many(y_stop), tilt0))
    return concat(brake, plan_rest(rest, brake.t_end, y_stop))
