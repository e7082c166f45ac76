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
The ``plant_simulator`` node: a 6-DOF underwater vehicle simulated with the core model.

The node wraps :class:`uuv_smc.core.model.plant.Plant`. It subscribes to ``cmd_wrench``
(``geometry_msgs/WrenchStamped``, body frame) or, with ``input:=thrusters``, to
``thruster_cmd`` (``std_msgs/Float64MultiArray``, one force per thruster), and publishes
``odom`` (``nav_msgs/Odometry``: pose of ``body_frame`` in ``world_frame``, twist in the
body frame; noise per ``noise.*``, covariance diagonal = sigma^2) and, with
``publish_ground_truth``, the noise-free state on ``~/ground_truth``. With
``sensors.enabled`` it also publishes the simulated navigation sensors ``dvl``, ``depth``,
``position_fix`` and, last in each step, ``imu`` (:mod:`uuv_smc.nodes.sensor_publishers`).

Two modes:

``realtime``
    A timer on the node clock at ``odom_rate`` integrates the plant over the elapsed
    node-clock time with the latest input held, then publishes odometry stamped *now*.
``lockstep``
    The node owns simulated time. It publishes ``/clock`` (t) and odometry for t, waits
    for the ``cmd_wrench`` stamped t (or ``lockstep_timeout`` wall seconds, then continues
    with the last wrench and warns), integrates one period ``1 / odom_rate`` and repeats,
    as fast as the controller answers. The step is triggered directly by the subscription
    callback that receives the matching wrench; a wall timer only handles start-up
    (waiting until the odometry and input topics are matched and every subscription
    listed in ``lockstep.wait_for_subscribers`` -- a bag recorder's, say -- is seen) and
    the timeout, so the node never busy-spins. Before it publishes the next odometry it
    waits until every reliable ``odom`` subscriber has acknowledged the last one (DDS
    acknowledgement, not the subscriber's callback): with a depth-1 history an odometry
    message is never overwritten before a slow reader (a bag recorder on a loaded
    machine) has it, so a recorded lockstep run is complete by construction. With a fixed
    ``seed`` a lockstep run is bit-for-bit reproducible.

Faults: a command older than ``cmd_timeout`` (node clock in realtime, simulated time in
lockstep; the age of a ``cmd_wrench`` is taken from its stamp, which is the stamp of the
odometry it answers) counts as zero input, so a dead or disconnected controller leaves
the vehicle unpowered instead of holding its last wrench; in realtime a ``cmd_wrench``
already older on arrival (the backlog a reliable link delivers after an outage) is
ignored. ``thruster_failure.indices`` fail (zero thrust) at ``thruster_failure.time``
of plant time, without telling anybody: the way to test a controller's reaction.

Health: ``/diagnostics`` at 1 Hz (:func:`uuv_smc.nodes.health.plant_status`).
"""

import functools

from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock
from rclpy.clock import ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Float64MultiArray

from uuv_smc.core.geometry import frames
from uuv_smc.core.model.current import OceanCurrent
from uuv_smc.core.model.plant import Plant
from uuv_smc.core.model.sensors import OdometryNoise
from uuv_smc.core.model.vehicle_file import load_vehicle
from uuv_smc.nodes import common
from uuv_smc.nodes import conversions
from uuv_smc.nodes import health
from uuv_smc.nodes import plant_params
from uuv_smc.nodes import sensor_publishers
from uuv_smc.nodes.diagnostics import DiagnosticsPublisher
from uuv_smc.nodes.plant_params import PlantSimulatorError  # noqa: F401 - re-exported


# Start-up: after both topics are matched, wait this long (wall) before the first step so
# that discovery has completed in both directions and the first odometry is not lost.
_LOCKSTEP_SETTLE_S = 0.3
# Realtime: a node-clock jump larger than this many periods is not integrated in one go.
_MAX_REALTIME_PERIODS = 10


class PlantSimulator(Node):
    """
    Simulate one underwater vehicle and publish its odometry.

    Parameters
    ----------
    node_name : str, optional
        Node name (default ``'plant_simulator'``).
    **kwargs
        Passed to :class:`rclpy.node.Node` (``context=``, ``parameter_overrides=``,
        ``cli_args=`` ...).

    Raises
    ------
    uuv_smc.core.errors.VehicleConfigError
        If the vehicle file is invalid (the message names the field).
    PlantSimulatorError
        If another parameter is invalid (the message names the parameter).

    """

    DEFAULT_NAME = 'plant_simulator'

    def __init__(self, node_name=DEFAULT_NAME, **kwargs):
        super().__init__(node_name, **kwargs)
        cfg = plant_params.declare_parameters(self)
        sensors_on, sensor_values = sensor_publishers.declare_parameters(self)
        self._frames = common.declare_frame_parameters(self)
        common.add_parameter_callbacks(self, self._validate_parameters, self._apply_parameters)

        self._vehicle = load_vehicle(cfg['vehicle_config'])
        sensor_cfg = sensor_publishers.sensor_config(sensor_values, self._vehicle.gravity)
        self._n_thrusters = len(self._vehicle.thrusters)
        self._mode = cfg['mode']
        self._input = cfg['input']
        self._period = 1.0 / cfg['odom_rate']
        self._period_ns = int(round(self._period * conversions.NS_PER_S))
        self._lockstep_timeout = cfg['lockstep_timeout']
        self._subscriber_waits = cfg['lockstep.wait_for_subscribers']

        seed = cfg['seed']
        conv = self._frames.convention
        current = OceanCurrent(
            mean=frames.world_vector_to_ned(cfg['current.mean'], conv),
            sigma=np.abs(frames.world_vector_to_ned(cfg['current.sigma'], conv)),
            time_constant=cfg['current.time_constant'],
            seed=seed)
        self._noise = OdometryNoise(
            position_sigma=cfg['noise.position_sigma'],
            orientation_sigma=cfg['noise.orientation_sigma'],
            linear_velocity_sigma=cfg['noise.linear_velocity_sigma'],
            angular_velocity_sigma=cfg['noise.angular_velocity_sigma'],
            seed=seed + 1)
        self._plant = Plant(self._vehicle, substep=cfg['substep'],
                            ideal_actuators=cfg['ideal_actuators'], current=current,
                            x0=plant_params.initial_state(cfg, conv))
        self._failure = plant_params.thruster_failure(cfg, self._plant.ideal_actuators,
                                                      self._n_thrusters)
        self._cmd_timeout_ns = int(round(cfg['cmd_timeout'] * conversions.NS_PER_S))
        self._cmd_stamp_ns = None   # stamp (wrench) or arrival (thrusters) of the input
        self._cmd_timed_out = False
        self._covariance = plant_params.odometry_covariance(cfg)

        # Latest valid input (zero until the first valid message).
        self._tau = np.zeros(6)
        self._thrust = np.zeros(self._n_thrusters)
        self._rejected = 0
        self._stale = 0
        self._unmatched = 0
        self._max_input = cfg['max_input']
        self._saturated_inputs = 0
        self._diverged = False
        self.steps = 0

        self._odom_msg = Odometry()
        self._odom_pub = self.create_publisher(Odometry, 'odom', common.state_qos())
        self._truth_pub = None
        if cfg['publish_ground_truth']:
            self._truth_msg = Odometry()
            self._truth_pub = self.create_publisher(Odometry, '~/ground_truth',
                                                    common.DEBUG_QOS)
        if self._input == 'wrench':
            self._input_sub = self.create_subscription(
                WrenchStamped, 'cmd_wrench', self._on_wrench, common.COMMAND_QOS)
        else:
            self._input_sub = self.create_subscription(
                Float64MultiArray, 'thruster_cmd', self._on_thrust, common.COMMAND_QOS)
        self._sensors = (sensor_publishers.SensorPublishers(self, sensor_cfg, seed,
                                                            self._frames)
                         if sensors_on else None)

        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        if self._mode == 'realtime':
            self._last_tick = None
            self._timer = self.create_timer(self._period, self._on_realtime_tick)
        else:
            self._clock_pub = self.create_publisher(ClockMsg, '/clock', common.CLOCK_QOS)
            self._clock_msg = ClockMsg()
            self._t_ns = 0
            self._waiting = False      # odometry for _t_ns published, answer pending
            self._started = False
            self._matched_since = None
            self._wait_start = None
            self._timeouts = 0
            timer_period = min(0.05, max(0.001, self._lockstep_timeout / 4.0))
            self._timer = self.create_timer(timer_period, self._on_lockstep_timer,
                                            clock=self._wall)
        self._diagnostics = DiagnosticsPublisher(
            self, functools.partial(health.plant_status, self),
            hardware_id=self._vehicle.name)
        self.get_logger().info(
            f'simulating {self._vehicle.name!r} ({self._n_thrusters} thrusters, '
            f'{"ideal" if cfg["ideal_actuators"] else "thruster-limited"} actuators), '
            f'mode {self._mode}, {cfg["odom_rate"]:g} Hz odometry, substep '
            f'{cfg["substep"]:g} s, input {self._input}, frames {self._frames}')

    # ------------------------------------------------------------------ parameters
    def _validate_parameters(self, params):
        for param in params:
            if param.name in ('lockstep_timeout', 'cmd_timeout') and (
                    param.type_ != Parameter.Type.DOUBLE or not (param.value > 0.0 or (
                        param.name == 'cmd_timeout' and param.value == 0.0))):
                kind = 'positive' if param.name == 'lockstep_timeout' else 'non-negative'
                return SetParametersResult(
                    successful=False, reason=f'{param.name} must be a {kind} number of seconds')
        return SetParametersResult(successful=True)

    def _apply_parameters(self, params):
        for param in params:
            if param.name == 'lockstep_timeout':
                self._lockstep_timeout = float(param.value)
            if param.name == 'cmd_timeout':
                self._cmd_timeout_ns = int(round(param.value * conversions.NS_PER_S))

    # ------------------------------------------------------------------ input
    def _on_wrench(self, msg):
        try:
            t_ns, tau = conversions.wrench_to_array(msg, self._frames)
        except conversions.MessageRejected as exc:
            self._reject(f'cmd_wrench ignored ({exc}); the last valid wrench holds')
            return
        tau = self._saturate(tau, 'cmd_wrench')
        if self._mode == 'lockstep':
            # Only the answer to the pending odometry drives the loop; anything else
            # (a late answer after a timeout, a zero wrench from a timed-out controller)
            # is not applied but counted (unmatched_count): the loop stays deterministic.
            if not (self._waiting and t_ns == self._t_ns):
                self._unmatched += 1
                return
            self._tau = tau
            self._cmd_stamp_ns = t_ns
            self._advance()
        else:
            now_ns = self.get_clock().now().nanoseconds
            if self._cmd_timeout_ns and now_ns - t_ns > self._cmd_timeout_ns:
                # Stale: e.g. the backlog a reliable link delivers after an outage.
                self._stale += 1
                self._reject(f'cmd_wrench stamped {(now_ns - t_ns) * 1e-9:.3f} s ago ignored '
                             f'(older than cmd_timeout {self._cmd_timeout_ns * 1e-9:g} s; '
                             f'{self._stale} stale so far)')
                return
            self._tau = tau
            # Aged from its arrival at the latest: a future stamp cannot outlive cmd_timeout.
            self._cmd_stamp_ns = min(t_ns, now_ns) if now_ns > 0 else t_ns

    def _on_thrust(self, msg):
        thrust = np.asarray(msg.data, dtype=float)
        if thrust.shape != (self._n_thrusters,):
            self._reject(f'thruster_cmd with {thrust.size} values rejected (the vehicle '
                         f'has {self._n_thrusters} thrusters)')
            return
        if not np.all(np.isfinite(thrust)):
            self._reject('non-finite thruster_cmd ignored; the last valid command holds')
            return
        self._thrust = self._saturate(thrust, 'thruster_cmd')
        if self._mode == 'lockstep':
            self._cmd_stamp_ns = self._t_ns
            if self._waiting:
                self._advance()
        else:
            self._cmd_stamp_ns = self.get_clock().now().nanoseconds

    def _saturate(self, values, topic):
        largest = float(np.max(np.abs(values))) if values.size else 0.0
        if largest <= self._max_input:
            return values
        self._saturated_inputs += 1
        self.get_logger().warning(
            f'{topic}: |value| {largest:.3g} beyond max_input {self._max_input:g}; saturated '
            f'({self._saturated_inputs} so far)', throttle_duration_sec=common.THROTTLE_S)
        return np.clip(values, -self._max_input, self._max_input)

    def _reject(self, text):
        self._rejected += 1
        self.get_logger().warning(f'{text} ({self._rejected} rejected so far)',
                                  throttle_duration_sec=common.THROTTLE_S)

    @property
    def rejected_count(self):
        """Return the number of input messages rejected so far."""
        return self._rejected

    @property
    def unmatched_count(self):
        """Return the number of lockstep cmd_wrench not answering the awaited odometry."""
        return self._unmatched

    @property
    def applied_wrench(self):
        """Return the body wrench (FRD) currently held as input (input ``wrench``)."""
        return self._tau

    @property
    def stale_count(self):
        """Return the number of cmd_wrench ignored for being older than ``cmd_timeout``."""
        return self._stale

    @property
    def command_timed_out(self):
        """Return True while the input is zero because no command is younger than it."""
        return self._cmd_timed_out

    @property
    def plant(self):
        """Return the simulated :class:`uuv_smc.core.model.plant.Plant`."""
        return self._plant

    # ------------------------------------------------------------------ integration
    def _command_fresh(self, now_ns):
        """Tell whether the held command is younger than ``cmd_timeout`` (say changes)."""
        if not self._cmd_timeout_ns or self._cmd_stamp_ns is None:
            return True  # no timeout, or no command yet (the input is zero anyway)
        age_ns = now_ns - self._cmd_stamp_ns
        fresh = age_ns <= self._cmd_timeout_ns
        if fresh == self._cmd_timed_out:
            self._cmd_timed_out = not fresh
            if fresh:
                self.get_logger().info('commands are back: applying them again')
            else:
                self.get_logger().warning(
                    f'no command for {age_ns * 1e-9:.2f} s (cmd_timeout '
                    f'{self._cmd_timeout_ns * 1e-9:g} s): zero input until one arrives')
        return fresh

    def _step(self, dt, now_ns):
        if self._diverged:
            return
        if self._failure is not None and self._plant.t >= self._failure[0] - 1e-12:
            self._plant.set_failed_thrusters(self._failure[1])
            self.get_logger().warning(
                f'thruster_failure: thrusters {list(self._failure[1])} failed at plant time '
                f'{self._plant.t:.3f} s (zero thrust from now on)')
            self._failure = None
        fresh = self._command_fresh(now_ns)
        if self._input == 'wrench':
            self._plant.step(dt, tau=self._tau if fresh else None)
        else:
            self._plant.step(dt, thrust=self._thrust if fresh else None)
        self.steps += 1
        if not np.all(np.isfinite(self._plant.x)):
            # Never publish it: stop simulating, say why once (the node stays up).
            self._diverged = True
            self.get_logger().error(
                f'the simulated state became non-finite at t = {self._plant.t:.3f} s (input '
                f'{np.array2string(self._tau if self._input == "wrench" else self._thrust)}):'
                ' simulation stopped, no more odometry; lower max_input or substep')

    @property
    def sensors(self):
        """Return the :class:`~uuv_smc.nodes.sensor_publishers.SensorPublishers` or None."""
        return self._sensors

    @property
    def diverged(self):
        """Return True once the state became non-finite (no odometry is published then)."""
        return self._diverged

    def _publish_odometry(self, stamp_ns):
        if self._diverged:
            return
        msg = self._odom_msg
        p, q, nu = self._noise.apply(self._plant.p, self._plant.q, self._plant.nu)
        conversions.fill_odometry(msg, stamp_ns, p, q, nu, self._frames)
        msg.pose.covariance, msg.twist.covariance = self._covariance
        self._odom_pub.publish(msg)
        if self._truth_pub is not None:
            truth = conversions.fill_odometry(self._truth_msg, stamp_ns, self._plant.p,
                                              self._plant.q, self._plant.nu, self._frames)
            self._truth_pub.publish(truth)
        if self._sensors is not None:
            # Lockstep: the step's time exactly; realtime: plant time (dropout windows).
            t = stamp_ns * 1e-9 if self._mode == 'lockstep' else self._plant.t
            self._sensors.publish(stamp_ns, t, self._plant.x, self._plant.derivative()[7:13],
                                  self._plant.current_velocity)

    def _on_realtime_tick(self):
        now_ns = self.get_clock().now().nanoseconds
        if self._last_tick is None:
            self._last_tick = now_ns
            self._publish_odometry(now_ns)
            return
        dt = (now_ns - self._last_tick) * 1e-9
        if dt <= 0.0:
            return
        self._last_tick = now_ns
        if dt > _MAX_REALTIME_PERIODS * self._period:
            self.get_logger().warning(
                f'node clock jumped by {dt:.3f} s; integrating only '
                f'{_MAX_REALTIME_PERIODS} periods', throttle_duration_sec=common.THROTTLE_S)
            dt = _MAX_REALTIME_PERIODS * self._period
        self._step(dt, now_ns)
        self._publish_odometry(now_ns)

    # ------------------------------------------------------------------ lockstep
    def _missing_subscribers(self):
        """Return ``topic: (seen, wanted)`` of every start condition not met yet."""
        missing = {}
        for topic, wanted in self._subscriber_waits.items():
            own = sum(1 for sub in self.subscriptions if sub.topic_name == topic)
            seen = self.count_subscribers(topic) - own
            if seen < wanted:
                missing[topic] = (seen, wanted)
        return missing

    def _input_matched(self):
        # With sensors on, an estimator may read the sensors and not the true odometry.
        read = self._odom_pub.get_subscription_count() > 0 or (
            self._sensors is not None and self._sensors.has_subscribers())
        if not (read and self._input_sub.get_publisher_count() > 0):
            return False
        missing = self._missing_subscribers()
        if missing:
            self.get_logger().info(
                'lockstep: waiting for subscribers: ' + ', '.join(
                    f'{topic} {seen}/{wanted}' for topic, (seen, wanted) in missing.items()),
                throttle_duration_sec=common.THROTTLE_S)
        return not missing

    def _publish_current(self):
        conversions.fill_stamp(self._clock_msg.clock, self._t_ns)
        self._clock_pub.publish(self._clock_msg)
        self._publish_odometry(self._t_ns)
        self._waiting = True
        self._wait_start = self._wall.now().nanoseconds

    def _advance(self):
        self._waiting = False
        self._step(self._period_ns * 1e-9, self._t_ns)  # exactly the stamp increment
        self._t_ns += self._period_ns
        # Pace on the slowest reliable reader: the depth-1 history would otherwise drop
        # the last odometry for a reader that has not acknowledged it yet.
        acked = self._odom_pub.wait_for_all_acked(Duration(seconds=self._lockstep_timeout))
        if self._sensors is not None:
            acked = self._sensors.wait_for_all_acked(self._lockstep_timeout) and acked
        if not acked:
            self.get_logger().warning(
                f'lockstep: an odom or sensor subscriber did not acknowledge within '
                f'{self._lockstep_timeout:g} s; it may miss messages',
                throttle_duration_sec=common.THROTTLE_S)
        self._publish_current()

    def _on_lockstep_timer(self):
        now = self._wall.now().nanoseconds
        if not self._started:
            if not self._input_matched():
                self._matched_since = None
                return
            if self._matched_since is None:
                self._matched_since = now
                return
            if (now - self._matched_since) * 1e-9 < _LOCKSTEP_SETTLE_S:
                return
            self._started = True
            self.get_logger().info('lockstep: controller connected, starting at t = 0')
            self._publish_current()
            return
        if self._waiting and (now - self._wait_start) * 1e-9 > self._lockstep_timeout:
            self._timeouts += 1
            self.get_logger().warning(
                f'lockstep: no answer to the odometry of t = {self._t_ns * 1e-9:.3f} s '
                f'within {self._lockstep_timeout:g} s; continuing with the last input '
                f'({self._timeouts} timeouts so far)', throttle_duration_sec=common.THROTTLE_S)
            self._advance()

    @property
    def timeouts(self):
        """Return the number of lockstep steps that continued after a timeout."""
        return self._timeouts if self._mode == 'lockstep' else 0

    @property
    def sim_time(self):
        """Return the simulated time of the last published odometry (s, lockstep)."""
        return self._t_ns * 1e-9 if self._mode == 'lockstep' else self._plant.t


def main(args=None):
    """Run the plant_simulator node (console script ``plant_simulator``)."""
    return common.run_node(PlantSimulator, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
