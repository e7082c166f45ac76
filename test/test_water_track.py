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
The DVL's water track (velocity through the water): sensor, filter update and nodes.

Holding still in a current, the thrust fixes only the product of the damping and the
current, so a model-aided filter on a wrong model cannot tell the two apart
(docs/estimation.md); a water-track velocity measures the current directly.
"""

from conftest import spin_until
from estimator_msgs import dvl_msg
from estimator_msgs import imu_msg
from hostile import deliver
from nav_msgs.msg import Odometry
import numpy as np
import pytest
import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy

from uuv_smc.core.config import read_ros_params
from uuv_smc.core.config import resolve_config
from uuv_smc.core.control.builder import build_controller
from uuv_smc.core.estimation import EstimatorConfig
from uuv_smc.core.estimation import ModelAidedEstimator
from uuv_smc.core.estimation.errorstate import FilterState
from uuv_smc.core.estimation.updates import check_measurement
from uuv_smc.core.estimation.updates import measurement_rows
from uuv_smc.core.geometry.rotations import quat_from_euler
from uuv_smc.core.geometry.rotations import quat_to_rotmat
from uuv_smc.core.model.measurements import ImuMeasurement
from uuv_smc.core.model.measurements import WaterTrackMeasurement
from uuv_smc.core.model.sensor_suite import SensorSuite
from uuv_smc.core.model.vehicle_file import load_vehicle
from uuv_smc.core.simulation import closed_loop
from uuv_smc.core.simulation import sensed_loop
from uuv_smc.core.simulation import study
from uuv_smc.nodes.plant_simulator import PlantSimulator
from uuv_smc.nodes.state_estimator import StateEstimator

CURRENT = np.array([0.2, -0.1, 0.05])     # world NED (m/s)


def _state(depth=5.0, yaw=0.7, nu=(0.5, 0.1, -0.05, 0.0, 0.0, 0.2)):
    x = np.zeros(13)
    x[2] = depth
    x[3:7] = quat_from_euler(0.05, -0.1, yaw)
    x[7:13] = nu
    return x


def _water(measurements):
    return [m for m in measurements if isinstance(m, WaterTrackMeasurement)]


def test_off_by_default_and_measures_the_velocity_through_the_water():
    assert 'water_track' not in SensorSuite(None, seed=0).enabled
    suite = SensorSuite({'water_track': {'enabled': True, 'sigma': 0.0}}, seed=0)
    x = _state()
    got = _water(suite.measure(0.0, x, np.zeros(6), CURRENT))
    R = quat_to_rotmat(x[3:7])
    np.testing.assert_allclose(got[0].v, x[7:10] - R.T @ CURRENT, rtol=0.0, atol=1e-12)
    # still water (no current given): the velocity over ground
    still = SensorSuite({'water_track': {'enabled': True, 'sigma': 0.0}}, seed=0)
    np.testing.assert_allclose(_water(still.measure(0.0, x, np.zeros(6)))[0].v, x[7:10],
                               rtol=0.0, atol=1e-12)


@pytest.mark.parametrize('x, reason', [
    (_state(depth=26.0), 'altitude'),                       # 4 m above the 30 m seabed
    (_state(nu=(8.0, 0.0, 0.0, 0.0, 0.0, 0.0)), 'speed'),   # beyond 7.5 m/s
])
def test_no_water_track_near_the_seabed_or_too_fast(x, reason):
    suite = SensorSuite({'water_track': {'enabled': True}}, seed=0)
    assert _water(suite.measure(0.0, x, np.zeros(6), CURRENT)) == []
    status = suite.status()['water_track']
    assert status.in_dropout and status.reason == reason and status.dropped == 1


def test_the_update_jacobian_matches_finite_differences():
    # r = v_m - (v - R^T V_c) at the state injected with a small error, against H dx.
    config = EstimatorConfig()
    n = 12 + 3 + config.n_model_error
    s = FilterState(0.0, [1.0, 2.0, 3.0], quat_from_euler(0.2, -0.3, 1.1),
                    [0.4, -0.2, 0.1, 0.05, -0.02, 0.3], [0.25, -0.15, 0.0], np.zeros(0),
                    np.eye(n) * 1e-3, np.zeros(config.n_model_error))
    m = WaterTrackMeasurement(0.0, np.array([0.1, 0.2, -0.1]), np.eye(3) * 4e-4)
    _, _, values = check_measurement(m, config)
    r0, H, _ = measurement_rows('water_track', values, s, config)
    eps = 1e-6
    for i in range(n):
        dx = np.zeros(n)
        dx[i] = eps
        plus, minus = s.copy(), s.copy()
        plus.inject(dx)
        minus.inject(-dx)
        r_plus = measurement_rows('water_track', values, plus, config)[0]
        r_minus = measurement_rows('water_track', values, minus, config)[0]
        # r = v_m - h: a change of the state moves r by -H dx
        np.testing.assert_allclose(-(r_plus - r_minus) / (2 * eps), H[:, i], rtol=0.0,
                                   atol=1e-8, err_msg=f'column {i}')


def _imu(t):
    return ImuMeasurement(t, quat_from_euler(0.0, 0.0, 1.2), np.zeros(3), np.zeros(3),
                          cov_q=np.eye(3) * 1e-4)


def test_waits_for_an_attitude_then_fused():
    # Started on its prior (attitude sigma 1 rad), the filter has no heading to refer the
    # velocity through the water to; after one AHRS sample it has.
    est = ModelAidedEstimator(None, EstimatorConfig())
    m = WaterTrackMeasurement(0.0, np.array([0.2, -0.1, 0.0]), np.eye(3) * 4e-4)
    assert est.update(m) is False
    assert est.rejections['water_track'] == {'attitude_unknown': 1}
    assert est.update(_imu(0.0)) is True
    assert est.update(WaterTrackMeasurement(0.02, m.v, m.cov)) is True


def test_refused_and_counted_without_a_current_in_the_state():
    est = ModelAidedEstimator(None, EstimatorConfig(disturbance='force'))
    m = WaterTrackMeasurement(0.0, np.zeros(3), np.eye(3) * 4e-4)
    assert est.update(m) is False
    assert est.rejections['water_track'] == {'no_current': 1}
    assert not est.initialized


def _station_current_error(water_track):
    """[WU] nominal, [VB] plant, station keeping in the 0.3 m/s current: the current error."""
    flat = study.variant_params(read_ros_params(resolve_config('smc_bluerov2_heavy')), 'smc')
    built = build_controller(flat)
    duration = 40.0
    out = sensed_loop.simulate_sensed(
        load_vehicle('bluerov2_heavy'), built.vehicle, None, None,
        study.make_reference('station', duration, 50.0), duration, 50.0,
        current=closed_loop.ROBUSTNESS_CURRENT, seed=1, estimator='model',
        controller=built.controller,
        sensors={'water_track': {'enabled': True}} if water_track else None)
    return sensed_loop.navigation_metrics(out, 10.0, converged_time=duration / 2.0)[
        'disturbance_relative_error']


def test_the_water_track_separates_the_current_from_a_wrong_damping():
    # Measured (seed 1): 34 % without the water track (the damping scale and the current
    # trade against each other), 7 % with it; issue 20's goal is 20 %.
    without = _station_current_error(False)
    with_wt = _station_current_error(True)
    assert without > 0.2, without
    assert with_wt < 0.2, with_wt


class _Listener(Node):
    """Answer every odometry with a zero wrench; record the water track."""

    def __init__(self, context):
        super().__init__('water_listener', context=context)
        from geometry_msgs.msg import TwistWithCovarianceStamped
        from geometry_msgs.msg import WrenchStamped
        qos = QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE)
        self.pub = self.create_publisher(WrenchStamped, 'cmd_wrench', qos)
        self.create_subscription(Odometry, 'odom', self.on_odom, qos)
        self.water = []
        self.create_subscription(TwistWithCovarianceStamped, 'water_track', self.water.append,
                                 qos)

    def on_odom(self, msg):
        from geometry_msgs.msg import WrenchStamped
        out = WrenchStamped()
        out.header.stamp = msg.header.stamp
        out.header.frame_id = msg.child_frame_id
        self.pub.publish(out)


def test_plant_publishes_the_water_track_in_the_body_frame(ros_context, executor):
    # At rest heading east (ENU yaw 0: body x east) in a current of 0.2 m/s east and
    # 0.1 m/s north, the water passes the body at (-0.2, -0.1, 0) FLU.
    plant = PlantSimulator(context=ros_context, parameter_overrides=[
        Parameter('mode', value='lockstep'), Parameter('lockstep_timeout', value=10.0),
        Parameter('initial.position', value=[0.0, 0.0, -5.0]),
        Parameter('current.mean', value=[0.2, 0.1, 0.0]),
        Parameter('sensors.enabled', value=True),
        Parameter('sensors.water_track.enabled', value=True),
        Parameter('lockstep.wait_for_subscribers', value=['odom:1', 'water_track:1'])])
    listener = _Listener(ros_context)
    for node in (plant, listener):
        executor.add_node(node)
    try:
        assert spin_until(executor, lambda: len(listener.water) >= 4, 60.0)
    finally:
        for node in (plant, listener):
            executor.remove_node(node)
            node.destroy_node()
    msg = listener.water[0]
    assert msg.header.frame_id == 'base_link'
    v = msg.twist.twist.linear
    np.testing.assert_allclose([v.x, v.y, v.z], [-0.2, -0.1, 0.0], atol=0.1)   # 5 sigma
    cov = np.reshape(msg.twist.covariance, (6, 6))
    np.testing.assert_allclose(np.diag(cov)[:3], [0.02 ** 2] * 3, rtol=1e-12)
    stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in listener.water]
    np.testing.assert_allclose(np.diff(stamps), 0.5, atol=1e-9)                # 2 Hz


@pytest.mark.parametrize('disturbance, accepted', [('current', 1), ('force', 0)])
def test_estimator_node_fuses_the_water_track_topic(ros_context, disturbance, accepted):
    node = StateEstimator(context=ros_context, parameter_overrides=[
        Parameter('mode', value='lockstep'), Parameter('disturbance', value=disturbance)])
    try:
        deliver(node, 'imu', imu_msg(_imu(0.0)))
        deliver(node, 'water_track', dvl_msg(WaterTrackMeasurement(
            0.0, np.array([0.3, -0.1, 0.0]), np.eye(3) * 4e-4)))
        counts = node.estimator.counters['water_track']
        assert counts['accepted'] == accepted
        assert counts['rejected'] == 1 - accepted
        if not accepted:
            assert node.estimator.rejections['water_track'] == {'no_current': 1}
    finally:
        node.destroy_node()


def test_no_other_topic_appears_without_it(ros_context):
    plant = PlantSimulator(context=ros_context, parameter_overrides=[
        Parameter('sensors.enabled', value=True)])
    try:
        topics = {pub.topic_name for pub in plant.publishers}
        assert '/dvl' in topics and '/water_track' not in topics
    finally:
        plant.destroy_node()
    assert rclpy.ok(context=ros_context)
