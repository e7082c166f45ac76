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
repeated (the stamp of the previous message on the same subscription) and at the ends of
their ranges, empty and long arrays, non-monotonic times, and serialized trajectories cut
short or with a forged point count. Each input goes to the subscription callback
in-process (:func:`hostile.deliver`); the node clock is simulated time set by the test,
so nothing depends on the machine's load. Where a node reads the stamp, it is compared
with that clock (the controller's ``odom`` and ``trajectory``; the plant's ``cmd_wrench``
in realtime with ``cmd_timeout`` and in lockstep); the generator replans at the arrival
time by design, and the campaign checks that it never reads a stamp at all. After each
input the invariants of issue 11 are checked:

* the callback returns (the node stays up) and the input is either used or counted as
  refused, never both or neither (the counters behind the throttled warnings);
* every value the node published is finite (all topics, debug topics included), every
  wrench within the wrench limits and every ``thruster_cmd`` within each thruster's
  ``[min_thrust, max_thrust]``;
* a valid input right after it is answered at once (in the same callback: within one
  period) and normally (finite, within the limits; the planner publishes a plan; the
  plant steps, and drops to zero input once the last command is ``cmd_timeout`` old).

Deterministic (``derandomize=True``) and bounded (``max_examples`` per subscription, in
:data:`EXAMPLES`). Set ``UUV_SMC_FUZZ_REPORT=path.json`` to write the count of generated
inputs per subscription, their stamp kinds and how many were used or refused (the
figures of ``docs/reliability.md``).
"""

import json
import math
import os
import struct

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

from uuv_smc.core.model.thrusters import thrust_limits
from uuv_smc.nodes import conversions
from uuv_smc.nodes import trajectory_cdr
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
    'plant_simulator/cmd_wrench (lockstep)': 150,
    'plant_simulator/thruster_cmd': 150,
}
COUNTS = dict.fromkeys(EXAMPLES, 0)
KINDS = {}
OUTCOMES = {}


def _settings(name):
    return settings(max_examples=EXAMPLES[name], derandomize=True, deadline=None,
                    database=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                          HealthCheck.too_slow])


def _count(name, kind, table=KINDS):
    if table is KINDS:
        COUNTS[name] += 1
    table.setdefault(name, {})
    table[name][kind] = table[name].get(kind, 0) + 1


def _used_or_refused(name, used, refused):
    """Check that an input was used or counted as refused, never both or neither."""
    assert used != refused, f'{name}: used {used}, counted as refused {refused}'
    _count(name, 'used' if used else 'refused', OUTCOMES)


@pytest.fixture(scope='module', autouse=True)
def _report():
    yield
    path = os.environ.get('UUV_SMC_FUZZ_REPORT')
    if path:
        with open(path, 'w', encoding='utf-8') as out:
            json.dump({'inputs': COUNTS, 'stamp_kinds': KINDS, 'outcomes': OUTCOMES}, out,
                      indent=2)


# ---------------------------------------------------------------------------- strategies

SPECIAL = [0.0, -0.0, math.nan, math.inf, -math.inf, 1e300, -1e300, 1e200, 1e154, 1e153,
           1e20, 1e9, -1e9, 1e7, 1e5, 5e-324, 1.0, -1.0]
hostile = st.one_of(st.sampled_from(SPECIAL), st.floats(allow_nan=True, allow_infinity=True),
                    st.floats(-10.0, 10.0))
FRAMES = ['odom', 'base_link', '', 'map', '/odom', 'bluerov2/odom', 'odom ', 'ODOM',
          'odom_ned', 'base_link_frd', '/bluerov2/base_link', 'x' * 300]
frame_id = st.one_of(st.sampled_from(FRAMES), st.text(max_size=12))


PAST = [1, NS // 2, NS - 1, NS + 1, 3 * NS, 100 * NS]
FUTURE = [1, NS // 2 - 1, NS // 2 + 1, NS + 1, 10 * NS]


@st.composite
def stamp(draw, now_offset=1_000_000):
    """
    ``(kind, sec, nanosec)`` relative to the node clock or at the type's ends.

    ``now`` is ``now_offset`` after the clock (1 ms; 0 for the lockstep plant, whose "now"
    is the stamp it awaits); ``repeated`` is filled with the previous stamp sent on the
    same subscription (:func:`_fill_stamp`).
    """
    kind = draw(st.sampled_from(['zero', 'past', 'future', 'repeated', 'range', 'now']))
    if kind == 'zero':
        return kind, 0, 0
    if kind == 'range':
        return kind, draw(st.sampled_from([-2 ** 31, 2 ** 31 - 1, -1])), draw(
            st.sampled_from([0, NS - 1, NS, 2 ** 32 - 1]))
    # Any offset, or one on either side of the thresholds (max_stamp_lead 0.5 s,
    # cmd_timeout 1 s) so that the stamp's verdict is tried both ways.
    offset = {'past': -draw(st.one_of(st.integers(1, 100 * NS), st.sampled_from(PAST))),
              'future': draw(st.one_of(st.integers(1, 10 * NS), st.sampled_from(FUTURE))),
              'repeated': 0, 'now': now_offset}[kind]
    return kind, None, offset


def _fill_stamp(header_stamp, spec, now_ns, last=None):
    """Write ``spec`` (``repeated``: ``last``, a ``(sec, nanosec)``); return what was written."""
    kind, sec, offset = spec
    if sec is not None:
        header_stamp.sec, header_stamp.nanosec = sec, offset
    elif kind == 'repeated' and last is not None:
        header_stamp.sec, header_stamp.nanosec = last
    else:
        conversions.fill_stamp(header_stamp, max(0, now_ns + offset))
    return header_stamp.sec, header_stamp.nanosec


def _split(t_ns):
    return None if t_ns is None else (t_ns // NS, t_ns % NS)


class _WatchedTime(Time):
    """A stamp that counts every read of its fields (the generator must never read one)."""

    reads = 0

    @property
    def sec(self):
        _WatchedTime.reads += 1
        return Time.sec.fget(self)

    @sec.setter
    def sec(self, value):
        Time.sec.fset(self, value)

    @property
    def nanosec(self):
        _WatchedTime.reads += 1
        return Time.nanosec.fget(self)

    @nanosec.setter
    def nanosec(self, value):
        Time.nanosec.fset(self, value)


def _watched(header, spec, now_ns, last=None):
    """Give ``header`` a watched stamp filled from ``spec``; return what was written."""
    watched = _WatchedTime()
    written = _fill_stamp(watched, spec, now_ns, last)
    header.stamp = watched
    _WatchedTime.reads = 0
    return written


def _unit_quaternion(draw):
    v = np.array(draw(st.lists(st.floats(-1, 1), min_size=4, max_size=4))) + [0, 0, 0, 2]
    return tuple(v / np.linalg.norm(v))


def quaternion(draw):
    kind = draw(st.sampled_from(['unit', 'zero', 'scaled', 'hostile']))
    if kind == 'unit':
        return _unit_quaternion(draw)
    if kind == 'zero':
        return (0.0, 0.0, 0.0, draw(st.sampled_from([0.0, 1e-9, -0.0])))
    if kind == 'scaled':
        return tuple(draw(st.sampled_from([1e-7, 0.5, 3.0, 1e150])) * x
                     for x in (0.0, 0.0, 0.6, 0.8))
    return tuple(draw(st.lists(hostile, min_size=4, max_size=4)))


def vec(draw, n):
    return [draw(hostile) for _ in range(n)]


def valid(draw, n):
    """``n`` ordinary values (the message is valid but for its stamp)."""
    return draw(st.lists(st.floats(-5.0, 5.0), min_size=n, max_size=n))


def one_bad(draw, n):
    """``n`` ordinary values with one hostile value at a random place."""
    values = draw(st.lists(st.floats(-5.0, 5.0), min_size=n, max_size=n))
    values[draw(st.integers(0, n - 1))] = draw(hostile)
    return values


@st.composite
def odometry(draw):
    """Draw odometry: a third valid but for the stamp, a third but for one number, a third not."""
    msg = Odometry()
    spec = draw(stamp())
    pos = msg.pose.pose.position
    o = msg.pose.pose.orientation
    tw = msg.twist.twist
    kind = draw(st.sampled_from([valid, one_bad, vec]))
    if kind is not vec:
        msg.header.frame_id, msg.child_frame_id = 'odom', 'base_link'
        values = kind(draw, 9)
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


def _twist(draw, values=vec):
    tw = Twist()
    tw.linear.x, tw.linear.y, tw.linear.z, tw.angular.x, tw.angular.y, tw.angular.z = \
        values(draw, 6)
    return tw


@st.composite
def trajectory(draw):
    """Draw a trajectory: a third valid but for the stamp, the rest with anything wrong."""
    msg = MultiDOFJointTrajectory()
    spec = draw(stamp())
    good = draw(st.integers(0, 2)) == 0
    if good:
        msg.header.frame_id, msg.joint_names = 'odom', ['base_link']
        n = draw(st.sampled_from([1, 2, 3, 17]))
        times = sorted(draw(st.lists(st.integers(0, 60 * NS), min_size=n, max_size=n,
                                     unique=True)))
    else:
        msg.header.frame_id = draw(st.one_of(st.just('odom'), frame_id))
        msg.joint_names = draw(st.one_of(st.just(['base_link']),
                                         st.lists(frame_id, max_size=3)))
        n = draw(st.sampled_from([0, 1, 2, 3, 17, 200]))
        times = sorted(draw(st.lists(st.integers(0, 60 * NS), min_size=n, max_size=n)))
        if draw(st.booleans()):                     # non-monotonic times
            times = draw(st.permutations(times))
    points = []
    for i in range(n):
        point = MultiDOFJointTrajectoryPoint()
        tf = Transform()
        if good:
            tf.translation.x, tf.translation.y, tf.translation.z = valid(draw, 3)
            tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w = _unit_quaternion(draw)
        elif draw(st.integers(0, 9)) == 0:
            tf.translation.x, tf.translation.y, tf.translation.z = vec(draw, 3)
            tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w = quaternion(draw)
        else:
            tf.translation.x = 0.01 * i
            tf.rotation.w = 1.0
        point.transforms = [tf] if good else draw(
            st.sampled_from([[tf], [tf], [tf], [], [tf, tf]]))
        if good:
            point.velocities = [_twist(draw, valid)]
            point.accelerations = [_twist(draw, valid)]
        elif draw(st.integers(0, 9)) == 0:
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
def pose_stamped(draw, good=None):
    """Draw a goal: a third (``good``: all) valid but for the stamp, the rest hostile."""
    msg = PoseStamped()
    spec = draw(stamp())
    kind = valid if good else draw(st.sampled_from([valid, one_bad, vec]))
    msg.header.frame_id = 'odom' if kind is valid else draw(
        st.one_of(st.just('odom'), frame_id))
    pos = msg.pose.position
    pos.x, pos.y, pos.z = kind(draw, 3)
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = _unit_quaternion(draw) if kind is valid else quaternion(draw)
    return spec, msg


@st.composite
def path(draw):
    """``(spec, msg, pose_specs)``: the path's stamp and one stamp per pose."""
    msg = Path()
    spec = draw(stamp())
    if draw(st.integers(0, 2)) == 0:                # valid but for the stamps
        msg.header.frame_id = 'odom'
        poses = draw(st.lists(pose_stamped(good=True), min_size=1, max_size=12))
    else:
        msg.header.frame_id = draw(st.one_of(st.just('odom'), frame_id))
        poses = draw(st.lists(pose_stamped(), max_size=draw(st.sampled_from([0, 3, 12]))))
    for _, pose in poses:
        if draw(st.booleans()):
            pose.header.frame_id = ''
    msg.poses = [pose for _, pose in poses]
    return spec, msg, [pose_spec for pose_spec, _ in poses]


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
        self.last = {}               # the last stamp sent per subscription (sec, nanosec)

    def set_ns(self, t_ns):
        self.t_ns = int(t_ns)
        self.clock.set_ros_time_override(RclTime(nanoseconds=self.t_ns))

    def advance(self, dt_ns):
        self.set_ns(self.t_ns + dt_ns)

    def stamp(self, name, header_stamp, spec, last=None):
        """Fill a stamp from ``spec``, repeating the last one sent on ``name``."""
        self.last[name] = _fill_stamp(header_stamp, spec, self.t_ns,
                                      last if last is not None else self.last.get(name))


