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
Bounded approach: the reference velocity a controller asks for stays within reach.

Far from the reference (a step of tens of metres, a half-turn of yaw) the surface of
theory eq. 3.1 asks for the reference velocity ``nu_r = nu + s = nu_d + 2 Lambda e +
Lambda^2 z``, tens of metres per second, which no thruster can deliver. The wrench then
saturates for the whole approach, the body-frame error of tens of metres turns every
degree of roll or pitch into a lateral demand at full thrust, and the attitude is lost
(issue 16, docs/theory.md sec. 7). Here the translation of ``nu_r`` is bounded inside
the ellipsoid ``sum_i (nu_r_i / v_max_i)^2 <= 1`` (i = surge, sway, heave),

    nu_r' = nu_r / max(1, ||W^-1 nu_r||),  W = diag(v_max),

and the yaw rate by ``v_max[5]`` (roll and pitch never), with the exact time derivative
(the feed-forward of eq. 3.3), so that the law tracks a reference velocity the vehicle
can fly without saturating. Inside the ellipsoid the law is unchanged, to the bit.
``v_max`` is a fraction of the nominal model's thrust-limited speed along each DOF
(:func:`thrust_limited_speeds`), or given per DOF.

Inside the ellipsoid a linear law brakes only when the error is already small: entering
its linear range at the top speed, it asks for more deceleration than the thrusters give
and overshoots. So the error-driven part ``f`` of ``nu_r`` (``2 Lambda e_p``, or
``Kd^-1 Kp e_p`` of the PID) is first held within the braking profile

    ||f|| <= sqrt(2 a ||e_p||),

