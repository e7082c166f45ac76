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
from uuv_smc.core.rotations import quat_from_yaw_many
from uuv_smc.core.rotations import rotate_z_many
from uuv_smc.core.trajectory.params import param_array
from uuv_smc.core.trajectory.params import param_float
from uuv_smc.core.trajectory.quintic import PLANNING_MARGIN
from uuv_smc.core.trajectory.reference import E3


class PatternTail:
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
            psi, psid, psidd = heading_kinematics(v, a, j)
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
        out['q'][mask] = quat_from_yaw_many(psi)
        out['w'][mask] = psid[:, None] * E3
        out['alpha'][mask] = psidd[:, None] * E3


def heading_kinematics(v, a, j):
    """Heading of the horizontal velocity and its first two time derivatives."""
    vx, vy, ax, ay, jx, jy = v[:, 0], v[:, 1], a[:, 0], a[:, 1], j[:, 0], j[:, 1]
    n = vx * vx + vy * vy
    num = vx * ay - vy * ax
    psi = np.arctan2(vy, vx)
    psid = num / n
    psidd = ((vx * jy - vy * jx) * n - num * 2.0 * (vx * ax + vy * ay)) / (n * n)
    return psi, psid, psidd


class HeadingTable:
    """Continuous (unwrapped) heading over the phase, to pick the 2 pi branch."""

    def __init__(self, geometry):
        self.theta = np.linspace(0.0, 2.0 * math.pi, 1441)
        _, d1, d2, d3 = geometry.evaluate(self.theta)
        psi, _, _ = heading_kinematics(d1, d2, d3)
        self.psi = np.unwrap(psi)
        self.delta = self.psi[-1] - self.psi[0]

    def unwrap(self, theta, psi_wrapped):
        turns = np.floor(theta / (2.0 * math.pi))
        ref = np.interp(theta - turns * 2.0 * math.pi, self.theta, self.psi) \
            + turns * self.delta
        return psi_wrapped + 2.0 * math.pi * np.round((ref - psi_wrapped) / (2.0 * math.pi))


class Circle:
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


class FigureEight:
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
        out = [rotate_z_many(self.heading, x) for x in local]
        out[0] = out[0] + self.center
        return tuple(out)


def pattern_rate(geometry, lim, speed, yaw_mode):
    """Largest phase rate with speed <= ``speed`` and every limit met (with margin)."""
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
