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

"""Integration tests of the trajectory_generator node (in-process, own Context)."""

import math

from conftest import matched
from conftest import spin_until
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path
import numpy as np
from numpy.testing import assert_allclose
import pytest
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock as ClockMsg
from trajectory_msgs.msg import MultiDOFJointTrajectory

from uuv_smc.core.config import config_dir
from uuv_smc.core.errors import TrajectoryError
from uuv_smc.core.trajectory.sampled import SampledTrajectory
from uuv_smc.nodes import common
from uuv_smc.nodes import conversions
from uuv_smc.nodes.trajectory_generator import TrajectoryGenerator

TIMEOUT = 10.0
ENU = common.FrameConfig('enu_flu', 'odom', 'base_link')
LIMITS = {'limits.max_speed': 1.0, 'limits.max_accel': 0.5, 'limits.max_yaw_rate': 0.6,
          'limits.max_yaw_accel': 0.6}


class Probe:
    """A test node: collects trajectories, publishes paths, goals and clock."""

    def __init__(self, context, executor, ns=''):
        from rclpy.node import Node

        self.node = Node('probe', namespace=ns or None, context=context)
        executor.add_node(self.node)
        self.msgs = []
        self.node.create_subscription(MultiDOFJointTrajectory, 'trajectory', self.msgs.append,
                                      common.LATCHED_QOS)
        self.path_pub = self.node.create_publisher(Path, 'waypoints', common.COMMAND_QOS)
        self.goal_pub = self.node.create_publisher(PoseStamped, 'goal_pose',
                                                   common.COMMAND_QOS)
        self.clock_pub = self.node.create_publisher(ClockMsg, '/clock', common.CLOCK_QOS)
        self.odom_pub = self.node.create_publisher(Odometry, 'odom', common.state_qos())

    def path(self, points, frame='odom', yaw=0.0):
        msg = Path()
        msg.header.frame_id = frame
        for x, y, z in points:
            pose = PoseStamped()
            pose.header.frame_id = frame
            pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = x, y, z
            pose.pose.orientation.w = math.cos(yaw / 2)
            pose.pose.orientation.z = math.sin(yaw / 2)
            msg.poses.append(pose)
        return msg


def _generator(context, executor, overrides=None, **kwargs):
    params = dict(LIMITS, **(overrides or {}))
    node = TrajectoryGenerator(
        context=context,
        parameter_overrides=[Parameter(k, value=v) for k, v in params.items()], **kwargs)
    executor.add_node(node)
    return node


def _read(msg):
    arrays = conversions.trajectory_to_arrays(msg, ENU)
    return arrays, SampledTrajectory(arrays['t'], arrays['p'], arrays['q'], arrays['v'],
                                     arrays['w'], arrays['a'], arrays['alpha'])


def _wait_for(executor, probe, count):
    assert spin_until(executor, lambda: len(probe.msgs) >= count, TIMEOUT), \
        f'expected {count} trajectory messages, got {len(probe.msgs)}'
    return probe.msgs[count - 1]


def _check_consistent(arrays, traj):
    """FD of the published poses match the published velocities and accelerations."""
    t = np.linspace(traj.t_start, traj.t_end, 4001)[1:-1]
    h = 1e-3
    plus, minus, mid = traj.sample_many(t + h), traj.sample_many(t - h), traj.sample_many(t)
    assert_allclose((plus['p'] - minus['p']) / (2 * h), mid['v'], atol=1e-4)
    assert_allclose((plus['v'] - minus['v']) / (2 * h), mid['a'], atol=1e-3)
    # The published points themselves: FD over the 0.1 s grid (error ~ jerk dt^2 / 6).
    dt = np.diff(arrays['t'])
    fd = (arrays['p'][2:] - arrays['p'][:-2]) / (dt[1:] + dt[:-1])[:, None]
    assert_allclose(fd, arrays['v'][1:-1], atol=5e-3)


