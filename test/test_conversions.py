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

"""Message <-> array conversions at the ROS boundary, in both frame conventions."""

from geometry_msgs.msg import PoseStamped
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path
import numpy as np
from numpy.testing import assert_allclose
import pytest

from uuv_smc.core.geometry.rotations import quat_from_euler
from uuv_smc.core.geometry.rotations import quat_to_rotmat
from uuv_smc.nodes.common import DEFAULT_FRAMES
from uuv_smc.nodes.common import FrameConfig
from uuv_smc.nodes.conversions import fill_odometry
from uuv_smc.nodes.conversions import fill_wrench
from uuv_smc.nodes.conversions import make_trajectory_msg
from uuv_smc.nodes.conversions import MessageRejected
from uuv_smc.nodes.conversions import odometry_to_state
from uuv_smc.nodes.conversions import path_to_poses
from uuv_smc.nodes.conversions import pose_stamped_to_pose
from uuv_smc.nodes.conversions import trajectory_to_arrays
from uuv_smc.nodes.conversions import wrench_to_array

CONVENTIONS = sorted(DEFAULT_FRAMES)
RNG = np.random.default_rng(7)


def _frames(convention):
    return FrameConfig(convention, *DEFAULT_FRAMES[convention])


def _random_state():
    p = RNG.normal(size=3) * 10.0
    q = quat_from_euler(*RNG.uniform(-np.pi, np.pi, size=3))
    nu = RNG.normal(size=6)
    return p, q, nu


@pytest.mark.parametrize('convention', CONVENTIONS)
def test_odometry_round_trip(convention):
    fc = _frames(convention)
    p, q, nu = _random_state()
    msg = fill_odometry(Odometry(), 1_234_567_890_123, p, q, nu, fc)
    assert msg.header.frame_id == fc.world_frame
    assert msg.child_frame_id == fc.body_frame
    t_ns, p2, q2, nu2 = odometry_to_state(msg, fc)
    assert t_ns == 1_234_567_890_123
    assert_allclose(p2, p, atol=1e-12)
    # Same rotation (q and -q are the same attitude).
    assert_allclose(quat_to_rotmat(q2), quat_to_rotmat(q), atol=1e-12)
    assert_allclose(nu2, nu, atol=1e-12)


def test_enu_odometry_means_ned_motion():
    # A vehicle at 2 m East, 1 m up, facing East, moving forward at 1 m/s (ENU/FLU).
    fc = _frames('enu_flu')
    msg = Odometry()
    msg.header.frame_id, msg.child_frame_id = fc.world_frame, fc.body_frame
    msg.pose.pose.position.x, msg.pose.pose.position.z = 2.0, 1.0
    msg.pose.pose.orientation.w = 1.0
    msg.twist.twist.linear.x = 1.0
    msg.twist.twist.angular.z = 0.5  # turning left (counter-clockwise seen from above)
    _, p, q, nu = odometry_to_state(msg, fc)
    assert_allclose(p, [0.0, 2.0, -1.0], atol=1e-12)       # north, east, down
    assert_allclose(quat_to_rotmat(q) @ nu[:3], [0.0, 1.0, 0.0], atol=1e-12)  # eastwards
    assert_allclose(nu[5], -0.5, atol=1e-12)               # yaw rate about FRD z (down)


@pytest.mark.parametrize('convention', CONVENTIONS)
def test_wrench_round_trip(convention):
    fc = _frames(convention)
    tau = RNG.normal(size=6) * 20.0
    msg = fill_wrench(WrenchStamped(), 5, tau, fc)
    t_ns, tau2 = wrench_to_array(msg, fc)
    assert t_ns == 5 and msg.header.frame_id == fc.body_frame
    assert_allclose(tau2, tau, atol=1e-12)


