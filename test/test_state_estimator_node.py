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
Issue 20: the ``state_estimator`` node (lockstep over DDS, in-process checks, parameters).

The sensor messages come from the synthetic run of :mod:`estimation_synth`, converted to
REP-103 messages by :mod:`estimator_msgs`, so the tests do not depend on the simulator's
sensor topics.
"""

from conftest import matched
from conftest import spin_until
from estimation_synth import make_run
from estimator_msgs import BUILDERS
from estimator_msgs import imu_msg
from estimator_msgs import wrench_msg
from hostile import all_finite
from hostile import Capture
from hostile import deliver
from nav_msgs.msg import Odometry
import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter

from uuv_smc.core.geometry import frames
from uuv_smc.core.geometry.rotations import quat_angle
from uuv_smc.nodes import conversions
from uuv_smc.nodes import health
from uuv_smc.nodes.diagnostics import ERROR
from uuv_smc.nodes.diagnostics import OK
from uuv_smc.nodes.diagnostics import STALE
from uuv_smc.nodes.diagnostics import WARN
from uuv_smc.nodes.diagnostics import Window
from uuv_smc.nodes.estimator_params import StateEstimatorError
from uuv_smc.nodes.state_estimator import StateEstimator
from uuv_smc.nodes.state_estimator import TOPICS

CURRENT = (0.2, -0.1, 0.0)


def _steps(run):
    """Group the run's events by arrival step: [(t, [(kind, obj), ...])], imu last."""
    steps = {}
    for t, kind, obj in run.events:
        steps.setdefault(round(t / 0.02), []).append((kind, obj))
    return [(k * 0.02, events) for k, events in sorted(steps.items())]


def _odom_state(msg, convention='enu_flu'):
    cfg = type('F', (), {'convention': convention, 'world_frame': msg.header.frame_id,
                         'body_frame': msg.child_frame_id})()
    return conversions.odometry_to_state(msg, cfg)


def test_lockstep_over_dds_one_odom_per_imu_stamped_like_it(ros_context, executor):
    run = make_run(duration=1.0, current=CURRENT)
    node = StateEstimator(context=ros_context, parameter_overrides=[
        Parameter('mode', value='lockstep')])
    sim = rclpy.create_node('fake_simulator', context=ros_context)
    executor.add_node(node)
    executor.add_node(sim)
    qos = 10
    pubs = {topic: sim.create_publisher(type_, topic, qos) for topic, type_ in (
        ('imu', imu_msg(run.events[-2][2]).__class__),
        ('dvl', BUILDERS['dvl'](run.events[0][2]).__class__),
        ('water_track', BUILDERS['dvl'](run.events[0][2]).__class__),
        ('depth', BUILDERS['depth'](run.events[1][2]).__class__),
        ('position_fix', BUILDERS['depth'](run.events[1][2]).__class__),
        ('cmd_wrench', wrench_msg(0.0, np.zeros(6)).__class__))}
    received = []
    sim.create_subscription(Odometry, 'odom', received.append, 10)
    assert spin_until(executor, lambda: all(matched(sim, t) for t in TOPICS + ('odom',)),
                      10.0)
    steps = _steps(run)
    for t, events in steps:
        n = len(received)
        for kind, obj in events:
            if kind != 'command':
                pubs[kind].publish(BUILDERS[kind](obj))
        assert spin_until(executor, lambda: len(received) == n + 1, 10.0), f'no odom at {t}'
        msg = received[-1]
        assert conversions.stamp_to_ns(msg.header.stamp) == int(round(t * 1e9))
        tau = [obj for kind, obj in events if kind == 'command'][0]
        pubs['cmd_wrench'].publish(wrench_msg(t, tau))     # the controller's answer
    assert spin_until(executor, lambda: node.estimator.counters['command']['accepted']
                      == len(steps), 10.0)
    executor.spin_once(timeout_sec=0.1)
    assert len(received) == len(steps)                     # one per step, no more
    for msg in received:
        assert (msg.header.frame_id, msg.child_frame_id) == ('odom', 'base_link')
        assert all_finite([msg])
        cov = np.array(msg.pose.covariance).reshape(6, 6)
        assert np.all(np.linalg.eigvalsh(cov) > 0.0)
    # every message of the run was fused (DDS does not order topics against each other,
    # so the in-process test below checks the values)
    counts = {kind: sum(1 for _, k, _ in run.events if k == kind) for kind in BUILDERS}
    assert {k: node.estimator.counters[k]['accepted'] for k in BUILDERS} == counts
    assert node.estimator.counters['position_fix']['late'] >= 1
    sim.destroy_node()


