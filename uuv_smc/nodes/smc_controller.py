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
The ``smc_controller`` node: odometry + trajectory in, body wrench out.

The node wraps a controller of :mod:`uuv_smc.core.control.laws` (``controller_type``:
``smc``, ``inverse_dynamics`` or ``pid``) and implements the contract's timing and safety
behaviour around it:

* Odometry-driven: every valid ``odom`` message is answered by exactly one
  ``cmd_wrench`` carrying the same ``header.stamp``. The latest ``trajectory`` is sampled
  at that stamp (:class:`uuv_smc.core.trajectory.sampled.SampledTrajectory`); without one the node
  holds the first pose it received (station keeping). A new trajectory that jumps away
  from the reference in force (more than 1 cm or 1 deg at the last stamp) resets the
  integral states of the controller; a rolling-horizon republication or a smooth replan
  keeps them, since they hold the estimate of the current and buoyancy offsets.
* Malformed input (NaN/Inf, zero quaternion, wrong frame id, a stamp not newer than the
  previous one) is dropped and counted (:attr:`SmcController.dropped`) with a throttled
  warning. The published wrench is always finite and saturated to the wrench limits of
  the vehicle's thrusters.
* No valid odometry for ``odom_timeout`` seconds of node clock, or of the steady
  (monotonic wall) clock: a zero wrench is published at ``zero_wrench_rate`` until
  odometry returns (said once each way). The steady-clock watchdog runs beside the ROS
  clock one so that a stopped simulator, whose ``/clock`` stops with it under
  ``use_sim_time``, or a system clock stepped back, still leads to a zero wrench within
  ``odom_timeout`` plus one watchdog period (armed from the first odometry on; a zero
  wrench only the steady clock called for carries the stamp of the last odometry
  answered, so that a lockstep simulator never takes it for the answer it awaits). The
  integral states are reset when odometry
  returns with a stamp gap longer than ``odom_timeout`` (or restarted stamps); a pause in
  wall time only (a lockstep simulator that stalled) keeps them.
* ``thrusters.disabled`` (thruster indices, settable at run time): the wrench is
  allocated over the other thrusters and the wrench limits are those of the rest
  (:func:`uuv_smc.core.model.thrusters.allocator_without`); refused with the reason when the
  rest cannot control every DOF.
* ``~/enable`` (``std_srvs/SetBool``) arms and disarms; disarmed answers odometry with a
  zero wrench. On SIGINT/SIGTERM :meth:`SmcController.on_shutdown` publishes a zero wrench.
* Gains (``smc.*``, ``pid.*``, declared from :data:`uuv_smc.core.control.GAIN_SCHEMAS`)
  and the nominal model's inertial and damping values (``vehicle.*``) can be changed at run
  time; a change is validated as a whole (a trial controller is built) and refused with
  the reason, or applied atomically between two control updates. Geometry is read-only.

Stack conventions: ``odom_twist_frame: world`` reads the twist of the odometry in the world
frame (uuv_simulator's and Plankton's ``pose_gt``); ``wrench_output: plain`` publishes
``cmd_wrench`` as a ``geometry_msgs/Wrench`` (no stamp, no frame id) for stacks that take
one. Frame ids may carry a namespace (``rexrov/base_link``).