def _wrench(msg):
    f, m = msg.wrench.force, msg.wrench.torque
    return np.array([f.x, f.y, f.z, m.x, m.y, m.z])


@pytest.fixture
def controller(ros_context):
    node = SmcController(context=ros_context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('odom_timeout', value=3600.0),
        Parameter('thruster_allocation', value=True),
        Parameter('max_trajectory_points', value=MAX_POINTS)])
    clock = _SimClock(node)
    cap = Capture(node)
    yield node, clock, cap
    node.destroy_node()


def _check_controller_outputs(node, cap):
    """Check everything published: finite, wrenches and thrusts within their limits."""
    assert all_finite(m for _, m in cap.messages)
    wrenches, thrusts = cap.on('cmd_wrench'), cap.on('thruster_cmd')
    assert len(thrusts) == len(wrenches)        # one thruster_cmd per wrench
    f_min, f_max = thrust_limits(node._vehicle.thrusters)
    for msg in wrenches:
        assert np.all(np.abs(_wrench(msg)) <= node._limits * (1 + 1e-9))
    for msg in thrusts:
        f = np.asarray(msg.data)
        assert f.shape == f_min.shape
        assert np.all(f >= f_min - 1e-9 * np.abs(f_min)), (f, f_min)
        assert np.all(f <= f_max + 1e-9 * np.abs(f_max)), (f, f_max)