@pytest.fixture
def lockstep(ros_context):
    node = StateEstimator(context=ros_context, parameter_overrides=[
        Parameter('mode', value='lockstep')])
    yield node, Capture(node)
    node.destroy_node()


FRAMES = {'enu_flu': ('odom', 'base_link'), 'ned_frd': ('odom_ned', 'base_link_frd')}


@pytest.mark.parametrize('convention', ['enu_flu', 'ned_frd'])
def test_lockstep_in_process_tracks_the_truth(ros_context, convention):
    # 6 s in-process (no DDS): the published odometry follows the truth; the pose and its
    # world-frame covariance are the NED estimate converted at the boundary.
    node = StateEstimator(context=ros_context, parameter_overrides=[
        Parameter('mode', value='lockstep'), Parameter('frame_convention', value=convention)])
    cap = Capture(node)
    world, body = FRAMES[convention]
    run = make_run(duration=6.0, current=CURRENT)
    for t, events in _steps(run):
        for kind, obj in events:
            if kind == 'command':
                deliver(node, 'cmd_wrench', wrench_msg(t, obj, convention, body))
            else:
                frame = world if kind in ('depth', 'position_fix') else body
                deliver(node, kind, BUILDERS[kind](obj, convention, frame))
    odom = cap.on('odom')
    assert len(odom) == len(run.t) and all_finite(odom)
    assert {(o.header.frame_id, o.child_frame_id) for o in odom} == {(world, body)}
    _, p, q, nu = _odom_state(odom[-1], convention)
    assert np.linalg.norm(p - run.p[-1]) < 0.3                  # 0.3 m fix sigma
    assert np.linalg.norm(nu[:3] - run.nu[-1, :3]) < 0.05
    assert np.degrees(quat_angle(q, run.q[-1])) < 2.0
    # covariance: ENU position block = NED block with x and y swapped
    nav = node.estimator.estimate(run.t[-1])
    np.testing.assert_allclose(p, nav.p, atol=1e-9)
    cov = np.array(odom[-1].pose.covariance).reshape(6, 6)
    order = [1, 0, 2] if convention == 'enu_flu' else [0, 1, 2]
    np.testing.assert_allclose(np.diag(cov)[:3], np.diag(nav.cov)[order], rtol=1e-9)
    twist = np.array(odom[-1].twist.covariance).reshape(6, 6)
    np.testing.assert_allclose(np.diag(twist), np.diag(nav.cov)[6:12], rtol=1e-9)
    dist = cap.on('disturbance')[-1].data
    current = frames.world_vector_from_ned(np.array(CURRENT), convention)
    assert len(dist) == 6 and np.linalg.norm(np.array(dist[:2]) - current[:2]) < 0.1
    # ~/model_error: the damping scales and the wrench bias (the node's body convention),
    # then their standard deviations, as the filter has them
    model_error = np.array(cap.on('model_error')[-1].data)
    assert len(cap.on('model_error')) == len(odom) and model_error.shape == (24,)
    np.testing.assert_allclose(model_error[:6], np.exp(nav.model_error[:6]), rtol=1e-12)
    np.testing.assert_allclose(
        model_error[6:12], frames.wrench_from_frd(nav.model_error[6:], convention),
        rtol=1e-12, atol=1e-15)
    sigma = np.sqrt(np.diag(nav.model_error_cov))
    np.testing.assert_allclose(model_error[12:18], np.exp(nav.model_error[:6]) * sigma[:6],
                               rtol=1e-12)
    np.testing.assert_allclose(model_error[18:],
                               np.abs(frames.wrench_from_frd(sigma[6:], convention)),
                               rtol=1e-12)
    node.destroy_node()