Debug topics: ``~/sliding_surface`` (s, 6 values), ``~/tracking_error`` (e, 6 values,
body frame, core FRD convention) and ``~/control_terms`` (tau_eq then tau_robust,
12 values, N and N m, FRD), all ``std_msgs/Float64MultiArray``; ``~/desired_pose``
(``geometry_msgs/PoseStamped``, world frame and convention): the desired pose of each
answer (every ``desired_pose_decimation``-th), stamped like the odometry it answers.
Health: ``/diagnostics`` at 1 Hz (:func:`uuv_smc.nodes.health.controller_status`).
"""

import functools
import threading

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from geometry_msgs.msg import Wrench
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock
from rclpy.clock import ClockType
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool
from trajectory_msgs.msg import MultiDOFJointTrajectory

from uuv_smc.core.control.builder import build_controller
from uuv_smc.core.geometry.state import DesiredState
from uuv_smc.core.geometry.state import reference_continues
from uuv_smc.core.trajectory.sampled import SampledTrajectory
from uuv_smc.nodes import common
from uuv_smc.nodes import controller_params
from uuv_smc.nodes import conversions
from uuv_smc.nodes import health
from uuv_smc.nodes.controller_params import SmcControllerError
from uuv_smc.nodes.diagnostics import DiagnosticsPublisher

ODOM_QUEUE_DEPTH = 10
DROP_REASONS = ('non_finite', 'zero_quaternion', 'wrong_frame', 'out_of_range', 'stale',
                'future')
#: The watchdog never fires before this many observed odometry periods.
TIMEOUT_PERIODS = 2.0


class SmcController(Node):
    """
    Sliding mode (or baseline) trajectory tracking controller node.

    Parameters
    ----------
    node_name : str, optional
        Node name (default ``'smc_controller'``).
    **kwargs
        Passed to :class:`rclpy.node.Node` (``context=``, ``parameter_overrides=`` ...).

    Raises
    ------
    uuv_smc.core.errors.VehicleConfigError
        If the nominal vehicle file is invalid.
    uuv_smc.core.errors.ControllerConfigError
        If a gain is invalid (the message names it).
    SmcControllerError
        If another parameter is invalid.

    """

    DEFAULT_NAME = 'smc_controller'

    def __init__(self, node_name=DEFAULT_NAME, **kwargs):
        super().__init__(node_name, **kwargs)
        cfg = controller_params.declare_parameters(self)
        self._frames = cfg['frames']
        self._controller_type = cfg['controller_type']
        self._odom_timeout = cfg['odom_timeout']
        self._zero_rate = cfg['zero_wrench_rate']
        self._max_lead_ns = cfg['max_lead_ns']
        self._max_points = cfg['max_trajectory_points']
        self._enabled = cfg['start_enabled']
        self._allocate = cfg['thruster_allocation']
        odom_reliability = cfg['odom_reliability']
        self._twist_frame = cfg['odom_twist_frame']
        self._pose_decimation = cfg['desired_pose_decimation']
        wrench_output = cfg['wrench_output']
        self._gains = cfg['gains']
        common.add_parameter_callbacks(self, self._validate_parameters, self._apply_parameters)
        built = build_controller(cfg['flat'])
        self._disabled = built.allocator.disabled if built.allocator is not None else ()
        self._vehicle = built.vehicle
        self._allocator = built.allocator
        self._limits = built.wrench_limits  # a vehicle file without thrusters: None
        self._controller = built.controller
        if self._allocate and self._allocator is None:
            raise SmcControllerError(
                f'parameter thruster_allocation: vehicle {self._vehicle.name!r} has no '
                f'thrusters to allocate to')

        self._lock = threading.Lock()
        self._trajectory = None
        self._hold = None
        self._last_stamp_ns = None
        self._last_t = None
        self._timed_out = False
        self._last_zero_ns = None
        self._last_arrival_ns = None
        self._odom_period = 0.0       # running estimate of the odometry period (s)
        self._clamp_warned = False
        self.dropped = dict.fromkeys(DROP_REASONS, 0)
        self.trajectories_rejected = 0
        self.trajectories_accepted = 0
        self.answered = 0
        self.controlled = 0           # answers with a finite controller output
        self.saturated = 0

        wrench_type = WrenchStamped if wrench_output == 'stamped' else Wrench
        self._wrench_msg = wrench_type()
        self._wrench_pub = self.create_publisher(wrench_type, 'cmd_wrench',
                                                 common.COMMAND_QOS)
        self._thrust_pub = None
        if self._allocate:
            self._thrust_pub = self.create_publisher(Float64MultiArray, 'thruster_cmd',
                                                     common.COMMAND_QOS)
        self._s_pub = self.create_publisher(Float64MultiArray, '~/sliding_surface',
                                            common.DEBUG_QOS)
        self._e_pub = self.create_publisher(Float64MultiArray, '~/tracking_error',
                                            common.DEBUG_QOS)
        self._terms_pub = self.create_publisher(Float64MultiArray, '~/control_terms',
                                                common.DEBUG_QOS)
        self._pose_msg = PoseStamped()
        self._pose_pub = self.create_publisher(PoseStamped, '~/desired_pose',
                                               common.DEBUG_QOS)
        # Depth ODOM_QUEUE_DEPTH, not 1: a scheduling hiccup of a few ms at 500 Hz must not
        # drop odometry that the contract says is answered (each answer keeps its stamp).
        odom_qos = common.state_qos(odom_reliability)
        odom_qos.depth = ODOM_QUEUE_DEPTH
        self.create_subscription(Odometry, 'odom', self._on_odom, odom_qos)
        # Raw: the point count is read before anything is deserialized, and the usual
        # layout is read with numpy (uuv_smc.nodes.trajectory_cdr), not as 6 objects/point.
        self.create_subscription(MultiDOFJointTrajectory, 'trajectory', self._on_trajectory,
                                 common.LATCHED_QOS, raw=True)
        self.create_service(SetBool, '~/enable', self._on_enable)

        self._last_odom_ns = self.get_clock().now().nanoseconds  # grace period at start
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._last_odom_steady_ns = self._steady.now().nanoseconds
        self._zero_period_ns = int(conversions.NS_PER_S / self._zero_rate)
        self._watchdog = None
        self._steady_watchdog = None
        self._start_watchdog()
        self._diagnostics = DiagnosticsPublisher(
            self, functools.partial(health.controller_status, self),
            hardware_id=self._vehicle.name)

        self.get_logger().info(
            f'{self._controller_type} controller for {self._vehicle.name!r}, wrench limits '
            f'{"none" if self._limits is None else np.array2string(self._limits, precision=1)}'
            f', frames {self._frames}, '
            f'{"armed" if self._enabled else "disarmed"}')

    # ------------------------------------------------------------------ parameters
    def _start_watchdog(self):
        for timer in (self._watchdog, self._steady_watchdog):
            if timer is not None:
                self.destroy_timer(timer)
        period = min(1.0 / self._zero_rate, self._odom_timeout / 2.0)
        self._watchdog = self.create_timer(period, self._on_watchdog)
        self._steady_watchdog = self.create_timer(period, self._on_steady_watchdog,
                                                  clock=self._steady)

    def _validate_parameters(self, params):
        try:
            controller_params.candidate(self, params)
        except (ValueError, TypeError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, params):
        new_gains, vehicle, odom_timeout, allocation = controller_params.candidate(self, params)
        prefix = controller_params.schema_prefix(self._controller_type)
        with self._lock:
            if allocation is not None:
                self._allocator, self._limits = allocation
                self._disabled = self._allocator.disabled
                self._controller.set_wrench_limits(self._limits, self._allocator)
                self.get_logger().warning(
                    f'thrusters.disabled {list(self._disabled)}: allocating over the other '
                    f'{self._allocator.n - len(self._disabled)} thrusters, wrench limits '
                    f'{np.array2string(self._limits, precision=1)}')
            if vehicle is not None:
                self._controller.set_nominal(vehicle)
                self._vehicle = vehicle
            if new_gains[prefix] != self._gains[prefix]:
                self._controller.set_gains(new_gains[prefix])
            self._gains = new_gains
            if odom_timeout != self._odom_timeout:
                self._odom_timeout = odom_timeout
                self._start_watchdog()
        self.get_logger().info('parameters updated: ' + ', '.join(p.name for p in params))

    # ------------------------------------------------------------------ inputs
    def _drop(self, reason, detail):
        self.dropped[reason] = self.dropped.get(reason, 0) + 1
        total = sum(self.dropped.values())
        self.get_logger().warning(
            f'odometry dropped ({detail}); {total} dropped so far '
            f'({", ".join(f"{k} {v}" for k, v in self.dropped.items() if v)})',
            throttle_duration_sec=common.THROTTLE_S)

    def _on_odom(self, msg):
        now_ns = self.get_clock().now().nanoseconds
        try:
            t_ns, p, q, nu = conversions.odometry_to_state(msg, self._frames,
                                                           self._twist_frame)
        except conversions.MessageRejected as exc:
            self._drop(exc.reason, str(exc))
            return
        if self._max_lead_ns and now_ns > 0 and t_ns - now_ns > self._max_lead_ns:
            self._drop('future', f'stamp {t_ns * 1e-9:.9f} s is {(t_ns - now_ns) * 1e-9:.3f} s '
                                 f'ahead of the node clock (max_stamp_lead)')
            return
        if self._last_stamp_ns is not None and t_ns <= self._last_stamp_ns:
            if not self._timed_out:
                self._drop('stale', f'stamp {t_ns * 1e-9:.9f} s is not newer than '
                                    f'{self._last_stamp_ns * 1e-9:.9f} s')
                return
            self.get_logger().info('odometry stamps restarted after the timeout')
        if self._timed_out:
            self._timed_out = False
            gap = None if self._last_stamp_ns is None else (t_ns - self._last_stamp_ns) * 1e-9
            if gap is None or gap <= 0.0 or gap > self._odom_timeout:
                self._controller.reset()
                self._last_t = None
                self.get_logger().info('odometry is back: control resumes')
            else:  # a pause in wall time only: the stamps continue, so do the states
                self.get_logger().info(
                    f'odometry is back: control resumes (stamp gap {gap:.3f} s, states kept)')
        self._last_stamp_ns = t_ns
        self._observe_period(now_ns)
        self._last_odom_ns = now_ns
        self._last_odom_steady_ns = self._steady.now().nanoseconds
        t = t_ns * 1e-9
        if not self._enabled:
            self._publish_wrench(msg.header.stamp, None)
            return
        with self._lock:
            desired = self._desired(t, p, q)
            dt = 0.0 if self._last_t is None else t - self._last_t
            self._last_t = t
            out = self._controller.update(t, p, q, nu, desired, dt)
        # One output guard for every published value (wrench and debug topics): huge but
        # finite inputs can overflow the law; the core cannot promise finiteness then.
        if not all(np.all(np.isfinite(v)) for v in (out.tau, out.s, out.e, out.tau_eq,
                                                    out.tau_robust)):
            self._drop('non_finite_output', 'controller output was not finite; zero wrench '
                                            'sent, debug topics skipped, controller reset')
            with self._lock:
                self._controller.reset()
                self._last_t = None
            self._publish_wrench(msg.header.stamp, None)
            return
        self.saturated += bool(out.saturated)
        self._publish_wrench(msg.header.stamp, out.tau)
        self._publish_debug(out)
        if self.controlled % self._pose_decimation == 0:
            conversions.fill_pose_stamped(self._pose_msg, t_ns, desired.p, desired.q,
                                          self._frames)
            self._pose_pub.publish(self._pose_msg)
        self.controlled += 1

    def _observe_period(self, now_ns):
        """Track the odometry period (node clock) that bounds the effective timeout."""
        if self._last_arrival_ns is not None and now_ns > self._last_arrival_ns:
            gap = (now_ns - self._last_arrival_ns) * 1e-9
            self._odom_period = gap if self._odom_period == 0.0 else (
                0.9 * self._odom_period + 0.1 * gap)
        self._last_arrival_ns = now_ns

    def _effective_timeout(self):
        """Return ``odom_timeout``, clamped to two observed odometry periods (warned once)."""
        floor = TIMEOUT_PERIODS * self._odom_period
        if self._odom_timeout >= floor:
            return self._odom_timeout
        if not self._clamp_warned:
            self._clamp_warned = True
            self.get_logger().warning(
                f'odom_timeout {self._odom_timeout:g} s is shorter than '
                f'{TIMEOUT_PERIODS:g} odometry periods ({self._odom_period:.4f} s each): '
                f'using {floor:.4f} s')
        return floor

    def _desired(self, t, p, q):
        if self._trajectory is not None:
            return self._trajectory.sample(t)
        if self._hold is None:
            self._hold = DesiredState.hold(p, q)
            self.get_logger().info(
                'no trajectory: station keeping at the first pose received '
                f'(NED {np.array2string(p, precision=3)})')
        return self._hold

    def _on_trajectory(self, msg):
        try:
            if isinstance(msg, bytes):
                arr = conversions.trajectory_cdr_to_arrays(msg, self._frames,
                                                           self._max_points)
            else:
                arr = conversions.trajectory_to_arrays(msg, self._frames, self._max_points)
            trajectory = SampledTrajectory(arr['t'], arr['p'], arr['q'], arr['v'],
                                           arr['w'], arr['a'], arr['alpha'])
        except (conversions.MessageRejected, ValueError) as exc:
            self.trajectories_rejected += 1
            self.get_logger().warning(f'trajectory rejected: {exc}',
                                      throttle_duration_sec=common.THROTTLE_S)
            return
        with self._lock:
            continues = self._continues(trajectory)
            self._trajectory = trajectory
            self.trajectories_accepted += 1
            if not continues:
                self._controller.reset_integral()
        log = self.get_logger().debug if continues else self.get_logger().info
        note = 'continues the reference in force' if continues else 'integral reset'
        log(f'new trajectory: {len(arr["t"])} points, t = {arr["t"][0]:.3f} .. '
            f'{arr["t"][-1]:.3f} s ({note})')

    def _continues(self, trajectory):
        """
        Tell whether ``trajectory`` continues the reference in force at the last stamp.

        A rolling-horizon republication or a replan that starts from the current desired
        state continues it; the integral states (the estimate of current and buoyancy
        offsets) stay valid then and are kept. A plan that jumps away from it
        (:func:`uuv_smc.core.geometry.state.reference_continues`) resets them.
        """
        if self._last_stamp_ns is None:
            return False
        t = self._last_stamp_ns * 1e-9
        old = self._trajectory.sample(t) if self._trajectory is not None else self._hold
        return reference_continues(old, trajectory, t)

    def _on_enable(self, request, response):
        enable = bool(request.data)
        if enable and not self._enabled:
            with self._lock:
                self._controller.reset()
                self._last_t = None
                if self._trajectory is None:
                    self._hold = None  # hold the pose where we are armed
        self._enabled = enable
        response.success = True
        response.message = 'armed' if enable else 'disarmed: zero wrench'
        self.get_logger().info(f'~/enable: {response.message}')
        return response

    # ------------------------------------------------------------------ outputs
    def _publish_wrench(self, stamp, tau, answer=True):
        """Publish ``tau`` (FRD; None = zero) stamped ``stamp``, and its thrusts."""
        msg = self._wrench_msg
        zero = tau is None
        conversions.fill_wrench(msg, conversions.stamp_to_ns(stamp),
                                np.zeros(6) if zero else tau, self._frames)
        self._wrench_pub.publish(msg)
        self.answered += bool(answer)
        if self._thrust_pub is not None:
            thrust = (np.zeros(len(self._vehicle.thrusters)) if zero
                      else self._allocator.allocate(tau))
            self._thrust_pub.publish(Float64MultiArray(data=[float(v) for v in thrust]))

    def _publish_debug(self, out):
        self._s_pub.publish(Float64MultiArray(data=out.s.tolist()))
        self._e_pub.publish(Float64MultiArray(data=out.e.tolist()))
        self._terms_pub.publish(Float64MultiArray(
            data=out.tau_eq.tolist() + out.tau_robust.tolist()))

    def _publish_zero(self):
        self._publish_wrench(self.get_clock().now().to_msg(), None, answer=False)

    def _on_watchdog(self):
        age = (self.get_clock().now().nanoseconds - self._last_odom_ns) * 1e-9
        self._check_timeout(age, 'node clock')

    def _on_steady_watchdog(self):
        if self._last_stamp_ns is None:
            return  # before the first odometry the node-clock watchdog decides alone
        age = (self._steady.now().nanoseconds - self._last_odom_steady_ns) * 1e-9
        self._check_timeout(age, 'steady clock')

    def _check_timeout(self, age, clock):
        """Enter the timeout (zero wrench) if ``age`` of the last odometry exceeds it."""
        if age <= self._effective_timeout():
            return
        if not self._timed_out:
            self._timed_out = True
            what = ('no odometry received yet' if self._last_stamp_ns is None
                    else f'no valid odometry for {age:.2f} s')
            self.get_logger().warning(
                f'{what} ({clock}, odom_timeout {self._effective_timeout():g} s): publishing a '
                f'zero wrench at {self._zero_rate:g} Hz until odometry arrives')
            self._last_zero_ns = None
        now_ns = self._steady.now().nanoseconds  # both watchdogs share one pace
        if self._last_zero_ns is None or now_ns - self._last_zero_ns >= \
                self._zero_period_ns * 0.999:
            self._last_zero_ns = now_ns
            stamp = self.get_clock().now()
            node_age = (stamp.nanoseconds - self._last_odom_ns) * 1e-9
            if self._last_stamp_ns is not None and node_age <= self._effective_timeout():
                # Only the steady clock saw the timeout: the node clock stands still (a
                # stopped or stalled simulator). Stamped like the last odometry answered,
                # the zero wrench cannot pass for the answer a lockstep simulator awaits.
                stamp = Time()
                conversions.fill_stamp(stamp, self._last_stamp_ns)
            else:
                stamp = stamp.to_msg()
            self._publish_wrench(stamp, None, answer=False)

    def on_shutdown(self):
        """Publish a zero wrench (and zero thrusts) and wait until it is delivered."""
        from rclpy.duration import Duration

        self._enabled = False
        self._publish_zero()
        self.get_logger().info('shutting down: zero wrench published')
        self._wrench_pub.wait_for_all_acked(Duration(seconds=1.0))
        if self._thrust_pub is not None:
            self._thrust_pub.wait_for_all_acked(Duration(seconds=1.0))

    # ------------------------------------------------------------------ introspection
    @property
    def controller(self):
        """Return the wrapped core controller."""
        return self._controller

    @property
    def enabled(self):
        """Return True while armed."""
        return self._enabled

    @property
    def disabled_thrusters(self):
        """Return the thrusters the allocation leaves out (``thrusters.disabled``)."""
        return self._disabled

    @property
    def wrench_limits(self):
        """Return the wrench limits in force (6,), or None without thrusters."""
        return self._limits

    @property
    def timed_out(self):
        """Return True while odometry is missing (zero wrench mode)."""
        return self._timed_out


def main(args=None):
    """Run the smc_controller node (console script ``smc_controller``)."""
    # The events executor: the odometry-driven loop holds 1 kHz (docs/reliability.md).
    return common.run_node(SmcController, args=args, executor='events')


if __name__ == '__main__':
    raise SystemExit(main())