def test_path_produces_a_trajectory_through_its_waypoints(ros_context, executor):
    gen = _generator(ros_context, executor, {'pattern': 'hold',
                                             'start.position': [1.0, 2.0, -3.0]})
    probe = Probe(ros_context, executor)
    first = _wait_for(executor, probe, 1)
    assert first.header.frame_id == 'odom'
    assert list(first.joint_names) == ['base_link']
    _, held = _read(first)
    assert_allclose(held.sample(held.t_end + 5.0).p[[1, 0]], [1.0, 2.0], atol=1e-9)  # NED
    waypoints = [(5.0, 2.0, -3.0), (5.0, 6.0, -4.0), (1.0, 6.0, -4.0)]
    assert spin_until(executor, lambda: gen.count_subscribers('trajectory') > 0, TIMEOUT)
    assert spin_until(executor, lambda: probe.path_pub.get_subscription_count() > 0, TIMEOUT)
    probe.path_pub.publish(probe.path(waypoints, yaw=0.7))
    msg = _wait_for(executor, probe, 2)
    arrays, traj = _read(msg)
    assert len(msg.points) > 50
    assert msg.header.stamp.sec > 0
    # In ENU as published: the last point is the last waypoint, at rest, yaw 0.7 rad.
    last = msg.points[-1]
    tr = last.transforms[0].translation
    assert_allclose([tr.x, tr.y, tr.z], waypoints[-1], atol=1e-9)
    assert_allclose([last.velocities[0].linear.x, last.velocities[0].linear.y], 0.0,
                    atol=1e-9)
    rot = last.transforms[0].rotation
    assert_allclose(2 * math.atan2(rot.z, rot.w), 0.7, atol=1e-9)
    # The interpolated reference passes through every waypoint (NED for the core).
    dense = traj.sample_many(np.arange(traj.t_start, traj.t_end, 0.01))['p']
    for x, y, z in waypoints:
        d = np.linalg.norm(dense - np.array([y, x, -z]), axis=1).min()
        assert d <= 0.5 * LIMITS['limits.max_speed'] * 0.01 + 1e-6
    _check_consistent(arrays, traj)
    speeds = np.linalg.norm(arrays['v'], axis=1)
    assert speeds.max() <= LIMITS['limits.max_speed'] * (1 + 1e-9)
    assert gen.rejected == dict.fromkeys(gen.rejected, 0)


@pytest.mark.parametrize('kind', ['empty', 'wrong_frame', 'non_finite'])
def test_bad_paths_are_refused_and_the_plan_continues(ros_context, executor, kind):
    gen = _generator(ros_context, executor, {
        'pattern': 'waypoints', 'waypoints.positions': [4.0, 0.0, -1.0, 4.0, 4.0, -1.0]})
    probe = Probe(ros_context, executor)
    _wait_for(executor, probe, 1)
    plan = gen.trajectory
    assert spin_until(executor, lambda: probe.path_pub.get_subscription_count() > 0, TIMEOUT)
    if kind == 'empty':
        bad = probe.path([])
    elif kind == 'wrong_frame':
        bad = probe.path([(1.0, 1.0, 1.0)], frame='map')
    else:
        bad = probe.path([(1.0, float('nan'), 1.0)])
    probe.path_pub.publish(bad)
    assert spin_until(executor, lambda: gen.rejected[kind] == 1, TIMEOUT)
    # A refused path publishes nothing: the next plan received must be the goal's (below).
    assert len(probe.msgs) == 1, 'a refused path must not publish a new plan'
    assert gen.trajectory is plan
    # A valid goal afterwards replans (from the current desired state).
    assert spin_until(executor, lambda: probe.goal_pub.get_subscription_count() > 0, TIMEOUT)
    goal = PoseStamped()
    goal.header.frame_id = 'odom'
    goal.pose.position.x, goal.pose.position.y = -2.0, 1.0
    goal.pose.orientation.w = 1.0
    probe.goal_pub.publish(goal)
    msg = _wait_for(executor, probe, 2)
    _, traj = _read(msg)
    assert_allclose(traj.sample(traj.t_end + 1).p, [1.0, -2.0, 0.0], atol=1e-9)
    t_switch = traj.t_start
    assert_allclose(traj.sample(t_switch).p, plan.sample(t_switch).p, atol=1e-6)
    assert_allclose(traj.sample(t_switch).v, plan.sample(t_switch).v, atol=1e-6)


def test_params_file_with_namespace_and_rolling_horizon(ros_context, executor):
    path = config_dir() / 'trajectory_helix.yaml'
    gen = TrajectoryGenerator(context=ros_context, cli_args=[
        '--ros-args', '-r', '__ns:=/auv7', '--params-file', str(path),
        '-p', 'publish_period:=0.3', '-p', 'horizon:=5.0'])
    executor.add_node(gen)
    assert gen.get_namespace() == '/auv7'
    assert gen.get_parameter('pattern').value == 'helix'
    assert gen.get_parameter('helix.radius').value == 4.0
    assert gen.get_parameter('limits.max_speed').value == 0.8
    probe = Probe(ros_context, executor, ns='/auv7')
    first = _wait_for(executor, probe, 1)
    second = _wait_for(executor, probe, 3)
    a1, t1 = _read(first)
    a2, t2 = _read(second)
    assert a2['t0_ns'] == a1['t0_ns'], 'one plan: every message has the plan start as t0'
    assert a2['t'][0] > a1['t'][0]
    for arrays in (a1, a2):
        assert_allclose(arrays['t'][-1] - arrays['t'][0], 5.0, atol=1e-6)
    # Overlapping horizons agree: both come from one continuous plan.
    ts = np.linspace(a2['t'][0], a1['t'][-1], 50)
    assert_allclose(t1.sample_many(ts)['p'], t2.sample_many(ts)['p'], atol=1e-6)
    _check_consistent(a2, t2)


