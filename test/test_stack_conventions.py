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

"""smc_controller parameters for other stacks' conventions: odom_twist_frame, wrench_output."""

import math

from conftest import spin_until
from geometry_msgs.msg import Wrench
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
from numpy.testing import assert_allclose
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from std_msgs.msg import Float64MultiArray

from uuv_smc.nodes.smc_controller import SmcController
from uuv_smc.nodes.smc_controller import SmcControllerError

RELIABLE = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
A_B = np.diag([1.0, -1.0, -1.0])  # FLU <-> FRD


class StackProbe(Node):
    """Odometry out (as the stack writes it), commands and the sliding variable in."""

    def __init__(self, context, wrench_type):
        super().__init__('stack_probe', context=context)
        self.odom_pub = self.create_publisher(Odometry, 'odom', RELIABLE)
        self.wrenches, self.surfaces = [], []
        self.create_subscription(wrench_type, 'cmd_wrench', self.wrenches.append, RELIABLE)
        self.create_subscription(Float64MultiArray, 'smc_controller/sliding_surface',
                                 lambda m: self.surfaces.append(np.array(m.data)), RELIABLE)

    def pose_gt(self, t_ns, yaw, v_world, w_world, child='rexrov/base_link'):
        msg = Odometry()
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
        msg.header.frame_id = 'world'
        msg.child_frame_id = child
        o = msg.pose.pose.orientation
        o.z, o.w = math.sin(yaw / 2.0), math.cos(yaw / 2.0)
        tw = msg.twist.twist
        tw.linear.x, tw.linear.y, tw.linear.z = v_world
        tw.angular.x, tw.angular.y, tw.angular.z = w_world
        self.odom_pub.publish(msg)


def _pair(ros_context, executor, wrench_type, **params):
    node = SmcController(context=ros_context, parameter_overrides=[
        Parameter(k, value=v) for k, v in dict({'odom_timeout': 30.0}, **params).items()])
    probe = StackProbe(ros_context, wrench_type)
    executor.add_node(node)
    executor.add_node(probe)
    assert spin_until(executor, lambda: probe.odom_pub.get_subscription_count() > 0
                      and probe.count_publishers('cmd_wrench') > 0
                      and probe.count_publishers('smc_controller/sliding_surface') > 0, 10.0)
    return node, probe


@pytest.mark.parametrize('twist_frame', ['world', 'child'])
def test_odom_twist_frame_world_reads_pose_gt(ros_context, executor, twist_frame):
    node, probe = _pair(ros_context, executor, WrenchStamped, odom_twist_frame=twist_frame,
                        world_frame='world', body_frame='rexrov/base_link')
    # heading 90 deg (ENU, FLU body): moving east at 1 m/s in the world is a sway to the
    # right of the body; a world yaw rate is the body's yaw rate (the axes coincide).
    yaw = math.pi / 2
    v_world, w_world = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 0.3])
    Rz = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    if twist_frame == 'world':
        v_flu, w_flu = Rz.T @ v_world, Rz.T @ w_world  # (0, -1, 0), (0, 0, 0.3)
    else:
        v_flu, w_flu = v_world, w_world
    probe.pose_gt(1_000_000_000, yaw, v_world, w_world)
    assert spin_until(executor, lambda: probe.surfaces and probe.wrenches, 10.0)
    # Station keeping on the first pose: e = 0 and z = 0, so s = nu_d - nu = -nu (FRD).
    nu_frd = np.r_[A_B @ v_flu, A_B @ w_flu]
    assert_allclose(probe.surfaces[0], -nu_frd, atol=1e-12)
    assert probe.wrenches[0].header.frame_id == 'rexrov/base_link'
    assert sum(node.dropped.values()) == 0


def test_wrench_output_plain(ros_context, executor):
    node, probe = _pair(ros_context, executor, Wrench, wrench_output='plain',
                        world_frame='world', body_frame='rexrov/base_link')
    for i in range(3):
        probe.pose_gt((i + 1) * 20_000_000, 0.0, (0.1, 0.0, 0.0), (0.0, 0.0, 0.0),
                      child='/rexrov/base_link' if i == 1 else 'rexrov/base_link')
        assert spin_until(executor, lambda: len(probe.wrenches) >= i + 1, 10.0)
    # every odometry answered (a leading '/' on the frame id names the same frame)
    assert len(probe.wrenches) == 3 and node.answered == 3
    assert sum(node.dropped.values()) == 0
    f = probe.wrenches[-1].force
    assert f.x < 0.0  # moving forward at 0.1 m/s: the station keeper pushes back (FLU x)
    assert all(math.isfinite(v) for v in (f.x, f.y, f.z))


@pytest.mark.parametrize('name, value', [('odom_twist_frame', 'body'),
                                         ('wrench_output', 'WrenchStamped')])
def test_a_bad_convention_choice_is_refused(ros_context, name, value):
    with pytest.raises(SmcControllerError, match=name):
        SmcController(context=ros_context, parameter_overrides=[Parameter(name, value=value)])
