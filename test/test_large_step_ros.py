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
A large step of the reference, once through the ROS stack (issue 16).

A one-point ``trajectory`` far from the vehicle is legal (contract: before the first point
the controller uses the first point, after it holds it), so a user may send a goal 30 m
away with no smooth plan in between. The thrusters then saturate for the whole approach;
the controller must still keep the vehicle upright (bounded approach of the reference
velocity, roll and pitch first in the allocation) and arrive.

The real nodes on one executor, each with the shipped ``--params-file``: plant_simulator
in lockstep (thrusters with saturation and lag) and smc_controller, recorded by the
project's bag_recorder; the step is published like the generator publishes its plan
(reliable, transient local) by a plain rclpy publisher. The recorded odometry is checked.
"""

import math

from conftest import spin_until
import numpy as np
import pytest

from uuv_smc.bag.reader import read_bag
from uuv_smc.core.geometry.rotations import quat_from_euler
from uuv_smc.tools.scenario import node_arguments
from uuv_smc.tools.scenario import subscriber_counts

#: Start 30 m deep (ENU, z up), heading east; the goal 25 m up, 15 m to the left, facing
#: north: 29 m and a 90 deg turn away, 5 m below the surface.
START = (0.0, 0.0, -30.0)
GOAL = (0.0, 15.0, -5.0)
GOAL_YAW = math.pi / 2

#: Simulated seconds per vehicle: the trip at its bounded approach speed (BlueROV2 about
#: 0.8 m/s, RexROV about 2 m/s) plus settling.
DURATION = {'bluerov2_heavy': 60.0, 'rexrov': 35.0}

TILT_LIMIT_DEG = 10.0
ARRIVAL_TOLERANCE_M = 0.1


def _goal_message():
    """Return the one-point trajectory to ``GOAL`` (ENU/FLU frames of the shipped files)."""
    from geometry_msgs.msg import Transform
    from geometry_msgs.msg import Twist
    from trajectory_msgs.msg import MultiDOFJointTrajectory
    from trajectory_msgs.msg import MultiDOFJointTrajectoryPoint

    msg = MultiDOFJointTrajectory()
    msg.header.frame_id = 'odom'
    msg.joint_names = ['base_link']
    tf = Transform()
    tf.translation.x, tf.translation.y, tf.translation.z = GOAL
    q = quat_from_euler(0.0, 0.0, GOAL_YAW)
    tf.rotation.w, tf.rotation.x, tf.rotation.y, tf.rotation.z = (float(v) for v in q)
    point = MultiDOFJointTrajectoryPoint()
    point.transforms = [tf]
    point.velocities = [Twist()]
    point.accelerations = [Twist()]
    msg.points = [point]  # header.stamp 0 and time_from_start 0: in force from the start
    return msg


def run_large_step(vehicle, context, executor, bag, controller_overrides=None):
    """
    Fly ``vehicle`` to the one-point goal in lockstep, recorded to ``bag``.

    Returns the simulated time reached (s); the caller reads and asserts the bag.
    """
    import rclpy
    from rclpy.qos import QoSProfile
    from rclpy.qos import ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from trajectory_msgs.msg import MultiDOFJointTrajectory

    from uuv_smc.nodes.bag_recorder import BagRecorder
    from uuv_smc.nodes.common import LATCHED_QOS
    from uuv_smc.nodes.plant_simulator import PlantSimulator
    from uuv_smc.nodes.smc_controller import SmcController

    sim = {'use_sim_time': True}
    common = {'context': context, 'start_parameter_services': False}
    recorder = BagRecorder(cli_args=node_arguments(None, dict(sim, output=str(bag))), **common)
    nodes = [recorder]
    controller = SmcController(cli_args=node_arguments(
        f'smc_{vehicle}', dict(sim, odom_reliability='reliable',
                               **(controller_overrides or {}))), **common)
    nodes.append(controller)
    user = rclpy.create_node('large_step_user', context=context)
    nodes.append(user)
    clock = {'t': 0.0}
    user.create_subscription(
        Clock, '/clock', lambda msg: clock.__setitem__(
            't', msg.clock.sec + 1e-9 * msg.clock.nanosec),
        QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    for node in nodes:
        executor.add_node(node)
    publisher = user.create_publisher(MultiDOFJointTrajectory, 'trajectory', LATCHED_QOS)
    publisher.publish(_goal_message())
    assert spin_until(executor, lambda: controller.trajectories_accepted == 1, 30.0)
    # Lockstep starts once every subscription above is matched (the recorder's too).
    plant = PlantSimulator(cli_args=node_arguments(f'plant_{vehicle}', {
        'mode': 'lockstep', 'initial.position': list(START),
        'lockstep.wait_for_subscribers': subscriber_counts(nodes)}), **common)
    executor.add_node(plant)
    duration = DURATION[vehicle]
    # Generous wall deadline (lockstep runs several times faster than real time).
    spin_until(executor, lambda: clock['t'] >= duration, 60.0 + 10.0 * duration, 0.05)
    controller.on_shutdown()
    recorder.on_shutdown()
    return clock['t']


def attitude_and_arrival(bag):
    """Return max |roll|, max |pitch| (deg), final distance to ``GOAL`` (m), the odometry."""
    odom = read_bag(bag).odom
    w, x, y, z = odom.q.T
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    final = np.linalg.norm(odom.p[-1] - np.asarray(GOAL))
    return (float(np.degrees(np.abs(roll).max())), float(np.degrees(np.abs(pitch).max())),
            float(final), odom)


@pytest.mark.slow
@pytest.mark.parametrize('vehicle', ['bluerov2_heavy', 'rexrov'])
def test_one_point_goal_30_m_away_is_reached_upright(
        vehicle, ros_context, executor, tmp_path):
    bag = tmp_path / 'bag'
    reached = run_large_step(vehicle, ros_context, executor, bag)
    assert reached >= DURATION[vehicle], f'simulated clock reached only {reached:.1f} s'
    roll, pitch, final, odom = attitude_and_arrival(bag)
    # The bag holds the whole run from the start pose (50 Hz odometry).
    assert len(odom.t) >= 0.95 * 50 * DURATION[vehicle]
    np.testing.assert_allclose(odom.p[0], START, rtol=0.0, atol=1e-3)
    # Upright all the way and arrived: within 0.1 m of the goal at the end, facing north.
    # Measured: max roll/pitch 7.2/1.9 deg (BlueROV2), 0.6/0.7 deg (RexROV), final error
    # < 3 mm. The controller before issue 16 rolled the BlueROV2 over (roll 180 deg,
    # pitch 90 deg) and pitched the RexROV 18 deg; with smc.approach_fraction 0 (the
    # allocation's roll/pitch priority alone) both still tip: 180/90 and 12/26 deg.
    assert roll <= TILT_LIMIT_DEG and pitch <= TILT_LIMIT_DEG, (roll, pitch)
    assert final <= ARRIVAL_TOLERANCE_M, final
    w, x, y, z = odom.q[-1]
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    np.testing.assert_allclose(yaw, GOAL_YAW, rtol=0.0, atol=math.radians(2.0))
