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
Property-based campaign (``hypothesis``) over every subscription of ``state_estimator``.

The same hostile values, frame ids and stamps as :mod:`test_fuzz_nodes` (NaN/Inf, huge
numbers, zero and non-unit quaternions, wrong and namespaced frames, stamps at zero, in
the past, repeated, ahead of the clock and at the ends of their range), plus the
covariance forms sensor drivers send (all zeros = unknown, -1 = field absent, negative,
non-finite). Each input goes to the subscription callback in-process on a lockstep node
whose clock is simulated time set by the test. After each input:

* the callback returns and the input is used (fused by the filter) or counted as refused
  (dropped by the node or refused by the filter), never both or neither;
* every value the node published is finite;
* a valid DVL sample and IMU sample right after it are fused and the IMU is answered at
  once by one ``odom`` stamped like it, with a finite, positive definite covariance.
"""

from estimation_synth import make_run
from estimator_msgs import imu_msg
from estimator_msgs import wrench_msg
from geometry_msgs.msg import PoseWithCovarianceStamped
from geometry_msgs.msg import TwistWithCovarianceStamped
from geometry_msgs.msg import WrenchStamped
from hostile import all_finite
from hostile import Capture
from hostile import deliver
from hypothesis import given
from hypothesis import HealthCheck
from hypothesis import settings
from hypothesis import strategies as st
import numpy as np
import pytest
from rclpy.parameter import Parameter
from sensor_msgs.msg import Imu
from test_fuzz_nodes import _fill_stamp
from test_fuzz_nodes import _SimClock
from test_fuzz_nodes import frame_id
from test_fuzz_nodes import hostile
from test_fuzz_nodes import quaternion
from test_fuzz_nodes import stamp

from uuv_smc.core.model.measurements import DvlMeasurement
from uuv_smc.nodes import conversions
from uuv_smc.nodes.state_estimator import StateEstimator

EXAMPLES = {'imu': 150, 'dvl': 100, 'water_track': 80, 'depth': 80, 'position_fix': 80,
            'cmd_wrench': 80}
SENSOR = {'imu': 'imu', 'dvl': 'dvl', 'water_track': 'water_track', 'depth': 'depth',
          'position_fix': 'position_fix', 'cmd_wrench': 'command'}


def _settings(topic):
    return settings(max_examples=EXAMPLES[topic], derandomize=True, deadline=None,
                    database=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                          HealthCheck.too_slow])


def _values(draw, n):
    kind = draw(st.sampled_from(['valid', 'one_bad', 'hostile']))
    values = draw(st.lists(st.floats(-5.0, 5.0), min_size=n, max_size=n))
    if kind == 'one_bad':
        values[draw(st.integers(0, n - 1))] = draw(hostile)
    elif kind == 'hostile':
        values = [draw(hostile) for _ in range(n)]
    return values


def _covariance(draw, n):
    """Draw a covariance as drivers send it: diagonal, zeros, -1 (absent) or anything."""
    kind = draw(st.sampled_from(['diagonal', 'zeros', 'absent', 'hostile', 'tiny', 'huge']))
    if kind == 'diagonal':
        return (np.eye(n) * draw(st.floats(1e-6, 1.0))).reshape(-1).tolist()
    if kind == 'zeros':
        return [0.0] * (n * n)
    if kind == 'absent':
        return [-1.0] + [0.0] * (n * n - 1)
    if kind == 'tiny':
        return (np.eye(n) * 5e-324).reshape(-1).tolist()
    if kind == 'huge':
        return (np.eye(n) * 1e300).reshape(-1).tolist()
    return [draw(hostile) for _ in range(n * n)]


def _frame(draw, good):
    return draw(st.one_of(st.just(good), st.just(good), frame_id))


@st.composite
def imu(draw):
    msg = Imu()
    msg.header.frame_id = _frame(draw, 'base_link')
    o = msg.orientation
    o.x, o.y, o.z, o.w = quaternion(draw)
    w, a = msg.angular_velocity, msg.linear_acceleration
    w.x, w.y, w.z = _values(draw, 3)
    a.x, a.y, a.z = _values(draw, 3)
    msg.orientation_covariance = _covariance(draw, 3)
    msg.angular_velocity_covariance = _covariance(draw, 3)
    msg.linear_acceleration_covariance = _covariance(draw, 3)
    return draw(stamp()), msg


@st.composite
def dvl(draw):
    msg = TwistWithCovarianceStamped()
    msg.header.frame_id = _frame(draw, 'base_link')
    lin = msg.twist.twist.linear
    lin.x, lin.y, lin.z = _values(draw, 3)
    msg.twist.covariance = _covariance(draw, 6)
    return draw(stamp()), msg


@st.composite
def pose(draw):
    msg = PoseWithCovarianceStamped()
    msg.header.frame_id = _frame(draw, 'odom')
    pos = msg.pose.pose.position
    pos.x, pos.y, pos.z = _values(draw, 3)
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = quaternion(draw)
    msg.pose.covariance = _covariance(draw, 6)
    return draw(stamp()), msg


@st.composite
def wrench(draw):
    msg = WrenchStamped()
    msg.header.frame_id = _frame(draw, 'base_link')
    f, m = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z, m.x, m.y, m.z = _values(draw, 6)
    return draw(stamp()), msg


@pytest.fixture
def estimator(ros_context):
    node = StateEstimator(context=ros_context, parameter_overrides=[
        Parameter('mode', value='lockstep'), Parameter('use_sim_time', value=True)])
    clock = _SimClock(node)
    cap = Capture(node)
    run = make_run(duration=0.02)
    good = {'imu': [m for _, k, m in run.events if k == 'imu'][0]}
    _answer(node, clock, cap, good)            # the filter is running
    yield node, clock, cap, good
    node.destroy_node()


def _answer(node, clock, cap, good):
    """Check that a valid DVL and IMU sample now are fused and the IMU answered at once."""
    assert all_finite(m for _, m in cap.messages)
    t = max(clock.t_ns + 20_000_000, (node._last_stamp_ns or 0) + 1_000_000,
            int(round((node.estimator.t or 0.0) * 1e9)) + 1_000_000)
    clock.set_ns(t)
    cap.clear()
    before = [(node.estimator.counters[s]['accepted'], dict(node.estimator.rejections[s]))
              for s in ('dvl', 'imu')]
    m = good['imu']
    from estimator_msgs import dvl_msg
    deliver(node, 'dvl', dvl_msg(DvlMeasurement(t * 1e-9, [0.0, 0.0, 0.0], np.eye(3) * 1e-4)))
    msg = imu_msg(m, t_ns=t)
    deliver(node, 'imu', msg)
    odom = cap.on('odom')
    assert len(odom) == 1 and conversions.stamp_to_ns(odom[0].header.stamp) == t
    assert all_finite(odom)
    assert np.all(np.linalg.eigvalsh(np.array(odom[0].pose.covariance).reshape(6, 6)) > 0.0)
    # Fused, or at worst gated (the filter may have been fed an accepted but wrong input,
    # e.g. a valid command with a wrong stamp); never refused for any other reason.
    for sensor, (n, reasons) in zip(('dvl', 'imu'), before):
        grown = {k for k, v in node.estimator.rejections[sensor].items()
                 if v != reasons.get(k, 0)}
        assert node.estimator.counters[sensor]['accepted'] == n + 1 or grown == {'gated'}, \
            (sensor, grown)
    cap.clear()


def _case(estimator, topic, case):
    node, clock, cap, good = estimator
    spec, msg = case
    if topic == 'cmd_wrench':
        last = node.estimator._state.tau_t
    else:
        last = node.estimator._last[SENSOR[topic]]
    last = None if last is None else divmod(int(round(last * 1e9)), 1_000_000_000)
    _fill_stamp(msg.header.stamp, spec, clock.t_ns, last)
    sensor = SENSOR[topic]
    counters = node.estimator.counters[sensor]
    before = (counters['accepted'], counters['rejected'], sum(node.dropped[topic].values()))
    deliver(node, topic, msg)
    counters = node.estimator.counters[sensor]
    used = counters['accepted'] == before[0] + 1
    refused = (counters['rejected'] == before[1] + 1) + (
        sum(node.dropped[topic].values()) == before[2] + 1)
    assert used + refused == 1, (used, counters, node.dropped[topic], before)
    assert counters['accepted'] + counters['rejected'] + sum(node.dropped[topic].values()) \
        == sum(before) + 1
    t_ns = conversions.stamp_to_ns(msg.header.stamp)
    if t_ns - clock.t_ns > 500_000_000:
        assert not used, 'a measurement stamped beyond max_stamp_lead was used'
    _answer(node, clock, cap, good)


@_settings('imu')
@given(case=imu())
def test_imu(estimator, case):
    _case(estimator, 'imu', case)


@_settings('dvl')
@given(case=dvl())
def test_dvl(estimator, case):
    _case(estimator, 'dvl', case)


@_settings('water_track')
@given(case=dvl())
def test_water_track(estimator, case):
    _case(estimator, 'water_track', case)


@_settings('depth')
@given(case=pose())
def test_depth(estimator, case):
    _case(estimator, 'depth', case)


@_settings('position_fix')
@given(case=pose())
def test_position_fix(estimator, case):
    _case(estimator, 'position_fix', case)


@_settings('cmd_wrench')
@given(case=wrench())
def test_cmd_wrench(estimator, case):
    _case(estimator, 'cmd_wrench', case)


def test_a_valid_command_is_used(estimator):
    # The campaign's helper on a known-good input (so that its "used" branch is live).
    node, clock, cap, good = estimator
    before = node.estimator.counters['command']['accepted']
    deliver(node, 'cmd_wrench', wrench_msg(clock.t_ns * 1e-9, np.zeros(6)))
    assert node.estimator.counters['command']['accepted'] == before + 1
