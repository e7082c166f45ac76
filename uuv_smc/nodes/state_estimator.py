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
The ``state_estimator`` node: sensor topics and ``cmd_wrench`` in, ``odom`` out.

A thin wrapper around :class:`uuv_smc.core.estimation.ModelAidedEstimator` (an
error-state EKF on the vehicle model with the commanded wrench, docs/estimation.md). It
subscribes to ``imu`` (``sensor_msgs/Imu``), ``dvl`` and the optional ``water_track``
(the DVL's velocity through the water; ``geometry_msgs/TwistWithCovarianceStamped``),
``depth`` and ``position_fix``
(``geometry_msgs/PoseWithCovarianceStamped``) and ``cmd_wrench``
(``geometry_msgs/WrenchStamped``), and publishes ``nav_msgs/Odometry`` with covariance on
``odom`` (remap it, e.g. ``-r odom:=odom_est``) and the disturbance estimate on
``~/disturbance`` (``std_msgs/Float64MultiArray``: the values, then their standard
deviations; a current in the world frame, a force bias in the body frame, the node's
convention) and the model-error parameters on ``~/model_error`` (the same layout: the
damping scales ``exp(eta)`` (6, 1 = the nominal's damping), then the wrench bias (6, N
and N m, body frame, the node's convention), as ``model_error`` has them; then their
standard deviations, the scales' to first order ``exp(eta) sigma_eta``).

``mode: realtime``
    A timer at ``rate`` publishes the estimate at the node clock's now, predicted from
    the last measurement (none while nothing was fused for ``output_timeout``).
``mode: lockstep``
    Each ``imu`` message (the simulator publishes it last in each step) that passes the
    checks, and is newer than the last odometry, is answered by one ``odom`` stamped like
    it, after the measurements of that step are fused (contract, "Sensor level").

Input checks: wrong frame ids, NaN/Inf, zero quaternions and out-of-range values are
dropped and counted with a throttled warning (:attr:`StateEstimator.dropped`), as are
stamps more than ``max_stamp_lead`` ahead of the node clock; the filter itself refuses
(and counts) measurements older than its history, outliers beyond its gate and anything
that would make it non-finite. Nothing non-finite is ever published.
Health: ``/diagnostics`` at 1 Hz (:func:`uuv_smc.nodes.health.estimator_status`).
"""

import functools

from geometry_msgs.msg import PoseWithCovarianceStamped
from geometry_msgs.msg import TwistWithCovarianceStamped
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from sensor_msgs.msg import Imu
from std_msgs.msg import Float64MultiArray

from uuv_smc.core.estimation import EstimatorError
from uuv_smc.core.estimation import KINEMATIC
from uuv_smc.core.estimation import ModelAidedEstimator
from uuv_smc.core.geometry import frames
from uuv_smc.core.model.vehicle_file import load_vehicle
from uuv_smc.nodes import common
from uuv_smc.nodes import conversions
from uuv_smc.nodes import estimator_inputs
from uuv_smc.nodes import estimator_params
from uuv_smc.nodes import health
from uuv_smc.nodes.diagnostics import DiagnosticsPublisher
from uuv_smc.nodes.estimator_params import StateEstimatorError  # noqa: F401 - re-exported

#: Queue depth of the sensor subscriptions: a step's messages arrive together.
SENSOR_QUEUE_DEPTH = 20
TOPICS = ('imu', 'dvl', 'water_track', 'depth', 'position_fix', 'cmd_wrench')


class StateEstimator(Node):
    """
    Model-aided navigation filter node: sensor topics and cmd_wrench in, odom out.

    Parameters
    ----------
    node_name : str, optional
        Node name (default ``'state_estimator'``).
    **kwargs
        Passed to :class:`rclpy.node.Node` (``context=``, ``parameter_overrides=`` ...).

    Raises
    ------
    uuv_smc.core.errors.VehicleConfigError
        If the vehicle file is invalid.
    StateEstimatorError
        If a parameter is invalid (the message names it).

    """

    DEFAULT_NAME = 'state_estimator'

    def __init__(self, node_name=DEFAULT_NAME, **kwargs):
        super().__init__(node_name, **kwargs)
        cfg = estimator_params.declare_parameters(self)
        common.add_parameter_callbacks(self, self._validate_parameters, self._apply_parameters)
        self._cfg = cfg
        self._frames = cfg['frames']
        self._mode = cfg['mode']
        self._imu_frame = cfg['imu_frame'] or self._frames.body_frame
        self._dvl_frame = cfg['dvl_frame'] or self._frames.body_frame
        self._fallback = {
            'imu': {'orientation': cfg['fallback.orientation_variance'],
                    'angular_velocity': cfg['fallback.angular_velocity_variance']},
            'dvl': cfg['fallback.dvl_variance'], 'water_track': cfg['fallback.dvl_variance'],
            'depth': cfg['fallback.depth_variance'],
            'position_fix': cfg['fallback.position_variance']}
        try:
            config = estimator_params.estimator_config(cfg)
        except ValueError as exc:
            raise StateEstimatorError(f'parameters: {exc}') from None
        vehicle = None
        self._vehicle_name = 'none'
        if cfg['propagation'] != KINEMATIC:
            vehicle = load_vehicle(cfg['vehicle_config'])
            self._vehicle_name = vehicle.name
        self.estimator = ModelAidedEstimator(vehicle, config)
        self.dropped = {topic: {} for topic in TOPICS}
        self.published = 0
        self.output_refused = 0
        self._last_stamp_ns = None       # of the last odometry published
        self._last_fused_ns = None       # node clock when a measurement was last fused

        self._odom_pub = self.create_publisher(Odometry, 'odom', common.state_qos())
        self._dist_pub = self.create_publisher(Float64MultiArray, '~/disturbance',
                                               common.DEBUG_QOS)
        self._model_error_pub = self.create_publisher(Float64MultiArray, '~/model_error',
                                                      common.DEBUG_QOS)
        qos = common.state_qos(cfg['sensor_reliability'])
        qos.depth = SENSOR_QUEUE_DEPTH
        # imu last: the executor serves the subscriptions ready together in creation
        # order, so a step's other measurements are fused before its imu answers it.
        self.create_subscription(WrenchStamped, 'cmd_wrench', self._on_wrench,
                                 common.COMMAND_QOS)
        self.create_subscription(TwistWithCovarianceStamped, 'dvl', self._on_dvl, qos)
        self.create_subscription(TwistWithCovarianceStamped, 'water_track',
                                 self._on_water_track, qos)
        self.create_subscription(PoseWithCovarianceStamped, 'depth', self._on_depth, qos)
        self.create_subscription(PoseWithCovarianceStamped, 'position_fix', self._on_fix, qos)
        self.create_subscription(Imu, 'imu', self._on_imu, qos)
        self._timer = None
        if self._mode == 'realtime':
            self._timer = self.create_timer(1.0 / cfg['rate'], self._on_timer)
        self._diagnostics = DiagnosticsPublisher(
            self, functools.partial(health.estimator_status, self),
            hardware_id=self._vehicle_name)
        self.get_logger().info(
            f'state estimator ({cfg["propagation"]}, vehicle {self._vehicle_name!r}, '
            f'disturbance {config.disturbance}), mode {self._mode}'
            + (f' at {cfg["rate"]:g} Hz' if self._mode == 'realtime' else '')
            + f', frames {self._frames}')

    # ------------------------------------------------------------------ parameters
    def _validate_parameters(self, params):
        try:
            estimator_params.candidate(self._cfg, params)
        except (ValueError, TypeError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, params):
        self._cfg, config = estimator_params.candidate(self._cfg, params)
        self.estimator.config = config
        self.estimator.predictor.config = config
        self.get_logger().info('parameters updated: ' + ', '.join(p.name for p in params))

    # ------------------------------------------------------------------ inputs
    def _drop(self, topic, reason, detail):
        counts = self.dropped[topic]
        counts[reason] = counts.get(reason, 0) + 1
        self.get_logger().warning(
            f'{topic} dropped ({detail}); {sum(counts.values())} dropped so far',
            throttle_duration_sec=common.THROTTLE_S)

    def _read(self, topic, reader, msg, *args):
        """Return ``(t_ns, measurement)`` of a message, or None (dropped and counted)."""
        try:
            t_ns, m = reader(msg, self._frames, *args)
        except conversions.MessageRejected as exc:
            self._drop(topic, exc.reason, str(exc))
            return None
        lead = self._cfg['max_stamp_lead']
        now_ns = self.get_clock().now().nanoseconds
        if lead > 0.0 and now_ns > 0 and (t_ns - now_ns) * 1e-9 > lead:
            self._drop(topic, 'future', f'stamp {t_ns * 1e-9:.3f} s is '
                                        f'{(t_ns - now_ns) * 1e-9:.3f} s ahead of the clock')
            return None
        return t_ns, m

    def _fuse(self, topic, m):
        if self.estimator.update(m):
            self._last_fused_ns = self.get_clock().now().nanoseconds
            return True
        counts = self.estimator.counters[topic]
        reasons = self.estimator.rejections[topic]
        self.get_logger().warning(
            f'{topic} refused by the filter ({", ".join(f"{k} {v}" for k, v in reasons.items())}'
            f'; {counts["rejected"]} refused so far)', throttle_duration_sec=common.THROTTLE_S)
        return False

    def _on_imu(self, msg):
        got = self._read('imu', estimator_inputs.imu_to_measurement, msg, self._imu_frame,
                         self._fallback['imu'])
        if got is None:
            return
        t_ns, m = got
        self._fuse('imu', m)
        if self._mode == 'lockstep':
            if self._last_stamp_ns is not None and t_ns <= self._last_stamp_ns:
                return   # a late or repeated sample: fused (or refused), not a new step
            self._publish(t_ns)

    def _on_dvl(self, msg):
        got = self._read('dvl', estimator_inputs.dvl_to_measurement, msg, self._dvl_frame,
                         self._fallback['dvl'])
        if got is not None:
            self._fuse('dvl', got[1])

    def _on_water_track(self, msg):
        got = self._read('water_track', estimator_inputs.water_track_to_measurement, msg,
                         self._dvl_frame, self._fallback['water_track'])
        if got is not None:
            self._fuse('water_track', got[1])

    def _on_depth(self, msg):
        got = self._read('depth', estimator_inputs.depth_to_measurement, msg,
                         self._fallback['depth'])
        if got is not None:
            self._fuse('depth', got[1])

    def _on_fix(self, msg):
        got = self._read('position_fix', estimator_inputs.fix_to_measurement, msg,
                         self._fallback['position_fix'])
        if got is not None:
            self._fuse('position_fix', got[1])

    def _on_wrench(self, msg):
        try:
            t_ns, tau = conversions.wrench_to_array(msg, self._frames)
        except conversions.MessageRejected as exc:
            self._drop('cmd_wrench', exc.reason, str(exc))
            return
        if not self.estimator.command(t_ns * 1e-9, tau):
            reasons = self.estimator.rejections['command']
            self.get_logger().warning(
                f'cmd_wrench refused by the filter ({reasons})',
                throttle_duration_sec=common.THROTTLE_S)

    # ------------------------------------------------------------------ outputs
    def _on_timer(self):
        if not self.estimator.initialized or self._last_fused_ns is None:
            return
        now_ns = self.get_clock().now().nanoseconds
        if (now_ns - self._last_fused_ns) * 1e-9 > self._cfg['output_timeout']:
            return
        if self._last_stamp_ns is not None and now_ns <= self._last_stamp_ns:
            return
        self._publish(now_ns)

    def _publish(self, t_ns):
        """Publish the estimate at ``t_ns`` on ``odom`` (and ``~/disturbance``) if finite."""
        try:
            nav = self.estimator.estimate(t_ns * 1e-9)
        except EstimatorError as exc:
            self.output_refused += 1
            self.get_logger().warning(f'no odometry for {t_ns * 1e-9:.3f} s: {exc}',
                                      throttle_duration_sec=common.THROTTLE_S)
            return
        pose_cov, twist_cov = estimator_inputs.odometry_covariances(
            nav, self._frames.convention)
        sigma = np.sqrt(np.maximum(np.diag(nav.disturbance_cov), 0.0))
        dist = nav.disturbance
        if dist.size == 3:
            dist = frames.world_vector_from_ned(dist, self._frames.convention)
            sigma = np.abs(frames.world_vector_from_ned(sigma, self._frames.convention))
        elif dist.size == 6:
            dist = frames.wrench_from_frd(dist, self._frames.convention)
            sigma = np.abs(frames.wrench_from_frd(sigma, self._frames.convention))
        model_error = self._model_error_values(nav)
        values = [nav.p, nav.q, nav.nu, pose_cov, twist_cov, dist, sigma, model_error]
        if not all(np.all(np.isfinite(v)) for v in values):
            self.output_refused += 1
            self.get_logger().error('the estimate is not finite: not published',
                                    throttle_duration_sec=common.THROTTLE_S)
            return
        msg = conversions.fill_odometry(Odometry(), t_ns, nav.p, nav.q, nav.nu, self._frames)
        msg.pose.covariance = pose_cov
        msg.twist.covariance = twist_cov
        self._odom_pub.publish(msg)
        self._last_stamp_ns = t_ns
        self.published += 1
        self._dist_pub.publish(Float64MultiArray(
            data=[float(v) for v in dist] + [float(v) for v in sigma]))
        if model_error.size:
            self._model_error_pub.publish(Float64MultiArray(
                data=[float(v) for v in model_error]))

    def _model_error_values(self, nav):
        """Return ``~/model_error``'s data: the scales and the bias, then their sigmas."""
        e = nav.model_error
        sigma = np.sqrt(np.maximum(np.diag(nav.model_error_cov), 0.0))
        values, sigmas = [], []
        n = 0
        if self.estimator.predictor.damping_scale:
            scale = np.exp(e[:6])
            values.append(scale)
            sigmas.append(scale * sigma[:6])
            n = 6
        if e.size > n:
            values.append(frames.wrench_from_frd(e[n:], self._frames.convention))
            sigmas.append(np.abs(frames.wrench_from_frd(sigma[n:], self._frames.convention)))
        return np.concatenate(values + sigmas) if values else np.zeros(0)

    # ------------------------------------------------------------------ introspection
    @property
    def mode(self):
        """Return ``'realtime'`` or ``'lockstep'``."""
        return self._mode

    def status_time(self):
        """Return the time (s) at which sensor ages are taken: the node clock, or the filter's."""
        if self._mode == 'lockstep' and self.estimator.t is not None:
            return self.estimator.t
        return self.get_clock().now().nanoseconds * 1e-9


def main(args=None):
    """Run the state_estimator node (console script ``state_estimator``)."""
    return common.run_node(StateEstimator, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