def _check_controller_answers(node, clock, cap):
    """Check that a valid odometry message now is answered at once, normally."""
    _check_controller_outputs(node, cap)
    clock.advance(20_000_000)
    t = max(clock.t_ns, (node._last_stamp_ns or 0) + 1_000_000)
    clock.set_ns(t)
    n = len(cap.on('cmd_wrench'))
    deliver(node, 'odom', _odom(t, x=0.2))
    answers = cap.on('cmd_wrench')
    assert len(answers) == n + 1
    assert conversions.stamp_to_ns(answers[-1].header.stamp) == t
    assert np.all(np.isfinite(_wrench(answers[-1])))
    if not node.enabled:
        np.testing.assert_array_equal(_wrench(answers[-1]), 0.0)
        np.testing.assert_array_equal(cap.on('thruster_cmd')[-1].data, 0.0)
    _check_controller_outputs(node, cap)
    cap.clear()


# ---------------------------------------------------------------------------- controller

@_settings('smc_controller/odom')
@given(case=odometry())
def test_controller_odometry(controller, case):
    node, clock, cap = controller
    spec, msg = case
    _count('smc_controller/odom', spec[0])
    # repeated: the last stamp answered (the previous message on this subscription).
    last = node._last_stamp_ns
    clock.stamp('smc_controller/odom', msg.header.stamp, spec, _split(last))
    before = (node.answered, dict(node.dropped))
    deliver(node, 'odom', msg)
    grown = [k for k, v in node.dropped.items() if v != before[1][k]]
    answered = node.answered - before[0]
    refused = len(grown) == 1 and node.dropped[grown[0]] == before[1][grown[0]] + 1 and (
        answered == 0 or grown == ['non_finite_output'])    # that one answers a zero wrench
    used = answered == 1 and not grown
    _used_or_refused('smc_controller/odom', used, refused)
    # The stamp decides: not newer than the last one answered, or too far ahead: refused.
    t_ns = conversions.stamp_to_ns(msg.header.stamp)
    if (last is not None and t_ns <= last) or t_ns - clock.t_ns > node._max_lead_ns > 0:
        assert not used, f'odometry stamped {t_ns} answered (last {last}, now {clock.t_ns})'
    _check_controller_answers(node, clock, cap)


