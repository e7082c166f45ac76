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
Property-based campaign (``hypothesis``) over every subscription of every node.

Generated messages carry non-finite and huge numbers in every field, zero and non-unit
quaternions, wrong and namespaced frame ids, stamps at zero, in the past, in the future,
repeated and at the ends of their ranges, empty and long arrays and non-monotonic times.
Each input goes to the subscription callback in-process (:func:`hostile.deliver`); the
node clock is simulated time set by the test, so nothing depends on the machine's load.
After each input the invariants of issue 11 are checked:

* the callback returns (the node stays up) and the input is either used or counted as
  refused (the counters behind the throttled warnings);
* every value the node published is finite (all topics, debug topics included);
* a valid input right after it is answered at once (in the same callback: within one
  period) and normally (finite, within the wrench limits; the planner publishes a plan).

Deterministic (``derandomize=True``) and bounded (``max_examples`` per subscription, in
:data:`EXAMPLES`). Set ``UUV_SMC_FUZZ_REPORT=path.json`` to write the count of generated
inputs per subscription (the figures of ``docs/reliability.md``).
"""

import json
import math
import os

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from geometry_msgs.msg import Transform
from geometry_msgs.msg import Twist
from geometry_msgs.msg import WrenchStamped
from hostile import all_finite
from hostile import Capture
from hostile import deliver
from hypothesis import given
from hypothesis import HealthCheck
from hypothesis import settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from rclpy.time import Time as RclTime
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool
from trajectory_msgs.msg import MultiDOFJointTrajectory
from trajectory_msgs.msg import MultiDOFJointTrajectoryPoint

from uuv_smc.nodes import conversions
from uuv_smc.nodes.plant_simulator import PlantSimulator
from uuv_smc.nodes.smc_controller import SmcController
from uuv_smc.nodes.trajectory_generator import TrajectoryGenerator

NS = 1_000_000_000
T0 = 100 * NS                     # simulated start time of every node clock

#: Generated inputs per subscription (the campaign's size, about 30 s on 2 loaded cores).
EXAMPLES = {
    'smc_controller/odom': 400,
    'smc_controller/trajectory': 150,
    'smc_controller/~/enable': 60,
    'trajectory_generator/goal_pose': 120,
    'trajectory_generator/waypoints': 100,
    'trajectory_generator/odom': 60,
    'plant_simulator/cmd_wrench': 200,
    'plant_simulator/thruster_cmd': 150,
}
COUNTS = dict.fromkeys(EXAMPLES, 0)
KINDS = {}


def _settings(name):
    return settings(max_examples=EXAMPLES[name], derandomize=True, deadline=None,
                    database=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                          HealthCheck.too_slow])


def _count(name, kind):
    COUNTS[name] += 1
    KINDS.setdefault(name, {})
    KINDS[name][kind] = KINDS[name].get(kind, 0) + 1


@pytest.fixture(scope='module', autouse=True)
def _report():
    yield
    path = os.environ.get('UUV_SMC_FUZZ_REPORT')
    if path:
        with open(path, 'w', encoding='utf-8') as out:
            json.dump({'inputs': COUNTS, 'stamp_kinds': KINDS}, out, indent=2)


# ---------------------------------------------------------------------------- strategies

SPECIAL = [0.0, -0.0, math.nan, math.inf, -math.inf, 1e300, -1e300, 1e200, 1e154, 1e153,
           1e20, 1e9, -1e9, 1e7, 1e5, 5e-324, 1.0, -1.0]
hostile = st.one_of(st.sampled_from(SPECIAL), st.floats(allow_nan=True, allow_infinity=True),
                    st.floats(-10.0, 10.0))
FRAMES = ['odom', 'base_link', '', 'map', '/odom', 'bluerov2/odom', 'odom ', 'ODOM',
          'odom_ned', 'base_link_frd', '/bluerov2/base_link', 'x' * 300]
frame_id = st.one_of(st.sampled_from(FRAMES), st.text(max_size=12))


@st.composite
def stamp(draw):
    """``(kind, sec, nanosec)`` relative to the node clock ``T0`` or at the type's ends."""
    kind = draw(st.sampled_from(['zero', 'past', 'future', 'repeated', 'range', 'now']))
    if kind == 'zero':
        return kind, 0, 0
    if kind == 'range':
        return kind, draw(st.sampled_from([-2 ** 31, 2 ** 31 - 1, -1])), draw(
            st.sampled_from([0, NS - 1, NS, 2 ** 32 - 1]))
    offset = {'past': -draw(st.integers(1, 100 * NS)), 'future': draw(st.integers(1, 10 * NS)),
              'repeated': 0, 'now': 1_000_000}[kind]
    return kind, None, offset