@pytest.mark.parametrize('model_error, size', [('none', 0), ('damping', 12), ('bias', 12)])
def test_model_error_topic_follows_the_model_error(ros_context, model_error, size):
    node = StateEstimator(context=ros_context, parameter_overrides=[
        Parameter('mode', value='lockstep'), Parameter('model_error', value=model_error)])
    cap = Capture(node)
    run = make_run(duration=0.5)
    for t, events in _steps(run):
        for kind, obj in events:
            if kind == 'command':
                deliver(node, 'cmd_wrench', wrench_msg(t, obj, 'enu_flu', 'base_link'))
            else:
                frame = 'odom' if kind in ('depth', 'position_fix') else 'base_link'
                deliver(node, kind, BUILDERS[kind](obj, 'enu_flu', frame))
    published = cap.on('model_error')
    assert len(cap.on('odom')) == len(run.t)
    assert len(published) == (len(run.t) if size else 0)
    assert all(len(m.data) == size for m in published)
    node.destroy_node()


def test_a_repeated_or_late_imu_is_fused_but_answers_no_new_step(lockstep):
    node, cap = lockstep
    run = make_run(duration=0.1)
    imus = [obj for _, kind, obj in run.events if kind == 'imu']
    for k in (1, 3, 3, 2):
        deliver(node, 'imu', imu_msg(imus[k]))
    assert len(cap.on('odom')) == 2                            # steps 1 and 3
    assert node.estimator.counters['imu']['accepted'] == 4
    assert node.estimator.counters['imu']['late'] == 1


@pytest.mark.parametrize('field, value, reason', [
    ('frame', 'map', 'wrong_frame'), ('nan', None, 'non_finite'),
    ('zero_q', None, 'zero_quaternion'), ('huge', None, 'out_of_range')])
def test_malformed_imu_is_dropped_counted_and_not_answered(lockstep, field, value, reason):
    node, cap = lockstep
    run = make_run(duration=0.02)
    m = [obj for _, kind, obj in run.events if kind == 'imu'][0]
    msg = imu_msg(m)
    if field == 'frame':
        msg.header.frame_id = value
    elif field == 'nan':
        msg.angular_velocity.x = float('nan')
    elif field == 'zero_q':
        msg.orientation.x = msg.orientation.y = msg.orientation.z = msg.orientation.w = 0.0
    else:
        msg.angular_velocity.z = 1e9
    deliver(node, 'imu', msg)
    assert node.dropped['imu'] == {reason: 1}
    assert cap.on('odom') == []


def test_realtime_publishes_at_the_node_clock_and_stops_when_nothing_is_fused(ros_context):
    node = StateEstimator(context=ros_context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('output_timeout', value=0.5)])
    try:
        from rclpy.time import Time as RclTime
        clock = node.get_clock()
        clock._set_ros_time_is_active(True)
        cap = Capture(node)
        run = make_run(duration=0.1)
        t0 = 100 * 10 ** 9
        clock.set_ros_time_override(RclTime(nanoseconds=t0))
        node._on_timer()
        assert cap.on('odom') == []                   # nothing fused yet
        m = [obj for _, kind, obj in run.events if kind == 'imu'][0]
        deliver(node, 'imu', imu_msg(m, t_ns=t0))
        for k in range(1, 4):
            clock.set_ros_time_override(RclTime(nanoseconds=t0 + k * 20_000_000))
            node._on_timer()
        odom = cap.on('odom')
        assert [conversions.stamp_to_ns(o.header.stamp) - t0 for o in odom] == \
            [20_000_000, 40_000_000, 60_000_000]
        clock.set_ros_time_override(RclTime(nanoseconds=t0 + 600_000_000))
        node._on_timer()
        assert len(cap.on('odom')) == 3               # output_timeout: silent
        # a measurement stamped 1 s ahead of the clock is dropped (max_stamp_lead 0.5 s)
        deliver(node, 'imu', imu_msg(m, t_ns=t0 + 1_600_000_000))
        assert node.dropped['imu'] == {'future': 1}
    finally:
        node.destroy_node()


def test_diagnostics_say_which_sensors_are_live(lockstep):
    node, _ = lockstep
    window = Window()
    assert health.estimator_status(node, window)[0] == STALE
    run = make_run(duration=2.0)
    for t, events in _steps(run):
        for kind, obj in events:
            if kind == 'command':
                deliver(node, 'cmd_wrench', wrench_msg(t, obj))
            elif kind != 'position_fix':
                deliver(node, kind, BUILDERS[kind](obj))
    level, message, values = health.estimator_status(node, window)
    assert (level, message) == (OK, 'live: imu, dvl, depth, command'), message
    values = dict(values)
    assert values['imu live'] and not values['position_fix live']
    # the DVL goes silent for 1.5 s: WARN names it
    imus = [obj for _, kind, obj in make_run(duration=3.5).events if kind == 'imu']
    for m in imus[101:176]:
        deliver(node, 'imu', imu_msg(m))
    level, message, _ = health.estimator_status(node, window)
    assert level == WARN and 'dvl' in message and 'depth' in message
    assert ERROR != level


