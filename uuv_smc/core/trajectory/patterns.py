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
Pattern geometry: analytic curves (circle, helix, figure eight) and lawnmower points.

A curve ``c(theta)`` returns its position and first three phase derivatives; a
:class:`PatternTail` runs it at a constant phase rate, with the heading of the
velocity (``tangent`` yaw mode) or a fixed yaw.
"""

import math

import numpy as np

from uuv_smc.core.errors import TrajectoryError
from uuv_smc.core.geometry.rotations_batch import quat_from_yaw_many
from uuv_smc.core.geometry.rotations_batch import rotate_z_many
from uuv_smc.core.trajectory.params import param_array
from uuv_smc.core.trajectory.params import param_float
from uuv_smc.core.trajectory.quintic import PLANNING_MARGIN
from uuv_smc.core.trajectory.reference import E3


class PatternTail:
    """
    An analytic periodic curve ``c(theta)`` run at constant phase rate ``omega``.

    The endless part of a circle, helix or figure-eight plan, after its lead-in.

    Parameters
    ----------
    geometry : Circle or FigureEight
        The curve.
    theta0 : float
        Phase at the start of the tail (rad).
    omega : float
        Phase rate (rad/s).
    yaw_mode : str
        ``'tangent'`` (heading of the velocity) or ``'fixed'``.
    yaw_fixed : float
        Yaw of the fixed mode (rad, unwrapped).
    yaw_offset : float
        Multiple of 2 pi added to the tangent heading (continuity with the lead-in).
    table : HeadingTable
        Unwrapping table of the curve's heading.

    """

    def __init__(self, geometry, theta0, omega, yaw_mode, yaw_fixed, yaw_offset, table):
        self.geometry = geometry
        self.theta0 = theta0
        self.omega = omega
        self.yaw_mode = yaw_mode
        self.yaw_fixed = yaw_fixed
        self.yaw_offset = yaw_offset
        self.table = table

    def kinematics(self, theta):
        """
        Return the tail's kinematics at phases ``theta``.

        Parameters
        ----------
        theta : ndarray, shape (N,)
            Phases (rad).

        Returns
        -------
        tuple
            ``p, v, a, j`` (N, 3) position and its first three time derivatives, ``psi``,
            ``psi_dot``, ``psi_ddot`` (N,) yaw (unwrapped), yaw rate and yaw acceleration.

        """
        p, d1, d2, d3 = self.geometry.evaluate(theta)
        om = self.omega
        v, a, j = d1 * om, d2 * om * om, d3 * om ** 3
        if self.yaw_mode == 'tangent':
            psi, psid, psidd = heading_kinematics(v, a, j)
            psi = self.table.unwrap(theta, psi) + self.yaw_offset
        else:
            psi = np.full(theta.shape, self.yaw_fixed)
            psid = np.zeros(theta.shape)
            psidd = np.zeros(theta.shape)
        return p, v, a, j, psi, psid, psidd

    def evaluate(self, tau, mask, out):
        """
        Write the desired states at tail times ``tau`` into ``out``.

        Parameters
        ----------
        tau : ndarray, shape (N,)
            Times (s) since the start of the tail.
        mask : ndarray of bool
            Rows of ``out`` to fill.
        out : dict
            Arrays of :meth:`~uuv_smc.core.trajectory.Trajectory.sample_many`; the attitude is
            the yaw only, ``w`` and ``alpha`` are about the vertical.

        """
        theta = self.theta0 + self.omega * tau
        p, v, a, _, psi, psid, psidd = self.kinematics(theta)
        out['p'][mask] = p
        out['v'][mask] = v
        out['a'][mask] = a
        out['q'][mask] = quat_from_yaw_many(psi)
        out['w'][mask] = psid[:, None] * E3
        out['alpha'][mask] = psidd[:, None] * E3


def heading_kinematics(v, a, j):
    """
    Return the heading of the horizontal velocity and its two time derivatives.

    Parameters
    ----------
    v, a, j : ndarray, shape (N, 3)
        Velocity, acceleration and jerk.

    Returns
    -------
    tuple of ndarray, shape (N,)
        ``psi = atan2(v_y, v_x)`` (wrapped), ``psi_dot = (v x a)_z / |v_xy|^2`` and its
        derivative ``psi_ddot``.

    """
    vx, vy, ax, ay, jx, jy = v[:, 0], v[:, 1], a[:, 0], a[:, 1], j[:, 0], j[:, 1]
    n = vx * vx + vy * vy
    num = vx * ay - vy * ax
    psi = np.arctan2(vy, vx)
    psid = num / n
    psidd = ((vx * jy - vy * jx) * n - num * 2.0 * (vx * ax + vy * ay)) / (n * n)
    return psi, psid, psidd


class HeadingTable:
    """
    Continuous (unwrapped) heading over the phase of a curve, to pick the 2 pi branch.

    Parameters
    ----------
    geometry : Circle or FigureEight
        The curve; its tangent heading is tabulated on 1441 phases of one period.

    """

    def __init__(self, geometry):
        self.theta = np.linspace(0.0, 2.0 * math.pi, 1441)
        _, d1, d2, d3 = geometry.evaluate(self.theta)
        psi, _, _ = heading_kinematics(d1, d2, d3)
        self.psi = np.unwrap(psi)
        self.delta = self.psi[-1] - self.psi[0]

    def unwrap(self, theta, psi_wrapped):
        """
        Return the wrapped headings moved to the branch of the continuous heading.

        Parameters
        ----------
        theta : ndarray, shape (N,)
            Phases (rad), any number of periods.
        psi_wrapped : ndarray, shape (N,)
            Headings at those phases, in ``(-pi, pi]``.

        Returns
        -------
        ndarray, shape (N,)
            ``psi_wrapped + 2 pi k`` nearest to the tabulated heading (plus the heading gained
            per full period).

        """
        turns = np.floor(theta / (2.0 * math.pi))
        ref = np.interp(theta - turns * 2.0 * math.pi, self.theta, self.psi) \
            + turns * self.delta
        return psi_wrapped + 2.0 * math.pi * np.round((ref - psi_wrapped) / (2.0 * math.pi))


class Circle:
    """
    Circle or helix about a vertical axis; ``sense`` +1 is clockwise seen from above.

    ``c(theta) = center + [r cos(s theta), r sin(s theta), pitch theta / 2 pi]``.

    Parameters
    ----------
    center : ndarray, shape (3,)
        Centre at phase 0 (m, NED).
    radius : float
        Radius (m).
    sense : float
        +1 (clockwise from above) or -1.
    pitch : float
        Depth gained per turn (m; 0 for a circle).

    """

    def __init__(self, center, radius, sense, pitch=0.0):
        self.center = center
        self.radius = radius
        self.sense = sense
        self.pitch = pitch

    def evaluate(self, theta):
        """
        Return the curve and its first three phase derivatives at ``theta``.

        Parameters
        ----------
        theta : ndarray, shape (N,)
            Phases (rad).

        Returns
        -------
        tuple of ndarray, shape (N, 3)
            ``c, dc/dtheta, d2c/dtheta2, d3c/dtheta3``.

        """
        r, s = self.radius, self.sense
        c, sn = np.cos(s * theta), np.sin(s * theta)
        z = np.zeros_like(theta)
        kz = self.pitch / (2.0 * math.pi)
        p = self.center + np.stack([r * c, r * sn, kz * theta], axis=-1)
        d1 = np.stack([-r * s * sn, r * s * c, z + kz], axis=-1)
        d2 = np.stack([-r * c, -r * sn, z], axis=-1)
        d3 = np.stack([r * s * sn, -r * s * c, z], axis=-1)
        return p, d1, d2, d3


class FigureEight:
    """
    Lemniscate of Gerono: ``x = L/2 sin(theta)``, ``y = W/2 sin(2 theta)``, rotated.

    Parameters
    ----------
    center : ndarray, shape (3,)
        Crossing point of the eight (m, NED).
    length, width : float
        Extent along and across the long axis (m).
    heading : float
        Direction of the long axis (rad from north).

    """

    def __init__(self, center, length, width, heading):
        self.center = center
        self.hx = 0.5 * length
        self.hy = 0.5 * width
        self.heading = heading

    def evaluate(self, theta):
        """
        Return the curve and its first three phase derivatives at ``theta``.

        Parameters
        ----------
        theta : ndarray, shape (N,)
            Phases (rad).

        Returns
        -------
        tuple of ndarray, shape (N, 3)
            ``c, dc/dtheta, d2c/dtheta2, d3c/dtheta3`` in the world frame.

        """
        hx, hy = self.hx, self.hy
        s1, c1 = np.sin(theta), np.cos(theta)
        s2, c2 = np.sin(2.0 * theta), np.cos(2.0 * theta)
        z = np.zeros_like(theta)
        local = [np.stack([hx * s1, hy * s2, z], axis=-1),
                 np.stack([hx * c1, 2.0 * hy * c2, z], axis=-1),
                 np.stack([-hx * s1, -4.0 * hy * s2, z], axis=-1),
                 np.stack([-hx * c1, -8.0 * hy * c2, z], axis=-1)]
        out = [rotate_z_many(self.heading, x) for x in local]
        out[0] = out[0] + self.center
        return tuple(out)


def pattern_rate(geometry, lim, speed, yaw_mode):
    """
    Return the largest phase rate with speed <= ``speed`` and every limit met.

    Parameters
    ----------
    geometry : Circle or FigureEight
        The curve.
    lim : Limits
        Kinematic limits (used with :data:`PLANNING_MARGIN`).
    speed : float
        Requested speed (m/s).
    yaw_mode : str
        With ``'tangent'`` the heading rate and acceleration bound the rate too.

    Returns
    -------
    float
        Phase rate ``omega`` (rad/s): the minimum over the bounds from speed
        ``omega |c'|``, acceleration ``omega^2 |c''|`` and, for the tangent heading, yaw
        rate and yaw acceleration (maxima over one period).

    """
    theta = np.linspace(0.0, 2.0 * math.pi, 1441)
    _, d1, d2, d3 = geometry.evaluate(theta)
    m = PLANNING_MARGIN
    n1 = np.linalg.norm(d1, axis=1).max()
    n2 = np.linalg.norm(d2, axis=1).max()
    rates = [min(speed, m * lim.max_speed) / n1, math.sqrt(m * lim.max_accel / n2)]
    if yaw_mode == 'tangent':
        _, yd, ydd = heading_kinematics(d1, d2, d3)
        rates.append(m * lim.max_yaw_rate / max(np.abs(yd).max(), 1e-12))
        rates.append(math.sqrt(m * lim.max_yaw_accel / max(np.abs(ydd).max(), 1e-12)))
    return min(rates)


def lawnmower_points(params, start, yaw0):
    """
    Return the waypoints of a lawnmower survey.

    Rows of ``row_length`` alternate direction, ``row_spacing`` apart, joined by two
    quarter circles of ``turn_radius`` (4 points each, 22.5 deg steps) and the straight
    between them.

    Parameters
    ----------
    params : dict
        ``rows`` (integer), ``row_length``, ``row_spacing``, ``turn_radius``
        (<= spacing / 2), ``heading`` (of the rows, default ``yaw0``), ``origin``
        (default the start position), ``side`` (``'right'`` or ``'left'``).
    start : DesiredState
        The start state.
    yaw0 : float
        The start yaw (rad).

    Returns
    -------
    ndarray, shape (N, 3)
        Waypoints in the world frame, without the origin when the start is on it.

    Raises
    ------
    TrajectoryError
        Invalid parameters.

    """
    rows = int(param_float(params, 'rows', 4, positive=True))
    if rows != param_float(params, 'rows', 4):
        raise TrajectoryError("parameter 'rows' must be an integer")
    length = param_float(params, 'row_length', 20.0, positive=True)
    spacing = param_float(params, 'row_spacing', 5.0, positive=True)
    radius = param_float(params, 'turn_radius', 0.5 * spacing, positive=True)
    if radius > 0.5 * spacing + 1e-9:
        raise TrajectoryError(
            f"parameter 'turn_radius' ({radius}) must be <= row_spacing / 2 ({spacing / 2})")
    heading = param_float(params, 'heading', yaw0)
    side = params.get('side', 'right')
    if side not in ('right', 'left'):
        raise TrajectoryError(f"parameter 'side' must be right or left, got {side!r}")
    sgn = 1.0 if side == 'right' else -1.0
    origin = param_array(params, 'origin', (3,), default=start.p)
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
    world = rotate_z_many(heading, xy) + origin
    return world[1:] if np.linalg.norm(world[0] - start.p) < 1e-9 else world
