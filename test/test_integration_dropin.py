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
Drop-in use: the controller flies a "real" vehicle stack it knows nothing about.

The test vehicle behaves like a robot running robot_localization and a thruster driver:
it publishes ENU/FLU odometry (``odom`` -> ``base_link``, twist in the child frame) with the
sensor-data QoS (best effort) on the wall clock, and applies whatever ``cmd_wrench`` it
receives (FLU) to its own simulated body. Its conversions are written with explicit
matrices (``explicit_frames.py``), independently of :mod:`uuv_smc.core.geometry.frames`, so a
convention error in the controller cannot cancel out. A mission planner (also this test)
sends a waypoint plan as an ENU trajectory; the vehicle must end on the last waypoint.
"""

import math

from conftest import spin_until
from explicit_frames import A_B
from explicit_frames import A_W
from explicit_frames import enu_quat_xyzw
from explicit_frames import enu_trajectory_msg
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy
from rclpy.qos import qos_profile_sensor_data
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy

from uuv_smc.core.config import resolve_config
from uuv_smc.core.geometry.rotations import quat_from_euler
from uuv_smc.core.geometry.rotations import quat_to_rotmat
from uuv_smc.core.geometry.state import DesiredState
from uuv_smc.core.model.plant import Plant
from uuv_smc.core.model.vehicle_file import load_vehicle
from uuv_smc.core.trajectory import plan_trajectory
from uuv_smc.nodes.smc_controller import SmcController

RATE = 50.0


class FakeVehicle(Node):
    """A vehicle stack publishing ENU/FLU odometry and applying FLU wrenches."""

    def __init__(self, **kwargs):
        super().__init__('fake_vehicle', **kwargs)
        params = load_vehicle('bluerov2_heavy')
        x0 = np.zeros(13)
        x0[2] = 2.0
        x0[3:7] = quat_from_euler(0.0, 0.0, 0.3)
        self.plant = Plant(params, x0=x0)
        self.tau_frd = np.zeros(6)
        self.wrenches = []
        self.bad_frames = 0
        self.last_stamp = None
        self.pub = self.create_publisher(Odometry, 'odom', qos_profile_sensor_data)
        self.create_subscription(WrenchStamped, 'cmd_wrench', self._on_wrench, 10)
        self.create_timer(1.0 / RATE, self._tick)

    def _on_wrench(self, msg):
        if msg.header.frame_id != 'base_link':
            self.bad_frames += 1
            return
        f, m = msg.wrench.force, msg.wrench.torque
        flu = np.array([f.x, f.y, f.z, m.x, m.y, m.z])
        self.tau_frd = np.concatenate([A_B @ flu[:3], A_B @ flu[3:]])
        self.wrenches.append(flu)

    def _tick(self):
        # Like a real vehicle, the body moves on the wall clock: each step integrates the
        # time elapsed between two odometry stamps, not the nominal period, so a tick
        # delayed by a busy CPU leaves state and stamp consistent (only sampled later).
        now = self.get_clock().now()
        if self.last_stamp is not None:
            self.plant.step((now - self.last_stamp).nanoseconds * 1e-9, tau=self.tau_frd)
        self.last_stamp = now
        msg = Odometry()
        msg.header.stamp = now.to_msg()
        msg.header.frame_id = 'odom'
        msg.child_frame_id = 'base_link'
        p_enu = A_W @ self.plant.p
        msg.pose.pose.position.x, msg.pose.pose.position.y, msg.pose.pose.position.z = p_enu
        o = msg.pose.pose.orientation
        o.x, o.y, o.z, o.w = enu_quat_xyzw(self.plant.q)
        v_flu, w_flu = A_B @ self.plant.nu[:3], A_B @ self.plant.nu[3:]
        tw = msg.twist.twist
        tw.linear.x, tw.linear.y, tw.linear.z = v_flu
        tw.angular.x, tw.angular.y, tw.angular.z = w_flu
        msg.pose.covariance[0] = 0.01  # a real filter fills covariances; ignored here
        self.pub.publish(msg)


def test_controller_flies_an_enu_vehicle_stack(ros_context, executor):
    vehicle = FakeVehicle(context=ros_context)
    controller = SmcController(context=ros_context, cli_args=[
        '--ros-args', '--params-file', str(resolve_config('smc_bluerov2_heavy'))])
    planner = Node('mission_planner', context=ros_context)
    for node in (vehicle, controller, planner):
        executor.add_node(node)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    from trajectory_msgs.msg import MultiDOFJointTrajectory
    pub = planner.create_publisher(MultiDOFJointTrajectory, 'trajectory', latched)

    # Let the controller station-keep for a moment on the first pose it received.
    assert spin_until(executor, lambda: len(vehicle.wrenches) > 25, timeout_sec=20.0)
    start_ned = vehicle.plant.p.copy()
    goal_ned = start_ned + np.array([1.2, -0.8, 0.5])
    goal_yaw = -1.0
    start = DesiredState(p=start_ned, q=quat_from_euler(0.0, 0.0, 0.3))
    traj = plan_trajectory(
        'waypoints', {'positions': [goal_ned.tolist()], 'yaws': [goal_yaw],
                      'yaw_mode': 'waypoint'}, start,
        {'max_speed': 0.4, 'max_accel': 0.2, 'max_yaw_rate': 0.4, 'max_yaw_accel': 0.4})
    assert math.isfinite(traj.duration) and traj.duration < 12.0
    times = np.arange(0.0, traj.duration + 0.05, 0.05)
    t0 = planner.get_clock().now()
    pub.publish(enu_trajectory_msg(traj, t0.to_msg(), times))

    def final_errors():
        error = np.linalg.norm(vehicle.plant.p - goal_ned)
        yaw = math.atan2(*(quat_to_rotmat(vehicle.plant.q)[[1, 0], 0]))
        return error, abs(math.remainder(yaw - goal_yaw, 2 * math.pi))

    def arrived():
        plan_over = (planner.get_clock().now() - t0).nanoseconds * 1e-9 > traj.duration
        error, yaw_error = final_errors()
        settled = np.linalg.norm(vehicle.plant.nu[:3]) < 0.02
        return plan_over and settled and error < 0.05 and yaw_error < math.radians(2.0)

    # Wait for the arrival itself (plan over, at rest on the goal); the deadline is generous
    # because a loaded CPU samples the loop less often, which only slows the settling.
    spin_until(executor, arrived, timeout_sec=traj.duration + 60.0)
    error, yaw_error = final_errors()
    assert vehicle.bad_frames == 0
    assert sum(controller.dropped.values()) == 0, controller.dropped
    # The vehicle must arrive: within 5 cm and 2 deg of the goal (real time, [WU] nominal
    # model on the [VB] vehicle, no current: the integral surface removes the offset).
    assert error < 0.05, f'final position error {error:.3f} m'
    assert yaw_error < math.radians(2.0), yaw_error
    assert all(np.all(np.isfinite(w)) for w in vehicle.wrenches)
