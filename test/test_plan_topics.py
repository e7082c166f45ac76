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
Issue 18 item 7: the plan in force and the pose tracked, published for visualisation.

``trajectory_generator/path`` and ``smc_controller/desired_pose``, in-process nodes in the
test's own Context.
"""

from conftest import matched
from conftest import spin_until
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path
import numpy as np
from numpy.testing import assert_allclose
from numpy.testing import assert_array_equal
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from rosbags.rosbag2 import Reader
from trajectory_msgs.msg import MultiDOFJointTrajectory

from uuv_smc.bag.topics import typestore
from uuv_smc.core.geometry import frames
from uuv_smc.core.trajectory.sampled import SampledTrajectory
from uuv_smc.nodes import common
from uuv_smc.nodes import conversions
from uuv_smc.nodes.bag_recorder import BagRecorder
from uuv_smc.nodes.plan_path import decimate
from uuv_smc.nodes.plan_path import MAX_POSES
from uuv_smc.nodes.smc_controller import SmcController
from uuv_smc.nodes.trajectory_generator import TrajectoryGenerator

TIMEOUT = 10.0
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
CONVENTIONS = {'enu_flu': common.FrameConfig('enu_flu', 'odom', 'base_link'),
               'ned_frd': common.FrameConfig('ned_frd', 'odom_ned', 'base_link_frd')}
#: Poses are compared with the plan sampled at their stamps. The stamps are epoch seconds
#: (float resolution ~2.4e-7 s) of a plan at <= 1 m/s: 1e-5 m and 1e-9 in 1 - |q . q_ref|
#: are far above that and far below any real error (a wrong sample is >= 0.1 s off).
POS_TOL = 1e-5
QUAT_TOL = 1e-9


def _ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _pose(pose):
    p, o = pose.position, pose.orientation
    return np.array([p.x, p.y, p.z]), np.array([o.w, o.x, o.y, o.z])


def _check_pose(pose, p_ned, q_ned, convention):
    p_ref, q_ref = frames.pose_from_ned_frd(p_ned, q_ned, convention)
    p, q = _pose(pose)
    assert_allclose(p, p_ref, atol=POS_TOL)
    assert 1.0 - abs(float(np.dot(q, q_ref))) < QUAT_TOL


class PathProbe(Node):
    """Subscribe (latched) to the generator's ``~/path``; publish goals."""

    def __init__(self, context, executor):
        super().__init__('path_probe', context=context)
        self.paths = []
        self.create_subscription(Path, 'trajectory_generator/path', self.paths.append,
                                 common.LATCHED_QOS)
        self.goal_pub = self.create_publisher(PoseStamped, 'goal_pose', common.COMMAND_QOS)
        executor.add_node(self)


def _generator(context, executor, convention='enu_flu', **params):
    params.setdefault('frame_convention', convention)
    node = TrajectoryGenerator(context=context, parameter_overrides=[
        Parameter(k, value=v) for k, v in params.items()])
    executor.add_node(node)
    return node


@pytest.mark.parametrize('n, max_n', [(0, 1000), (1, 1000), (2, 2), (999, 1000),
                                      (1000, 1000), (1001, 1000), (7001, 1000),
                                      (20000, 1000), (10, 3)])
def test_decimate_keeps_first_and_last_evenly(n, max_n):
    keep = decimate(n, max_n)
    assert len(keep) == min(n, max_n)
    assert np.all(np.diff(keep) > 0)
    if n:
        assert (keep[0], keep[-1]) == (0, n - 1)
    if n > max_n:
        gaps = np.diff(keep)
        assert gaps.max() - gaps.min() <= 1   # evenly: the gaps differ by rounding only
    else:
        assert_array_equal(keep, np.arange(n))