def _fill_stamp(header_stamp, spec, now_ns, last_ns):
    kind, sec, offset = spec
    if sec is not None:
        header_stamp.sec, header_stamp.nanosec = sec, offset
        return
    base = last_ns if kind == 'repeated' and last_ns is not None else now_ns
    conversions.fill_stamp(header_stamp, max(0, base + offset))


def quaternion(draw):
    kind = draw(st.sampled_from(['unit', 'zero', 'scaled', 'hostile']))
    if kind == 'unit':
        v = np.array(draw(st.lists(st.floats(-1, 1), min_size=4, max_size=4))) + [0, 0, 0, 2]
        return tuple(v / np.linalg.norm(v))
    if kind == 'zero':
        return (0.0, 0.0, 0.0, draw(st.sampled_from([0.0, 1e-9, -0.0])))
    if kind == 'scaled':
        return tuple(draw(st.sampled_from([1e-7, 0.5, 3.0, 1e150])) * x
                     for x in (0.0, 0.0, 0.6, 0.8))
    return tuple(draw(st.lists(hostile, min_size=4, max_size=4)))


def vec(draw, n):
    return [draw(hostile) for _ in range(n)]


def one_bad(draw, n):
    """``n`` ordinary values with one hostile value at a random place."""
    values = draw(st.lists(st.floats(-5.0, 5.0), min_size=n, max_size=n))
    values[draw(st.integers(0, n - 1))] = draw(hostile)
    return values


@st.composite
def odometry(draw):
    """Half the messages are valid but for one hostile number; the rest hostile all over."""
    msg = Odometry()
    spec = draw(stamp())
    pos = msg.pose.pose.position
    o = msg.pose.pose.orientation
    tw = msg.twist.twist
    if draw(st.booleans()):
        msg.header.frame_id, msg.child_frame_id = 'odom', 'base_link'
        values = one_bad(draw, 9)
        o.w = 1.0
    else:
        msg.header.frame_id = draw(st.one_of(st.just('odom'), frame_id))
        msg.child_frame_id = draw(st.one_of(st.just('base_link'), frame_id))
        values = vec(draw, 9)
        o.x, o.y, o.z, o.w = quaternion(draw)
    pos.x, pos.y, pos.z = values[:3]
    tw.linear.x, tw.linear.y, tw.linear.z, tw.angular.x, tw.angular.y, tw.angular.z = \
        values[3:]
    msg.pose.covariance = [draw(hostile)] * 36
    return spec, msg


def _twist(draw):
    tw = Twist()
    tw.linear.x, tw.linear.y, tw.linear.z, tw.angular.x, tw.angular.y, tw.angular.z = \
        vec(draw, 6)
    return tw


@st.composite
def trajectory(draw):
    msg = MultiDOFJointTrajectory()
    spec = draw(stamp())
    msg.header.frame_id = draw(st.one_of(st.just('odom'), frame_id))
    msg.joint_names = draw(st.one_of(st.just(['base_link']), st.lists(frame_id, max_size=3)))
    n = draw(st.sampled_from([0, 1, 2, 3, 17, 200]))
    times = sorted(draw(st.lists(st.integers(0, 60 * NS), min_size=n, max_size=n)))
    if draw(st.booleans()):                         # non-monotonic times
        times = draw(st.permutations(times))
    points = []
    for i in range(n):
        point = MultiDOFJointTrajectoryPoint()
        tf = Transform()
        if draw(st.integers(0, 9)) == 0:
            tf.translation.x, tf.translation.y, tf.translation.z = vec(draw, 3)
            tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w = quaternion(draw)
        else:
            tf.translation.x = 0.01 * i
            tf.rotation.w = 1.0
        point.transforms = draw(st.sampled_from([[tf], [tf], [tf], [], [tf, tf]]))
        if draw(st.integers(0, 9)) == 0:
            point.velocities = [_twist(draw)]
            point.accelerations = draw(st.sampled_from([[], [_twist(draw)]]))
        else:
            point.velocities = [Twist()]
            point.accelerations = [Twist()]
        point.time_from_start.sec = times[i] // NS
        point.time_from_start.nanosec = times[i] % NS
        points.append(point)
    msg.points = points
    return spec, msg


