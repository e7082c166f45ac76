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
The ``trajectory_generator`` node: smooth, limit-aware references on ``trajectory``.

The plan comes from :func:`uuv_smc.core.trajectory.plan_trajectory` (pattern and limits
from parameters); a ``waypoints`` (``nav_msgs/Path``) or ``goal_pose``
(``geometry_msgs/PoseStamped``) message replans from the current desired state at the
node-clock time of its arrival (:meth:`~uuv_smc.core.trajectory.Trajectory.replan`:
position, velocity, acceleration and attitude continuous).

Publishing (``trajectory``, ``trajectory_msgs/MultiDOFJointTrajectory``, transient-local
latched QoS :data:`uuv_smc.nodes.common.LATCHED_QOS`):

* Points on a fixed grid ``t_start + k * sample_period`` (default 0.1 s); the receiver
  interpolates them with :class:`uuv_smc.core.trajectory.sampled.SampledTrajectory` (quintic
  Hermite on position through ``p, v, a``; slerp on attitude). Measured interpolation
  error of 0.1 s sampling against the continuous plan (all patterns, limits 1 m/s,
  0.3 m/s^2, 0.5 rad/s): position <= 2e-6 m, velocity <= 6e-5 m/s, acceleration
  <= 7e-3 m/s^2 (largest next to the knots, where the plan's jerk jumps), attitude
  <= 1e-8 in ``1 - |q . q_ref|``.
* Finite plans (hold, waypoints, lawnmower, a Path, a goal) are published once, whole,
  ``header.stamp = t_start``; the message stays latched, so a controller started later
  receives it. If the plan would need more than ``max_points`` points the spacing grows
  to fit (a long mission at 20000 points).
* Endless patterns (circle, helix, figure_eight) are published as a rolling horizon of
  ``horizon`` seconds (default 60 s), republished every ``publish_period`` seconds of
  node clock (default 10 s); each message starts one grid step before "now". All
  messages of one plan have the same ``header.stamp`` (the plan's start, t0), so a
  receiver can tell a continuation (same stamp, identical values on the overlap) from a
  new plan (new stamp). A controller that misses messages keeps a plan that is valid
  for ``horizon - publish_period`` seconds more.

Time: the node clock (``use_sim_time`` works; the simulator's ``/clock`` in lockstep
mode). The plan starts at ``start_time`` (node-clock seconds) when that is set: it is
planned and published (latched) at once, which makes a lockstep closed loop independent
of when ``/clock`` arrives. Otherwise it starts at the first non-zero clock value: a
wall-clock timer polls until ``/clock`` has arrived. Paths and goals received before the
clock runs are kept and applied then.

Input checks: an empty path, a wrong ``header.frame_id`` (path or pose), non-finite
values or zero quaternions are refused with a throttled warning naming the reason and
counted in :attr:`TrajectoryGenerator.rejected`; the current plan continues. So is a
request the planner refuses (:class:`~uuv_smc.core.errors.TrajectoryError`). Stamps of
paths and goals are not read (the plan starts at the arrival). Odometry refused as the
start pose (``start_from_odom``) is counted in ``odom_rejected``.

Visualisation and health: ``~/path`` (``nav_msgs/Path``, latched) is the plan in force,
at most 1000 poses (:mod:`uuv_smc.nodes.plan_path`), republished with every trajectory
message (every replan, every rolling-horizon republication); ``/diagnostics`` at 1 Hz
(:func:`uuv_smc.nodes.health.generator_status`).

Parameters are in the ROS frame convention of ``frame_convention`` (positions in the
world frame, yaw about the world "up" axis for ``enu_flu`` / "down" for ``ned_frd``)
and converted to the core's NED once, through :mod:`uuv_smc.core.geometry.frames`.
"""

import functools
import math

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path
import numpy as np
from rclpy.clock import Clock
from rclpy.clock import ClockType
from rclpy.node import Node
from trajectory_msgs.msg import MultiDOFJointTrajectory

from uuv_smc.core.errors import TrajectoryError
from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.geometry import frames
from uuv_smc.core.geometry.rotations import quat_from_euler
from uuv_smc.core.geometry.rotations import quat_to_euler
from uuv_smc.core.geometry.state import DesiredState
from uuv_smc.core.trajectory import Limits
from uuv_smc.core.trajectory import PATTERNS
from uuv_smc.core.trajectory import plan_trajectory
from uuv_smc.core.trajectory import YAW_MODES
from uuv_smc.core.trajectory.excitation import EXCITATION_DEFAULTS
from uuv_smc.core.trajectory.sampled import from_trajectory
from uuv_smc.nodes import common
from uuv_smc.nodes import conversions
from uuv_smc.nodes import health
from uuv_smc.nodes import plan_path
from uuv_smc.nodes.diagnostics import DiagnosticsPublisher

_POLL_S = 0.05
REJECT_REASONS = ('empty', 'wrong_frame', 'non_finite', 'zero_quaternion', 'out_of_range',
                  'planner')

_PATTERN_PARAMS = {
    # name: (default, description, kind) with kind: 'pos' (world position), 'yaw'
    # (heading angle), 'scalar', 'int', 'bool', 'str', 'strarray', 'posarray' (flat
    # x y z ...), 'yawarray'.
    'hold': {
        'position': ([], 'pose to hold, [x, y, z] in the world frame (m); empty = stop '
                     'smoothly and hold where the vehicle comes to rest', 'pos'),
        'yaw': ([], 'yaw to hold, [psi] (rad); empty = keep the current yaw', 'yaw'),
    },
    'waypoints': {
        'positions': ([], 'waypoints, flat [x1, y1, z1, x2, ...] in the world frame (m)',
                      'posarray'),
        'yaws': ([], 'per-waypoint yaw (rad), one per waypoint or empty', 'yawarray'),
    },
    'circle': {
        'radius': (5.0, 'radius (m)', 'scalar'),
        'center': ([], '[x, y, z] in the world frame (m); empty = the start lies on the '
                   'circle, heading along it', 'pos'),
        'speed': (0.0, 'speed along the curve (m/s); 0 = the speed limit', 'scalar'),
        'clockwise': (True, 'turn clockwise seen from above', 'bool'),
    },
    'helix': {
        'radius': (5.0, 'radius (m)', 'scalar'),
        'center': ([], '[x, y, z] of the first turn (m); empty = the start lies on it',
                   'pos'),
        'pitch': (1.0, 'depth gained per turn (m, positive descends)', 'scalar'),
        'speed': (0.0, 'speed along the curve (m/s); 0 = the speed limit', 'scalar'),
        'clockwise': (True, 'turn clockwise seen from above', 'bool'),
    },
    'figure_eight': {
        'length': (10.0, 'extent along the long axis (m)', 'scalar'),
        'width': (5.0, 'extent across (m)', 'scalar'),
        'center': ([], 'crossing point [x, y, z] (m); empty = the start position', 'pos'),
        'heading': ([], 'direction of the long axis, [psi] (rad); empty = start yaw',
                    'yaw'),
        'speed': (0.0, 'largest speed along the curve (m/s); 0 = the speed limit',
                  'scalar'),
    },
    'lawnmower': {
        'rows': (4, 'number of survey rows', 'int'),
        'row_length': (20.0, 'length of a row (m)', 'scalar'),
        'row_spacing': (5.0, 'distance between rows (m)', 'scalar'),
        'turn_radius': (2.5, 'radius of the turns between rows (m), <= row_spacing / 2',
                        'scalar'),
        'heading': ([], 'direction of the first row, [psi] (rad); empty = start yaw', 'yaw'),
        'origin': ([], 'start of the first row [x, y, z] (m); empty = the start', 'pos'),
        'side': ('right', 'side of the first row the next rows are on: right or left',
                 'str'),
    },
    'excitation': {
        'dofs': (list(EXCITATION_DEFAULTS['dofs']), 'DOFs excited one after the other '
                 '(surge, sway, heave along the start heading, roll, pitch, yaw about it)',
                 'strarray'),
        'segment': (EXCITATION_DEFAULTS['segment'], 'duration of each single-DOF segment '
                    '(s)', 'scalar'),
        'joint': (EXCITATION_DEFAULTS['joint'], 'duration of the final all-DOF segment (s); '
                  '0 = none', 'scalar'),
        'rest': (EXCITATION_DEFAULTS['rest'], 'rest at the start pose before each segment '
                 '(s)', 'scalar'),
        'bandwidth': (EXCITATION_DEFAULTS['bandwidth'], 'highest excitation frequency '
                      '(rad/s), about the closed-loop bandwidth', 'scalar'),
        'components': (EXCITATION_DEFAULTS['components'], 'sines per channel, log-spaced '
                       'from bandwidth/8 to bandwidth', 'int'),
        'amplitude': (EXCITATION_DEFAULTS['amplitude'], 'fraction of the limits used, '
                      '(0, 1]', 'scalar'),
        'max_excursion': (EXCITATION_DEFAULTS['max_excursion'], 'largest displacement '
                          'from the start along one axis (m)', 'scalar'),
        'max_tilt': (EXCITATION_DEFAULTS['max_tilt'], 'largest roll or pitch angle (rad)',
                     'scalar'),
    },
}


def yaw_to_ned(yaw, convention):
    """Return the NED yaw of a heading ``yaw`` given in ``convention`` (rad)."""
    q = frames.quat_to_ned_frd(quat_from_euler(0.0, 0.0, float(yaw)), convention)
    return quat_to_euler(q)[2]


class TrajectoryGenerator(Node):
    """
    Publish smooth reference trajectories from patterns, paths and goals.

    Parameters
    ----------
    node_name : str, optional
        Node name (default ``'trajectory_generator'``).
    **kwargs
        Passed to :class:`rclpy.node.Node` (``context=``, ``parameter_overrides=``,
        ``cli_args=`` ...).

    Raises
    ------
    uuv_smc.core.errors.TrajectoryError
        Invalid pattern, pattern parameters or limits (the message names the parameter).

    """

    DEFAULT_NAME = 'trajectory_generator'

    def __init__(self, node_name=DEFAULT_NAME, **kwargs):
        super().__init__(node_name, **kwargs)
        self._frames = common.declare_frame_parameters(self)
        conv = self._frames.convention
        ro = {'read_only': True}
        self._pattern = self.declare_parameter(
            'pattern', 'hold', common.descriptor(
                'reference pattern at start', additional_constraints='one of: '
                + ', '.join(PATTERNS), **ro)).value
        if self._pattern not in PATTERNS:
            raise TrajectoryError(f'parameter pattern: {self._pattern!r} is not one of '
                                  f'{", ".join(PATTERNS)}')
        self._yaw_mode = self.declare_parameter(
            'yaw_mode', '', common.descriptor(
                'yaw mode of the pattern: fixed, tangent (heading along the velocity), '
                'waypoint (per-waypoint yaw); empty = the pattern default (tangent for '
                'curves and lawnmower, waypoint for hold/waypoints)', **ro)).value
        self._path_yaw_mode = self.declare_parameter(
            'path_yaw_mode', 'waypoint', common.descriptor(
                "yaw mode of plans from waypoints/goal_pose: waypoint (the poses' full "
                '3D attitude), tangent, fixed (the current yaw)', **ro)).value
        for name, value in (('yaw_mode', self._yaw_mode),
                            ('path_yaw_mode', self._path_yaw_mode)):
            if value and value not in YAW_MODES:
                raise TrajectoryError(f'parameter {name}: {value!r} is not one of '
                                      f'{", ".join(YAW_MODES)}')
        fixed_yaw = self._declare_array(
            'fixed_yaw', 'yaw of the fixed yaw mode, [psi] (rad); empty = the start yaw')
        self._limits = Limits(
            max_speed=common.declare_numeric(self, 'limits.max_speed', 1.0, common.descriptor(
                'largest speed |v| (m/s)', float_range=(1e-3, 20.0), **ro)),
            max_accel=common.declare_numeric(self, 'limits.max_accel', 0.3, common.descriptor(
                'largest acceleration |a| (m/s^2)', float_range=(1e-3, 20.0), **ro)),
            max_yaw_rate=common.declare_numeric(
                self, 'limits.max_yaw_rate', 0.5, common.descriptor(
                    'largest angular rate |w| (rad/s)', float_range=(1e-3, 10.0), **ro)),
            max_yaw_accel=common.declare_numeric(
                self, 'limits.max_yaw_accel', 0.5, common.descriptor(
                    'largest angular acceleration |alpha| (rad/s^2)',
                    float_range=(1e-3, 20.0), **ro)))
        start_p = common.declare_numeric(self, 'start.position', [0.0, 0.0, 0.0],
                                         common.descriptor(
                                             'start position [x, y, z] in the world frame '
                                             '(m)', **ro))
        start_yaw = common.declare_numeric(self, 'start.yaw', 0.0, common.descriptor(
            'start yaw (rad)', float_range=(-2 * math.pi, 2 * math.pi), **ro))
        self._start_from_odom = self.declare_parameter(
            'start_from_odom', False, common.descriptor(
                'wait for the first odom message and start the pattern from its pose '
                'instead of start.position / start.yaw', **ro)).value
        start_time = common.declare_numeric(self, 'start_time', -1.0, common.descriptor(
            'node-clock time (s) at which the plan starts, published at once (latched); '
            'negative: when the node clock first reads a non-zero time. A fixed start '
            'makes a lockstep closed loop independent of when /clock arrives',
            float_range=(-1.0, 1e9), **ro))
        self._start_ns = (int(round(start_time * conversions.NS_PER_S)) if start_time >= 0.0
                          else None)
        self._dt = common.declare_numeric(self, 'sample_period', 0.1, common.descriptor(
            'spacing of the published points (s)', float_range=(1e-3, 10.0), **ro))
        self._period = common.declare_numeric(self, 'publish_period', 10.0, common.descriptor(
            'republishing period of the rolling horizon of endless patterns (s, node '
            'clock)', float_range=(1e-2, 3600.0), **ro))
        self._horizon = common.declare_numeric(self, 'horizon', 60.0, common.descriptor(
            'length of the rolling horizon of endless patterns (s)',
            float_range=(0.1, 3600.0), **ro))
        self._max_points = common.declare_numeric(
            self, 'max_points', 20000, common.descriptor(
                'most points in one message; a longer finite plan is sampled more coarsely',
                int_range=(10, 1000000), **ro))
        self._max_position = common.declare_numeric(
            self, 'max_position', 1e5, common.descriptor(
                'a waypoint or goal with a coordinate beyond this (m, world frame) is '
                'refused: it bounds the plan (duration, 32-bit time_from_start) and the '
                'planning work', float_range=(1.0, 1e7), **ro))
        if self._horizon <= self._period:
            raise TrajectoryError(
                f'parameter horizon ({self._horizon} s) must exceed publish_period '
                f'({self._period} s)')
        self._params = self._pattern_params(self._pattern, conv)
        common.add_parameter_callbacks(self)
        self._fixed_yaw = None
        if len(fixed_yaw):
            self._fixed_yaw = yaw_to_ned(fixed_yaw[0], conv)
            self._params['yaw'] = self._fixed_yaw
        if self._yaw_mode:
            self._params['yaw_mode'] = self._yaw_mode
        p_ned, q_ned = frames.pose_to_ned_frd(
            np.asarray(start_p, dtype=float).reshape(3),
            quat_from_euler(0.0, 0.0, start_yaw), conv)
        self._start = DesiredState.hold(p_ned, q_ned)
        # Plan once now (validates the parameters at start, t_start is set later).
        plan_trajectory(self._pattern, self._params, self._start, self._limits)

        self.rejected = dict.fromkeys(REJECT_REASONS, 0)
        self.odom_rejected = 0           # odometry refused as the start pose
        self.published = 0
        self.replans = 0
        self.plan_source = self._pattern  # the pattern, then the input of the last replan
        self._traj = None
        self._pending = None
        self._last_pub_ns = None
        self._pub = self.create_publisher(MultiDOFJointTrajectory, 'trajectory',
                                          common.LATCHED_QOS)
        self._path_pub = self.create_publisher(Path, '~/path', common.LATCHED_QOS)
        self.create_subscription(Path, 'waypoints', self._on_path, common.COMMAND_QOS)
        self.create_subscription(PoseStamped, 'goal_pose', self._on_goal, common.COMMAND_QOS)
        self._odom_start = None
        if self._start_from_odom:
            self._odom_sub = self.create_subscription(Odometry, 'odom', self._on_odom,
                                                      common.state_qos('best_effort'))
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = self.create_timer(min(_POLL_S, self._period), self._on_timer,
                                        clock=self._wall)
        self._diagnostics = DiagnosticsPublisher(
            self, functools.partial(health.generator_status, self),
            hardware_id=self._frames.world_frame)

    # ------------------------------------------------------------------ parameters
    def _pattern_params(self, pattern, conv):
        """Declare every pattern's parameters; return the chosen one's, in NED."""
        out = {}
        for pat, fields in _PATTERN_PARAMS.items():
            for name, (default, desc, kind) in fields.items():
                full = f'{pat}.{name}'
                if kind == 'int':
                    value = common.declare_numeric(self, full, default, common.descriptor(
                        desc, int_range=(1, 10000), read_only=True))
                elif kind in ('bool', 'str', 'strarray'):
                    value = self.declare_parameter(full, default, common.descriptor(
                        desc, read_only=True)).value
                elif kind == 'scalar':
                    value = common.declare_numeric(self, full, float(default),
                                                   common.descriptor(
                                                       desc, float_range=(0.0, 1e5),
                                                       read_only=True))
                else:
                    value = self._declare_array(full, desc)
                if pat == pattern:
                    self._convert(out, full, name, value, kind, conv)
        if 'speed' in out and out['speed'] == 0.0:
            del out['speed']
        return out

    def _declare_array(self, name, desc):
        """Declare an optional number-array parameter (no default); return a list."""
        value = self.declare_parameter(name, None, common.descriptor(
            desc + ' (number array, optional)', read_only=True, dynamic_typing=True)).value
        if value is None:
            return []
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            value = [value]
        try:
            return [float(v) for v in value]
        except (TypeError, ValueError):
            raise TrajectoryError(f'parameter {name}: expected numbers, got {value!r}')

    @staticmethod
    def _convert(out, full, name, value, kind, conv):
        if kind in ('pos', 'yaw') and len(value) == 0:
            return
        if kind == 'pos':
            if len(value) != 3:
                raise TrajectoryError(f'parameter {full}: expected 3 values or none, got '
                                      f'{len(value)}')
            out[name] = frames.world_position_to_ned(np.asarray(value, dtype=float), conv)
        elif kind == 'yaw':
            if len(value) != 1:
                raise TrajectoryError(f'parameter {full}: expected 1 value or none')
            out[name] = yaw_to_ned(value[0], conv)
        elif kind == 'posarray':
            if len(value) == 0 or len(value) % 3:
                raise TrajectoryError(f'parameter {full}: expected 3 N values (x, y, z per '
                                      f'waypoint), got {len(value)}')
            out[name] = frames.world_position_to_ned(
                np.asarray(value, dtype=float).reshape(-1, 3), conv)
        elif kind == 'yawarray':
            if len(value):
                out[name] = np.array([yaw_to_ned(v, conv) for v in value])
        else:
            out[name] = value

    # ------------------------------------------------------------------ time
    def _now_ns(self):
        """Node-clock time (ns), or None while simulated time has not arrived."""
        now = self.get_clock().now().nanoseconds
        return now if now > 0 else None

    def _on_timer(self):
        now = self._now_ns()
        if self._traj is None:
            t_start = self._start_ns if self._start_ns is not None else now
            if t_start is None or (self._start_from_odom and self._odom_start is None):
                return
            start = self._odom_start if self._start_from_odom else self._start
            try:
                self._traj = plan_trajectory(self._pattern, self._params, start,
                                             self._limits, t_start=t_start * 1e-9)
            except TrajectoryError as exc:   # pragma: no cover - checked in __init__
                self.get_logger().error(f'cannot plan the pattern: {exc}')
                return
            self.get_logger().info(
                f'planned {self._pattern} at t = {t_start * 1e-9:.3f} s (duration '
                f'{self._traj.duration:.1f} s)')
            self._publish(max(now or 0, t_start), force=True)
        if now is None:
            return
        if self._pending is not None:
            request, self._pending = self._pending, None
            self._apply(request, now)
        self._publish(now)

    def _on_odom(self, msg):
        if self._odom_start is not None:
            return
        try:
            _, p, q, _ = conversions.odometry_to_state(msg, self._frames)
        except conversions.MessageRejected as exc:
            self._refuse_start(str(exc))
            return
        if float(np.max(np.abs(p))) > self._max_position:
            self._refuse_start(f'position beyond max_position {self._max_position:g} m')
            return
        self._odom_start = DesiredState.hold(p, q)

    def _refuse_start(self, detail):
        self.odom_rejected += 1
        self.get_logger().warning(
            f'odom refused as start: {detail} ({self.odom_rejected} refused so far)',
            throttle_duration_sec=common.THROTTLE_S)

    # ------------------------------------------------------------------ requests
    def _reject(self, what, reason, detail):
        self.rejected[reason] = self.rejected.get(reason, 0) + 1
        self.get_logger().warning(
            f'{what} refused ({reason}): {detail}; keeping the current plan',
            throttle_duration_sec=common.THROTTLE_S)

    def _on_path(self, msg):
        try:
            p, q = conversions.path_to_poses(msg, self._frames)
        except conversions.MessageRejected as exc:
            self._reject('waypoints path', exc.reason, exc)
            return
        self._request(('waypoints', p, q))

    def _on_goal(self, msg):
        try:
            p, q = conversions.pose_stamped_to_pose(msg, self._frames)
        except conversions.MessageRejected as exc:
            self._reject('goal_pose', exc.reason, exc)
            return
        self._request(('goal_pose', p[None, :], q[None, :]))

    def _request(self, request):
        largest = float(np.max(np.abs(request[1])))
        if largest > self._max_position:
            self._reject(request[0], 'out_of_range',
                         f'coordinate {largest:.3g} m beyond max_position '
                         f'{self._max_position:g} m')
            return
        now = self._now_ns()
        if now is None or self._traj is None:
            self._pending = request
            return
        self._apply(request, now)

    def _apply(self, request, now):
        what, p, q = request
        params = {'positions': p, 'orientations': q, 'yaw_mode': self._path_yaw_mode}
        if self._fixed_yaw is not None:
            params['yaw'] = self._fixed_yaw
        previous = self._traj
        try:
            traj = self._traj.replan('waypoints', params, now * 1e-9)
            self._traj = traj
            self._publish(now, force=True)
            self.replans += 1
            self.plan_source = what
        except (TrajectoryError, UuvSmcError, ValueError, ArithmeticError,
                RecursionError) as exc:
            # Numerical failures of the planner (overflow, recursion) are refusals too:
            # the node keeps its plan and keeps running.
            self._traj = previous
            self._reject(what, 'planner', f'{type(exc).__name__}: {exc}')
            return
        self.get_logger().info(
            f'replanned from {what} with {len(p)} pose(s) at t = {now * 1e-9:.3f} s '
            f'(duration {traj.duration:.1f} s)')

    # ------------------------------------------------------------------ publishing
    def _publish(self, now, force=False):
        traj = self._traj
        if traj is None:
            return
        if not traj.endless:
            if not force:
                return
            t_start = traj.t_start
            t_end = max(traj.t_end, t_start)
            dt = self._dt
            if (t_end - t_start) / dt + 1 > self._max_points:
                dt = (t_end - t_start) / (self._max_points - 2)
            t0_ns = int(round(t_start * conversions.NS_PER_S))
        else:
            if (not force and self._last_pub_ns is not None
                    and now - self._last_pub_ns < self._period * conversions.NS_PER_S):
                return
            k0 = max(0, int(math.floor((now * 1e-9 - traj.t_start) / self._dt)) - 1)
            t_start = traj.t_start + k0 * self._dt
            t_end = t_start + self._horizon
            dt = self._dt
            # Every message of one plan carries the plan's start as t0 (header.stamp), so
            # a receiver can tell a continuation from a new plan.
            t0_ns = int(round(traj.t_start * conversions.NS_PER_S))
        sampled = from_trajectory(traj, 0.0, t_start, t_end, dt,
                                  grid_origin=traj.t_start if traj.endless else None)
        values = (sampled.p, sampled.q, sampled.v, sampled.w, sampled.a, sampled.alpha)
        if not all(np.all(np.isfinite(x)) for x in values):
            raise TrajectoryError('the plan sampled to non-finite values')
        # Serialized with numpy (milliseconds for max_points points, not seconds).
        data = conversions.make_trajectory_cdr(
            t0_ns, sampled.t - t0_ns * 1e-9, sampled.p, sampled.q, sampled.v, sampled.w,
            sampled.a, sampled.alpha, self._frames)
        self._pub.publish(data)
        self._path_pub.publish(plan_path.make_path(t0_ns, sampled.t, sampled.p, sampled.q,
                                                   self._frames))
        self._last_pub_ns = now
        self.published += 1

    @property
    def trajectory(self):
        """Return the current continuous plan (core :class:`Trajectory`), or None before t0."""
        return self._traj


def main(args=None):
    """Run the trajectory_generator node until SIGINT/SIGTERM."""
    return common.run_node(TrajectoryGenerator, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
