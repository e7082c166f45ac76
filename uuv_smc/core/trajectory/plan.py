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
The planner's entry point, :func:`plan_trajectory`: a pattern request to a plan.

It validates the request, turns the pattern into waypoints or a curve
(:mod:`~uuv_smc.core.trajectory.patterns`) and calls the planners of
:mod:`~uuv_smc.core.trajectory.waypoints`.
"""

import math

import numpy as np

from uuv_smc.core.errors import TrajectoryError
from uuv_smc.core.geometry.rotations import quat_yaw
from uuv_smc.core.trajectory.braking import brake_then
from uuv_smc.core.trajectory.excitation import ExcitationTrajectory
from uuv_smc.core.trajectory.params import check_start
from uuv_smc.core.trajectory.params import param_array
from uuv_smc.core.trajectory.params import param_float
from uuv_smc.core.trajectory.params import unit_quaternion
from uuv_smc.core.trajectory.patterns import Circle
from uuv_smc.core.trajectory.patterns import FigureEight
from uuv_smc.core.trajectory.patterns import lawnmower_points
from uuv_smc.core.trajectory.quintic import Limits
from uuv_smc.core.trajectory.waypoints import plan_pattern
from uuv_smc.core.trajectory.waypoints import plan_waypoints

PATTERNS = ('hold', 'waypoints', 'circle', 'helix', 'lawnmower', 'figure_eight',
            'excitation')
YAW_MODES = ('fixed', 'tangent', 'waypoint')


def plan_trajectory(pattern, params, start, limits=None, t_start=0.0):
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
        * ``excitation``: the identification run around the start pose, see
          :class:`~uuv_smc.core.trajectory.excitation.ExcitationTrajectory` (``dofs``,
          ``segment``, ``joint``, ``rest``, ``bandwidth``, ``components``,
          ``amplitude``, ``max_excursion``, ``max_tilt``). The start should be at rest.
    start : DesiredState
        State the plan starts from (use the current desired state when replanning).
    limits : Limits or dict, optional
        Kinematic limits (defaults of :class:`Limits`).
    t_start : float
        Absolute time (s) of the start state.

    Returns
    -------
    Trajectory or ExcitationTrajectory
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
    start = check_start(start)
    if pattern == 'excitation':
        return ExcitationTrajectory(start, lim, t_start, **params)
    default_mode = 'waypoint' if pattern in ('hold', 'waypoints') else 'tangent'
    yaw_mode = params.get('yaw_mode', default_mode)
    if yaw_mode not in YAW_MODES:
        raise TrajectoryError(f'yaw_mode must be one of {YAW_MODES}, got {yaw_mode!r}')
    psi0 = quat_yaw(start.q)
    yaw_fixed = param_float(params, 'yaw', psi0)
    if pattern == 'hold':
        pos = param_array(params, 'position', (3,))
        ori = param_array(params, 'orientation', (4,))
        if ori is not None:
            ori = unit_quaternion(ori, 'orientation')
        if pos is None and ori is None and 'yaw' not in params:
            moving = (np.linalg.norm(start.v) > 0 or np.linalg.norm(start.a) > 0
                      or abs(start.w[2]) > 0 or abs(start.alpha[2]) > 0)
            if not moving:
                return plan_waypoints(pattern, start, start.p[None, :], lim, t_start,
                                      'fixed', psi0)
            return brake_then(pattern, start, lim, t_start, None)
        pos = start.p if pos is None else pos
        mode = 'waypoint' if ori is not None else 'fixed'
        return plan_waypoints(pattern, start, pos[None, :], lim, t_start, mode, yaw_fixed,
                              orientations=None if ori is None else ori[None, :])
    if pattern == 'waypoints':
        positions = param_array(params, 'positions', (-1, 3))
        if positions is None:
            raise TrajectoryError("missing pattern parameter 'positions'")
        yaws = param_array(params, 'yaws', (len(positions),))
        ori = param_array(params, 'orientations', (len(positions), 4))
        if ori is not None:
            ori = np.array([unit_quaternion(o, f'orientations[{i}]') for i, o in enumerate(ori)])
        if yaw_mode == 'waypoint' and yaws is None and ori is None:
            yaw_mode = 'fixed'
        return plan_waypoints(pattern, start, positions, lim, t_start, yaw_mode, yaw_fixed,
                              yaws=yaws, orientations=ori)
    if pattern == 'lawnmower':
        points = lawnmower_points(params, start, psi0)
        mode = 'tangent' if yaw_mode == 'waypoint' else yaw_mode
        return plan_waypoints(pattern, start, points, lim, t_start, mode, yaw_fixed)
    speed = param_float(params, 'speed', lim.max_speed, positive=True)
    if pattern in ('circle', 'helix'):
        radius = param_float(params, 'radius', 5.0, positive=True)
        sense = 1.0 if bool(params.get('clockwise', True)) else -1.0
        pitch = param_float(params, 'pitch', 1.0) if pattern == 'helix' else 0.0
        center = param_array(params, 'center', (3,))
        if center is None:
            side = psi0 + sense * math.pi / 2.0
            center = start.p + radius * np.array([math.cos(side), math.sin(side), 0.0])
        # Phase origin: the point of the circle at depth center[2] on the x axis.
        geometry = Circle(center, radius, sense, pitch)
    else:
        length = param_float(params, 'length', 10.0, positive=True)
        width = param_float(params, 'width', 5.0, positive=True)
        heading = param_float(params, 'heading', psi0)
        center = param_array(params, 'center', (3,), default=start.p)
        geometry = FigureEight(center, length, width, heading)
    return plan_pattern(pattern, geometry, start, lim, t_start, speed, yaw_mode, yaw_fixed)