@pytest.mark.parametrize('convention', sorted(CONVENTIONS))
def test_path_is_latched_decimated_and_the_plan_in_force(ros_context, executor, convention):
    cfg = CONVENTIONS[convention]
    # About 750 s at 1 m/s: 7500 points of 0.1 s, so the path must be decimated.
    gen = _generator(ros_context, executor, convention, pattern='waypoints', **{
        'waypoints.positions': [0.0, 0.0, 0.0, 400.0, 0.0, 0.0, 400.0, 300.0, 5.0]})
    assert spin_until(executor, lambda: gen.published >= 1, TIMEOUT)
    probe = PathProbe(ros_context, executor)   # started after the publication: latched
    assert spin_until(executor, lambda: probe.paths, TIMEOUT)
    path = probe.paths[0]
    traj = gen.trajectory
    assert (traj.t_end - traj.t_start) / 0.1 > 5 * MAX_POSES
    assert len(path.poses) == MAX_POSES
    assert path.header.frame_id == cfg.world_frame
    assert _ns(path.header.stamp) == round(traj.t_start * 1e9)
    stamps = np.array([_ns(p.header.stamp) for p in path.poses])
    assert np.all(np.diff(stamps) > 0)
    assert stamps[0] == round(traj.t_start * 1e9)
    assert abs(stamps[-1] - traj.t_end * 1e9) < 1e3     # last pose: the plan's end (1 us)
    for stamped in path.poses:
        assert stamped.header.frame_id == cfg.world_frame
        ref = traj.sample(_ns(stamped.header.stamp) * 1e-9)
        _check_pose(stamped.pose, ref.p, ref.q, convention)
    final, _ = _pose(path.poses[-1].pose)
    assert_allclose(final, [400.0, 300.0, 5.0], atol=POS_TOL)


def test_path_is_republished_on_every_replan(ros_context, executor):
    gen = _generator(ros_context, executor, pattern='hold')
    probe = PathProbe(ros_context, executor)
    assert spin_until(executor, lambda: probe.paths, TIMEOUT)
    assert spin_until(executor, lambda: matched(probe, 'goal_pose'), TIMEOUT)
    for i, goal in enumerate(([3.0, 1.0, -2.0], [-1.0, 4.0, 0.5])):
        msg = PoseStamped()
        msg.header.frame_id = 'odom'
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = goal
        msg.pose.orientation.w = 1.0
        probe.goal_pub.publish(msg)
        assert spin_until(executor, lambda: len(probe.paths) >= i + 2, TIMEOUT)
        assert gen.replans == i + 1
        assert len(probe.paths[-1].poses) <= MAX_POSES
        assert_allclose(_pose(probe.paths[-1].poses[-1].pose)[0], goal, atol=POS_TOL)
    assert len(probe.paths) == 3


class ControllerProbe(Node):
    """Publish a trajectory and odometry; collect wrenches' stamps and desired poses."""

    def __init__(self, context, executor, cfg):
        super().__init__('pose_probe', context=context)
        self.cfg = cfg
        self.poses = []
        self.answers = []
        self.odom_pub = self.create_publisher(Odometry, 'odom', RELIABLE)
        self.traj_pub = self.create_publisher(MultiDOFJointTrajectory, 'trajectory',
                                              common.LATCHED_QOS)
        self.create_subscription(PoseStamped, 'smc_controller/desired_pose',
                                 self.poses.append, RELIABLE)
        from geometry_msgs.msg import WrenchStamped
        self.create_subscription(WrenchStamped, 'cmd_wrench',
                                 lambda m: self.answers.append(_ns(m.header.stamp)), RELIABLE)
        executor.add_node(self)

    def odom(self, t_ns):
        msg = Odometry()
        conversions.fill_odometry(msg, t_ns, np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]),
                                  np.zeros(6), self.cfg)
        self.odom_pub.publish(msg)


def _plan(t0_ns):
    """Return a 10 s plan in world NED: a line north-east-down with a yaw turn, 11 points."""
    t = np.linspace(0.0, 10.0, 11)
    p = np.outer(t, [0.5, 0.2, 0.1])
    yaw = 0.1 * t
    q = np.column_stack([np.cos(yaw / 2), np.zeros_like(t), np.zeros_like(t),
                         np.sin(yaw / 2)])
    v = np.tile([0.5, 0.2, 0.1], (11, 1))
    w = np.tile([0.0, 0.0, 0.1], (11, 1))
    zero = np.zeros((11, 3))
    return t0_ns, t, p, q, v, w, zero, zero


@pytest.mark.parametrize('convention, decimation', [('enu_flu', 1), ('ned_frd', 1),
                                                    ('enu_flu', 3)])