@st.composite
def pose_stamped(draw, frame_weight=True):
    msg = PoseStamped()
    spec = draw(stamp())
    msg.header.frame_id = draw(st.one_of(st.just('odom'), frame_id))
    pos = msg.pose.position
    pos.x, pos.y, pos.z = draw(st.sampled_from([vec, one_bad]))(draw, 3)
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = quaternion(draw)
    return spec, msg


@st.composite
def path(draw):
    msg = Path()
    spec = draw(stamp())
    msg.header.frame_id = draw(st.one_of(st.just('odom'), frame_id))
    poses = draw(st.lists(pose_stamped(), max_size=draw(st.sampled_from([0, 3, 12]))))
    for _, pose in poses:
        if draw(st.booleans()):
            pose.header.frame_id = ''
    msg.poses = [pose for _, pose in poses]
    return spec, msg


# ---------------------------------------------------------------------------- helpers

def _odom(t_ns, x=0.0):
    msg = Odometry()
    conversions.fill_stamp(msg.header.stamp, t_ns)
    msg.header.frame_id = 'odom'
    msg.child_frame_id = 'base_link'
    msg.pose.pose.position.x = x
    msg.pose.pose.orientation.w = 1.0
    return msg


class _SimClock:
    """Set a node's simulated clock (``use_sim_time``) directly, as /clock would."""

    def __init__(self, node, t_ns=T0):
        self.clock = node.get_clock()
        self.clock._set_ros_time_is_active(True)
        self.set_ns(t_ns)

    def set_ns(self, t_ns):
        self.t_ns = int(t_ns)
        self.clock.set_ros_time_override(RclTime(nanoseconds=self.t_ns))

    def advance(self, dt_ns):
        self.set_ns(self.t_ns + dt_ns)


def _wrench(msg):
    f, m = msg.wrench.force, msg.wrench.torque
    return np.array([f.x, f.y, f.z, m.x, m.y, m.z])


@pytest.fixture
def controller(ros_context):
    node = SmcController(context=ros_context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('odom_timeout', value=3600.0),
        Parameter('thruster_allocation', value=True),
        Parameter('max_trajectory_points', value=100)])
    clock = _SimClock(node)
    cap = Capture(node)
    yield node, clock, cap
    node.destroy_node()


def _check_controller_answers(node, clock, cap):
    """Check that a valid odometry message now is answered at once, normally."""
    clock.advance(20_000_000)
    t = max(clock.t_ns, (node._last_stamp_ns or 0) + 1_000_000)
    clock.set_ns(t)
    n = len(cap.on('cmd_wrench'))
    deliver(node, 'odom', _odom(t, x=0.2))
    answers = cap.on('cmd_wrench')
    assert len(answers) == n + 1
    assert conversions.stamp_to_ns(answers[-1].header.stamp) == t
    tau = _wrench(answers[-1])
    assert np.all(np.isfinite(tau))
    if node.enabled:
        assert np.all(np.abs(tau) <= node._limits * (1 + 1e-9))
    assert all_finite(m for _, m in cap.messages)
    cap.clear()


# ---------------------------------------------------------------------------- controller