def _points_count_offset(msg):
    """Return where the CDR bytes of ``msg`` hold its point count (computed independently)."""
    def align(b):
        return (b + 3) // 4 * 4

    def size(text):                  # a string is serialized up to its first NUL
        return len(text.encode().split(b'\0')[0]) + 1

    body = 8 + 4 + size(msg.header.frame_id)                   # stamp, frame_id
    body = align(body) + 4                                     # joint_names count
    for name in msg.joint_names:
        body = align(body) + 4 + size(name)
    return 4 + align(body)                                     # after the encapsulation


#: The campaign's controller refuses trajectories of more points than this.
MAX_POINTS = 100
#: Forged point counts with the bytes left as they are (the buffer far too short).
HUGE_COUNTS = [2 ** 32 - 1, 4_000_000_000, 2 ** 31, 10_000_001]


@st.composite
def trajectory_bytes(draw):
    """``(spec, msg, kind, forge)``: how the serialized message is damaged, if at all."""
    spec, msg = draw(trajectory())
    kind = draw(st.sampled_from(['intact', 'intact', 'cut', 'huge count', 'short count']))
    forge = None
    if kind == 'huge count':
        forge = draw(st.sampled_from(HUGE_COUNTS))
    elif kind == 'short count':     # a few points more than the bytes hold, below the limit
        forge = len(msg.points) + draw(st.integers(1, 20))
    elif kind == 'cut':
        forge = draw(st.floats(0.0, 1.0, exclude_max=True))
    return spec, msg, kind, forge