@pytest.mark.parametrize('convention', CONVENTIONS)
def test_trajectory_round_trip(convention):
    fc = _frames(convention)
    n = 5
    offsets = np.linspace(0.0, 2.0, n)
    p = RNG.normal(size=(n, 3))
    q = np.array([quat_from_euler(0.1, -0.2, yaw) for yaw in np.linspace(-3, 3, n)])
    v, w, a, alpha = (RNG.normal(size=(n, 3)) for _ in range(4))
    t0_ns = 10 * 1_000_000_000 + 250_000_000
    msg = make_trajectory_msg(t0_ns, offsets, p, q, v, w, a, alpha, fc)
    assert msg.joint_names == [fc.body_frame]
    out = trajectory_to_arrays(msg, fc)
    assert out['t0_ns'] == t0_ns
    assert_allclose(out['t'], 10.25 + offsets, atol=1e-9)
    for key, ref in (('p', p), ('v', v), ('w', w), ('a', a), ('alpha', alpha)):
        assert_allclose(out[key], ref, atol=1e-12, err_msg=key)
    for qa, qb in zip(out['q'], q):
        assert_allclose(quat_to_rotmat(qa), quat_to_rotmat(qb), atol=1e-12)


def _odom(fc):
    msg = Odometry()
    msg.header.frame_id, msg.child_frame_id = fc.world_frame, fc.body_frame
    msg.pose.pose.orientation.w = 1.0
    return msg


@pytest.mark.parametrize('mutate, reason', [
    (lambda m: setattr(m.header, 'frame_id', 'map'), 'wrong_frame'),
    (lambda m: setattr(m, 'child_frame_id', 'imu'), 'wrong_frame'),
    (lambda m: setattr(m.pose.pose.position, 'x', float('nan')), 'non_finite'),
    (lambda m: setattr(m.twist.twist.angular, 'z', float('inf')), 'non_finite'),
    (lambda m: setattr(m.pose.pose.orientation, 'w', 0.0), 'zero_quaternion'),
    (lambda m: setattr(m.pose.pose.orientation, 'w', float('nan')), 'non_finite'),
])
def test_bad_odometry_is_rejected_with_reason(mutate, reason):
    fc = _frames('enu_flu')
    msg = _odom(fc)
    odometry_to_state(msg, fc)  # the unmodified message is accepted
    mutate(msg)
    with pytest.raises(MessageRejected) as info:
        odometry_to_state(msg, fc)
    assert info.value.reason == reason


def test_non_unit_quaternion_is_normalised():
    fc = _frames('ned_frd')
    msg = _odom(fc)
    msg.pose.pose.orientation.w = 2.0
    _, _, q, _ = odometry_to_state(msg, fc)
    assert_allclose(q, [1.0, 0.0, 0.0, 0.0], atol=1e-15)


def test_bad_trajectories_are_rejected():
    fc = _frames('enu_flu')
    args = [np.zeros((2, 3))] * 2
    good = make_trajectory_msg(0, [0.0, 1.0], np.zeros((2, 3)),
                               np.tile([1.0, 0, 0, 0], (2, 1)), *args, *args, fc)
    trajectory_to_arrays(good, fc)
    same_time = make_trajectory_msg(0, [1.0, 1.0], np.zeros((2, 3)),
                                    np.tile([1.0, 0, 0, 0], (2, 1)), *args, *args, fc)
    with pytest.raises(MessageRejected, match='increase strictly'):
        trajectory_to_arrays(same_time, fc)
    good.points = []
    with pytest.raises(MessageRejected) as info:
        trajectory_to_arrays(good, fc)
    assert info.value.reason == 'empty'
    other = make_trajectory_msg(0, [0.0], np.zeros((1, 3)), np.array([[1.0, 0, 0, 0]]),
                                *([np.zeros((1, 3))] * 4), _frames('ned_frd'))
    with pytest.raises(MessageRejected) as info:
        trajectory_to_arrays(other, fc)
    assert info.value.reason == 'wrong_frame'