@_settings('smc_controller/odom')
@given(case=odometry())
def test_controller_odometry(controller, case):
    node, clock, cap = controller
    spec, msg = case
    _count('smc_controller/odom', spec[0])
    _fill_stamp(msg.header.stamp, spec, clock.t_ns, node._last_stamp_ns)
    before = node.answered + sum(node.dropped.values())
    deliver(node, 'odom', msg)
    assert node.answered + sum(node.dropped.values()) == before + 1   # used or counted
    assert all_finite(m for _, m in cap.messages)
    _check_controller_answers(node, clock, cap)


@_settings('smc_controller/trajectory')
@given(case=trajectory(), huge=st.booleans())
def test_controller_trajectory(controller, case, huge):
    node, clock, cap = controller
    spec, msg = case
    _count('smc_controller/trajectory', spec[0])
    _fill_stamp(msg.header.stamp, spec, clock.t_ns, None)
    data = serialize_message(msg)
    if huge:     # the same message claiming 4 billion points, or cut short
        data = data[:-1] if len(msg.points) else data[:8] + b'\xff' * 4 + data[12:]
    before = node.trajectories_accepted + node.trajectories_rejected
    node._on_trajectory(data)
    assert node.trajectories_accepted + node.trajectories_rejected == before + 1
    _check_controller_answers(node, clock, cap)


@_settings('smc_controller/~/enable')
@given(enable=st.lists(st.booleans(), min_size=1, max_size=4))
def test_controller_enable_service(controller, enable):
    node, clock, cap = controller
    for value in enable:
        _count('smc_controller/~/enable', 'request')
        response = node._on_enable(SetBool.Request(data=value), SetBool.Response())
        assert response.success and node.enabled == value
        _check_controller_answers(node, clock, cap)
        if not value:
            np.testing.assert_array_equal(_wrench(node._wrench_msg), 0.0)


# ---------------------------------------------------------------------------- generator

@pytest.fixture
def generator(ros_context):
    node = TrajectoryGenerator(context=ros_context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('start_time', value=T0 * 1e-9),
        Parameter('max_points', value=500), Parameter('start_from_odom', value=True)])
    clock = _SimClock(node)
    cap = Capture(node)
    deliver(node, 'odom', _odom(T0))
    node._on_timer()
    assert node.trajectory is not None
    yield node, clock, cap
    node.destroy_node()


def _check_generator_answers(node, clock, cap):
    """Check the published plans (finite, increasing times); a valid goal replans at once."""
    assert all_finite(cap.on('trajectory'))
    for msg in cap.on('trajectory'):
        t = [conversions.stamp_to_ns(p.time_from_start) for p in msg.points]
        assert len(t) > 0 and np.all(np.diff(t) > 0)
    clock.advance(100_000_000)
    cap.clear()
    goal = PoseStamped()
    goal.header.frame_id = 'odom'
    goal.pose.position.x = 2.0
    goal.pose.orientation.w = 1.0
    plan = node.trajectory
    deliver(node, 'goal_pose', goal)
    assert node.trajectory is not plan and len(cap.on('trajectory')) == 1
    assert all_finite(cap.on('trajectory'))
    cap.clear()


def _generator_case(node, clock, cap, topic, name, case):
    spec, msg = case
    _count(name, spec[0])
    _fill_stamp(msg.header.stamp, spec, clock.t_ns, None)
    before = (node.trajectory, sum(node.rejected.values()))
    deliver(node, topic, msg)
    used = node.trajectory is not before[0]
    refused = sum(node.rejected.values()) == before[1] + 1
    assert used != refused                       # used or counted, never both or none
    _check_generator_answers(node, clock, cap)


@_settings('trajectory_generator/goal_pose')
@given(case=pose_stamped())
def test_generator_goal_pose(generator, case):
    _generator_case(*generator, 'goal_pose', 'trajectory_generator/goal_pose', case)


@_settings('trajectory_generator/waypoints')
@given(case=path())
def test_generator_waypoints(generator, case):
    _generator_case(*generator, 'waypoints', 'trajectory_generator/waypoints', case)