the speed from which the deceleration ``a`` stops the vehicle within ``||e_p||``
(:func:`uuv_smc.core.control.bounds.brake_velocity`; ``a`` per DOF from
:func:`braking_decelerations`, combined along ``e_p`` as an ellipsoid). Its demand is at
most ``2 a`` along the whole approach (docs/theory.md sec. 7.3), so ``a`` is half the
thrust-limited deceleration by default (``braking_fraction``).
"""

import math

import numpy as np

from uuv_smc.core.control.bounds import bound_velocity
from uuv_smc.core.control.ops import SCALAR

__all__ = ['thrust_limited_speeds', 'velocity_bound', 'braking_decelerations',
           'yaw_braking_deceleration', 'bound_reference_velocity']


def thrust_limited_speeds(model, wrench_limits):
    """
    Return the steady speed along each DOF at which the damping takes the whole thrust.

    Solves ``D_lin[i, i] v + d_quad[i] v^2 = tau_max_i - |g_i|`` for ``v >= 0``, per DOF,
    with the nominal damping (Fossen eq. 6.3; off-diagonal damping ignored) and the
    restoring force at level attitude (the heave needs ``|W - B|`` of its thrust).

    Parameters
    ----------
    model : uuv_smc.core.model.dynamics.VehicleModel
        The nominal model.
    wrench_limits : array_like, shape (6,)
        Per-axis wrench bound (N, N m); ``inf`` gives an infinite speed.

    Returns
    -------
    ndarray, shape (6,)
        Speeds (m/s for surge, sway, heave; rad/s for roll, pitch, yaw); ``inf`` where
        the axis has no limit or no damping, or cannot even hold the restoring force
        (nothing to bound there).

    """
    lim = np.asarray(wrench_limits, dtype=float)
    lin = np.diag(np.asarray(model.D_lin, dtype=float))
    quad = np.asarray(model.d_quad, dtype=float)
    g0 = np.abs(model.g(np.array((1.0, 0.0, 0.0, 0.0))))
    out = np.empty(6)
    for i in range(6):
        f = lim[i] - g0[i]
        if not math.isfinite(f):
            out[i] = math.inf
            continue
        if f <= 0.0:
            out[i] = math.inf
            continue
        a, b = float(lin[i]), float(quad[i])
        if b > 0.0:
            out[i] = (-a + math.sqrt(a * a + 4.0 * b * f)) / (2.0 * b)
        elif a > 0.0:
            out[i] = f / a
        else:
            out[i] = math.inf
    return out


def velocity_bound(model, wrench_limits, fraction, velocity_limit):
    """
    Return the per-DOF bound ``v_max`` of the reference velocity, or None when off.

    Parameters
    ----------
    model : uuv_smc.core.model.dynamics.VehicleModel
        The nominal model.
    wrench_limits : array_like, shape (6,)
        Per-axis wrench bound (N, N m).
    fraction : float
        Fraction of the thrust-limited speed used where ``velocity_limit`` is 0;
        0 turns the bound off (None is returned).
    velocity_limit : array_like, shape (6,)
        Explicit bound per DOF (m/s, rad/s); 0 = ``fraction`` x thrust-limited speed.

    Returns
    -------
    ndarray, shape (6,), or None
        Bound per DOF (``inf`` where none applies).

    """
    given = np.asarray(velocity_limit, dtype=float)
    if fraction <= 0.0:
        return None
    auto = fraction * thrust_limited_speeds(model, wrench_limits)
    out = np.where(given > 0.0, given, auto)
    return None if np.all(np.isinf(out)) else out


def braking_decelerations(model, wrench_limits, fraction):
    """
    Return the braking profile's deceleration per translation DOF, or None when off.

    ``a_i = fraction (tau_max_i - |g_i|) / M_ii`` (m/s^2), i = surge, sway, heave: the
    nominal thrust left after the restoring force at level attitude, over the nominal
    inertia including the added mass (``M = M_RB + M_A``, Fossen eq. 6.3, diagonal),
    damping not counted (it helps a vehicle that brakes). With the default ``fraction``
    0.5 the deceleration the approach asks for, ``2 a`` at most (docs/theory.md sec. 7.3),
    stays within what the thrusters give alone along each DOF.

    Parameters
    ----------
    model : uuv_smc.core.model.dynamics.VehicleModel
        The nominal model.
    wrench_limits : array_like, shape (6,)
        Per-axis wrench bound (N, N m); ``inf`` gives no braking on that DOF.
    fraction : float
        Share of the thrust-limited deceleration (-); 0 turns the profile off.

    Returns
    -------
    ndarray, shape (3,), or None
        ``a_i`` (m/s^2; ``inf`` where none applies), None if none applies anywhere.

    """
    if fraction <= 0.0:
        return None
    lim = np.asarray(wrench_limits, dtype=float)[:3]
    g0 = np.abs(model.g(np.array((1.0, 0.0, 0.0, 0.0))))[:3]
    m = np.diag(np.asarray(model.M, dtype=float))[:3]
    f = lim - g0
    with np.errstate(invalid='ignore', divide='ignore'):
        out = np.where(np.isfinite(f) & (f > 0.0) & (m > 0.0), fraction * f / m, np.inf)
    return None if np.all(np.isinf(out)) else out


def yaw_braking_deceleration(model, wrench_limits, fraction):
    """
    Return the yaw braking profile's deceleration (rad/s^2), or None when off.

    ``a = fraction tau_max_N / M_66`` (the yaw moment limit over the nominal yaw inertia,
    added inertia included; damping not counted), as :func:`braking_decelerations` for
    the translation (docs/theory.md eq. 7.6).

    Parameters
    ----------
    model : uuv_smc.core.model.dynamics.VehicleModel
        The nominal model.
    wrench_limits : array_like, shape (6,)
        Per-axis wrench bound (N, N m); an infinite yaw limit gives no braking.
    fraction : float
        Share of the thrust-limited deceleration (-); 0 turns the profile off.

    """
    lim = float(np.asarray(wrench_limits, dtype=float)[5])
    m = float(np.asarray(model.M, dtype=float)[5, 5])
    if fraction <= 0.0 or not math.isfinite(lim) or lim <= 0.0 or m <= 0.0:
        return None
    return fraction * lim / m


def bound_reference_velocity(nu_r, nu_r_dot, v_max):
    """
    Bound ``nu_r``: translation inside the ellipsoid of ``v_max``, yaw rate by ``v_max[5]``.

    The translation block is scaled as a whole (its direction is kept); of the rotation
    only the yaw rate is bounded. Roll and pitch rates are never bounded: righting the
    vehicle must not wait for a heading change (a bound on the whole rotation block would
    shrink the roll and pitch demands with the yaw demand).

    Parameters
    ----------
    nu_r : ndarray, shape (6,)
        Reference velocity (m/s, rad/s), body frame.
    nu_r_dot : ndarray, shape (6,)
        Its time derivative (m/s^2, rad/s^2).
    v_max : ndarray, shape (6,)
        Semi-axes of the translation ellipsoid and the yaw-rate bound (``inf``: not
        bounded; entries 3 and 4 are not used).

    Returns
    -------
    nu_r, nu_r_dot : ndarray, shape (6,)
        The bounded reference velocity and its exact derivative (the inputs themselves
        when nothing is bounded).
    active : int
        Bit mask of what was bounded: 1 translation, 2 yaw (0: none, the law is
        unchanged).

    """
    b, bd, lim_t, lim_y = bound_velocity(SCALAR, np.asarray(nu_r, dtype=float).tolist(),
                                         np.asarray(nu_r_dot, dtype=float).tolist(),
                                         np.asarray(v_max, dtype=float).tolist())
    active = int(lim_t) | 2 * int(lim_y)
    if not active:
        return nu_r, nu_r_dot, 0
    return np.array(b), np.array(bd), active