def test_path_and_goal():
    fc = _frames('enu_flu')
    path = Path()
    with pytest.raises(MessageRejected):
        path_to_poses(path, fc)  # wrong (empty) frame id
    path.header.frame_id = fc.world_frame
    with pytest.raises(MessageRejected) as info:
        path_to_poses(path, fc)
    assert info.value.reason == 'empty'
    for x in (1.0, 2.0):
        pose = PoseStamped()
        pose.pose.position.x = x
        pose.pose.orientation.w = 1.0
        path.poses.append(pose)
    p, q = path_to_poses(path, fc)
    assert_allclose(p, [[0.0, 1.0, 0.0], [0.0, 2.0, 0.0]], atol=1e-12)
    assert q.shape == (2, 4)
    goal = path.poses[1]
    goal.header.frame_id = 'map'
    with pytest.raises(MessageRejected):
        pose_stamped_to_pose(goal, fc)
    goal.header.frame_id = fc.world_frame
    p_goal, _ = pose_stamped_to_pose(goal, fc)
    assert_allclose(p_goal, [0.0, 2.0, 0.0], atol=1e-12)


@pytest.mark.parametrize('convention', CONVENTIONS)
def test_world_frame_twist_of_pose_gt(convention):
    # uuv_simulator's pose_gt: the same motion with the twist written in the world frame
    # (v_world = R v_body, w_world = R w_body, R from the message's own quaternion).
    fc = FrameConfig(convention, 'world', 'rexrov/base_link')
    p, q, nu = _random_state()
    msg = fill_odometry(Odometry(), 5, p, q, nu, fc)
    o, tw = msg.pose.pose.orientation, msg.twist.twist
    R = quat_to_rotmat([o.w, o.x, o.y, o.z])
    v_body = np.array([tw.linear.x, tw.linear.y, tw.linear.z])
    w_body = np.array([tw.angular.x, tw.angular.y, tw.angular.z])
    (tw.linear.x, tw.linear.y, tw.linear.z) = R @ v_body
    (tw.angular.x, tw.angular.y, tw.angular.z) = R @ w_body
    _, p2, q2, nu2 = odometry_to_state(msg, fc, twist_frame='world')
    assert_allclose(nu2, nu, atol=1e-12)
    assert_allclose(p2, p, atol=1e-12)
    # read as nav_msgs/Odometry specifies, the same message gives another velocity
    _, _, _, nu_child = odometry_to_state(msg, fc)
    assert np.linalg.norm(nu_child - nu) > 0.1


def test_namespaced_frame_ids_and_a_leading_slash():
    fc = FrameConfig('enu_flu', 'world', 'rexrov/base_link')
    p, q, nu = _random_state()
    msg = fill_odometry(Odometry(), 5, p, q, nu, fc)
    assert msg.child_frame_id == 'rexrov/base_link'
    msg.child_frame_id = '/rexrov/base_link'  # ROS 1 tf_prefix style: the same frame
    odometry_to_state(msg, fc)
    msg.child_frame_id = 'base_link'  # another robot's (or no) namespace: not ours
    with pytest.raises(MessageRejected, match='wrong_frame'):
        odometry_to_state(msg, fc)
    # the trajectory's joint name follows the same rule
    zeros = np.zeros((2, 3))
    traj = make_trajectory_msg(0, [0.0, 1.0], zeros, np.tile([1.0, 0, 0, 0], (2, 1)),
                               zeros, zeros, zeros, zeros, fc)
    assert list(traj.joint_names) == ['rexrov/base_link']
    traj.joint_names = ['/rexrov/base_link']
    trajectory_to_arrays(traj, fc)
    traj.joint_names = ['base_link']
    with pytest.raises(MessageRejected, match='joint_names'):
        trajectory_to_arrays(traj, fc)


@pytest.mark.parametrize('convention', CONVENTIONS)
def test_plain_wrench_is_filled_like_the_stamped_one(convention):
    from geometry_msgs.msg import Wrench

    fc = _frames(convention)
    tau = RNG.normal(size=6) * 10.0
    stamped = fill_wrench(WrenchStamped(), 42, tau, fc)
    plain = fill_wrench(Wrench(), 42, tau, fc)
    assert plain == stamped.wrench