@_settings('trajectory_generator/odom')
@given(case=odometry())
def test_generator_start_odometry(ros_context, case):
    # A generator waiting for its start pose (start_from_odom) takes the first valid one.
    spec, msg = case
    _count('trajectory_generator/odom', spec[0])
    node = TrajectoryGenerator(context=ros_context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('start_time', value=T0 * 1e-9),
        Parameter('start_from_odom', value=True), Parameter('max_points', value=200)])
    try:
        clock = _SimClock(node)
        cap = Capture(node)
        _fill_stamp(msg.header.stamp, spec, clock.t_ns, None)
        deliver(node, 'odom', msg)
        node._on_timer()
        deliver(node, 'odom', _odom(T0, x=1.0))
        node._on_timer()
        assert node.trajectory is not None and all_finite(cap.on('trajectory'))
        _check_generator_answers(node, clock, cap)
    finally:
        node.destroy_node()


# ---------------------------------------------------------------------------- plant

def _plant(ros_context, **params):
    # Stepped by hand with commands of any stamp: ``cmd_timeout`` off, so every accepted
    # command, hostile or not, reaches the dynamics.
    params.setdefault('cmd_timeout', 0.0)
    node = PlantSimulator(context=ros_context, parameter_overrides=[
        Parameter(k, value=v) for k, v in params.items()])
    return node, Capture(node)


def _check_plant(node, cap, zero):
    for _ in range(3):
        node._step(0.02, 0)
        node._publish_odometry(T0)
    assert not node.diverged and np.all(np.isfinite(node.plant.x))
    assert all_finite(cap.on('odom'))
    assert len(cap.on('odom')) == 3
    zero()                                        # good input: back to a quiet vehicle
    node._step(0.02, 0)
    assert np.all(np.isfinite(node.plant.x))
    cap.clear()


@pytest.fixture
def wrench_plant(ros_context):
    node, cap = _plant(ros_context, ideal_actuators=True)
    yield node, cap
    node.destroy_node()


@st.composite
def wrench_msg(draw):
    msg = WrenchStamped()
    spec = draw(stamp())
    msg.header.frame_id = draw(st.one_of(st.just('base_link'), frame_id))
    f, m = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z, m.x, m.y, m.z = draw(st.sampled_from([vec, one_bad]))(draw, 6)
    return spec, msg


@_settings('plant_simulator/cmd_wrench')
@given(case=wrench_msg())
def test_plant_cmd_wrench(wrench_plant, case):
    node, cap = wrench_plant
    spec, msg = case
    _count('plant_simulator/cmd_wrench', spec[0])
    _fill_stamp(msg.header.stamp, spec, T0, None)
    deliver(node, 'cmd_wrench', msg)
    assert np.all(np.isfinite(node.applied_wrench))

    def zero():
        deliver(node, 'cmd_wrench', WrenchStamped(header=msg.header.__class__(
            frame_id='base_link')))
        np.testing.assert_array_equal(node.applied_wrench, 0.0)
    _check_plant(node, cap, zero)


@pytest.fixture
def thruster_plant(ros_context):
    node, cap = _plant(ros_context, input='thrusters')
    yield node, cap
    node.destroy_node()


@_settings('plant_simulator/thruster_cmd')
@given(values=st.one_of(st.lists(hostile, min_size=8, max_size=8),
                        st.lists(hostile, max_size=20),
                        st.lists(st.sampled_from([1e308, -1e308, 1e4, 44.0]), min_size=8,
                                 max_size=8)))
def test_plant_thruster_cmd(thruster_plant, values):
    node, cap = thruster_plant
    _count('plant_simulator/thruster_cmd', f'{len(values)} values')
    deliver(node, 'thruster_cmd', Float64MultiArray(data=values))

    def zero():
        deliver(node, 'thruster_cmd', Float64MultiArray(data=[0.0] * 8))
    _check_plant(node, cap, zero)


def test_stamp_strategy_covers_every_kind():
    # Not a tautology: the campaign's claims about stamps rest on these kinds being drawn.
    seen = set()

    @settings(max_examples=200, derandomize=True, database=None)
    @given(spec=stamp())
    def draw(spec):
        seen.add(spec[0])
        msg = Time()
        _fill_stamp(msg, spec, T0, T0)

    draw()
    assert seen == {'zero', 'past', 'future', 'repeated', 'range', 'now'}