@_settings('smc_controller/trajectory')
@given(case=trajectory_bytes())
def test_controller_trajectory(controller, case):
    node, clock, cap = controller
    spec, msg, kind, forge = case
    name = 'smc_controller/trajectory'
    _count(name, spec[0])
    _count(name + ' bytes', kind, OUTCOMES)
    clock.stamp(name, msg.header.stamp, spec)
    data = serialize_message(msg)
    offset = _points_count_offset(msg)
    assert struct.unpack_from('<I', data, offset)[0] == len(msg.points)
    if kind == 'cut':
        data = data[:int(forge * len(data))]
    elif kind.endswith('count'):
        data = data[:offset] + struct.pack('<I', forge) + data[offset + 4:]
    before = (node.trajectories_accepted, node.trajectories_rejected)
    parsed = []                      # did the node read beyond the header?
    parse = trajectory_cdr.parse_trajectory
    trajectory_cdr.parse_trajectory = lambda raw: parsed.append(1) or parse(raw)
    try:
        node._on_trajectory(data)
    finally:
        trajectory_cdr.parse_trajectory = parse
    used = node.trajectories_accepted == before[0] + 1
    refused = node.trajectories_rejected == before[1] + 1
    _used_or_refused(name, used, refused)
    if kind != 'intact':
        assert refused, f'{kind} ({forge}) was not refused'
    if kind == 'huge count':         # refused from the count alone, nothing more read
        assert not parsed, f'{forge} points: the bytes were parsed'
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
    clock.last['trajectory_generator/goal_pose'] = _split(clock.t_ns)
    conversions.fill_stamp(goal.header.stamp, clock.t_ns)
    goal.pose.position.x = 2.0
    goal.pose.orientation.w = 1.0
    plan = node.trajectory
    deliver(node, 'goal_pose', goal)
    assert node.trajectory is not plan and len(cap.on('trajectory')) == 1
    assert all_finite(cap.on('trajectory'))
    cap.clear()


def _generator_case(node, clock, cap, topic, name, case):
    spec, msg, pose_specs = case if len(case) == 3 else (*case, [])
    _count(name, spec[0])
    # The generator replans at the arrival time (node clock), by design: no stamp of the
    # message (nor of a path's poses) may be read, whatever it holds.
    for pose, pose_spec in zip(getattr(msg, 'poses', []), pose_specs):
        _watched(pose.header, pose_spec, clock.t_ns)
    clock.last[name] = _watched(msg.header, spec, clock.t_ns, clock.last.get(name))
    before = (node.trajectory, sum(node.rejected.values()))
    deliver(node, topic, msg)
    assert _WatchedTime.reads == 0, f'{name}: a stamp was read'
    used = node.trajectory is not before[0]
    refused = sum(node.rejected.values()) == before[1] + 1
    _used_or_refused(name, used, refused)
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
    name = 'trajectory_generator/odom'
    _count(name, spec[0])
    node = TrajectoryGenerator(context=ros_context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('start_time', value=T0 * 1e-9),
        Parameter('start_from_odom', value=True), Parameter('max_points', value=200)])
    try:
        clock = _SimClock(node)
        cap = Capture(node)
        _fill_stamp(msg.header.stamp, spec, clock.t_ns)
        deliver(node, 'odom', msg)
        start = node._odom_start
        _used_or_refused(name, start is not None, node.odom_rejected == 1)
        # The stamp is read with the pose but not used: the same odometry stamped zero
        # gives the same start pose, or the same refusal.
        node._odom_start = None
        msg.header.stamp = Time()
        deliver(node, 'odom', msg)
        if start is None:
            assert node._odom_start is None and node.odom_rejected == 2
        else:
            np.testing.assert_array_equal(node._odom_start.p, start.p)
            np.testing.assert_array_equal(node._odom_start.q, start.q)
        node._on_timer()
        deliver(node, 'odom', _odom(T0, x=1.0))
        node._on_timer()
        assert node.trajectory is not None and all_finite(cap.on('trajectory'))
        _check_generator_answers(node, clock, cap)
    finally:
        node.destroy_node()