# ---------------------------------------------------------------------------- parameters

@pytest.mark.parametrize('name, value', [
    ('noise.linear_acceleration', -1.0), ('gate_probability', 0.1),
    ('gate_probability', 'high'), ('timeout.dvl', 0.0), ('command_timeout', 1e9),
    ('mode', 'lockstep'), ('rate', 10.0), ('vehicle_config', 'rexrov'),
    ('model_error', 'none'), ('noise.damping_scale', -1.0), ('current_vertical', True),
    ('noise.wrench_bias', [0.5, 0.5]), ('noise.wrench_bias', [0.5] * 5 + [-0.1]),
    ('noise.wrench_bias', 0.5)])
def test_invalid_or_read_only_parameter_changes_are_refused(ros_context, name, value):
    node = StateEstimator(context=ros_context)
    try:
        before = node.get_parameter(name).value
        result = node.set_parameters([Parameter(name, value=value)])[0]
        assert not result.successful and result.reason
        assert node.get_parameter(name).value == before
    finally:
        node.destroy_node()


def test_a_valid_runtime_change_reaches_the_filter(ros_context):
    node = StateEstimator(context=ros_context)
    try:
        result = node.set_parameters([Parameter('noise.linear_acceleration', value=0.2),
                                      Parameter('timeout.dvl', value=3.0)])
        assert all(r.successful for r in result), [r.reason for r in result]
        assert node.estimator.config.sigma_linear_acceleration == 0.2
        assert node.estimator.config.timeouts['dvl'] == 3.0
        result = node.set_parameters([Parameter('noise.damping_scale', value=0.01)])
        assert result[0].successful, result[0].reason
        # the predictor reads the damping scales' and the wrench bias's random walks
        # from the new config
        walk = [0.1, 0.1, 1.0, 1.0, 1.0, 0.1]
        result = node.set_parameters([Parameter('noise.wrench_bias', value=walk)])
        assert result[0].successful, result[0].reason
        assert node.estimator.predictor.config.sigma_model_error.tolist() == [0.01] * 6 + walk
    finally:
        node.destroy_node()


@pytest.mark.parametrize('name, value, match', [
    ('mode', 'fast', 'mode'), ('propagation', 'magic', 'propagation'),
    ('disturbance', 'wind', 'disturbance'), ('model_error', 'mass', 'model_error'),
    ('vehicle_config', 'no_such_vehicle', 'no_such_vehicle'),
    ('frame_convention', 'xyz', 'xyz')])
def test_invalid_start_parameters_are_refused_with_a_reason(ros_context, name, value, match):
    with pytest.raises(ValueError, match=match):
        StateEstimator(context=ros_context, parameter_overrides=[Parameter(name, value=value)])


def test_two_wrench_biases_are_refused_at_start(ros_context):
    with pytest.raises(ValueError, match='model_error'):
        StateEstimator(context=ros_context, parameter_overrides=[
            Parameter('disturbance', value='force'), Parameter('model_error', value='bias')])


def test_the_damping_scale_and_a_wrench_bias_are_estimated_by_default(ros_context):
    node = StateEstimator(context=ros_context)
    try:
        config = node.estimator.config
        assert config.model_error == 'damping_bias' and config.n_model_error == 12
        # a horizontal current: its down component has neither prior nor walk
        assert not config.current_vertical
        assert config.initial_sigma_disturbance[2] == 0.0 and config.sigma_disturbance[2] == 0.0
    finally:
        node.destroy_node()


def test_kinematic_propagation_needs_no_vehicle(ros_context):
    node = StateEstimator(context=ros_context, parameter_overrides=[
        Parameter('propagation', value='kinematic'),
        Parameter('vehicle_config', value='no_such_vehicle')])
    try:
        assert node.estimator.model is None
    finally:
        node.destroy_node()


def test_state_estimator_error_is_a_value_error():
    assert issubclass(StateEstimatorError, ValueError)
