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
Regression tests of issue 11's hostile inputs, one per reported failure.

Nodes are driven in-process: messages go straight to the subscription callbacks
(:func:`hostile.deliver`) and every publisher is captured (:class:`hostile.Capture`), so
each test is deterministic and needs no DDS round trip.
"""

import math

from geometry_msgs.msg import PoseStamped
from geometry_msgs.msg import WrenchStamped
from hostile import all_finite
from hostile import Capture
from hostile import deliver
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path
import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from rclpy.time import Time as RclTime
from std_msgs.msg import Float64MultiArray

from uuv_smc.core.errors import UuvSmcError
from uuv_smc.nodes import conversions
from uuv_smc.nodes import trajectory_cdr
from uuv_smc.nodes.common import FrameConfig
from uuv_smc.nodes.plant_simulator import PlantSimulator
from uuv_smc.nodes.smc_controller import SmcController
from uuv_smc.nodes.trajectory_generator import TrajectoryGenerator

ENU = FrameConfig('enu_flu', 'odom', 'base_link')
NS = 1_000_000_000
DEBUG = ('sliding_surface', 'tracking_error', 'control_terms')


def odom(t_ns, p=(0.0, 0.0, 0.0), twist=(0.0,) * 6):
    """Odometry at ``t_ns`` (pose and twist given in NED/FRD, written in ENU/FLU)."""
    return conversions.fill_odometry(Odometry(), t_ns, np.asarray(p, dtype=float),
                                     np.array([1.0, 0.0, 0.0, 0.0]),
                                     np.asarray(twist, dtype=float), ENU)


def controller(ros_context, **overrides):
    params = dict({'odom_timeout': 30.0}, **overrides)
    node = SmcController(context=ros_context, parameter_overrides=[
        Parameter(k, value=v) for k, v in params.items()])
    return node, Capture(node)


def now_ns(node):
    return node.get_clock().now().nanoseconds


def wrench(msg):
    f, m = msg.wrench.force, msg.wrench.torque
    return np.array([f.x, f.y, f.z, m.x, m.y, m.z])


# ---------------------------------------------------------------------------- controller

@pytest.mark.parametrize('value', [1e200, 1e300, -1e300, 1e5])
def test_huge_twist_publishes_nothing_non_finite(ros_context, value):
    node, cap = controller(ros_context)
    t0 = now_ns(node) - NS
    deliver(node, 'odom', odom(t0))
    deliver(node, 'odom', odom(t0 + 20_000_000, twist=(value, 0.0, 0.0, 0.0, 0.0, 0.0)))
    deliver(node, 'odom', odom(t0 + 40_000_000, p=(0.3, 0.0, 0.0)))
    assert all_finite(m for _, m in cap.messages)
    assert node.dropped['out_of_range'] == 1
    # The valid message after it is answered with a real (non-zero) command.
    answers = cap.on('cmd_wrench')
    assert len(answers) == 2 and np.linalg.norm(wrench(answers[-1])) > 0.0
    for name in DEBUG:
        assert len(cap.on(name)) == 2


def test_output_guard_covers_the_debug_topics(ros_context):
    node, cap = controller(ros_context)
    good = node.controller.update

    def overflowing(*args):
        out = good(*args)
        out.tau_eq = np.full(6, math.inf)   # what 1e200 m/s did to control_terms
        return out

    node.controller.update = overflowing
    deliver(node, 'odom', odom(now_ns(node)))
    assert all_finite(m for _, m in cap.messages)
    np.testing.assert_array_equal(wrench(cap.on('cmd_wrench')[-1]), 0.0)
    assert not any(cap.on(name) for name in DEBUG)
    assert node.dropped['non_finite_output'] == 1
    node.controller.update = good
    deliver(node, 'odom', odom(now_ns(node), p=(0.5, 0.0, 0.0)))
    assert len(cap.on('control_terms')) == 1 and all_finite(m for _, m in cap.messages)


def test_future_stamp_does_not_make_valid_odometry_stale(ros_context):
    node, cap = controller(ros_context)
    t = now_ns(node)
    deliver(node, 'odom', odom(t + NS))               # 1 s ahead of the node clock
    assert node.dropped['future'] == 1
    for k in range(5):
        deliver(node, 'odom', odom(now_ns(node)))
    assert len(cap.on('cmd_wrench')) == 5
    assert node.dropped['stale'] == 0


def test_odom_timeout_has_a_lower_bound(ros_context):
    with pytest.raises(UuvSmcError, match='odom_timeout'):
        controller(ros_context, odom_timeout=0.001)
    node, _ = controller(ros_context, odom_timeout=0.05)
    result = node.set_parameters([Parameter('odom_timeout', value=0.001)])[0]
    assert not result.successful and 'odom_timeout' in result.reason


def test_odom_timeout_shorter_than_the_odometry_period_is_clamped(ros_context):
    node, _ = controller(ros_context, odom_timeout=0.02)
    assert node._effective_timeout() == pytest.approx(0.02)
    for k in range(20):                               # odometry arriving at 20 Hz
        node._observe_period(k * 50_000_000)
    assert node._effective_timeout() == pytest.approx(0.1)


def _trajectory_bytes(n, t0_ns=0, dt=0.01):
    p = np.zeros((n, 3))
    p[:, 0] = np.arange(n) * 1e-3
    q = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    z = np.zeros((n, 3))
    return conversions.make_trajectory_cdr(t0_ns, np.arange(n) * dt, p, q, z, z, z, z, ENU)


def test_huge_trajectory_is_refused_before_deserialization(ros_context):
    node, cap = controller(ros_context, max_trajectory_points=1000)
    data = _trajectory_bytes(100_000)
    node._on_trajectory(data)            # the raw subscription's callback
    assert node.trajectories_rejected == 1 and node.trajectories_accepted == 0
    deliver(node, 'odom', odom(now_ns(node)))
    assert len(cap.on('cmd_wrench')) == 1


def test_trajectory_read_from_bytes_equals_the_object_reader():
    rng = np.random.default_rng(4)
    n = 257
    p, v, w, a, al = (rng.normal(size=(n, 3)) for _ in range(5))
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    times = np.cumsum(rng.uniform(0.01, 0.5, n)) - 0.2
    for frames in (ENU, FrameConfig('ned_frd', 'odom_ned', 'base_link_frd'),
                   FrameConfig('enu_flu', 'w', 'a_longer_body_name')):
        msg = conversions.make_trajectory_msg(7 * NS + 5, times, p, q, v, w, a, al, frames)
        data = conversions.make_trajectory_cdr(7 * NS + 5, times, p, q, v, w, a, al, frames)
        from rclpy.serialization import deserialize_message
        from trajectory_msgs.msg import MultiDOFJointTrajectory
        assert deserialize_message(data, MultiDOFJointTrajectory) == msg
        by_object = conversions.trajectory_to_arrays(msg, frames)
        by_bytes = conversions.trajectory_cdr_to_arrays(serialize_message(msg), frames)
        for key, value in by_object.items():
            np.testing.assert_array_equal(by_bytes[key], value, err_msg=key)


def test_other_trajectory_layouts_and_garbage_bytes(ros_context):
    node, _ = controller(ros_context)
    msg = conversions.make_trajectory_msg(
        0, np.array([0.0, 1.0]), np.zeros((2, 3)), np.tile([1.0, 0, 0, 0], (2, 1)),
        *(np.zeros((2, 3)) for _ in range(4)), ENU)
    msg.points[1].velocities = []        # not the one-of-each layout: object path
    assert trajectory_cdr.parse_trajectory(serialize_message(msg)) is None
    deliver(node, 'trajectory', msg)
    assert node.trajectories_accepted == 1
    for garbage in (b'', b'\x00\x01\x00\x00', bytes(range(256)) * 3,
                    serialize_message(msg)[:-7]):
        node._on_trajectory(garbage)
    assert node.trajectories_rejected == 4


# ---------------------------------------------------------------------------- generator

def _goal(x, frame='odom'):
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.pose.position.x = float(x)
    msg.pose.orientation.w = 1.0
    return msg


def _generator(ros_context, **overrides):
    node = TrajectoryGenerator(context=ros_context, parameter_overrides=[
        Parameter(k, value=v) for k, v in dict({'start_time': 1.0}, **overrides).items()])
    cap = Capture(node)
    node._on_timer()                     # plans and publishes the start pattern
    return node, cap


@pytest.mark.parametrize('x', [1e9, 1e20, 1e153, 1e154, -1e300])
def test_huge_goals_are_refused_and_the_plan_kept(ros_context, x):
    node, cap = _generator(ros_context)
    plan = node.trajectory
    deliver(node, 'goal_pose', _goal(x))
    path = Path()
    path.header.frame_id = 'odom'
    path.poses = [_goal(1.0), _goal(x)]
    deliver(node, 'waypoints', path)
    assert node.trajectory is plan
    assert node.rejected['out_of_range'] == 2
    deliver(node, 'goal_pose', _goal(3.0))
    assert node.trajectory is not plan and all_finite(cap.on('trajectory'))


def test_a_far_goal_within_the_bound_has_increasing_times(ros_context):
    node, cap = _generator(ros_context, max_position=1e5)
    deliver(node, 'goal_pose', _goal(9e4))
    msg = cap.on('trajectory')[-1]
    offsets = np.array([conversions.stamp_to_ns(p.time_from_start) for p in msg.points])
    assert len(offsets) == node._max_points - 1 and np.all(np.diff(offsets) > 0)
    assert all_finite([msg])


def test_planner_failures_are_refusals(ros_context):
    node, cap = _generator(ros_context)
    plan = node.trajectory

    def explode(*args, **kwargs):
        raise RecursionError('maximum recursion depth exceeded')

    plan.replan = explode
    deliver(node, 'goal_pose', _goal(2.0))
    assert node.trajectory is plan and node.rejected['planner'] == 1


def test_time_from_start_beyond_32_bit_seconds_is_refused():
    n = 3
    z = np.zeros((n, 3))
    q = np.tile([1.0, 0, 0, 0], (n, 1))
    with pytest.raises(ValueError, match='32-bit'):
        conversions.make_trajectory_cdr(0, np.array([0.0, 1.0, 2.2e9]), z, q, z, z, z, z,
                                        ENU)


# ---------------------------------------------------------------------------- plant

#: The plant tests step the node by hand with unstamped commands: without ``cmd_timeout``
#: every command is applied, so the hostile values really reach the dynamics.
_NO_CMD_TIMEOUT = [Parameter('cmd_timeout', value=0.0)]


def _wrench_msg(values):
    msg = WrenchStamped()
    msg.header.frame_id = 'base_link'
    f, m = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z, m.x, m.y, m.z = (float(v) for v in values)
    return msg


@pytest.mark.parametrize('command', [[1e7, 0, 0, 0, 0, 0], [1e308] * 6, [0, 0, 0, -1e9, 0, 1e9]])
def test_plant_with_ideal_actuators_stays_finite(ros_context, command):
    node = PlantSimulator(context=ros_context, parameter_overrides=[
        Parameter('ideal_actuators', value=True), *_NO_CMD_TIMEOUT])
    cap = Capture(node)
    deliver(node, 'cmd_wrench', _wrench_msg(command))
    assert np.all(np.abs(node.applied_wrench) <= 1e4)
    for _ in range(100):
        node._step(0.02, 0)
        node._publish_odometry(1)
    deliver(node, 'cmd_wrench', _wrench_msg([0.0] * 6))
    for _ in range(50):
        node._step(0.02, 0)
        node._publish_odometry(1)
    assert not node.diverged and np.all(np.isfinite(node.plant.x))
    assert len(cap.on('odom')) == 150 and all_finite(cap.on('odom'))


def test_plant_thrusters_saturate_huge_commands(ros_context):
    node = PlantSimulator(context=ros_context, parameter_overrides=[
        Parameter('input', value='thrusters'), *_NO_CMD_TIMEOUT])
    cap = Capture(node)
    deliver(node, 'thruster_cmd', Float64MultiArray(data=[1e308] * 8))
    for _ in range(50):
        node._step(0.02, 0)
        node._publish_odometry(1)
    assert np.all(np.isfinite(node.plant.x)) and all_finite(cap.on('odom'))


def test_plant_stops_with_an_error_instead_of_publishing_nan(ros_context):
    node = PlantSimulator(context=ros_context, parameter_overrides=[
        Parameter('ideal_actuators', value=True), Parameter('max_input', value=1e9),
        *_NO_CMD_TIMEOUT])
    cap = Capture(node)
    deliver(node, 'cmd_wrench', _wrench_msg([1e9, 0, 0, 1e9, 0, 1e9]))
    for _ in range(100):
        node._step(0.02, 0)
        node._publish_odometry(1)
    assert node.diverged
    assert all_finite(cap.on('odom'))


def _set_sim_time(node, t_ns):
    clock = node.get_clock()
    clock._set_ros_time_is_active(True)
    clock.set_ros_time_override(RclTime(nanoseconds=int(t_ns)))


def _stamped_wrench(values, t_ns):
    msg = _wrench_msg(values)
    conversions.fill_stamp(msg.header.stamp, t_ns)
    return msg


@pytest.mark.parametrize('lead_s', [0.5, 10.0, 2 ** 31 - 101])
def test_future_stamped_command_stops_acting_cmd_timeout_after_arrival(ros_context, lead_s):
    node = PlantSimulator(context=ros_context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('ideal_actuators', value=True)])
    t0 = 100 * NS
    _set_sim_time(node, t0)
    node._on_realtime_tick()
    deliver(node, 'cmd_wrench', _stamped_wrench([50.0, 0, 0, 0, 0, 0], t0 + int(lead_s * NS)))
    assert node.applied_wrench[0] == pytest.approx(50.0)      # applied (not stale)
    _set_sim_time(node, t0 + 900_000_000)
    node._on_realtime_tick()
    assert not node.command_timed_out
    _set_sim_time(node, t0 + 1_100_000_000)                   # cmd_timeout (1 s) after
    node._on_realtime_tick()
    assert node.command_timed_out                             # zero input from now on


def test_lockstep_counts_the_wrenches_that_answer_nothing(ros_context):
    node = PlantSimulator(context=ros_context, parameter_overrides=[
        Parameter('mode', value='lockstep'), Parameter('ideal_actuators', value=True)])
    Capture(node)
    node._started = True
    node._publish_current()                   # the odometry of t = 0 is out, answer awaited
    period = node._period_ns
    deliver(node, 'cmd_wrench', _stamped_wrench([1.0] * 6, period))      # ahead
    assert node._t_ns == 0 and node.unmatched_count == 1
    deliver(node, 'cmd_wrench', _stamped_wrench([1.0] * 6, 0))           # the answer
    assert node._t_ns == period and node.unmatched_count == 1
    deliver(node, 'cmd_wrench', _stamped_wrench([1.0] * 6, 0))           # repeated: late
    assert node._t_ns == period and node.unmatched_count == 2
    assert node.rejected_count == 0


def test_generator_counts_odometry_refused_as_the_start(ros_context):
    node = TrajectoryGenerator(context=ros_context, parameter_overrides=[
        Parameter('start_from_odom', value=True)])
    deliver(node, 'odom', odom(0, p=(math.nan, 0.0, 0.0)))
    deliver(node, 'odom', odom(0, p=(1e9, 0.0, 0.0)))          # beyond max_position
    assert node.odom_rejected == 2 and node._odom_start is None
    deliver(node, 'odom', odom(0, p=(1.0, 0.0, 0.0)))
    assert node.odom_rejected == 2 and node._odom_start is not None


# ---------------------------------------------------------------------------- parameters

def _ranged_parameters(node):
    out = []
    for name in sorted(node._parameters):
        desc = node.describe_parameter(name)
        if desc.floating_point_range:
            r = desc.floating_point_range[0]
            out.append((name, 'double', r.from_value, r.to_value, desc.read_only))
        elif desc.integer_range:
            r = desc.integer_range[0]
            out.append((name, 'integer', r.from_value, r.to_value, desc.read_only))
    return out


@pytest.mark.parametrize('node_class', [SmcController, TrajectoryGenerator, PlantSimulator])
def test_every_ranged_parameter_refuses_values_outside_its_range(ros_context, node_class):
    # A node kept for the whole test holds the context's DDS participant: without it every
    # refused construction destroys the participant and the next one creates it again,
    # and Fast DDS 2.14 can hang in destroy_participant (DomainParticipant::set_listener
    # spinning with the GIL held) when discovery traffic arrives at that moment.
    keeper = rclpy.create_node('ranged_parameter_keeper', context=ros_context,
                               start_parameter_services=False, enable_rosout=False)
    try:
        _refuse_out_of_range(ros_context, node_class)
    finally:
        keeper.destroy_node()


def _outside(kind, lo, hi):
    """Return the values just outside ``[lo, hi]``: ``(below, above)`` plus NaN for doubles."""
    if kind == 'double':
        return [lo - max(1.0, abs(lo)), hi + max(1.0, abs(hi)), math.nan]
    return [int(lo) - 1, int(hi) + 1]


def _refuse_out_of_range(ros_context, node_class):
    probe = node_class(context=ros_context)
    ranged = _ranged_parameters(probe)
    probe.destroy_node()
    assert len(ranged) >= 3
    for name, kind, lo, hi, read_only in ranged:
        bad = _outside(kind, lo, hi)
        for value in bad:
            # At start: one error naming the parameter, nothing constructed.
            with pytest.raises(UuvSmcError, match=name.replace('.', r'\.')):
                node_class(context=ros_context,
                           parameter_overrides=[Parameter(name, value=value)])
        if not read_only:
            # At run time: refused with a reason, the old value kept (below and above).
            node = node_class(context=ros_context)
            old = node.get_parameter(name).value
            for value in bad[:2]:
                result = node.set_parameters([Parameter(name, value=value)])[0]
                assert not result.successful and result.reason, (name, value)
                assert node.get_parameter(name).value == old
            node.destroy_node()