# ---------------------------------------------------------------------------- plant

def _plant(ros_context, **params):
    """Make a plant stepped by hand, ``cmd_timeout`` at its default (1 s), on sim time."""
    node = PlantSimulator(context=ros_context, parameter_overrides=[
        Parameter(k, value=v) for k, v in dict({'use_sim_time': True}, **params).items()])
    return node, Capture(node)


def _zero_wrench(t_ns):
    msg = WrenchStamped()
    msg.header.frame_id = 'base_link'
    conversions.fill_stamp(msg.header.stamp, t_ns)
    return msg


def _realtime_plant(ros_context, zero, **params):
    node, cap = _plant(ros_context, **params)
    clock = _SimClock(node)
    node._on_realtime_tick()                     # the first tick only starts the clock
    zero(node, clock)                            # a command is held from the start
    cap.clear()
    return node, clock, cap


def _check_realtime_plant(node, clock, cap, zero):
    """Check steps, the command timeout and that a fresh command is applied at once."""
    for _ in range(3):                           # the held input acts (hostile or not)
        clock.advance(20_000_000)
        node._on_realtime_tick()
    assert not node.diverged and np.all(np.isfinite(node.plant.x))
    # Nothing for longer than cmd_timeout: zero input, whatever the last command's stamp.
    clock.advance(node._cmd_timeout_ns + 20_000_000)
    node._on_realtime_tick()
    assert node.command_timed_out, 'the last command still acts after cmd_timeout'
    zero(node, clock)                            # good input: back to a quiet vehicle
    clock.advance(20_000_000)
    node._on_realtime_tick()
    assert not node.command_timed_out and np.all(np.isfinite(node.plant.x))
    odom = cap.on('odom')
    assert len(odom) == 5 and all_finite(odom)
    assert conversions.stamp_to_ns(odom[-1].header.stamp) == clock.t_ns
    cap.clear()


def _send_zero_wrench(node, clock):
    clock.last['plant_simulator/cmd_wrench'] = _split(clock.t_ns)
    deliver(node, 'cmd_wrench', _zero_wrench(clock.t_ns))
    np.testing.assert_array_equal(node.applied_wrench, 0.0)


@pytest.fixture
def wrench_plant(ros_context):
    node, clock, cap = _realtime_plant(ros_context, _send_zero_wrench, ideal_actuators=True)
    yield node, clock, cap
    node.destroy_node()


@st.composite
def wrench_msg(draw, now_offset=1_000_000):
    msg = WrenchStamped()
    spec = draw(stamp(now_offset))
    kind = draw(st.sampled_from([valid, one_bad, vec]))
    msg.header.frame_id = 'base_link' if kind is valid else draw(
        st.one_of(st.just('base_link'), frame_id))
    f, m = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z, m.x, m.y, m.z = kind(draw, 6)
    return spec, msg


@_settings('plant_simulator/cmd_wrench')
@given(case=wrench_msg())
def test_plant_cmd_wrench(wrench_plant, case):
    # Realtime: the stamp is the age of the command (stale beyond cmd_timeout).
    node, clock, cap = wrench_plant
    spec, msg = case
    name = 'plant_simulator/cmd_wrench'
    _count(name, spec[0])
    clock.stamp(name, msg.header.stamp, spec)
    before = (node.applied_wrench, node.rejected_count)
    deliver(node, 'cmd_wrench', msg)
    used = node.applied_wrench is not before[0]
    _used_or_refused(name, used, node.rejected_count == before[1] + 1)
    age_ns = clock.t_ns - conversions.stamp_to_ns(msg.header.stamp)
    if age_ns > node._cmd_timeout_ns:
        assert not used, f'a cmd_wrench {age_ns * 1e-9:.3f} s old was applied'
    assert np.all(np.abs(node.applied_wrench) <= node._max_input)
    _check_realtime_plant(node, clock, cap, _send_zero_wrench)