def test_desired_pose_per_answer_is_the_reference_at_the_odometry_stamp(
        ros_context, executor, convention, decimation):
    cfg = CONVENTIONS[convention]
    node = SmcController(context=ros_context, parameter_overrides=[
        Parameter('odom_timeout', value=30.0), Parameter('frame_convention', value=convention),
        Parameter('desired_pose_decimation', value=decimation)])
    executor.add_node(node)
    probe = ControllerProbe(ros_context, executor, cfg)
    assert spin_until(executor, lambda: all(
        matched(n, topic) for n, topic in ((probe, 'odom'), (probe, 'cmd_wrench'),
                                           (probe, 'smc_controller/desired_pose'),
                                           (probe, 'trajectory'))), TIMEOUT)
    t0_ns = 1_000_000_000_000
    plan = _plan(t0_ns)
    probe.traj_pub.publish(conversions.make_trajectory_msg(*plan, cfg))
    assert spin_until(executor, lambda: node.trajectories_accepted == 1, TIMEOUT)
    _, t, p, q, v, w, a, alpha = plan
    reference = SampledTrajectory(t + t0_ns * 1e-9, p, q, v, w, a, alpha)
    # Stamps between and on the knots, before the start and after the end of the plan.
    stamps = [t0_ns + int(s * 1e9) for s in (-1.0, 0.0, 0.25, 1.0, 2.5, 3.7, 5.0, 7.77,
                                             9.9, 10.0, 12.0)]
    for i, t_ns in enumerate(stamps):
        probe.odom(t_ns)
        assert spin_until(executor, lambda: len(probe.answers) > i, TIMEOUT)
    expected = stamps[::decimation]
    assert spin_until(executor, lambda: len(probe.poses) >= len(expected), TIMEOUT)
    spin_until(executor, lambda: False, 0.2)   # nothing more arrives
    assert probe.answers == stamps
    assert [_ns(m.header.stamp) for m in probe.poses] == expected
    for msg in probe.poses:
        assert msg.header.frame_id == cfg.world_frame
        ref = reference.sample(_ns(msg.header.stamp) * 1e-9)
        _check_pose(msg.pose, ref.p, ref.q, convention)


def test_the_recorder_records_path_desired_pose_and_diagnostics(
        ros_context, executor, tmp_path):
    # The path is latched before the recorder starts; the controller answers odometry.
    gen = _generator(ros_context, executor, pattern='hold')
    assert spin_until(executor, lambda: gen.published >= 1, TIMEOUT)
    node = SmcController(context=ros_context,
                         parameter_overrides=[Parameter('odom_timeout', value=30.0)])
    executor.add_node(node)
    topics = ['trajectory_generator/path', 'smc_controller/desired_pose', '/diagnostics']
    recorder = BagRecorder(context=ros_context, parameter_overrides=[
        Parameter('output', value=str(tmp_path / 'bag')), Parameter('topics', value=topics)])
    executor.add_node(recorder)
    probe = ControllerProbe(ros_context, executor, CONVENTIONS['enu_flu'])
    assert spin_until(executor, lambda: matched(probe, 'odom') and all(
        matched(recorder, t) for t in topics[:2]), TIMEOUT)
    t_ns = 1_000_000_000

    def more():
        nonlocal t_ns
        t_ns += 50_000_000
        probe.odom(t_ns)
        counts = recorder.counts
        return min(counts.values()) > 0 and counts['/diagnostics'] >= 3

    assert spin_until(executor, more, TIMEOUT), recorder.counts
    recorder.close()
    ts = typestore()
    got = {}
    with Reader(tmp_path / 'bag') as reader:
        for conn, _, raw in reader.messages():
            got.setdefault(conn.topic, []).append(ts.deserialize_cdr(raw, conn.msgtype))
            assert conn.msgtype == {'/trajectory_generator/path': 'nav_msgs/msg/Path',
                                    '/smc_controller/desired_pose':
                                        'geometry_msgs/msg/PoseStamped',
                                    '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
                                    }[conn.topic]
    assert sorted(got) == sorted('/' + t.lstrip('/') for t in topics)
    assert got['/trajectory_generator/path'][0].header.frame_id == 'odom'
    names = [s.name for m in got['/diagnostics'] for s in m.status]
    assert len(names) >= 3
    assert set(names) <= {'/smc_controller', '/trajectory_generator', '/bag_recorder'}