def test_sim_time_plan_starts_at_first_clock(ros_context, executor):
    gen = _generator(ros_context, executor, {'pattern': 'circle', 'use_sim_time': True})
    probe = Probe(ros_context, executor)
    # Connected, yet nothing: a plan published before /clock would also be received
    # first, ahead of the one checked below (same latched publisher, in order).
    assert spin_until(executor, lambda: matched(probe.node, 'trajectory'), TIMEOUT)
    assert not probe.msgs, 'no trajectory before /clock arrives'
    clock = ClockMsg()
    clock.clock.sec = 1000
    assert spin_until(executor, lambda: probe.clock_pub.get_subscription_count() > 0,
                      TIMEOUT)

    def tick():
        probe.clock_pub.publish(clock)
        return bool(probe.msgs)

    assert spin_until(executor, tick, TIMEOUT)
    arrays, _ = _read(probe.msgs[0])
    assert abs(arrays['t0_ns'] - 1000 * 10 ** 9) < 10 ** 6   # t0 = the first clock
    assert abs(gen.trajectory.t_start - 1000.0) < 1e-9


def test_ned_convention_publishes_in_ned(ros_context, executor):
    gen = _generator(ros_context, executor, {
        'pattern': 'hold', 'frame_convention': 'ned_frd',
        'start.position': [3.0, 4.0, 5.0], 'start.yaw': 1.0})
    assert gen.get_parameter('frame_convention').value == 'ned_frd'
    probe = Probe(ros_context, executor)
    msg = _wait_for(executor, probe, 1)
    assert msg.header.frame_id == 'odom_ned'
    tr = msg.points[0].transforms[0]
    assert_allclose([tr.translation.x, tr.translation.y, tr.translation.z], [3, 4, 5])
    assert_allclose(2 * math.atan2(tr.rotation.z, tr.rotation.w), 1.0, atol=1e-12)


def test_start_from_odometry(ros_context, executor):
    gen = _generator(ros_context, executor, {'pattern': 'circle', 'circle.radius': 3.0,
                                             'start_from_odom': True})
    probe = Probe(ros_context, executor)
    # Connected, yet nothing (a premature plan would arrive first and fail the checks below).
    assert spin_until(executor, lambda: matched(probe.node, 'trajectory'), TIMEOUT)
    assert not probe.msgs, 'no trajectory before the first odometry'
    odom = Odometry()
    odom.header.frame_id = 'odom'
    odom.child_frame_id = 'base_link'
    odom.header.stamp = gen.get_clock().now().to_msg()
    odom.pose.pose.position.x, odom.pose.pose.position.y = 3.0, -1.0
    odom.pose.pose.position.z = -2.0
    odom.pose.pose.orientation.w = math.cos(0.25)
    odom.pose.pose.orientation.z = math.sin(0.25)

    def tick():
        probe.odom_pub.publish(odom)
        return bool(probe.msgs)

    assert spin_until(executor, tick, TIMEOUT)
    first = probe.msgs[0].points[0]
    tr = first.transforms[0]
    assert_allclose([tr.translation.x, tr.translation.y, tr.translation.z], [3, -1, -2],
                    atol=1e-6)
    assert_allclose(2 * math.atan2(tr.rotation.z, tr.rotation.w), 0.5, atol=1e-6)
    assert gen.trajectory.endless


@pytest.mark.parametrize('overrides', [
    {'pattern': 'spiral'},
    {'pattern': 'circle', 'circle.radius': 0.0},
    {'pattern': 'waypoints', 'waypoints.positions': [1.0, 2.0]},
    {'yaw_mode': 'sideways'},
])
def test_invalid_parameters_are_refused(ros_context, overrides):
    with pytest.raises(TrajectoryError):
        TrajectoryGenerator(context=ros_context, parameter_overrides=[
            Parameter(k, value=v) for k, v in overrides.items()])