@pytest.fixture
def lockstep_plant(ros_context):
    node, cap = _plant(ros_context, mode='lockstep', ideal_actuators=True,
                       use_sim_time=False)
    node._t_ns = T0                  # the plant owns simulated time in lockstep
    node._started = True             # as after start-up: the odometry of T0 is out,
    node._publish_current()          # its answer awaited
    cap.clear()
    yield node, cap, {}
    node.destroy_node()


@_settings('plant_simulator/cmd_wrench (lockstep)')
@given(case=wrench_msg(now_offset=0))
def test_plant_cmd_wrench_lockstep(lockstep_plant, case):
    # Lockstep: only the wrench stamped with the awaited step ("now") steps the plant.
    node, cap, last = lockstep_plant
    spec, msg = case
    name = 'plant_simulator/cmd_wrench (lockstep)'
    _count(name, spec[0])
    _fill_stamp(msg.header.stamp, spec, node._t_ns, last.get(name))
    t = node._t_ns
    before = node.rejected_count + node.unmatched_count
    deliver(node, 'cmd_wrench', msg)
    stepped = node._t_ns == t + node._period_ns
    assert stepped or node._t_ns == t
    if conversions.stamp_to_ns(msg.header.stamp) != t:
        assert not stepped, 'a cmd_wrench not answering the awaited odometry stepped'
    _used_or_refused(name, stepped, node.rejected_count + node.unmatched_count == before + 1)
    assert len(cap.on('odom')) == int(stepped)
    t = node._t_ns                   # the valid answer to the pending odometry steps it
    last[name] = _split(t)
    deliver(node, 'cmd_wrench', _zero_wrench(t))
    assert node._t_ns == t + node._period_ns and not node.diverged
    np.testing.assert_array_equal(node.applied_wrench, 0.0)
    odom = cap.on('odom')
    assert all_finite(odom) and conversions.stamp_to_ns(odom[-1].header.stamp) == node._t_ns
    assert np.all(np.isfinite(node.plant.x))
    cap.clear()


def _send_zero_thrust(node, clock):
    deliver(node, 'thruster_cmd', Float64MultiArray(data=[0.0] * 8))
    np.testing.assert_array_equal(node._thrust, 0.0)


@pytest.fixture
def thruster_plant(ros_context):
    node, clock, cap = _realtime_plant(ros_context, _send_zero_thrust, input='thrusters')
    yield node, clock, cap
    node.destroy_node()


@_settings('plant_simulator/thruster_cmd')
@given(values=st.one_of(st.lists(hostile, min_size=8, max_size=8),
                        st.lists(hostile, max_size=20),
                        st.lists(st.sampled_from([1e308, -1e308, 1e4, 44.0]), min_size=8,
                                 max_size=8)))
def test_plant_thruster_cmd(thruster_plant, values):
    # No stamp: the command ages from its arrival.
    node, clock, cap = thruster_plant
    name = 'plant_simulator/thruster_cmd'
    _count(name, f'{len(values)} values')
    before = (node._thrust, node.rejected_count)
    deliver(node, 'thruster_cmd', Float64MultiArray(data=values))
    _used_or_refused(name, node._thrust is not before[0], node.rejected_count == before[1] + 1)
    assert np.all(np.abs(node._thrust) <= node._max_input)
    _check_realtime_plant(node, clock, cap, _send_zero_thrust)


def test_stamp_strategy_covers_every_kind():
    # Not a tautology: the campaign's claims about stamps rest on these kinds being drawn.
    seen = set()

    @settings(max_examples=200, derandomize=True, database=None)
    @given(spec=stamp())
    def draw(spec):
        seen.add(spec[0])
        msg = Time()
        _fill_stamp(msg, spec, T0, (100, 0))

    draw()
    assert seen == {'zero', 'past', 'future', 'repeated', 'range', 'now'}
